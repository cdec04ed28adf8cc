"""Training-free tracking of any clip by sampling-based MPC (SAMCON / MuJoCo-MPC / CEM spirit).

At every control window (20 Hz) the tracker

1. builds a nominal plan over ``horizon`` seconds (``jump_horizon`` within ``jump_horizon`` of a
   flight phase of at least ``jump_flight`` s, so that a take-off is planned through its landing
   and the landing through its recovery): the reference hinge angles at each window's end
   plus the feed-forward offsets of :mod:`freemotion.tracking.feedforward` (inverse dynamics of
   the reference turned into PD target offsets) plus a residual, warm-started from the previous
   window's best residual shifted by one window;
2. samples plans: the nominal one, the plain reference + feed-forward (residual 0) and the
   nominal plus Gaussian noise on ``knots`` knots (linear across windows), ``noise`` rad scaled
   per joint (:data:`NOISE_SCALE`); with ``iterations`` > 1 it refines by CEM (new mean and std
   from the ``elites`` best plans); windows that start off the reference or whose horizon holds
   a flight phase of the reference get more samples and iterations (``boost_*``);
3. rolls them all out from the current simulator state with ``mujoco.rollout`` (one ``MjData``
   per thread), PD targets held for each 1/20 s window;
4. scores each rollout by tracking cost against the reference at every simulation step
   (:class:`CostWeights`: world and root-relative body positions, pelvis position, height,
   orientation and velocity, centre of mass and its velocity, feet, hinge angles; optionally
   the bodies that touch a scene object) and commits
   the best plan's first window (or, with ``temperature`` > 0, a softmax-weighted average).

When the character ends a window far from the reference while the reference is on the ground
(``rewind_error``; a stumble after a landing, a fall on its way), the tracker backtracks as
SAMCON does: the simulation returns to its state ``rewind_s`` earlier and those windows are planned
again with twice the samples and one more CEM iteration (per ``rewind_levels``), from the warm
start they had; ``rewinds`` bounds the extra cost per clip.

No force is ever applied to the root: the character is moved by its joint torques and contacts
only (there is no residual root assistance, optional or not).
"""

from __future__ import annotations

import os
from dataclasses import asdict, dataclass, field, replace
from typing import Any

import mujoco
import numpy as np
from mujoco import rollout as mj_rollout

from freemotion.body.skeleton import SKELETON
from freemotion.motion.clip import Clip
from freemotion.physics.scene import Scene
from freemotion.physics.sim import Simulation
from freemotion.tracking.base import Progress, TrackerError, TrackResult
from freemotion.tracking.feedforward import feedforward_at_steps, flight_steps, long_phases
from freemotion.tracking.metrics import POSTURE_BOUNDS, PostureBounds
from freemotion.tracking.reference import Reference, run_tracking

#: Knot-noise scale per joint (times ``SamplingConfig.noise``): the legs and the lower trunk carry
#: balance; arms matter less; wrists, fingers, toes and the head hardly at all.
NOISE_SCALE: dict[str, float] = {
    "hip": 1.0, "knee": 1.0, "ankle": 1.0, "spine": 0.7, "chest": 0.5, "upper_chest": 0.3,
    "toes": 0.2, "neck": 0.2, "head": 0.1, "collar": 0.1, "shoulder": 0.3, "elbow": 0.2,
    "wrist": 0.05, "fingers": 0.0,
}
#: Joints (skeleton names) whose world positions the feet cost compares.
FEET = ("left_ankle", "right_ankle", "left_toes", "right_toes")
#: The torso's frame for the torso cost: the upper chest's axis (first joint to second) and the
#: line between the collars (third to fourth). All four joints are fixed in the upper chest's
#: body, so the two vectors give its whole orientation, twist included, which is what the
#: torso bound of :mod:`freemotion.tracking.metrics` measures.
TORSO_FRAME = ("upper_chest", "neck", "right_collar", "left_collar")


