"""Acting with the policy and collecting simulated rollouts (in this process or in workers).

:func:`act` is the one place that turns states and references into PD targets (training
collection, evaluation and the registered tracker all use it). :func:`run_episodes` runs a batch
of episodes in lock-step (one :class:`Simulation` per episode, one batched network call per
control step) with ControlVAE's early termination: an episode ends when the mean body-position
error to the reference exceeds ``fail_distance`` (0.5 m, PHC), the character falls out of the
scene, or the simulation diverges. :class:`Collector` spreads episodes over ``spawn`` worker
processes (each with its own simulations, torch on one thread).
"""

from __future__ import annotations

import multiprocessing as mp
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, TypeVar

import mujoco
import numpy as np
import torch

from freemotion.body.pose import HINGE_HI, HINGE_LO
from freemotion.physics.sim import Simulation, SimulationDiverged
from freemotion.tracking.learned.config import ModelConfig
from freemotion.tracking.learned.data import Task
from freemotion.tracking.learned.features import (
    flat_obs,
    observe,
    pack_state,
    state_height_maps,
    target_extra,
)
from freemotion.tracking.learned.networks import Policy

ACT_LO = torch.as_tensor(HINGE_LO.reshape(-1), dtype=torch.float32)
ACT_HI = torch.as_tensor(HINGE_HI.reshape(-1), dtype=torch.float32)


