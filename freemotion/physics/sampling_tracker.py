"""Training-free tracking of any clip by predictive sampling (SAMCON / MuJoCo-MPC spirit).

At every control window (20 Hz) the tracker

1. builds a nominal plan over ``horizon`` seconds: the reference hinge angles at each window's end
   plus a residual, warm-started from the previous window's best residual shifted by one window;
2. samples ``samples`` plans: the nominal one, the plain reference (residual 0) and the nominal
   plus Gaussian noise (``noise`` rad) on ``knots`` knots, linearly interpolated across windows;
3. rolls them all out from the current simulator state with ``mujoco.rollout`` (one ``MjData``
   per thread), PD targets held for each 1/20 s window;
4. scores each rollout by tracking cost against the reference at every simulation step
   (:class:`CostWeights`: world body positions, root-relative body positions, root height,
   root orientation, hinge angles, root velocity) and commits the best plan's first window
   (or, with ``temperature`` > 0, a softmax-weighted average of the plans).

No force is ever applied to the root: the character is moved by its joint torques and contacts
only (there is no residual root assistance, optional or not).
"""

from __future__ import annotations

import os
from dataclasses import asdict, dataclass, field

import mujoco
import numpy as np
from mujoco import rollout as mj_rollout

from freemotion.motion.clip import Clip
from freemotion.physics.reference import Reference, run_tracking
from freemotion.physics.scene import Scene
from freemotion.physics.sim import Simulation
from freemotion.physics.tracker import TrackResult


@dataclass(frozen=True)
class CostWeights:
    """Weights of the per-step tracking cost terms (each term in metres or radians)."""

    body_pos: float = 1.0  # mean world body-position error (m)
    body_local: float = 1.0  # mean root-relative body-position error (m)
    root_height: float = 2.0  # |pelvis height error| (m)
    root_rot: float = 0.3  # pelvis orientation error angle (rad)
    joints: float = 0.1  # mean |hinge angle error| (rad)
    root_vel: float = 0.05  # |pelvis linear velocity error| (m/s)
    fall: float = 10.0  # added per step when the mean body error exceeds 0.35 m


@dataclass(frozen=True)
class SamplingConfig:
    """Options of :class:`SamplingTracker` (defaults meet the benchmark targets on 2 cores)."""

    samples: int = 48
    horizon: float = 0.5  # s: long enough to see a slow topple coming
    knots: int = 2
    noise: float = 0.02  # rad, std of the knot perturbations (0.1 rad on 69 hinges is mostly
    #                      harmful noise: the plain reference then wins every window and the
    #                      character topples as under plain PD)
    temperature: float = 0.0  # 0: commit the best plan; > 0: softmax weights exp(-cost/T/min)
    threads: int = 0  # 0: all CPU cores
    seed: int = 0
    weights: CostWeights = field(default_factory=CostWeights)


class SamplingTracker:
    """Predictive-sampling tracker (see the module docstring). ``track(clip, scene)``."""

    name = "sampling"

    def __init__(self, config: SamplingConfig | None = None, *, stop_on_failure: bool = True,
                 **overrides):
        cfg = config or SamplingConfig()
        if overrides:
            cfg = SamplingConfig(**{**asdict(cfg), "weights": cfg.weights, **overrides})
        if cfg.samples < 2 or cfg.knots < 1 or cfg.horizon <= 0 or cfg.noise < 0:
            raise ValueError(f"bad sampling config {cfg}: need samples >= 2, knots >= 1, "
                             "horizon > 0, noise >= 0")
        self.config = cfg
        self.stop_on_failure = stop_on_failure

    def track(self, clip: Clip, scene: Scene | None = None) -> TrackResult:
        scene = scene if scene is not None else Scene.flat()
        ref = Reference(clip, scene)
        planner = _Planner(ref, self.config)
        try:
            result = run_tracking(ref, planner.plan, stop_on_failure=self.stop_on_failure,
                                  name=self.name, info={"config": _jsonable(asdict(self.config))})
        finally:
            planner.close()
        result.info["rollout_steps"] = planner.rollout_steps
        return result