def default_threads() -> int:
    """Rollout threads when ``SamplingConfig.threads`` is 0: ``OMP_NUM_THREADS`` where it is set
    (Ray sets it to a task's CPUs, so a batch's runs do not each take every core), else the CPUs
    this process may run on."""
    try:
        n = int(os.environ.get("OMP_NUM_THREADS", ""))
    except ValueError:
        n = 0
    if n > 0:
        return n
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (
        os.cpu_count() or 1)


def noise_scale() -> np.ndarray:
    """(23, 3) per-hinge noise scale from :data:`NOISE_SCALE` (rows: joints 1..23)."""
    out = np.empty((len(SKELETON.joints) - 1, 3))
    for i, j in enumerate(SKELETON.joints[1:]):
        key = j.name.removeprefix("left_").removeprefix("right_")
        out[i] = NOISE_SCALE[key]
    return out


@dataclass(frozen=True)
class CostWeights:
    """Weights of the per-step tracking cost terms (each term in metres, radians or m/s)."""

    body_pos: float = 1.0  # mean world body-position error (m)
    body_local: float = 1.0  # mean root-relative body-position error (m)
    root_pos: float = 2.0  # |pelvis world position error| (m)
    root_height: float = 2.0  # |pelvis height error| (m)
    # As heavy as the torso's: at 0.3 the pelvis lagged a punch's or a turn's quick hip
    # rotation past the 15° bound (bench/results/2026-12-24-mocap-feet.md).
    root_rot: float = 1.0  # pelvis orientation error angle (rad)
    joints: float = 0.1  # mean |hinge angle error| (rad)
    root_vel: float = 0.3  # |pelvis linear velocity error| (m/s)
    feet: float = 1.0  # mean world error of the ankles and toes (m)
    com: float = 3.0  # |centre-of-mass position error| (m)
    com_vel: float = 0.5  # |centre-of-mass velocity error| (m/s)
    # The posture terms keep the trunk upright where the body terms above let it stoop: on the
    # builtin walk the tracked torso ended 36° off without them, 14° with them (docs/tracking.md).
    torso: float = 1.0  # orientation error angle of the upper chest (rad; :data:`TORSO_FRAME`)
    head: float = 2.0  # |head's horizontal offset from the pelvis − the reference's| (m)
    # The bodies that touch a scene object in the reference (a hand on a box, the pelvis on a
    # seat, the back on a bed) held to their places harder than the rest. Off: at 3 per m the
    # reach's contact error fell 0.035 -> 0.030 m, but a sofa sit and CMU 143_18 on its chair
    # lost the head bound (bench/results/2026-12-24-lie-on-the-bed.md).
    objects: float = 0.0  # mean world error of the bodies touching an object (m; Reference)
    fall: float = 10.0  # added per step when the mean body error exceeds 0.35 m
    # Success asks for the posture bounds at every frame, but the terms above are means over
    # the horizon: a plan that grazes a bound for a few frames costs hardly more than one that
    # keeps clear of it. This term sees the plan's worst step: per plan, this weight times the
    # squared excess of the pelvis or torso angle and of the head offset over ``bounds_from``
    # of :data:`~freemotion.tracking.metrics.POSTURE_BOUNDS` (1 at the bound). Off: at 1 it
    # held the CMU run's torso but lost the chair clip and the start-stop clips' balance
    # (12 of 21 CMU runs within the bounds against 13; docs/tracking.md).
    bounds: float = 0.0  # per plan, on its worst step (each bound's fraction, squared)
    bounds_from: float = 0.7  # fraction of each posture bound where the term starts


