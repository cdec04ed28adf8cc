"""Position inverse kinematics on a subset of the humanoid's hinges.

Damped least squares (Levenberg–Marquardt) with an active set for joint limits: MuJoCo computes
the forward kinematics and the hinge axes/anchors (``xaxis``, ``xanchor``); the Jacobian column
of a hinge for an end point is ``axis × (point − anchor)``. Only the hinges named by the caller
move, limits are never exceeded (a hinge at a limit whose step points outward is frozen), and an
unreachable target ends at the closest point the chain can reach (a least-squares minimum).
All positions are in the MuJoCo world frame, metres.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from freemotion.body.kinematics import KinematicModel
from freemotion.body.pose import HINGE_HI, HINGE_LO, Pose
from freemotion.body.skeleton import SKELETON

#: Stop when every end point is this close to its target (metres).
POSITION_TOLERANCE = 1e-4
#: Largest change of one hinge per iteration (radians), for robustness far from the solution.
MAX_STEP = 0.35
#: Restarts when a descent ends short of a target, for chains of at most this many hinges.
RESTARTS = 3
RESTART_ITERATIONS = 40
RESTART_MAX_HINGES = 9
RESTART_SEED = 0


@dataclass(frozen=True)
class Target:
    """Drive the origin of ``joint`` (its body frame) to ``position`` (MuJoCo world, metres)."""

    joint: str
    position: np.ndarray


@dataclass
class IKResult:
    pose: Pose
    residuals: dict[str, float]  # joint -> distance to target (metres)
    iterations: int
    limited: list[str] = field(default_factory=list)  # "joint.axis" ending at a range limit


def hinges_of(joints: tuple[str, ...] | list[str]) -> list[tuple[int, int]]:
    """(row, column) indices into ``Pose.angles`` for all three hinges of each joint."""
    out: list[tuple[int, int]] = []
    for name in joints:
        row = SKELETON.index[name] - 1
        if row < 0:
            raise ValueError("the pelvis has no hinges")
        out.extend((row, k) for k in range(3))
    return out


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.cross`` over the last axis of broadcast (..., 3) arrays, without its per-call
    axis bookkeeping, which costs more than the product on the IK's small arrays."""
    a1, a2, a3 = a[..., 0], a[..., 1], a[..., 2]
    b1, b2, b3 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a2 * b3 - a3 * b2, a3 * b1 - a1 * b3, a1 * b2 - a2 * b1], axis=-1)


