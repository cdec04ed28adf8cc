"""Model-based training of the tracker as in ControlVAE, with height maps in the loop.

One iteration (:meth:`Trainer.iteration`):

1. **Collect** ``transitions_per_iter`` simulated transitions with the current policy
   (posterior latent sampled with the fixed std, actions + N(0, ``action_noise``), a
   ``prior_fraction`` of episodes acting from the prior), from start frames drawn where the
   policy is weakest (per-frame error statistics, :meth:`Trainer.plan_episodes`), with early
   termination (0.5 m mean body error, a fall, a divergence); store them in the replay buffer.
2. **World model**: ``world_batches`` mini-batches of ``world_batch`` runs of ``world_rollout``
   real transitions; starting from the first real state and feeding the real actions, the model
   predicts each next state (Δv, Δω integrated by semi-implicit Euler); L1 loss on the
   observation parts against the real states (``world_weights``).
3. **Policy**: ``policy_batches`` mini-batches of ``policy_batch`` real start states rolled out
   ``policy_rollout`` steps through the (frozen) world model with the posterior's actions toward
   the reference; loss Σ γᵗ (tracking L1 (``weights``) + KL weight · KL + action regulariser),
   back-propagated through the world model into the policy. Height maps along imagined
   rollouts are read from the task's scene at the imagined pelvis (no gradient).

Rollouts never span two clips (each run stays within one task's reference, which is padded with
its last frame past the end).
"""

from __future__ import annotations

import csv
import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import torch

from freemotion.errors import FreeMotionError
from freemotion.physics.character import CONTROL_HZ
from freemotion.tracking.learned.buffer import ReplayBuffer
from freemotion.tracking.learned.checkpoint import (
    CHECKPOINT_FORMAT,
    TrackingCheckpointError,
    load_buffer,
    load_checkpoint,
    load_state,
    save_buffer,
    save_checkpoint,
)
from freemotion.tracking.learned.collect import (
    Collector,
    Episode,
    EpisodeResult,
    decode_action,
    policy_inputs,
)
from freemotion.tracking.learned.config import (
    LossWeights,
    ModelConfig,
    TrainConfig,
    model_config_from_dict,
    train_config_from_dict,
)
from freemotion.tracking.learned.data import Task, clip_hash
from freemotion.tracking.learned.features import (
    delta_local,
    flat_obs,
    heading,
    height_maps,
    integrate,
    observe,
)
from freemotion.tracking.learned.networks import Policy, WorldModel, kl_divergence

DT = 1.0 / CONTROL_HZ
#: Per-frame error given to frames never visited (m): they are sampled first.
UNSEEN_ERROR = 0.5
#: Smoothing of the per-frame error statistics (weight of a new measurement).
ERR_EMA = 0.3
#: Added to every frame's error when sampling start frames, so no frame is left out.
ERR_FLOOR = 0.05
#: Control frames before a failure that are marked as failing (0.5 s).
FAIL_LOOKBACK = 10


class TrainingError(FreeMotionError, RuntimeError):
    """Training cannot start or continue (no tasks, CUDA missing, incompatible resume)."""

    #: Each is a usage error (what was asked for cannot be done here); RuntimeError kept for
    #: callers.
    exit_code = 2


def resolve_device(name: str) -> torch.device:
    if name == "cpu":
        return torch.device("cpu")
    if name == "cuda":
        if not torch.cuda.is_available():
            raise TrainingError("--device cuda was asked for, but torch sees no CUDA device "
                                f"(torch {torch.__version__}, built with CUDA "
                                f"{torch.version.cuda or 'none'}); use --device cpu")
        return torch.device("cuda")
    raise TrainingError(f"unknown device {name!r}; devices are: cpu, cuda")