@dataclass(frozen=True)
class SamplingConfig:
    """Options of :class:`SamplingTracker` (the defaults are the measured best; docs/physics.md)."""

    samples: int = 32
    horizon: float = 0.5  # s: long enough to see a slow topple coming
    jump_horizon: float = 0.8  # s: the horizon of windows that see a jump coming (a flight phase
    #                            of at least ``jump_flight`` s), so a take-off is planned through
    #                            to its landing (docs/physics.md; ≤ horizon: off)
    jump_flight: float = 0.4  # s: shorter flights (a running stride's: 0.2–0.25 s in CMU 02_03)
    #                           keep ``horizon``
    knots: int = 2
    noise: float = 0.05  # rad, std of the knot perturbations at the legs (times NOISE_SCALE)
    per_joint_noise: bool = True  # scale the noise per joint (NOISE_SCALE) or use it flat
    iterations: int = 2  # CEM iterations per window (1: plain predictive sampling)
    elites: int = 8  # CEM: best plans (at most samples) whose knots give the next mean and std
    refine_samples: int | None = None  # samples of each CEM iteration after the first (None:
    #                                     ``samples``); boosted and rewound windows scale it as
    #                                     they scale ``samples``
    boost_iterations: int = 1  # extra CEM iterations in windows that start off the reference …
    boost_error: float = 0.08  # … by more than this mean body error (m), or ahead of a flight
    boost_samples: int | None = None  # samples per iteration in those windows (None:
    #                                    twice ``samples``; 0: ``samples``)
    boost_flight: float = 0.0  # s: only flight phases at least this long trigger a boost
    accept_samples: int = 0  # early acceptance (0: off): a plain window first rolls out this
    #                          many plans and keeps the best if its predicted mean body error
    #                          stays within ``accept_error`` over the horizon …
    accept_error: float = 0.05  # m
    accept_rot_deg: float = 6.0  # … its pelvis and torso within this angle of the reference's
    accept_head_m: float = 0.03  # … and the head's offset from the pelvis within this of it
    accept_boosts: bool = False  # boosted windows too: their plain ``samples`` first, the boost
    #                              only when those fail the test
    feedforward: float = 1.0  # scale of the inverse-dynamics target offsets (0: off, 1: full)
    per_step: bool = False  # PD targets follow the reference at every simulation step (else held
    #                          per window at the window's end)
    lead: float = 0.0  # s: with per_step, targets are the reference this far ahead
    rewinds: int = 0  # SAMCON-style backtracking: at most this many per clip (0: off; see
    #                   docs/physics.md for why it is off by default) …
    rewind_error: float = 0.12  # … when the mean body error (m) at a window's end, the reference
    #                             on the ground there, exceeds this …
    rewind_s: float = 0.5  # … go back this far (s) and search again with more effort:
    rewind_levels: int = 2  # samples ×2 and one more CEM iteration per level, at most this many
    decay: float = 0.9  # warm start: the shifted previous best residual times this (1: no decay)
    temperature: float = 0.0  # 0: commit the best plan; > 0: softmax weights exp(-cost/T/min)
    threads: int = 0  # 0: the cores this process may use (:func:`default_threads`)
    seed: int = 0
    weights: CostWeights = field(default_factory=CostWeights)

    @property
    def boost_count(self) -> int:
        """Samples per iteration in boosted windows (``boost_samples`` resolved)."""
        if self.boost_samples is None:
            return 2 * self.samples
        return self.boost_samples or self.samples