class PositionIK:
    """Reusable solver bound to one :class:`KinematicModel`."""

    def __init__(self, km: KinematicModel):
        self.km = km
        m = km.model
        self._jnt = np.zeros((len(SKELETON.joints) - 1, 3), dtype=int)
        for i, j in enumerate(SKELETON.joints[1:]):
            for k, axis in enumerate(j.hinge_order):
                self._jnt[i, k] = m.joint(f"{j.name}_{axis}").id
        self._body = km.layout.body_ids
        self._affects_cache: dict[tuple, np.ndarray] = {}

    @staticmethod
    def _count_limits(q: np.ndarray, lo: np.ndarray, hi: np.ndarray, q0: np.ndarray,
                      mask: np.ndarray | None = None) -> int:
        hit = ((q <= lo + 1e-9) | (q >= hi - 1e-9)) & (np.abs(q - q0) > 1e-9)
        return int(np.sum(hit if mask is None else hit & mask))

    def _affects(self, bodies: list[int], jnt_ids: np.ndarray) -> np.ndarray:
        """(targets, hinges) 1.0 where the hinge's body is the target body or an ancestor."""
        key = (tuple(bodies), tuple(int(j) for j in jnt_ids))
        if key in self._affects_cache:
            return self._affects_cache[key]
        m = self.km.model
        out = np.zeros((len(bodies), len(jnt_ids)))
        for t, b in enumerate(bodies):
            ancestors = set()
            while b > 0:
                ancestors.add(b)
                b = int(m.body_parentid[b])
            out[t] = [float(m.jnt_bodyid[j] in ancestors) for j in jnt_ids]
        self._affects_cache[key] = out
        return out

    def _evaluate(self, work: Pose, rows: np.ndarray, cols: np.ndarray, q: np.ndarray,
                  bodies: list[int], goal: np.ndarray) -> tuple[np.ndarray, float]:
        """(targets, 3) position errors (m) and their sum of squares with hinges ``q`` set."""
        work.angles[rows, cols] = q
        self.km.layout.pose_to_qpos(work, self.km.data.qpos)
        mujoco.mj_kinematics(self.km.model, self.km.data)
        err = goal - self.km.data.xpos[bodies]
        return err, float(np.sum(err ** 2))

    def _descend(self, work: Pose, rows: np.ndarray, cols: np.ndarray, q: np.ndarray,
                 lo: np.ndarray, hi: np.ndarray, bodies: list[int], goal: np.ndarray,
                 jnt_ids: np.ndarray, max_iterations: int) -> tuple[np.ndarray, float, int]:
        """Levenberg–Marquardt with step acceptance and a limit active set."""
        data = self.km.data
        affects = self._affects(bodies, jnt_ids)
        err, cost = self._evaluate(work, rows, cols, q, bodies, goal)
        lam = 1e-2
        it = 0
        for it in range(1, max_iterations + 1):  # noqa: B007 - the count is returned
            if np.sqrt(np.max(np.sum(err ** 2, axis=1))) < POSITION_TOLERANCE:
                break
            points = data.xpos[bodies].copy()
            axes = data.xaxis[jnt_ids]
            anchors = data.xanchor[jnt_ids]
            jac = _cross(axes[None, :, :], points[:, None, :] - anchors[None, :, :])
            jac *= affects[:, :, None]  # a hinge moves only the targets below it
            jac = jac.transpose(0, 2, 1).reshape(-1, len(q))
            e = err.reshape(-1)
            accepted = False
            while lam < 1e4:
                free = np.ones(len(q), dtype=bool)
                dq = np.zeros(len(q))
                for _ in range(4):  # freeze hinges that would push past their limit
                    jf = jac[:, free]
                    dq = np.zeros(len(q))
                    dq[free] = jf.T @ np.linalg.solve(jf @ jf.T + lam * np.eye(len(e)), e)
                    out = ((q <= lo + 1e-12) & (dq < 0)) | ((q >= hi - 1e-12) & (dq > 0))
                    if not out.any():
                        break
                    free &= ~out
                    if not free.any():
                        break
                step = np.abs(dq).max(initial=0.0)
                if step > MAX_STEP:
                    dq *= MAX_STEP / step
                q_new = np.clip(q + dq, lo, hi)
                err_new, cost_new = self._evaluate(work, rows, cols, q_new, bodies, goal)
                if cost_new < cost:
                    q, err, accepted = q_new, err_new, True
                    improvement = cost - cost_new
                    cost = cost_new
                    lam = max(lam / 3.0, 1e-6)
                    break
                lam *= 4.0
            if not accepted or improvement < 1e-7 * cost:
                break
        self._evaluate(work, rows, cols, q, bodies, goal)
        return q, cost, it

    def solve(self, pose: Pose, targets: list[Target], hinges: list[tuple[int, int]],
              max_iterations: int = 100) -> IKResult:
        """Move only ``hinges`` of ``pose`` (a copy) so the targets' joints reach their targets.

        When the first descent stops short or ends against joint limits (a straight knee or
        elbow is a singular start, where the nearest solution is often a hyper-extended one),
        it is retried once with those one-sided hinges bent 40 degrees into their range; the
        result that reaches the target with fewer hinges at a limit is kept.
        """
        work = pose.copy()
        rows = np.array([h[0] for h in hinges], dtype=int)
        cols = np.array([h[1] for h in hinges], dtype=int)
        lo, hi = HINGE_LO[rows, cols], HINGE_HI[rows, cols]
        bodies = [self._body[SKELETON.index[t.joint]] for t in targets]
        goal = np.stack([np.asarray(t.position, dtype=float) for t in targets])
        jnt_ids = self._jnt[rows, cols]
        q0 = np.clip(work.angles[rows, cols], lo, hi)
        q, cost, it = self._descend(work, rows, cols, q0, lo, hi, bodies, goal, jnt_ids,
                                    max_iterations)
        one_sided = (hi - lo > np.radians(90)) & ((lo > -np.radians(10)) | (hi < np.radians(10)))
        n_limits = self._count_limits(q, lo, hi, q0)
        stuck = self._count_limits(q, lo, hi, q0, one_sided) > 0
        if one_sided.any() and (np.sqrt(cost) > POSITION_TOLERANCE or stuck):
            bend = np.where(lo > -np.radians(10), lo + np.radians(40), hi - np.radians(40))
            seed = q0.copy()
            far = np.abs(q0 - bend) > np.radians(20)
            seed[one_sided & far] = bend[one_sided & far]
            q2, cost2, it2 = self._descend(work, rows, cols, seed, lo, hi, bodies, goal, jnt_ids,
                                           max_iterations)
            it += it2
            ok1, ok2 = np.sqrt(cost) <= POSITION_TOLERANCE, np.sqrt(cost2) <= POSITION_TOLERANCE
            better = (ok2 and not ok1) or (ok1 == ok2 and (
                (ok1 and self._count_limits(q2, lo, hi, q0) < n_limits) or
                (not ok1 and cost2 < cost - 1e-12)))
            if better:
                q, cost = q2, cost2
        if np.sqrt(cost) > POSITION_TOLERANCE and len(q) <= RESTART_MAX_HINGES:
            # Joint limits can trap a descent in a local minimum: a few deterministic restarts
            # from spread-out starts inside the ranges; keep the best.
            rng = np.random.default_rng(RESTART_SEED)
            for _ in range(RESTARTS):
                seed = rng.uniform(lo + 0.2 * (hi - lo), hi - 0.2 * (hi - lo))
                q2, cost2, it2 = self._descend(work, rows, cols, seed, lo, hi, bodies, goal,
                                               jnt_ids, RESTART_ITERATIONS)
                it += it2
                if cost2 < cost - 1e-12:
                    q, cost = q2, cost2
                if np.sqrt(cost) <= POSITION_TOLERANCE:
                    break
        work.angles[rows, cols] = q
        pos = self.km.joint_positions(work)
        residuals = {t.joint: float(np.linalg.norm(pos[SKELETON.index[t.joint]] - t.position))
                     for t in targets}
        moved = np.abs(q - pose.angles[rows, cols]) > 1e-9
        at_limit = ((q <= lo + 1e-9) | (q >= hi - 1e-9)) & moved
        limited = [f"{SKELETON.joints[r + 1].name}.{SKELETON.joints[r + 1].hinge_order[c]}"
                   for r, c, flag in zip(rows, cols, at_limit, strict=True) if flag]
        return IKResult(work, residuals, it, limited)
