"""Model-free training of the same policy: PPO on the real simulation (DeepMimic-style).

Why a third method: the sampling tracker's labels are mostly not a function of the state the
student sees (docs/tracking.md, "Why distillation plateaus"), and the world-model route needs a
GPU's worth of updates. PPO learns the feedback from the simulator's own returns; with
``feedforward`` actions the untrained policy is already gravity-compensated PD, so the search
starts near a plan that stands.

One iteration (:meth:`PPO.iteration`):

1. every worker advances its ``envs`` persistent episodes by ``horizon`` control steps (20 Hz)
   with actions ``mean + std·ε`` (``mean``: the posterior mean through the decoder, plus the
   task's :meth:`~freemotion.tracking.learned.data.Task.action_base`; ``std`` a learnt per-hinge
   vector); an episode ends at the clip's last frame (truncated: bootstrapped) or at a failure
   (terminal: the 0.5 m mean body error of the benchmark, a fall out of the scene, a divergence)
   and restarts at a frame drawn where the policy is weakest (:meth:`Trainer.plan_episodes`);
2. generalised advantage estimation with a value network (inputs: the policy's observation,
   target and height map, through the policy's normalisers);
3. ``epochs`` passes of clipped-surrogate updates in ``minibatch`` samples, plus the KL of the
   posterior residual with the trainer's weight (so the latent stays a ControlVAE latent).

The per-iteration log reuses the trainer's columns: ``world_loss`` holds the value loss,
``track_loss`` the mean reward per step.

Reward per step, in [0, 1] (:func:`tracking_reward`): ``Σ wᵢ exp(-eᵢ/sᵢ)`` over the mean world
body-position error, the pelvis-relative body-position error and the body-velocity error.

The value network, its optimiser and the action std are saved beside the checkpoint
(``<ckpt>.ppo.pt``) so that ``--resume`` continues the same run.
"""

from __future__ import annotations

import math
import pickle
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import torch
from torch import nn

from freemotion.physics.sim import Simulation, SimulationDiverged
from freemotion.tracking.learned.checkpoint import TrackingCheckpointError
from freemotion.tracking.learned.collect import (
    ACT_HI,
    ACT_LO,
    Collector,
    EpisodeResult,
    policy_inputs,
    start_episode,
)
from freemotion.tracking.learned.features import (
    HM_DIM,
    OBS_DIM,
    TARGET_EXTRA,
    pack_state,
    state_height_maps,
)
from freemotion.tracking.learned.networks import Policy, kl_divergence, mlp
from freemotion.tracking.learned.train import IterationLog, Trainer
from freemotion.tracking.sampling import noise_scale


@dataclass(frozen=True)
class RewardWeights:
    """Weights ``w`` and error scales ``s`` of :func:`tracking_reward` (m, m, m/s)."""

    world: float = 0.3
    world_scale: float = 0.15
    local: float = 0.5
    local_scale: float = 0.05
    vel: float = 0.2
    vel_scale: float = 1.0


@dataclass(frozen=True)
class PPOConfig:
    envs: int = 16  # persistent episodes per worker, stepped in lock-step (batched inference)
    horizon: int = 64  # control steps per episode per iteration (3.2 s)
    gamma: float = 0.95  # DeepMimic's
    lam: float = 0.95
    clip: float = 0.2
    epochs: int = 4
    minibatch: int = 512
    lr: float = 1e-4  # policy (RAdam, the trainer's optimiser)
    value_lr: float = 1e-3
    value_hidden: int = 256
    value_layers: int = 3
    init_std: float = 0.05  # rad, times the sampling tracker's per-joint noise scale
    max_grad_norm: float = 1.0
    reward: RewardWeights = field(default_factory=RewardWeights)


#: PPO schedules by the trainer's configuration name (``tiny``: seconds-long smoke runs).
PPO_CONFIGS: dict[str, PPOConfig] = {
    "paper": PPOConfig(envs=32, minibatch=2048),
    "cpu": PPOConfig(),
    "tiny": PPOConfig(envs=4, horizon=8, epochs=1, minibatch=16),
}


