"""The learned tracker ``controlvae`` behind the physics package's tracker interface.

At every control window it observes the simulated state and the height map, takes the reference
state of the next control frame (the clip at 20 Hz), runs the posterior encoder (its mean, no
sampling; the prior is not used) and the decoder, and sends the PD targets to the simulation
(the physics package's :func:`~freemotion.tracking.reference.run_tracking` loop, so failures,
recording and timing are the same as for every tracker). Networks run on the CPU under
``torch.no_grad`` with one thread.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from freemotion.motion.clip import Clip
from freemotion.physics.scene import Scene
from freemotion.physics.sim import Simulation
from freemotion.tracking.base import Progress, TrackResult
from freemotion.tracking.learned.checkpoint import (
    TrackingCheckpointError,
    load_checkpoint,
    load_state,
)
from freemotion.tracking.learned.collect import act
from freemotion.tracking.learned.config import model_config_from_dict
from freemotion.tracking.learned.data import Task
from freemotion.tracking.learned.features import pack_state, state_height_maps
from freemotion.tracking.learned.networks import Policy
from freemotion.tracking.reference import Reference, run_tracking

#: The checkpoint shipped with the package.
DEFAULT_CHECKPOINT = Path(__file__).parent / "checkpoints" / "default.pt"


def load_policy(path: str | Path | None = None) -> tuple[Policy, dict]:
    """The policy of a checkpoint (default: the shipped one) and the checkpoint's dictionary."""
    p = Path(path) if path is not None else DEFAULT_CHECKPOINT
    if path is None and not p.is_file():
        raise TrackingCheckpointError(
            f"no default checkpoint at {p}; train one with `freemotion train-tracker CLIPS --out "
            "CKPT` and pass --policy CKPT")
    ck = load_checkpoint(p)
    try:
        cfg = model_config_from_dict(ck["model_config"])
    except TypeError as e:
        raise TrackingCheckpointError(f"{p}: bad model_config ({e}); expected the fields of "
                                      "freemotion.tracking.learned.config.ModelConfig") from None
    policy = Policy(cfg)
    load_state(policy, ck["policy"], "policy", p)
    policy.eval()
    return policy, ck


class ControlVAETracker:
    """``track(clip, scene)`` with a trained policy (``policy``: checkpoint path, default the
    shipped one). ``stop_on_failure`` as for the other trackers."""

    name = "controlvae"

    def __init__(self, policy: str | Path | None = None, *, stop_on_failure: bool = True,
                 threads: int = 1):
        self.path = Path(policy) if policy is not None else DEFAULT_CHECKPOINT
        self.policy, ck = load_policy(policy)
        self.counters = dict(ck.get("counters", {}))
        self.config_name = ck.get("config_name", "")
        self.stop_on_failure = stop_on_failure
        self.threads = threads

    def track(self, clip: Clip, scene: Scene | None = None, *,
              progress: Progress | None = None) -> TrackResult:
        """Track ``clip`` in ``scene`` (default flat ground) with the policy."""
        scene = scene if scene is not None else Scene.flat()
        ref = Reference(clip, scene)
        task = Task.build(clip, scene, sim=ref.sim)
        last = task.num_frames - 1
        base = task.action_base(self.policy.cfg.action_mode)

        def policy(sim: Simulation, window: int) -> np.ndarray:
            s = pack_state(sim.state())[None]
            hm = state_height_maps(scene, s)
            f = min(window + 1, last)
            a = act(self.policy, s, hm, task.ref_states[f][None], task.ref_hm[f][None],
                    base[f][None])
            return a[0].reshape(23, 3).astype(np.float64)

        old = torch.get_num_threads()
        torch.set_num_threads(self.threads)
        try:
            result = run_tracking(ref, policy, stop_on_failure=self.stop_on_failure,
                                  name=self.name, progress=progress,
                                  info={"checkpoint": str(self.path),
                                        "config": self.config_name,
                                        "action_mode": self.policy.cfg.action_mode,
                                        "train_wall_s": float(
                                            self.counters.get("train_wall_s", 0.0)),
                                        "train_env_steps": int(self.counters.get("env_steps", 0))})
        finally:
            torch.set_num_threads(old)
        return result