class _Planner:
    def __init__(self, ref: Reference, cfg: SamplingConfig):
        self.ref = ref
        self.cfg = cfg
        sim: Simulation = ref.sim
        self.model = sim.model
        self.n_win = max(1, int(round(cfg.horizon / (ref.n_sub * ref.dt))))
        self.n_steps = self.n_win * ref.n_sub
        nthread = cfg.threads or os.cpu_count() or 1
        self.datas = [mujoco.MjData(self.model) for _ in range(nthread)]
        self.rng = np.random.default_rng(cfg.seed)
        self.residual = np.zeros((self.n_win, 23, 3))
        self.spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
        m = self.model
        self.qpos_at = 1  # FULLPHYSICS = time, qpos, qvel, act, …
        self.qvel_at = 1 + m.nq
        self.sensor_idx = sim.sensor_pos[:, None] + np.arange(3)[None, :]
        self.hinge = sim.layout.hinge_qpos.ravel()
        self.root = sim.layout.root_qpos
        self.rollout_steps = 0
        self._state = np.empty(mujoco.mj_stateSize(m, self.spec))
        # Knot interpolation matrix: windows x knots.
        w = np.linspace(0.0, 1.0, self.n_win)
        k = np.linspace(0.0, 1.0, cfg.knots) if cfg.knots > 1 else np.zeros(1)
        self.interp = np.clip(1.0 - np.abs(w[:, None] - k[None, :]) * max(cfg.knots - 1, 1), 0, 1)
        if cfg.knots == 1:
            self.interp = np.ones((self.n_win, 1))
        self.interp /= self.interp.sum(axis=1, keepdims=True)

    def close(self) -> None:
        self.datas.clear()

    def plan(self, sim: Simulation, window: int) -> np.ndarray:
        cfg, ref, m = self.cfg, self.ref, self.model
        K = cfg.samples
        nominal = np.concatenate([self.residual[1:], self.residual[-1:]], axis=0)
        res = np.repeat(nominal[None], K, axis=0)
        res[1] = 0.0
        if cfg.noise > 0 and K > 2:
            knots = self.rng.normal(0.0, cfg.noise, (K - 2, cfg.knots, 23 * 3))
            res[2:] += np.einsum("wk,bkj->bwj", self.interp, knots).reshape(K - 2, self.n_win, 23, 3)
        targets = ref.window_targets(window, self.n_win)[None] + res  # K, W, 23, 3
        ctrl = np.zeros((K, self.n_win, m.nu))
        sim.actuators.targets_to_ctrl(targets, ctrl)
        ctrl = np.repeat(ctrl, ref.n_sub, axis=1)  # K, S, nu
        mujoco.mj_getState(m, sim.data, self._state, self.spec)
        state, sens = mj_rollout.rollout(m, self.datas, self._state[None], ctrl,
                                         persistent_pool=True)
        self.rollout_steps += K * self.n_steps
        cost = self._cost(state, sens, window * ref.n_sub)
        if cfg.temperature > 0:
            c = cost - cost.min()
            wts = np.exp(-c / (cfg.temperature * max(float(np.median(c)), 1e-9)))
            wts /= wts.sum()
            best_res = np.einsum("b,bwij->wij", wts, res)
        else:
            best_res = res[int(np.argmin(cost))]
        self.residual = best_res
        return ref.window_targets(window, 1)[0] + best_res[0]

    def _cost(self, state: np.ndarray, sens: np.ndarray, step0: int) -> np.ndarray:
        ref, wts, m = self.ref, self.cfg.weights, self.model
        S = state.shape[1]
        steps = np.minimum(step0 + 1 + np.arange(S), len(ref.qpos) - 1)
        qpos = state[:, :, self.qpos_at:self.qpos_at + m.nq]
        qvel = state[:, :, self.qvel_at:self.qvel_at + m.nv]
        pos = sens[:, :, self.sensor_idx]  # K, S, 24, 3
        rpos = ref.body_pos[steps][None]
        d_world = np.linalg.norm(pos - rpos, axis=-1).mean(-1)
        d_local = np.linalg.norm((pos - pos[:, :, :1]) - (rpos - rpos[:, :, :1]), axis=-1).mean(-1)
        r = self.root
        dh = np.abs(qpos[:, :, r + 2] - ref.qpos[steps][None, :, r + 2])
        dot = np.abs(np.sum(qpos[:, :, r + 3:r + 7] * ref.qpos[steps][None, :, r + 3:r + 7], -1))
        drot = 2.0 * np.arccos(np.clip(dot, 0.0, 1.0))
        dj = np.abs(qpos[:, :, self.hinge] - ref.qpos[steps][None][:, :, self.hinge]).mean(-1)
        rd = ref.sim.layout.root_dof
        dv = np.linalg.norm(qvel[:, :, rd:rd + 3] - ref.qvel[steps][None, :, rd:rd + 3], axis=-1)
        c = (wts.body_pos * d_world + wts.body_local * d_local + wts.root_height * dh
             + wts.root_rot * drot + wts.joints * dj + wts.root_vel * dv
             + wts.fall * (d_world > 0.35))
        total = c.mean(axis=1)
        return np.where(np.isfinite(total), total, np.inf)


def _jsonable(d):
    if isinstance(d, dict):
        return {k: _jsonable(v) for k, v in d.items()}
    return d