def part_loss(pred: torch.Tensor, pred_hm: torch.Tensor, target: torch.Tensor,
              target_hm: torch.Tensor, w: LossWeights) -> torch.Tensor:
    """(B,) weighted L1 between the observation parts of predicted and target states
    (velocities scaled by the control period), plus the world pelvis position error."""
    p, t = observe(pred, pred_hm), observe(target, target_hm)
    loss = (w.pos * (p["pos"] - t["pos"]).abs().mean(-1)
            + w.rot * (p["rot"] - t["rot"]).abs().mean(-1)
            + w.vel * DT * (p["vel"] - t["vel"]).abs().mean(-1)
            + w.avel * DT * (p["avel"] - t["avel"]).abs().mean(-1)
            + w.height * (p["height"] - t["height"]).abs().mean(-1)
            + w.up * (p["up"] - t["up"]).abs().mean(-1))
    return loss + w.root * (pred[..., 0, 0:3] - target[..., 0, 0:3]).abs().mean(-1)


@dataclass
class Counters:
    iteration: int = 0
    env_steps: int = 0
    train_wall_s: float = 0.0
    world_updates: int = 0
    policy_updates: int = 0


@dataclass
class IterationLog:
    iteration: int
    env_steps: int
    train_wall_s: float
    world_loss: float
    policy_loss: float
    track_loss: float
    kl: float
    kl_weight: float
    episode_success: float
    mean_error_m: float
    mean_episode_len: float
    collect_s: float
    world_s: float
    policy_s: float
    eval_success: float = float("nan")
    eval_mpjpe_mm: float = float("nan")