class SamplingTracker:
    """Predictive-sampling tracker (see the module docstring). ``track(clip, scene)``."""

    name = "sampling"

    def __init__(self, config: SamplingConfig | None = None, *, stop_on_failure: bool = True,
                 **overrides: Any):
        cfg = config or SamplingConfig()
        if overrides:
            w = overrides.pop("weights", cfg.weights)
            if isinstance(w, dict):
                w = replace(cfg.weights, **w)
            cfg = replace(cfg, weights=w, **overrides)
        if (cfg.samples < 3 or cfg.knots < 1 or cfg.horizon <= 0 or cfg.noise < 0
                or cfg.jump_flight < 0
                or cfg.rewinds < 0 or cfg.rewind_s <= 0 or cfg.rewind_levels < 0
                or cfg.iterations < 1 or cfg.elites < 1 or cfg.boost_iterations < 0
                or cfg.boost_count < 3
                or (cfg.refine_samples is not None and cfg.refine_samples < 3)
                or cfg.accept_error < 0 or 0 < cfg.accept_samples < 3):
            raise TrackerError(f"bad sampling config {cfg}: need samples >= 3, knots >= 1, "
                             "horizon > 0, noise >= 0, iterations >= 1, elites >= 1, "
                             "boost_iterations >= 0, boost_samples None, 0 or >= 3, "
                             "refine_samples None or >= 3, rewinds >= 0, rewind_s > 0, "
                             "rewind_levels >= 0, accept_error >= 0, accept_samples 0 or >= 3")
        self.config = cfg
        self.stop_on_failure = stop_on_failure

    def track(self, clip: Clip, scene: Scene | None = None, *,
              progress: Progress | None = None) -> TrackResult:
        """Track ``clip`` in ``scene`` (default flat); ``progress(done, total)`` per window."""
        scene = scene if scene is not None else Scene.flat()
        ref = Reference(clip, scene)
        planner = _Planner(ref, self.config)
        try:
            result = run_tracking(ref, planner.plan, stop_on_failure=self.stop_on_failure,
                                  name=self.name, info={"config": _jsonable(asdict(self.config))},
                                  progress=progress,
                                  rewind=planner.rewind if self.config.rewinds > 0 else None)
        finally:
            planner.close()
        result.info["rollout_steps"] = planner.rollout_steps
        result.info["windows_accepted_early"] = planner.accepted
        return result