def tracking_reward(state: np.ndarray, ref: np.ndarray, w: RewardWeights = RewardWeights()
                    ) -> tuple[float, float]:
    """(reward in [0, 1], mean world body-position error in m) of a (24, 13) simulated state
    against the (24, 13) reference state of the same frame (world frame)."""
    d = state[:, :3] - ref[:, :3]
    e_world = float(np.linalg.norm(d, axis=1).mean())
    e_local = float(np.linalg.norm(d - d[:1], axis=1).mean())
    e_vel = float(np.linalg.norm(state[:, 7:10] - ref[:, 7:10], axis=1).mean())
    r = (w.world * math.exp(-e_world / w.world_scale) + w.local * math.exp(-e_local / w.local_scale)
         + w.vel * math.exp(-e_vel / w.vel_scale))
    return r / (w.world + w.local + w.vel), e_world


def gae(rewards: np.ndarray, values: np.ndarray, next_values: np.ndarray, terminal: np.ndarray,
        end: np.ndarray, gamma: float, lam: float) -> np.ndarray:
    """Advantages (E, T) of rollouts (E envs × T steps): ``terminal`` (no bootstrap) and ``end``
    (an episode boundary after the step: terminal or truncated) are bool (E, T)."""
    adv = np.zeros_like(rewards)
    last = np.zeros(rewards.shape[0], rewards.dtype)
    for t in range(rewards.shape[1] - 1, -1, -1):
        delta = rewards[:, t] + gamma * next_values[:, t] * (~terminal[:, t]) - values[:, t]
        last = delta + gamma * lam * (~end[:, t]) * last
        adv[:, t] = last
    return adv


class ValueNet(nn.Module):
    """V(s, target, height map) on the policy's normalised inputs."""

    def __init__(self, hidden: int, layers: int):
        super().__init__()
        self.net = mlp(OBS_DIM + OBS_DIM + TARGET_EXTRA + HM_DIM, hidden, layers, 1)

    def forward(self, policy: Policy, obs: torch.Tensor, tgt: torch.Tensor, hm: torch.Tensor
                ) -> torch.Tensor:
        with torch.no_grad():
            x = torch.cat([policy.obs_norm(obs), policy.target_norm(tgt), policy.hm_norm(hm)], -1)
        return self.net(x).squeeze(-1)


def std_scale() -> np.ndarray:
    """(69,) per-hinge exploration scale: the sampling tracker's noise scale, at least 0.05
    (its fingers have none; a zero std has no log-probability)."""
    return np.maximum(noise_scale().reshape(-1), 0.05)