class Trainer:
    """State of one training run (networks, optimisers, buffer, statistics); see the module
    docstring. ``tasks`` are clips in scenes, ``workers`` collection processes (0: in process)."""

    def __init__(self, tasks: list[Task], model_cfg: ModelConfig, train_cfg: TrainConfig, *,
                 device: str = "cpu", workers: int = 0, seed: int = 0,
                 config_name: str = "custom"):
        if not tasks:
            raise TrainingError("no tasks to train on: give at least one clip")
        self.tasks = tasks
        self.model_cfg = model_cfg
        self.cfg = train_cfg
        self.config_name = config_name
        self.device = resolve_device(device)
        self.seed = seed
        self.rng = np.random.default_rng(seed)
        torch.manual_seed(seed)
        self.policy = Policy(model_cfg).to(self.device)
        self.world = WorldModel(model_cfg).to(self.device)
        self.opt_policy = torch.optim.RAdam(self.policy.parameters(), lr=train_cfg.policy_lr)
        self.opt_world = torch.optim.RAdam(self.world.parameters(), lr=train_cfg.world_lr)
        self.buffer = ReplayBuffer(train_cfg.buffer_size)
        self.counters = Counters()
        self.history: list[dict] = []
        self.err_stats = [np.full(t.num_frames, UNSEEN_ERROR, np.float32) for t in tasks]
        self.workers = workers
        self._collector: Collector | None = None
        self._cpu_policy = Policy(model_cfg)
        # Reference tensors of all tasks, padded to the longest (index clamped per task).
        tmax = max(t.num_frames for t in tasks)
        ref = np.zeros((len(tasks), tmax, 24, 13), np.float32)
        ref_hm = np.zeros((len(tasks), tmax, 121), np.float32)
        ref_a = np.zeros((len(tasks), tmax, 69), np.float32)
        for k, t in enumerate(tasks):
            n = t.num_frames
            ref[k, :n], ref_hm[k, :n] = t.ref_states, t.ref_hm
            ref_a[k, :n] = t.action_base(self.model_cfg.action_mode)
            ref[k, n:], ref_hm[k, n:], ref_a[k, n:] = (ref[k, n - 1], ref_hm[k, n - 1],
                                                       ref_a[k, n - 1])
        self.ref = torch.as_tensor(ref, device=self.device)
        self.ref_hm = torch.as_tensor(ref_hm, device=self.device)
        self.ref_a = torch.as_tensor(ref_a, device=self.device)
        self.lengths = np.array([t.num_frames for t in tasks])
        scene_keys: dict[str, int] = {}
        self.task_scene = np.array([scene_keys.setdefault(repr(t.scene.to_dict()), len(scene_keys))
                                    for t in tasks])
        self.scenes = {v: tasks[int(np.flatnonzero(self.task_scene == v)[0])].scene
                       for v in scene_keys.values()}

    # --- collection ----------------------------------------------------------------------
    @property
    def collector(self) -> Collector:
        if self._collector is None:
            self._collector = Collector(self.tasks, self.model_cfg, self.workers)
        return self._collector

    def close(self) -> None:
        if self._collector is not None:
            self._collector.close()
            self._collector = None

    def plan_episodes(self, n: int) -> list[Episode]:
        """``n`` episodes whose (task, start frame) are drawn ∝ per-frame error + a floor."""
        weights = [np.asarray(e[:-1] if len(e) > 1 else e, np.float64) + ERR_FLOOR
                   for e in self.err_stats]
        flat = np.concatenate(weights)
        pick = self.rng.choice(len(flat), size=n, p=flat / flat.sum())
        offsets = np.cumsum([0] + [len(w) for w in weights])
        out = []
        for p in pick:
            k = int(np.searchsorted(offsets, p, side="right") - 1)
            start = int(p - offsets[k])
            out.append(Episode(k, start, self.cfg.collect_len,
                               bool(self.rng.random() < self.cfg.prior_fraction)))
        return out

    def update_err_stats(self, results: list[EpisodeResult]) -> None:
        for r in results:
            e = self.err_stats[r.task]
            frames = r.start + 1 + np.arange(len(r.errors))
            frames = np.minimum(frames, len(e) - 1)
            e[frames] = (1 - ERR_EMA) * e[frames] + ERR_EMA * r.errors
            if r.failed:  # the frames just before a failure count as failing
                f = min(r.start + len(r.errors) + 1, len(e) - 1)
                lo = max(r.start, f - FAIL_LOOKBACK)
                e[lo:f + 1] = np.maximum(e[lo:f + 1], self.cfg.fail_distance)

    def sync_cpu_policy(self) -> Policy:
        self._cpu_policy.load_state_dict({k: v.detach().cpu()
                                          for k, v in self.policy.state_dict().items()})
        self._cpu_policy.eval()
        return self._cpu_policy

    def collect(self) -> dict:
        target = self.cfg.transitions_per_iter
        got, results = 0, []
        pol = self.sync_cpu_policy()
        while got < target:
            n_ep = max(2 * max(self.workers, 1),
                       math.ceil((target - got) / max(self.cfg.collect_len // 2, 1)))
            eps = self.plan_episodes(n_ep)
            res = self.collector.run(pol, eps, sample=True, noise=self.cfg.action_noise,
                                     fail_distance=self.cfg.fail_distance,
                                     seed=int(self.rng.integers(2**31)))
            for r in res:
                got += self.buffer.add(r)
            results += res
        self.update_err_stats(results)
        self.counters.env_steps += got
        post = [r for r in results if not r.failed]
        lens = [len(r.errors) for r in results]
        errs = np.concatenate([r.errors for r in results if len(r.errors)] or [np.zeros(1)])
        return {"transitions": got, "episode_success": len(post) / max(len(results), 1),
                "mean_error_m": float(errs.mean()), "mean_episode_len": float(np.mean(lens))}

    def fit_normalizers(self) -> None:
        """Fit the input/output statistics on the buffer (once, after the first collection)."""
        n = len(self.buffer)
        d = {k: torch.as_tensor(v[:n]) for k, v in self.buffer.data.items()}
        task = self.buffer.index["task"][:n]
        frame = np.minimum(self.buffer.index["frame"][:n] + 1, self.lengths[task] - 1)
        ref = self.ref.cpu()[task, frame]
        ref_hm = self.ref_hm.cpu()[task, frame]
        with torch.no_grad():
            obs, tgt = policy_inputs(d["state"], d["hm"], ref, ref_hm)
            for norm, x in ((self.policy.obs_norm, obs), (self.policy.target_norm, tgt),
                            (self.policy.hm_norm, d["hm"]), (self.world.act_norm, d["action"]),
                            (self.world.delta_norm,
                             delta_local(d["state"], d["next_state"]).reshape(n, -1))):
                norm.fit(x.to(self.device))

    # --- height maps of imagined states ---------------------------------------------------
    def imagined_hm(self, task: np.ndarray, state: torch.Tensor) -> torch.Tensor:
        s = state.detach()
        h = heading(s)
        pelvis = s[:, 0, 0:3].cpu().numpy().astype(np.float64)
        cs = torch.stack([h.c, h.s], -1).cpu().numpy().astype(np.float64)
        out = np.empty((len(task), 121), np.float32)
        sc = self.task_scene[task]
        for key, scene in self.scenes.items():
            m = sc == key
            if m.any():
                out[m] = height_maps(scene, pelvis[m], cs[m])
        return torch.as_tensor(out, device=self.device)

    # --- updates ---------------------------------------------------------------------------
    def world_step(self) -> float:
        cfg = self.cfg
        b = self.buffer.sample(cfg.world_batch, cfg.world_rollout, self.rng)
        t = {k: torch.as_tensor(v, device=self.device) for k, v in b.items()
             if k not in ("task", "frame")}
        s = t["state"][:, 0]
        total = torch.zeros((), device=self.device)
        for j in range(cfg.world_rollout):
            hm = t["hm"][:, j]  # the real trajectory's height map (close to the imagined one)
            obs = flat_obs(observe(s, hm))
            delta = self.world(self.policy.obs_norm(obs).detach(), t["action"][:, j],
                               self.policy.hm_norm(hm).detach())
            s = integrate(s, delta, DT)
            m = t["mask"][:, j]
            total = total + (part_loss(s, t["next_hm"][:, j], t["next_state"][:, j],
                                       t["next_hm"][:, j], cfg.world_weights) * m).sum() \
                / m.sum().clamp_min(1.0)
        loss = total / cfg.world_rollout
        self.opt_world.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_norm_(self.world.parameters(), cfg.grad_clip)
        self.opt_world.step()
        self.counters.world_updates += 1
        return float(loss.detach())

    def kl_weight(self) -> float:
        u = min(self.counters.iteration / max(self.cfg.kl_ramp_iters, 1), 1.0)
        return self.cfg.kl_start + u * (self.cfg.kl_end - self.cfg.kl_start)

    def policy_step(self) -> tuple[float, float, float]:
        cfg = self.cfg
        b = self.buffer.sample(cfg.policy_batch, 1, self.rng)
        task, frame = b["task"], b["frame"]
        s = torch.as_tensor(b["state"][:, 0], device=self.device)
        hm = torch.as_tensor(b["hm"][:, 0], device=self.device)
        task_t = torch.as_tensor(task, device=self.device)
        for p in self.world.parameters():
            p.requires_grad_(False)
        total = torch.zeros((), device=self.device)
        track_sum, kl_sum, norm = 0.0, 0.0, 0.0
        klw = self.kl_weight()
        std = self.model_cfg.posterior_std
        try:
            for j in range(cfg.policy_rollout):
                f = torch.as_tensor(np.minimum(frame + j + 1, self.lengths[task] - 1),
                                    device=self.device)
                ref, ref_hm, ref_a = (self.ref[task_t, f], self.ref_hm[task_t, f],
                                      self.ref_a[task_t, f])
                obs, tgt = policy_inputs(s, hm, ref, ref_hm)
                mu, res = self.policy.latent(obs, tgt, hm)
                z = mu + res + std * torch.randn_like(mu)
                a, out = decode_action(self.policy, obs, z, ref_a)
                delta = self.world(self.policy.obs_norm(obs), a, self.policy.hm_norm(hm))
                s = integrate(s, delta, DT)
                hm = self.imagined_hm(task, s)
                track = part_loss(s, hm, ref, ref_hm, cfg.weights).mean()
                kl = kl_divergence(res, std).mean()
                g = cfg.discount ** j
                total = total + g * (track + klw * kl + cfg.action_reg * (out ** 2).mean())
                track_sum += g * float(track.detach())
                kl_sum += g * float(kl.detach())
                norm += g
            loss = total / norm
            self.opt_policy.zero_grad(set_to_none=True)
            loss.backward()
            torch.nn.utils.clip_grad_norm_(self.policy.parameters(), cfg.grad_clip)
            self.opt_policy.step()
        finally:
            for p in self.world.parameters():
                p.requires_grad_(True)
        self.counters.policy_updates += 1
        return float(loss.detach()), track_sum / norm, kl_sum / norm

    def evaluate(self) -> dict:
        """Deterministic full-clip runs of every task: success rate and MPJPE (mm)."""
        pol = self.sync_cpu_policy()
        eps = [Episode(k, 0, t.frames - 1) for k, t in enumerate(self.tasks) if t.frames > 1]
        res = self.collector.run(pol, eps, sample=False, noise=0.0,
                                 fail_distance=self.cfg.fail_distance, seed=0)
        ok = [not r.failed and len(r.errors) >= e.length for r, e in zip(res, eps, strict=True)]
        errs = np.concatenate([r.errors for r in res if len(r.errors)] or [np.zeros(1)])
        return {"eval_success": float(np.mean(ok)) if ok else 0.0,
                "eval_mpjpe_mm": float(errs.mean() * 1000.0),
                "per_task": {self.tasks[e.task].name: bool(o)
                             for e, o in zip(eps, ok, strict=True)}}

    def iteration(self) -> IterationLog:
        t0 = time.perf_counter()
        c = self.collect()
        if self.counters.iteration == 0 and not bool(self.policy.obs_norm.fitted):
            self.fit_normalizers()
        t1 = time.perf_counter()
        wl = [self.world_step() for _ in range(self.cfg.world_batches)]
        t2 = time.perf_counter()
        pl = [self.policy_step() for _ in range(self.cfg.policy_batches)]
        t3 = time.perf_counter()
        self.counters.iteration += 1
        self.counters.train_wall_s += t3 - t0
        log = IterationLog(
            iteration=self.counters.iteration, env_steps=self.counters.env_steps,
            train_wall_s=self.counters.train_wall_s, world_loss=float(np.mean(wl)),
            policy_loss=float(np.mean([p[0] for p in pl])),
            track_loss=float(np.mean([p[1] for p in pl])), kl=float(np.mean([p[2] for p in pl])),
            kl_weight=self.kl_weight(), episode_success=c["episode_success"],
            mean_error_m=c["mean_error_m"], mean_episode_len=c["mean_episode_len"],
            collect_s=t1 - t0, world_s=t2 - t1, policy_s=t3 - t2)
        self.history.append(asdict(log))
        return log

    # --- checkpoints -----------------------------------------------------------------------
    def task_meta(self) -> list[dict]:
        return [{"name": t.name, "hash": clip_hash(t.clip), "scene": t.scene.to_dict(),
                 "frames": t.frames} for t in self.tasks]

    def checkpoint(self, *, optimizers: bool = True, extra: dict | None = None) -> dict:
        ck = {
            "format": CHECKPOINT_FORMAT,
            "config_name": self.config_name,
            "model_config": asdict(self.model_cfg),
            "train_config": asdict(self.cfg),
            "policy": {k: v.detach().cpu() for k, v in self.policy.state_dict().items()},
            "world_model": {k: v.detach().cpu() for k, v in self.world.state_dict().items()},
            "counters": asdict(self.counters),
            "tasks": self.task_meta(),
            "err_stats": [torch.as_tensor(e) for e in self.err_stats],
            "history": self.history,
            "seed": self.seed,
        }
        if optimizers:
            ck["optimizers"] = {"policy": self.opt_policy.state_dict(),
                                "world_model": self.opt_world.state_dict()}
        ck.update(extra or {})
        return ck

    def save(self, path: str | Path, *, keep_buffer: bool = True) -> Path:
        out = save_checkpoint(path, self.checkpoint())
        if keep_buffer and len(self.buffer):
            save_buffer(path, self.buffer.state_dict())
        return out

    def load(self, path: str | Path, *, buffer: bool = True) -> None:
        """Resume from ``path``: networks, optimisers, counters, history, statistics (when the
        task list is the same) and the replay buffer (when its file exists)."""
        ck = load_checkpoint(path)
        mc = model_config_from_dict(ck["model_config"])
        if mc != self.model_cfg:
            raise TrackingCheckpointError(
                f"{path}: its model config {ck['model_config']} differs from this run's "
                f"{asdict(self.model_cfg)}; resume with the same --config and --action")
        load_state(self.policy, ck["policy"], "policy", path)
        load_state(self.world, ck["world_model"], "world model", path)
        if "optimizers" in ck:
            self.opt_policy.load_state_dict(ck["optimizers"]["policy"])
            self.opt_world.load_state_dict(ck["optimizers"]["world_model"])
        self.counters = Counters(**ck["counters"])
        self.history = list(ck.get("history", []))
        if ck.get("tasks") == self.task_meta() and "err_stats" in ck:
            self.err_stats = [np.asarray(e, np.float32).copy() for e in ck["err_stats"]]
        if buffer:
            state = load_buffer(path)
            if state is not None and ck.get("tasks") == self.task_meta():
                self.buffer.load_state_dict(state)


def trainer_from_checkpoint_config(ck: dict) -> tuple[ModelConfig, TrainConfig]:
    return model_config_from_dict(ck["model_config"]), train_config_from_dict(ck["train_config"])


# --- logging ------------------------------------------------------------------------------
class RunLogger:
    """TensorBoard events (``<stem>_tb/``), a CSV (``<stem>.csv``) and a PNG plot
    (``<stem>.png``) next to the checkpoint."""

    def __init__(self, ckpt: Path):
        self.ckpt = ckpt
        self.csv = ckpt.with_suffix(".csv")
        self.png = ckpt.with_suffix(".png")
        from torch.utils.tensorboard import SummaryWriter

        self.tb = SummaryWriter(log_dir=str(ckpt.parent / f"{ckpt.stem}_tb"))

    def log(self, row: dict) -> None:
        step = int(row["iteration"])
        for k, v in row.items():
            if k != "iteration" and isinstance(v, (int, float)) and math.isfinite(v):
                self.tb.add_scalar(f"train/{k}", v, step)
        new = not self.csv.exists()
        with open(self.csv, "a", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(row))
            if new:
                w.writeheader()
            w.writerow(row)

    def plot(self, history: list[dict]) -> None:
        if not history:
            return
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        x = [h["env_steps"] for h in history]
        fig, axes = plt.subplots(1, 3, figsize=(13, 3.6))
        for k in ("world_loss", "track_loss"):
            axes[0].plot(x, [h[k] for h in history], label=k)
        axes[0].set_yscale("log")
        axes[0].set_title("losses")
        axes[1].plot(x, [h["episode_success"] for h in history], label="collected episodes")
        ev = [(h["env_steps"], h["eval_success"]) for h in history
              if math.isfinite(h.get("eval_success", float("nan")))]
        if ev:
            axes[1].plot(*zip(*ev, strict=True), "o-", label="full clips (eval)")
        axes[1].set_ylim(-0.02, 1.02)
        axes[1].set_title("success rate")
        axes[2].plot(x, [h["mean_error_m"] * 1000 for h in history], label="collected")
        axes[2].set_title("mean body error (mm)")
        for a in axes:
            a.set_xlabel("simulated transitions")
            a.legend(fontsize=7)
        fig.tight_layout()
        from freemotion.tracking.learned.checkpoint import atomic_write

        atomic_write(self.png, lambda p: fig.savefig(p, dpi=90, format="png"))
        plt.close(fig)

    def close(self) -> None:
        self.tb.close()


def best_path(out: Path) -> Path:
    """Where :func:`train` keeps the best-evaluated checkpoint: ``<stem>.best.pt``."""
    return out.with_name(f"{out.stem}.best{out.suffix}")


def _score(ev: dict) -> tuple[float, float]:
    return (float(ev.get("eval_success", 0.0)), -float(ev.get("eval_mpjpe_mm", float("inf"))))


def _best_so_far(out: Path) -> tuple[float, float] | None:
    p = best_path(out)
    if not p.is_file():
        return None
    try:
        score = load_checkpoint(p).get("eval_score")
    except TrackingCheckpointError:
        return None
    if not isinstance(score, (list, tuple)) or len(score) != 2:  # no usable score: no best yet
        return None
    return float(score[0]), float(score[1])


def _keep_best(trainer: Trainer, out: Path, ev: dict,
               best: tuple[float, float] | None) -> tuple[float, float] | None:
    """Save the networks as ``<stem>.best.pt`` when ``ev`` beats ``best`` (success rate first,
    then lower MPJPE); returns the best score."""
    score = _score(ev)
    if best is None or score > best:
        save_checkpoint(best_path(out), trainer.checkpoint(
            optimizers=False, extra={"eval_score": list(score), "eval": {
                k: v for k, v in ev.items() if k != "per_task"}}))
        return score
    return best


@dataclass
class RunOptions:
    minutes: float = 10.0
    max_iters: int | None = None
    checkpoint_minutes: float = 3.0
    eval_every: int = 10
    keep_buffer: bool = True
    extra: dict = field(default_factory=dict)


def train(trainer: Trainer, out: Path, opts: RunOptions,
          on_iteration: Callable[[IterationLog, dict], None] | None = None,
          step: Callable[[], IterationLog] | None = None,
          on_save: Callable[[Path], None] | None = None) -> dict:
    """Run iterations (``step``, default :meth:`Trainer.iteration`) until ``minutes`` of wall
    time (this session) or ``max_iters`` in total;
    checkpoint every ``checkpoint_minutes`` and at the end; evaluate every ``eval_every``
    iterations and at the end; ``on_save(out)`` after every checkpoint (a method's own state).
    Returns the last evaluation."""
    logger = RunLogger(out)
    best = _best_so_far(out)
    t_start = time.perf_counter()
    last_ck = t_start
    ev: dict = {}
    try:
        while True:
            if opts.max_iters is not None and trainer.counters.iteration >= opts.max_iters:
                break
            if time.perf_counter() - t_start >= opts.minutes * 60.0 and trainer.counters.iteration:
                break
            log = (step or trainer.iteration)()
            row = trainer.history[-1]
            if opts.eval_every and log.iteration % opts.eval_every == 0:
                ev = trainer.evaluate()
                row["eval_success"], row["eval_mpjpe_mm"] = ev["eval_success"], ev["eval_mpjpe_mm"]
                best = _keep_best(trainer, out, ev, best)
            logger.log(row)
            if on_iteration:
                on_iteration(log, row)
            if time.perf_counter() - last_ck >= opts.checkpoint_minutes * 60.0:
                trainer.save(out, keep_buffer=opts.keep_buffer)
                if on_save:
                    on_save(out)
                logger.plot(trainer.history)
                last_ck = time.perf_counter()
        ev = trainer.evaluate()
        if trainer.history:
            trainer.history[-1]["eval_success"] = ev["eval_success"]
            trainer.history[-1]["eval_mpjpe_mm"] = ev["eval_mpjpe_mm"]
        _keep_best(trainer, out, ev, best)
        trainer.save(out, keep_buffer=opts.keep_buffer)
        if on_save:
            on_save(out)
        logger.plot(trainer.history)
    finally:
        logger.close()
        trainer.close()
    return ev