class _Planner:
    def __init__(self, ref: Reference, cfg: SamplingConfig):
        self.ref = ref
        self.cfg = cfg
        sim: Simulation = ref.sim
        self.model = sim.model
        def windows(horizon_s: float) -> int:
            return max(1, int(round(horizon_s / (ref.n_sub * ref.dt))))

        self.n_win = windows(cfg.horizon)
        self.n_steps = self.n_win * ref.n_sub
        # Windows whose long horizon holds a jump's flight plan over the long horizon.
        self.n_win_jump = max(self.n_win, windows(cfg.jump_horizon))
        # The reference's flight phases (the contacts come from its inverse dynamics: once).
        flight = flight_steps(ref)
        self.jump = (long_phases(flight, cfg.jump_flight, ref.dt)
                     if self.n_win_jump > self.n_win else None)
        nthread = cfg.threads or default_threads()
        self.datas = [mujoco.MjData(self.model) for _ in range(nthread)]
        self.rng = np.random.default_rng(cfg.seed)
        self.residual = np.zeros((self.n_win_jump, 23, 3))
        self.spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
        m = self.model
        self.qpos_at = 1  # FULLPHYSICS = time, qpos, qvel, act, …
        self.qvel_at = 1 + m.nq
        self.sensor_idx = sim.sensor_pos[:, None] + np.arange(3)[None, :]
        self.com_at, self.com_vel_at = sim.sensor_com, sim.sensor_com_vel
        self.hinge = sim.layout.hinge_qpos.ravel()
        self.root = sim.layout.root_qpos
        self.feet = np.array([SKELETON.index[n] for n in FEET])
        self.torso_frame = tuple(SKELETON.index[n] for n in TORSO_FRAME)
        self.ref_torso = body_frames(ref.body_pos, self.torso_frame)  # once per clip
        self.head = SKELETON.index["head"]
        self.object_contact = (ref.object_contact if cfg.weights.objects
                               and bool(ref.object_contact.any()) else None)
        self.std = cfg.noise * (noise_scale() if cfg.per_joint_noise else np.ones((23, 3)))
        self.offsets = (cfg.feedforward * feedforward_at_steps(ref) if cfg.feedforward
                        else None)
        self.flight = (long_phases(flight, cfg.boost_flight, ref.dt)
                       if cfg.boost_iterations > 0 or cfg.boost_count > cfg.samples else None)
        if cfg.per_step:
            n = len(ref.angles)
            ahead = np.minimum(np.arange(n) + int(round(cfg.lead / ref.dt)), n - 1)
            self.step_targets = ref.angles[ahead] + (self.offsets if self.offsets is not None
                                                     else 0.0)
        self.rollout_steps = 0
        self.accepted = 0  # windows whose first plans passed the test (accept_error)
        self.accepting = cfg.accept_samples > 0 or cfg.accept_boosts
        #: whether the cost needs the per-step posture errors besides its own terms: early
        #: acceptance tests them, the bounds term weighs their worst step
        self.posture = self.accepting or bool(cfg.weights.bounds)
        #: early acceptance's limits on a plan's worst body error (m), pelvis or torso angle
        #: (rad) and head offset (m) over the horizon
        self.accept_limits = np.array([cfg.accept_error, np.radians(cfg.accept_rot_deg),
                                       cfg.accept_head_m])
        # Backtracking: the warm start each window began with, the effort level per window.
        self.ground = ~flight
        self.rewind_windows = max(1, int(round(cfg.rewind_s / (ref.n_sub * ref.dt))))
        self.rewinds_used = 0
        self.level: dict[int, int] = {}
        self.start_residual: dict[int, np.ndarray] = {}
        self._state = np.empty(mujoco.mj_stateSize(m, self.spec))
        self.interp = {n: knot_interpolation(n, cfg.knots) for n in {self.n_win, self.n_win_jump}}

    def windows_at(self, window: int) -> int:
        """Planning horizon (windows) of ``window``: the long one from ``jump_horizon`` before a
        jump's flight phase until ``jump_horizon`` after its landing (the recovery)."""
        if self.jump is None:
            return self.n_win
        s, n = window * self.ref.n_sub, self.n_win_jump * self.ref.n_sub
        return self.n_win_jump if bool(self.jump[max(0, s - n):s + n].any()) else self.n_win

    def close(self) -> None:
        self.datas.clear()

    def nominal_targets(self, window: int, count: int) -> np.ndarray:
        """(count, 23, 3) reference targets of windows ``window …`` plus the feed-forward
        offsets at each window's middle."""
        t = self.ref.window_targets(window, count)
        if self.offsets is not None:
            n = self.ref.n_sub
            mids = np.minimum((window + np.arange(count)) * n + n // 2, len(self.offsets) - 1)
            t = t + self.offsets[mids]
        return t

    def rewind(self, sim: Simulation, window: int, err: float) -> int | None:
        """The window to go back to after ``window`` ended ``err`` (m) off the reference, or
        None (see the module docstring)."""
        cfg, ref = self.cfg, self.ref
        s = min((window + 1) * ref.n_sub, len(self.ground) - 1)
        if (self.rewinds_used >= cfg.rewinds or err <= cfg.rewind_error or not self.ground[s]
                or self.level.get(window, 0) >= cfg.rewind_levels):
            return None
        back = max(0, window + 1 - self.rewind_windows)
        for k in range(back, window + 1):
            self.level[k] = self.level.get(k, 0) + 1
        self.rewinds_used += 1
        self.residual = self.start_residual[back]
        return back

    def plan(self, sim: Simulation, window: int) -> np.ndarray:
        cfg, ref, m = self.cfg, self.ref, self.model
        if cfg.rewinds > 0:
            self.start_residual[window] = self.residual
            self.start_residual.pop(window - self.rewind_windows - 1, None)
        K, W = cfg.samples, self.windows_at(window)
        shifted = cfg.decay * np.concatenate([self.residual[1:], self.residual[-1:]], axis=0)
        nominal = shifted[:W]
        if cfg.per_step:
            s0 = window * ref.n_sub
            idx = np.minimum(s0 + np.arange(W * ref.n_sub), len(self.step_targets) - 1)
            base = self.step_targets[idx]  # S, 23, 3
        else:
            base = self.nominal_targets(window, W)
        mujoco.mj_getState(m, sim.data, self._state, self.spec)
        mean = np.zeros((cfg.knots, 23, 3))
        std = np.broadcast_to(self.std, (cfg.knots, 23, 3))
        best_cost, best_res = np.inf, nominal
        boost = self._boost(sim, window)
        n_it = cfg.iterations + (cfg.boost_iterations if boost else 0)
        if boost:
            K = cfg.boost_count
        level = self.level.get(window, 0)
        scale = K * 2 ** level / cfg.samples
        K, n_it = K * 2 ** level, n_it + level
        # CEM's refinement searches a narrower distribution than the first draw: it needs fewer
        # samples (docs/tracking.md, bench/results/2026-12-23-tracking-cost.md).
        K_refine = (K if cfg.refine_samples is None
                    else max(3, int(round(cfg.refine_samples * scale))))
        # Early acceptance: the first plans alone, the rest of the draw (and the boost) only
        # when their best is not good enough (SamplingConfig.accept_*).
        first = K
        if boost and cfg.accept_boosts:
            first = min(K, cfg.samples * 2 ** level)
        elif not boost and cfg.accept_samples > 0:
            first = min(K, cfg.accept_samples * 2 ** level)
        for it in range(n_it):
            if it == 1:
                K = K_refine
            knots = mean[None] + std[None] * self.rng.standard_normal((K, cfg.knots, 23, 3))
            if it == 0:
                knots[0] = 0.0
            res = nominal[None] + np.einsum("wk,bkij->bwij", self.interp[W], knots)
            if it == 0:
                res[1] = 0.0  # the plain reference (and feed-forward) plan
            if it == 0 and first < K:
                cost, worst = self._rollout_cost(base[None], res[:first], window)
                b = int(np.argmin(cost))
                if worst is not None and bool(np.all(worst[b] <= self.accept_limits)):
                    best_cost, best_res = float(cost[b]), res[b]
                    self.accepted += 1
                    break
                cost = np.concatenate([cost, self._rollout_cost(base[None], res[first:],
                                                                window)[0]])
            else:
                cost = self._rollout_cost(base[None], res, window)[0]
            order = np.argsort(cost)
            if cost[order[0]] < best_cost:
                best_cost, best_res = float(cost[order[0]]), res[order[0]]
                if cfg.temperature > 0:
                    c = cost - cost.min()
                    wts = np.exp(-c / (cfg.temperature * max(float(np.median(c)), 1e-9)))
                    best_res = np.einsum("b,bwij->wij", wts / wts.sum(), res)
            if it + 1 < n_it:
                elite = knots[order[:min(cfg.elites, K)]]
                mean = elite.mean(axis=0)
                std = np.maximum(elite.std(axis=0), 0.1 * self.std)
        # Past a short plan, the longer warm start carries on (for the next jump window).
        self.residual = np.concatenate([best_res, shifted[W:]], axis=0)
        if cfg.per_step:
            return base[:ref.n_sub] + best_res[0]
        return base[0] + best_res[0]

    def _boost(self, sim: Simulation, window: int) -> bool:
        """Whether this window gets more search (``SamplingConfig.boost_*``): the character is
        off the reference, or the reference leaves the ground within the horizon."""
        cfg, ref = self.cfg, self.ref
        if cfg.boost_iterations <= 0 and cfg.boost_count <= cfg.samples:
            return False
        s = window * ref.n_sub
        err = float(np.linalg.norm(sim.data.xpos[sim.layout.body_ids] - ref.body_pos[s],
                                   axis=1).mean())
        flight = self.flight is not None and bool(self.flight[s:s + self.n_steps].any())
        return err > cfg.boost_error or flight

    def _rollout_cost(self, base: np.ndarray, res: np.ndarray, window: int
                      ) -> tuple[np.ndarray, np.ndarray | None]:
        """Cost of plans ``base`` (1, W or S, 23, 3) + ``res`` (K, W, 23, 3), and what early
        acceptance tests (:meth:`_cost`)."""
        ref, m = self.ref, self.model
        K, W = res.shape[:2]
        if base.shape[1] == W:
            ctrl = np.zeros((K, W, m.nu))
            ref.sim.actuators.targets_to_ctrl(base + res, ctrl)
            ctrl = np.repeat(ctrl, ref.n_sub, axis=1)  # K, S, nu
        else:
            ctrl = np.zeros((K, base.shape[1], m.nu))
            ref.sim.actuators.targets_to_ctrl(base + np.repeat(res, ref.n_sub, axis=1), ctrl)
        state, sens = mj_rollout.rollout(m, self.datas, self._state[None], ctrl,
                                         persistent_pool=True)
        self.rollout_steps += K * ctrl.shape[1]
        return self._cost(state, sens, window * ref.n_sub)

    def _cost(self, state: np.ndarray, sens: np.ndarray, step0: int
              ) -> tuple[np.ndarray, np.ndarray | None]:
        """(K,) mean tracking cost per plan over the horizon, and with early acceptance on the
        (K, 3) worst body error (m), pelvis or torso angle (rad) and head offset (m) over the
        horizon, what the posture bounds measure (else None)."""
        ref, wts, m = self.ref, self.cfg.weights, self.model
        S = state.shape[1]
        steps = np.minimum(step0 + 1 + np.arange(S), len(ref.qpos) - 1)
        qpos = state[:, :, self.qpos_at:self.qpos_at + m.nq]
        qvel = state[:, :, self.qvel_at:self.qvel_at + m.nv]
        pos = sens[:, :, self.sensor_idx]  # K, S, 24, 3
        rpos = ref.body_pos[steps][None]
        err = np.linalg.norm(pos - rpos, axis=-1)  # K, S, 24
        d_world = err.mean(-1)
        d_local = np.linalg.norm((pos - pos[:, :, :1]) - (rpos - rpos[:, :, :1]), axis=-1).mean(-1)
        r = self.root
        rq = ref.qpos[steps][None]
        dh = np.abs(qpos[:, :, r + 2] - rq[:, :, r + 2])
        dot = np.abs(np.sum(qpos[:, :, r + 3:r + 7] * rq[:, :, r + 3:r + 7], -1))
        drot = 2.0 * np.arccos(np.clip(dot, 0.0, 1.0))
        dj = np.abs(qpos[:, :, self.hinge] - rq[:, :, self.hinge]).mean(-1)
        rd = ref.sim.layout.root_dof
        dv = np.linalg.norm(qvel[:, :, rd:rd + 3] - ref.qvel[steps][None, :, rd:rd + 3], axis=-1)
        com = sens[:, :, self.com_at:self.com_at + 3]
        com_v = sens[:, :, self.com_vel_at:self.com_vel_at + 3]
        d_com = np.linalg.norm(com - ref.com[steps][None], axis=-1)
        d_com_v = np.linalg.norm(com_v - ref.com_vel[steps][None], axis=-1)
        c = (wts.com * d_com + wts.com_vel * d_com_v
             + wts.body_pos * d_world + wts.body_local * d_local + wts.root_pos * err[:, :, 0]
             + wts.root_height * dh + wts.root_rot * drot + wts.joints * dj + wts.root_vel * dv
             + wts.feet * err[:, :, self.feet].mean(-1) + wts.fall * (d_world > 0.35))
        if self.object_contact is not None:
            touching = self.object_contact[steps]  # S, 24
            c = c + wts.objects * ((err * touching[None]).sum(-1)
                                   / np.maximum(touching.sum(-1), 1)[None])
        torso = head = None
        if wts.torso or self.posture:
            torso = frames_angle(body_frames(pos, self.torso_frame), self.ref_torso[steps][None])
            if wts.torso:
                c = c + wts.torso * torso
        if wts.head or self.posture:
            h = self.head
            off = (pos[:, :, h, :2] - pos[:, :, 0, :2]) - (rpos[:, :, h, :2] - rpos[:, :, 0, :2])
            head = np.linalg.norm(off, axis=-1)
            if wts.head:
                c = c + wts.head * head
        total = c.mean(axis=1)
        worst = None
        if torso is not None and head is not None and self.posture:
            trunk = np.maximum(drot, torso)  # the worse of pelvis and torso, per step
            if wts.bounds:
                total = total + wts.bounds * bound_excess(trunk, head,
                                                          wts.bounds_from).max(axis=1)
            if self.accepting:
                worst = np.stack([d_world.max(axis=1), trunk.max(axis=1), head.max(axis=1)],
                                 axis=1)
        return np.where(np.isfinite(total), total, np.inf), worst


def bound_excess(angle: np.ndarray, head: np.ndarray, start: float,
                 bounds: PostureBounds = POSTURE_BOUNDS) -> np.ndarray:
    """Squared excess over ``start`` (a fraction of each bound) of an orientation error
    ``angle`` (rad) and a head-offset error ``head`` (m), each as a fraction of its bound,
    scaled to read 1 at the bound and summed over the two; same shape as the inputs."""
    def part(x: np.ndarray, bound: float) -> np.ndarray:
        return np.square(np.maximum(x / bound - start, 0.0) / (1.0 - start))

    return (part(angle, float(np.radians(bounds.orientation_deg)))
            + part(head, bounds.head_offset_m))


def body_frames(pos: np.ndarray, joints: tuple[int, ...]) -> np.ndarray:
    """(..., 3, 3) orthonormal frames (rows) from joints a→b (first axis) and c→d (second,
    made orthogonal to the first) of joint positions ``pos`` (..., J, 3)."""
    a, b, c, d = joints
    e1 = pos[..., b, :] - pos[..., a, :]
    e1 = e1 / np.maximum(np.linalg.norm(e1, axis=-1, keepdims=True), 1e-9)
    v = pos[..., d, :] - pos[..., c, :]
    e2 = v - np.sum(v * e1, axis=-1, keepdims=True) * e1
    e2 = e2 / np.maximum(np.linalg.norm(e2, axis=-1, keepdims=True), 1e-9)
    return np.stack([e1, e2, np.cross(e1, e2)], axis=-2)


def frames_angle(frames: np.ndarray, ref_frames: np.ndarray) -> np.ndarray:
    """Rotation angle (rad) between frames (..., 3, 3) of :func:`body_frames` (broadcast)."""
    trace = np.sum(frames * ref_frames, axis=(-2, -1))
    return np.arccos(np.clip((trace - 1.0) / 2.0, -1.0, 1.0))


def frame_angle(pos: np.ndarray, ref_pos: np.ndarray, joints: tuple[int, ...]) -> np.ndarray:
    """Rotation angle (rad) between the body frames that ``joints`` (a, b, c, d; see
    :func:`body_frames`) give in ``pos`` and in ``ref_pos`` (both (..., J, 3), broadcast)."""
    return frames_angle(body_frames(pos, joints), body_frames(ref_pos, joints))


def knot_interpolation(windows: int, knots: int) -> np.ndarray:
    """(windows, knots) weights that spread ``knots`` residual knots linearly over ``windows``
    control windows (rows sum to 1)."""
    if knots == 1:
        return np.ones((windows, 1))
    w = np.linspace(0.0, 1.0, windows)
    k = np.linspace(0.0, 1.0, knots)
    out = np.clip(1.0 - np.abs(w[:, None] - k[None, :]) * (knots - 1), 0, 1)
    return out / out.sum(axis=1, keepdims=True)


def _jsonable(d: Any) -> Any:
    if isinstance(d, dict):
        return {k: _jsonable(v) for k, v in d.items()}
    return d