def policy_inputs(state: torch.Tensor, hm: torch.Tensor, target: torch.Tensor,
                  target_hm: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """(obs, target features) of states and their reference next states."""
    obs = flat_obs(observe(state, hm))
    tgt = torch.cat([flat_obs(observe(target, target_hm)), target_extra(state, target)], dim=-1)
    return obs, tgt


def decode_action(policy: Policy, obs: torch.Tensor, z: torch.Tensor,
                  base: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """(PD targets clipped to the hinge ranges, raw decoder output) for latents ``z``;
    ``base`` is the task's :meth:`~freemotion.tracking.learned.data.Task.action_base` (zeros in the
    absolute mode)."""
    out = policy.decode(obs, z)
    a = out + base
    return torch.maximum(torch.minimum(a, ACT_HI), ACT_LO), out


@torch.no_grad()
def act(policy: Policy, state: np.ndarray, hm: np.ndarray, target: np.ndarray,
        target_hm: np.ndarray, base: np.ndarray, *, sample: bool = False,
        use_prior: np.ndarray | None = None, noise: float = 0.0,
        rng: np.random.Generator | None = None) -> np.ndarray:
    """(N, 69) PD targets (rad) for (N, 24, 13) states with (N, 121) height maps, the reference
    next states/height maps and the action bases (:meth:`Task.action_base` at the next frames).

    Deterministic by default (posterior mean, no noise: inference); ``sample`` draws z with the
    posterior std, ``use_prior`` (N,) bool acts from the prior instead, ``noise`` adds Gaussian
    noise (rad) to the actions."""
    t = lambda x: torch.as_tensor(np.asarray(x, dtype=np.float32))  # noqa: E731
    st, tg = t(state), t(target)
    obs, tgt = policy_inputs(st, t(hm), tg, t(target_hm))
    mu, res = policy.latent(obs, tgt, t(hm))
    z = mu + res
    if use_prior is not None:
        z = torch.where(t(use_prior)[:, None] > 0, mu, z)
    if sample:
        gen = torch.Generator().manual_seed(int((rng or np.random.default_rng()).integers(2**31)))
        z = z + policy.cfg.posterior_std * torch.randn(z.shape, generator=gen)
    a_t, _ = decode_action(policy, obs, z, t(base))
    a = a_t.numpy()
    if noise > 0:
        a = a + (rng or np.random.default_rng()).normal(0.0, noise, a.shape)
        a = np.clip(a, ACT_LO.numpy(), ACT_HI.numpy())
    return a.astype(np.float32)


def start_episode(sim: Simulation, task: Task, frame: int) -> tuple[np.ndarray, np.ndarray]:
    """Reset ``sim`` to ``task``'s clip at ``frame`` (lifted out of the ground); returns the
    packed (24, 13) state and its (121,) height map."""
    mujoco.mj_resetData(sim.model, sim.data)
    sim.set_from_clip(task.clip, frame)
    lift_out_of_ground(sim)
    s = pack_state(sim.state())
    return s, state_height_maps(task.scene, s[None])[0]


def lift_out_of_ground(sim: Simulation) -> None:
    """Raise the character so that its lowest geom is just above the scene's ground."""
    lift = sim.ground_lift()
    if lift > 0:
        sim.data.qpos[sim.layout.root_qpos + 2] += lift
        mujoco.mj_forward(sim.model, sim.data)


@dataclass
class Episode:
    """Where an episode starts and how it acts."""

    task: int
    start: int
    length: int
    use_prior: bool = False


@dataclass
class EpisodeResult:
    """Transitions of one episode: states (n+1, 24, 13), height maps (n+1, 121), actions
    (n, 69); ``errors`` (n,) mean body error after each step (m); ``failed`` whether it ended
    early (error, fall or divergence)."""

    task: int
    start: int
    states: np.ndarray
    hms: np.ndarray
    actions: np.ndarray
    errors: np.ndarray
    failed: bool


class SimPool:
    """Simulations per scene, reused across episodes (compiling a model takes a while)."""

    def __init__(self) -> None:
        self._free: dict[str, list[Simulation]] = {}

    def get(self, task: Task) -> Simulation:
        key = repr(task.scene.to_dict())
        lst = self._free.setdefault(key, [])
        return lst.pop() if lst else Simulation(task.scene)

    def put(self, task: Task, sim: Simulation) -> None:
        self._free.setdefault(repr(task.scene.to_dict()), []).append(sim)


def run_episodes(policy: Policy, tasks: list[Task], episodes: list[Episode], *,
                 pool: SimPool | None = None, sample: bool = True, noise: float = 0.0,
                 fail_distance: float = 0.5, seed: int = 0) -> list[EpisodeResult]:
    """Run ``episodes`` in lock-step (see the module docstring)."""
    pool = pool or SimPool()
    rng = np.random.default_rng(seed)
    n = len(episodes)
    sims = [pool.get(tasks[e.task]) for e in episodes]
    bases = {e.task: tasks[e.task].action_base(policy.cfg.action_mode) for e in episodes}
    states: list[list[np.ndarray]] = [[] for _ in range(n)]
    hms: list[list[np.ndarray]] = [[] for _ in range(n)]
    actions: list[list[np.ndarray]] = [[] for _ in range(n)]
    errors: list[list[float]] = [[] for _ in range(n)]
    failed = [False] * n
    active = list(range(n))
    for i, (e, sim) in enumerate(zip(episodes, sims, strict=True)):
        s, hm = start_episode(sim, tasks[e.task], e.start)
        states[i].append(s)
        hms[i].append(hm)
    step = 0
    while active:
        idx = [tasks[episodes[i].task] for i in active]
        frames = [min(episodes[i].start + step + 1, idx[k].num_frames - 1)
                  for k, i in enumerate(active)]
        st = np.stack([states[i][-1] for i in active])
        hm = np.stack([hms[i][-1] for i in active])
        tg = np.stack([t.ref_states[f] for t, f in zip(idx, frames, strict=True)])
        tg_hm = np.stack([t.ref_hm[f] for t, f in zip(idx, frames, strict=True)])
        ref_a = np.stack([bases[episodes[i].task][f] for i, f in zip(active, frames, strict=True)])
        prior = np.array([episodes[i].use_prior for i in active])
        a = act(policy, st, hm, tg, tg_hm, ref_a, sample=sample, use_prior=prior, noise=noise,
                rng=rng)
        still = []
        for k, i in enumerate(active):
            sim, task = sims[i], idx[k]
            try:
                sim.step(a[k].reshape(23, 3).astype(np.float64))
            except SimulationDiverged:
                failed[i] = True
                continue
            s = pack_state(sim.state())
            err = float(np.linalg.norm(s[:, :3] - tg[k][:, :3], axis=1).mean())
            states[i].append(s)
            hms[i].append(state_height_maps(task.scene, s[None])[0])
            actions[i].append(a[k])
            errors[i].append(err)
            if err > fail_distance or task.scene.fell_off(s[:, :3]):
                failed[i] = True
            elif step + 1 < episodes[i].length and frames[k] < task.num_frames - 1:
                still.append(i)
        active = still
        step += 1
    for e, sim in zip(episodes, sims, strict=True):
        pool.put(tasks[e.task], sim)
    out = []
    for i, e in enumerate(episodes):
        k = len(actions[i])
        out.append(EpisodeResult(
            e.task, e.start, np.stack(states[i][:k + 1]), np.stack(hms[i][:k + 1]),
            np.stack(actions[i]) if k else np.zeros((0, 69), np.float32),
            np.array(errors[i], dtype=np.float32), failed[i]))
    return out


# --- worker processes -----------------------------------------------------------------------
_W: dict[str, Any] = {}
#: A :meth:`Collector.map` job and its result.
J = TypeVar("J")
R = TypeVar("R")


def _init_worker(task_specs: list[dict], model_cfg: dict) -> None:
    torch.set_num_threads(1)
    _W["tasks"] = [Task.from_spec(s) for s in task_specs]
    _W["policy"] = Policy(ModelConfig(**model_cfg))
    _W["pool"] = SimPool()


def _apply(args: tuple[Callable[[dict[str, Any], J], R], J]) -> R:
    fn, job = args
    return fn(_W, job)


def _work(args: tuple) -> list[EpisodeResult]:
    state_dict, episodes, kwargs = args
    pol = _W["policy"]
    pol.load_state_dict(state_dict)
    pol.eval()
    return run_episodes(pol, _W["tasks"], episodes, pool=_W["pool"], **kwargs)


class Collector:
    """Runs episodes in ``workers`` spawned processes (0: in this process)."""

    def __init__(self, tasks: list[Task], model_cfg: ModelConfig, workers: int = 0):
        self.tasks = tasks
        self.workers = workers
        self.model_cfg = model_cfg
        self.pool = SimPool()
        self._local: dict | None = None
        self._procs = None
        if workers > 0:
            from dataclasses import asdict

            ctx = mp.get_context("spawn")
            self._procs = ctx.Pool(workers, initializer=_init_worker,
                                   initargs=([t.spec() for t in tasks], asdict(model_cfg)))

    def run(self, policy: Policy, episodes: list[Episode],
            **kwargs: Any) -> list[EpisodeResult]:
        """:func:`run_episodes` over the workers; one result per episode, in their order."""
        if self._procs is None:
            return run_episodes(policy, self.tasks, episodes, pool=self.pool, **kwargs)
        sd = {k: v.detach().cpu() for k, v in policy.state_dict().items()}
        chunks = [episodes[i::self.workers] for i in range(self.workers)]
        seed = int(kwargs.pop("seed", 0))
        jobs = [(sd, c, {**kwargs, "seed": seed + 7919 * i}) for i, c in enumerate(chunks) if c]
        per_chunk = self._procs.map(_work, jobs)
        # Episode k went to chunk k % workers at place k // workers (only trailing chunks are
        # empty): put each result back at its episode's place.
        return [per_chunk[k % self.workers][k // self.workers] for k in range(len(episodes))]

    def map(self, fn: Callable[[dict[str, Any], J], R], jobs: Sequence[J]) -> list[R]:
        """``[fn(state, job) for job in jobs]``, spread over the workers (or in this process).
        ``fn`` is a module-level function; ``state`` is its process's dict of ``tasks``,
        ``policy`` (to load weights into) and simulation ``pool``, which persists between calls
        (anything ``fn`` stores there is found again by a later job in the same process)."""
        if self._procs is None:
            if self._local is None:
                self._local = {"tasks": self.tasks, "policy": Policy(self.model_cfg),
                               "pool": self.pool}
            return [fn(self._local, job) for job in jobs]
        return self._procs.map(_apply, [(fn, job) for job in jobs], chunksize=1)

    def close(self) -> None:
        if self._procs is not None:
            self._procs.close()
            self._procs.join()
            self._procs = None