def _mean_action(policy: Policy, st: torch.Tensor, hm: torch.Tensor, tg: torch.Tensor,
                 tg_hm: torch.Tensor, base: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """(unclipped mean PD targets, posterior residual) for raw input tensors."""
    obs, tgt = policy_inputs(st, hm, tg, tg_hm)
    mu, res = policy.latent(obs, tgt, hm)
    out = policy.decode(obs, mu + res)
    return out + base, res


def _log_prob(a: torch.Tensor, mean: torch.Tensor, log_std: torch.Tensor) -> torch.Tensor:
    z = (a - mean) / log_std.exp()
    return (-0.5 * z * z - log_std - 0.5 * math.log(2 * math.pi)).sum(-1)


# --- rollouts (in a worker process or in this one) ---------------------------------------------
@dataclass
class _Env:
    """One persistent episode: its task, start frame, current frame, simulation and state."""

    task: int
    start: int
    frame: int
    sim: Simulation
    state: np.ndarray
    hm: np.ndarray
    errors: list[float]


def rollout(W: dict, job: tuple) -> dict:
    """Advance the persistent episodes kept in ``W`` (a :meth:`Collector.map` state) by
    ``horizon`` steps. ``job`` = (policy state dict, log std, starts, envs, horizon,
    fail_distance, reward weights, seed): new episodes start at ``starts`` (task, frame) in
    order, then at random frames. Returns the step arrays (E, T, …) and the ended episodes."""
    state_dict, log_std, starts, envs, horizon, fail_distance, reward, seed = job
    tasks, pol, pool = W["tasks"], W["policy"], W["pool"]
    pol.load_state_dict(state_dict)
    pol.eval()
    rng = np.random.default_rng(seed)
    queue = list(starts)
    bases = W.setdefault("bases", {})

    def begin() -> _Env:
        if queue:
            k, f = queue.pop(0)
        else:
            k = int(rng.integers(len(tasks)))
            f = int(rng.integers(max(tasks[k].num_frames - 1, 1)))
        if k not in bases:
            bases[k] = tasks[k].action_base(pol.cfg.action_mode)
        sim = pool.get(tasks[k])
        s, hm = start_episode(sim, tasks[k], f)
        return _Env(k, f, f, sim, s, hm, [])

    if len(W.get("envs", ())) != envs:
        W["envs"] = [begin() for _ in range(envs)]
    env_list: list[_Env] = W["envs"]
    E, T = envs, horizon
    keys = {"state": (24, 13), "hm": (HM_DIM,), "target": (24, 13), "target_hm": (HM_DIM,),
            "base": (69,), "action": (69,), "next_state": (24, 13), "next_hm": (HM_DIM,),
            "next_target": (24, 13), "next_target_hm": (HM_DIM,)}
    out = {k: np.zeros((E, T) + s, np.float32) for k, s in keys.items()}
    out.update(logp=np.zeros((E, T), np.float32), reward=np.zeros((E, T), np.float32),
               terminal=np.zeros((E, T), bool), end=np.zeros((E, T), bool))
    ended: list[tuple[int, int, list[float], bool]] = []
    std = np.exp(log_std).astype(np.float32)
    log_std_t = torch.as_tensor(log_std, dtype=torch.float32)
    lo, hi = ACT_LO.numpy(), ACT_HI.numpy()
    for t_ in range(T):
        f1 = [min(e.frame + 1, tasks[e.task].num_frames - 1) for e in env_list]
        st = np.stack([e.state for e in env_list])
        hm = np.stack([e.hm for e in env_list])
        tg = np.stack([tasks[e.task].ref_states[f] for e, f in zip(env_list, f1, strict=True)])
        tg_hm = np.stack([tasks[e.task].ref_hm[f] for e, f in zip(env_list, f1, strict=True)])
        base = np.stack([bases[e.task][f] for e, f in zip(env_list, f1, strict=True)])
        with torch.no_grad():
            mean, _ = _mean_action(pol, *(torch.as_tensor(x) for x in (st, hm, tg, tg_hm, base)))
        a_t = mean + torch.as_tensor(std * rng.standard_normal(mean.shape), dtype=mean.dtype)
        logp = _log_prob(a_t, mean, log_std_t).numpy()
        a = a_t.numpy()
        executed = np.clip(a, lo, hi)
        for name, v in (("state", st), ("hm", hm), ("target", tg), ("target_hm", tg_hm),
                        ("base", base), ("action", a)):
            out[name][:, t_] = v
        out["logp"][:, t_] = logp
        for i, e in enumerate(env_list):
            task = tasks[e.task]
            # After a divergence the step's next state stays the last finite one: a terminal
            # step's next value is multiplied by 0, and NaN · 0 would still be NaN.
            s = st[i]
            try:
                e.sim.step(executed[i].reshape(23, 3).astype(np.float64))
                s_new = pack_state(e.sim.state())
                failed = not np.all(np.isfinite(s_new))
                if not failed:
                    s = s_new
            except SimulationDiverged:
                failed = True
            if not failed:
                r, err = tracking_reward(s, tg[i], reward)
                failed = err > fail_distance or task.scene.fell_off(s[:, :3])
            else:
                r, err = 0.0, fail_distance
            e.frame = f1[i]
            e.errors.append(err)
            e.state = s
            e.hm = state_height_maps(task.scene, s[None])[0] if not failed else hm[i]
            out["reward"][i, t_] = 0.0 if failed else r
            f2 = min(e.frame + 1, task.num_frames - 1)
            out["next_state"][i, t_], out["next_hm"][i, t_] = e.state, e.hm
            out["next_target"][i, t_] = task.ref_states[f2]
            out["next_target_hm"][i, t_] = task.ref_hm[f2]
            if failed or e.frame >= task.num_frames - 1:
                out["terminal"][i, t_], out["end"][i, t_] = failed, True
                ended.append((e.task, e.start, list(e.errors), failed))
                pool.put(task, e.sim)
                env_list[i] = begin()
    return {**out, "ended": ended}


# --- the trainer ------------------------------------------------------------------------------
class PPO:
    """PPO on ``trainer``'s policy (see the module docstring); ``workers`` rollout processes
    (0: in this process). ``trainer`` provides the tasks, the networks, evaluation, the
    per-frame statistics and checkpoints."""

    def __init__(self, trainer: Trainer, cfg: PPOConfig = PPOConfig(), workers: int = 0):
        self.tr, self.cfg, self.workers = trainer, cfg, workers
        dev = trainer.device
        self.value = ValueNet(cfg.value_hidden, cfg.value_layers).to(dev)
        self.log_std = nn.Parameter(torch.as_tensor(
            np.log(cfg.init_std * std_scale()), dtype=torch.float32, device=dev))
        self.opt = trainer.opt_policy
        for g in self.opt.param_groups:
            g["lr"] = cfg.lr
        self.opt_value = torch.optim.Adam(list(self.value.parameters()) + [self.log_std],
                                          lr=cfg.value_lr)
        self.collector = Collector(trainer.tasks, trainer.model_cfg, workers)
        # The std never collapses below a tenth of its start.
        self.log_std_floor = torch.as_tensor(np.log(0.1 * cfg.init_std * std_scale()),
                                             dtype=torch.float32, device=dev)

    @staticmethod
    def state_path(ckpt: str | Path) -> Path:
        """The value network, its optimiser and the action std beside ``ckpt``:
        ``<ckpt>.ppo.pt``."""
        ckpt = Path(ckpt)
        return ckpt.with_name(ckpt.name + ".ppo.pt")

    def save(self, ckpt: str | Path) -> None:
        path = self.state_path(ckpt)
        tmp = path.with_name(path.name + ".tmp")
        torch.save({"value": self.value.state_dict(), "log_std": self.log_std.detach().cpu(),
                    "optimizer": self.opt_value.state_dict(), "config": asdict(self.cfg)}, tmp)
        tmp.replace(path)

    def load(self, ckpt: str | Path) -> bool:
        """Read the state saved by :meth:`save` beside ``ckpt``; False if there is none."""
        path = self.state_path(ckpt)
        if not path.is_file():
            return False
        try:
            st = torch.load(path, map_location=self.tr.device, weights_only=True)
            self.value.load_state_dict(st["value"])
            with torch.no_grad():
                self.log_std.copy_(st["log_std"])
            self.opt_value.load_state_dict(st["optimizer"])
        except (OSError, RuntimeError, KeyError, ValueError, EOFError,
                pickle.UnpicklingError) as e:
            raise TrackingCheckpointError(f"{path}: unreadable PPO state ({e}); delete it to "
                                          "start the value network afresh") from None
        return True

    def close(self) -> None:
        self.collector.close()

    def _collect(self) -> list[dict]:
        tr, cfg = self.tr, self.cfg
        n = max(self.workers, 1)
        sd = {k: v.detach().cpu() for k, v in tr.policy.state_dict().items()}
        log_std = self.log_std.detach().cpu().numpy()
        eps = tr.plan_episodes(2 * cfg.envs * n)
        starts = [(e.task, e.start) for e in eps]
        seed = int(tr.rng.integers(2**31))
        jobs = [(sd, log_std, starts[i::n], cfg.envs, cfg.horizon, tr.cfg.fail_distance,
                 cfg.reward, seed + 7919 * i) for i in range(n)]
        return self.collector.map(rollout, jobs)

    def iteration(self) -> IterationLog:
        tr, cfg = self.tr, self.cfg
        t0 = time.perf_counter()
        parts = self._collect()
        t1 = time.perf_counter()
        ended = [x for p in parts for x in p["ended"]]
        tr.update_err_stats([EpisodeResult(k, s, np.zeros((0, 24, 13)), np.zeros((0, HM_DIM)),
                                           np.zeros((0, 69)), np.asarray(err, np.float32), f)
                             for k, s, err, f in ended])
        d = {k: np.concatenate([p[k] for p in parts]) for k in parts[0] if k != "ended"}
        E, T = d["reward"].shape
        dev = tr.device
        flat = lambda x: torch.as_tensor(x.reshape(E * T, *x.shape[2:]), device=dev)  # noqa: E731
        X = {k: flat(v) for k, v in d.items()}
        with torch.no_grad():
            obs, tgt = policy_inputs(X["state"], X["hm"], X["target"], X["target_hm"])
            nobs, ntgt = policy_inputs(X["next_state"], X["next_hm"], X["next_target"],
                                       X["next_target_hm"])
            # a fresh policy: the first rollouts' statistics
            if not bool(tr.policy.obs_norm.fitted):
                for norm, x in ((tr.policy.obs_norm, obs), (tr.policy.target_norm, tgt),
                                (tr.policy.hm_norm, X["hm"])):
                    norm.fit(x)
            v = self.value(tr.policy, obs, tgt, X["hm"]).cpu().numpy().reshape(E, T)
            nv = self.value(tr.policy, nobs, ntgt, X["next_hm"]).cpu().numpy().reshape(E, T)
        adv = gae(d["reward"], v, nv, d["terminal"], d["end"], cfg.gamma, cfg.lam)
        ret = torch.as_tensor((adv + v).reshape(-1), device=dev)
        adv_t = torch.as_tensor(adv.reshape(-1), device=dev)
        adv_t = (adv_t - adv_t.mean()) / (adv_t.std() + 1e-8)
        N = E * T
        pol_losses, kls, v_losses = [], [], []
        tr.policy.train()
        for _ in range(cfg.epochs):
            perm = torch.randperm(N, device=dev)
            for i in range(0, N, cfg.minibatch):
                b = perm[i:i + cfg.minibatch]
                mean, res = _mean_action(tr.policy, X["state"][b], X["hm"][b], X["target"][b],
                                         X["target_hm"][b], X["base"][b])
                ratio = torch.exp(_log_prob(X["action"][b], mean, self.log_std) - X["logp"][b])
                surr = torch.minimum(ratio * adv_t[b],
                                     ratio.clamp(1 - cfg.clip, 1 + cfg.clip) * adv_t[b])
                kl = kl_divergence(res, tr.model_cfg.posterior_std).mean()
                loss = -surr.mean() + tr.kl_weight() * kl
                vloss = (self.value(tr.policy, obs[b], tgt[b], X["hm"][b]) - ret[b]).pow(2).mean()
                self.opt.zero_grad(set_to_none=True)
                self.opt_value.zero_grad(set_to_none=True)
                (loss + vloss).backward()
                nn.utils.clip_grad_norm_(tr.policy.parameters(), cfg.max_grad_norm)
                self.opt.step()
                self.opt_value.step()
                pol_losses.append(float(loss.detach()))
                kls.append(float(kl.detach()))
                v_losses.append(float(vloss.detach()))
        tr.policy.eval()
        with torch.no_grad():
            self.log_std.copy_(torch.maximum(self.log_std, self.log_std_floor))
        t2 = time.perf_counter()
        tr.counters.policy_updates += len(pol_losses)
        tr.counters.env_steps += N
        tr.counters.iteration += 1
        tr.counters.train_wall_s += t2 - t0
        log = IterationLog(
            iteration=tr.counters.iteration, env_steps=tr.counters.env_steps,
            train_wall_s=tr.counters.train_wall_s, world_loss=float(np.mean(v_losses)),
            policy_loss=float(np.mean(pol_losses)), track_loss=float(d["reward"].mean()),
            kl=float(np.mean(kls)), kl_weight=tr.kl_weight(),
            episode_success=float(np.mean([not f for *_, f in ended])) if ended else float("nan"),
            mean_error_m=float(np.mean([np.mean(e) for _, _, e, _ in ended])) if ended
            else float("nan"),
            mean_episode_len=float(np.mean([len(e) for _, _, e, _ in ended])) if ended
            else float(T),
            collect_s=t1 - t0, world_s=0.0, policy_s=t2 - t1)
        tr.history.append(asdict(log))
        return log
