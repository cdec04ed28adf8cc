"""How much of the sampling tracker's action is a function of the state a student sees?

Distillation (:mod:`freemotion.tracking.learned.distill`) regresses the student's PD targets on the
expert's. Two measurements bound what it can learn:

* :func:`label_spread` — along the expert's own run of a clip, at every ``every``-th control
  window, the expert plans again from the *same* simulation state and the same warm start with
  ``seeds`` different random streams: the per-hinge standard deviation of the first action (rad)
  is label noise no student can fit; it is compared with how far the mean label lies from the
  nominal plan (reference + inverse-dynamics feed-forward) and with the warm start's own first
  step (the expert's memory of earlier windows, which the state does not show).
* :func:`label_predictability` — on a distillation data file (``<ckpt>.distill.npz``), an MLP on
  the student's inputs is fitted to the labels' offset from the nominal on a random 80 % and
  scored on the other 20 %: held-out L1 next to the L1 of predicting the nominal (zero offset).
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import torch

from freemotion.motion.clip import Clip
from freemotion.physics.scene import Scene
from freemotion.tracking.learned.checkpoint import TrackingCheckpointError
from freemotion.tracking.learned.data import Task
from freemotion.tracking.reference import Reference
from freemotion.tracking.sampling import SamplingConfig, _Planner


def label_spread(clip: Clip, scene: Scene | None = None, *, seeds: int = 6, every: int = 5,
                 cfg: SamplingConfig | None = None) -> dict:
    """See the module docstring (``cfg``: the sampling tracker's, default its defaults). Means
    over the probed windows, in rad."""
    cfg = cfg if cfg is not None else SamplingConfig()
    scene = scene if scene is not None else Scene.flat()
    task = Task.build(clip, scene)
    ref = Reference(clip, scene)
    sim = ref.sim
    base = task.action_base("feedforward")
    q0, v0 = ref.start_state()
    mujoco.mj_resetData(sim.model, sim.data)
    sim.data.qpos[:], sim.data.qvel[:] = q0, v0
    mujoco.mj_forward(sim.model, sim.data)
    planner = _Planner(ref, cfg)
    spec = mujoco.mjtState.mjSTATE_INTEGRATION
    saved = np.empty(mujoco.mj_stateSize(sim.model, spec))
    spread, offset, memory = [], [], []
    last = min(ref.n_windows, task.num_frames - 1)

    def restore() -> None:
        mujoco.mj_setState(sim.model, sim.data, saved, spec)
        mujoco.mj_forward(sim.model, sim.data)

    for w in range(last):
        if w and w % every == 0:
            mujoco.mj_getState(sim.model, sim.data, saved, spec)
            residual, rng = planner.residual.copy(), planner.rng
            labels = []
            for k in range(seeds):
                restore()
                planner.residual = residual.copy()
                planner.rng = np.random.default_rng(10_000 + 97 * w + k)
                labels.append(planner.plan(sim, w).reshape(-1))
            L = np.stack(labels)
            spread.append(float(L.std(axis=0).mean()))
            offset.append(float(np.abs(L.mean(axis=0) - base[w + 1]).mean()))
            memory.append(float(np.abs(residual[1]).mean()))  # the shifted warm start's first step
            restore()
            planner.residual, planner.rng = residual, rng
        sim.step(planner.plan(sim, w))
    planner.close()
    return {"clip": clip.meta.get("name", ""), "scene": scene.type, "probes": len(spread),
            "seeds": seeds, "seed_std_rad": float(np.mean(spread)) if spread else None,
            "mean_label_offset_rad": float(np.mean(offset)) if offset else None,
            "warm_start_rad": float(np.mean(memory)) if memory else None}


def label_predictability(data: str | Path, *, steps: int = 3000, seed: int = 0) -> dict:
    """See the module docstring. L1 values are means over the 69 hinges (rad)."""
    from freemotion.tracking.learned.collect import policy_inputs

    path = Path(data)
    try:
        with np.load(path) as z:
            d = {k: torch.as_tensor(z[k]) for k in ("state", "hm", "target", "target_hm",
                                                      "ref_a", "expert")}
    except (OSError, ValueError, KeyError) as e:
        raise TrackingCheckpointError(f"{path}: not a distillation data file ({e}); expected "
                                      "the <ckpt>.distill.npz that `--method distill` writes"
                                      ) from None
    n = len(d["expert"])
    if n < 10:
        raise TrackingCheckpointError(f"{path}: {n} labels; at least 10 are needed")
    g = torch.Generator().manual_seed(seed)
    torch.manual_seed(seed)
    obs, tgt = policy_inputs(d["state"], d["hm"], d["target"], d["target_hm"])
    x = torch.cat([obs, tgt, d["hm"]], dim=-1)
    x = (x - x.mean(0)) / x.std(0).clamp_min(1e-2)
    y = d["expert"] - d["ref_a"]
    perm = torch.randperm(n, generator=g)
    cut = int(0.8 * n)
    tr, te = perm[:cut], perm[cut:]
    net = torch.nn.Sequential(torch.nn.Linear(x.shape[1], 512), torch.nn.ELU(),
                              torch.nn.Linear(512, 512), torch.nn.ELU(), torch.nn.Linear(512, 69))
    opt = torch.optim.Adam(net.parameters(), 1e-3)
    for _ in range(steps):
        b = tr[torch.randint(0, len(tr), (256,), generator=g)]
        loss = (net(x[b]) - y[b]).abs().mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
    with torch.no_grad():
        fit = lambda idx: float((net(x[idx]) - y[idx]).abs().mean())  # noqa: E731
        nominal = float(y[te].abs().mean())
        held_out = fit(te)
        return {"data": str(path), "labels": n, "train_l1_rad": fit(tr),
                "held_out_l1_rad": held_out, "nominal_l1_rad": nominal,
                "explained_fraction": (nominal - held_out) / nominal if nominal > 0 else None}
