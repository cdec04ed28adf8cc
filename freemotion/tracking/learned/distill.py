"""The cheaper route: distil the policy from the sampling tracker (behaviour cloning + DAgger).

Instead of back-propagating through a world model, the same posterior/decoder is trained by
supervised learning on the **expert's** PD targets: the physics package's predictive-sampling
planner is queried at every state the rollouts visit (DAgger relabelling), so the student also
learns what to do in the states its own mistakes lead to.

One iteration (:meth:`Distiller.iteration`):

1. roll out ``episodes_per_iter`` episodes (start frames drawn where the student is weakest, as
   in :class:`~freemotion.tracking.learned.train.Trainer`); at every control step the expert
   plans from the current state, and the executed action is the expert's with probability β (1
   in the first iteration, then ``beta_decay``ⁱ) and the student's otherwise; the (state,
   reference, expert action) triple is stored;
2. ``updates`` mini-batches drawn from all the aggregated data: L1 between the student's action
   (posterior mean + std·ε through the decoder) and the expert's, plus the KL to the learnable
   prior with the ControlVAE weight.

The aggregated data is saved beside the checkpoint (``<ckpt>.distill.npz``, :meth:`Distiller.save`)
so that a resumed run keeps every expert label. The result is a normal checkpoint (the world
model in it is untrained and unused by the tracker).
The expert is the planner of :mod:`freemotion.tracking.sampling` (``_Planner``, private
there; the physics package may want to expose it).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from freemotion.physics.sim import SimulationDiverged
from freemotion.tracking.learned.checkpoint import TrackingCheckpointError
from freemotion.tracking.learned.collect import (
    EpisodeResult,
    act,
    decode_action,
    policy_inputs,
    start_episode,
)
from freemotion.tracking.learned.features import pack_state, state_height_maps
from freemotion.tracking.learned.networks import kl_divergence
from freemotion.tracking.learned.train import IterationLog, Trainer
from freemotion.tracking.reference import Reference
from freemotion.tracking.sampling import SamplingConfig, _Planner


@dataclass(frozen=True)
class DistillConfig:
    episodes_per_iter: int = 4
    episode_len: int = 20  # control steps (1 s)
    beta_decay: float = 0.5
    updates: int = 200  # mini-batches per iteration, drawn from all the data gathered so far
    batch: int = 256
    lr: float = 1e-3
    samples: int = 32  # sampling planner: samples per window (the tracker's default)
    horizon: float = 0.5  # s (the tracker's default: a shorter one recovers less)
    threads: int = 0  # planner threads (0: all cores)


class Distiller:
    """DAgger distillation into ``trainer``'s policy (see the module docstring); ``trainer``
    provides the tasks, the networks, evaluation, the per-frame statistics and checkpoints."""

    def __init__(self, trainer: Trainer, cfg: DistillConfig = DistillConfig()):
        self.tr = trainer
        self.cfg = cfg
        # The trainer's policy optimiser, so its moments are saved with the checkpoint.
        self.opt = trainer.opt_policy
        for g in self.opt.param_groups:
            g["lr"] = cfg.lr
        self.refs: dict[int, Reference] = {}
        self.data: dict[str, list[np.ndarray]] = {k: [] for k in
                                                  ("state", "hm", "target", "target_hm",
                                                   "ref_a", "expert")}
        self.sampling = SamplingConfig(samples=cfg.samples, horizon=cfg.horizon,
                                       threads=cfg.threads)

    @staticmethod
    def data_path(ckpt: str | Path) -> Path:
        """The aggregated DAgger data beside checkpoint ``ckpt``: ``<ckpt>.distill.npz``."""
        ckpt = Path(ckpt)
        return ckpt.with_name(ckpt.name + ".distill.npz")

    def save(self, ckpt: str | Path) -> None:
        """Write the aggregated data (so a resumed run keeps every expert label)."""
        if not self.data["expert"]:
            return
        path = self.data_path(ckpt)
        tmp = path.with_name(path.name + ".tmp.npz")
        arrays = {k: np.stack(v) for k, v in self.data.items()}
        np.savez(tmp, **arrays)  # type: ignore[arg-type]  # mypy maps ** onto allow_pickle
        tmp.replace(path)

    def load(self, ckpt: str | Path) -> int:
        """Read the data saved by :meth:`save` beside ``ckpt`` (if any); returns its size."""
        path = self.data_path(ckpt)
        if not path.is_file():
            return 0
        try:
            with np.load(path) as z:
                loaded = {k: list(z[k]) for k in self.data}
        except (OSError, ValueError, KeyError) as e:
            raise TrackingCheckpointError(f"{path}: unreadable distillation data ({e}); "
                                          "delete it to start the data afresh") from None
        self.data = loaded
        return len(loaded["expert"])

    def ref(self, k: int) -> Reference:
        if k not in self.refs:
            t = self.tr.tasks[k]
            self.refs[k] = Reference(t.clip, t.scene)
        return self.refs[k]

    def rollout(self, k: int, start: int, beta: float, rng: np.random.Generator) -> EpisodeResult:
        task, ref = self.tr.tasks[k], self.ref(k)
        sim = ref.sim
        s, hm = start_episode(sim, task, start)
        planner = _Planner(ref, self.sampling)
        base = task.action_base(self.tr.model_cfg.action_mode)
        pol = self.tr.sync_cpu_policy()
        states, hms, actions, errors = [s], [hm], [], []
        failed = False
        last = min(task.num_frames - 1, start + self.cfg.episode_len)
        for f in range(start + 1, last + 1):
            expert = planner.plan(sim, f - 1).reshape(-1).astype(np.float32)
            student = act(pol, states[-1][None], hms[-1][None], task.ref_states[f][None],
                          task.ref_hm[f][None], base[f][None])[0]
            for key, v in (("state", states[-1]), ("hm", hms[-1]), ("target", task.ref_states[f]),
                           ("target_hm", task.ref_hm[f]), ("ref_a", base[f]),
                           ("expert", expert)):
                self.data[key].append(v)
            a = expert if rng.random() < beta else student
            try:
                sim.step(a.reshape(23, 3).astype(np.float64))
            except SimulationDiverged:
                failed = True
                break
            s = pack_state(sim.state())
            err = float(np.linalg.norm(s[:, :3] - task.ref_states[f][:, :3], axis=1).mean())
            states.append(s)
            hms.append(state_height_maps(task.scene, s[None])[0])
            actions.append(a)
            errors.append(err)
            if err > self.tr.cfg.fail_distance or task.scene.fell_off(s[:, :3]):
                failed = True
                break
        planner.close()
        return EpisodeResult(k, start, np.stack(states), np.stack(hms),
                             np.stack(actions) if actions else np.zeros((0, 69), np.float32),
                             np.array(errors, np.float32), failed)

    def fit(self, rng: np.random.Generator) -> float:
        tr, cfg = self.tr, self.cfg
        if not self.data["expert"]:
            return float("nan")
        d = {k: torch.as_tensor(np.stack(v)).to(tr.device) for k, v in self.data.items()}
        n = len(d["expert"])
        std = tr.model_cfg.posterior_std
        losses = []
        if n:
            for _ in range(cfg.updates):
                b = torch.as_tensor(rng.integers(0, n, min(cfg.batch, n)), device=tr.device)
                obs, tgt = policy_inputs(d["state"][b], d["hm"][b], d["target"][b],
                                         d["target_hm"][b])
                mu, res = tr.policy.latent(obs, tgt, d["hm"][b])
                a, _ = decode_action(tr.policy, obs, mu + res + std * torch.randn_like(mu),
                                     d["ref_a"][b])
                loss = (a - d["expert"][b]).abs().mean() \
                    + tr.kl_weight() * kl_divergence(res, std).mean()
                self.opt.zero_grad(set_to_none=True)
                loss.backward()
                torch.nn.utils.clip_grad_norm_(tr.policy.parameters(), tr.cfg.grad_clip)
                self.opt.step()
                losses.append(float(loss.detach()))
        tr.counters.policy_updates += len(losses)
        return float(np.mean(losses)) if losses else float("nan")

    def iteration(self) -> IterationLog:
        tr = self.tr
        t0 = time.perf_counter()
        beta = self.cfg.beta_decay ** tr.counters.iteration
        eps = tr.plan_episodes(self.cfg.episodes_per_iter)
        res = [self.rollout(e.task, e.start, beta, tr.rng) for e in eps]
        for r in res:
            tr.buffer.add(r)
        tr.update_err_stats(res)
        if tr.counters.iteration == 0 and not bool(tr.policy.obs_norm.fitted):
            tr.fit_normalizers()  # statistics of the first (expert-driven, β = 1) rollouts
        t1 = time.perf_counter()
        loss = self.fit(tr.rng)
        t2 = time.perf_counter()
        got = sum(len(r.errors) for r in res)
        tr.counters.env_steps += got
        tr.counters.iteration += 1
        tr.counters.train_wall_s += t2 - t0
        errs = np.concatenate([r.errors for r in res if len(r.errors)] or [np.zeros(1)])
        log = IterationLog(iteration=tr.counters.iteration, env_steps=tr.counters.env_steps,
                           train_wall_s=tr.counters.train_wall_s, world_loss=float("nan"),
                           policy_loss=loss, track_loss=loss, kl=float("nan"),
                           kl_weight=tr.kl_weight(),
                           episode_success=float(np.mean([not r.failed for r in res])),
                           mean_error_m=float(errs.mean()),
                           mean_episode_len=float(np.mean([len(r.errors) for r in res])),
                           collect_s=t1 - t0, world_s=0.0, policy_s=t2 - t1)
        from dataclasses import asdict

        tr.history.append(asdict(log))
        return log
