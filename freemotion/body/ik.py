"""Position inverse kinematics on a subset of the humanoid's hinges.

Damped least squares (Levenberg–Marquardt) with an active set for joint limits: MuJoCo computes
the forward kinematics and the hinge axes/anchors (``xaxis``, ``xanchor``); the Jacobian column
of a hinge for an end point is ``axis × (point − anchor)``. Only the hinges named by the caller
move, limits are never exceeded (a hinge at a limit whose step points outward is frozen), and an
unreachable target ends at the closest point the chain can reach (a least-squares minimum).
All positions are in the MuJoCo world frame, metres.

Steps are smallest in each hinge's share of its range, not in radians: a knee's ±5° varus or
±20° twist costs as much to use as its 155° of flexion would over the same share, so a chain
bends where a body bends. Where a descent still moves a small-range hinge, a retry or a
restart found the answer from another start, or the target is out of reach, a relax pass
follows (:meth:`PositionIK._relax`):
a target out of reach is approached by the large-range hinges with the small ones at 0; a
reachable one is reached by the large-range hinges alone where they can, else the small ones
are used where the gain is worth the change (:data:`RELAX_WEIGHT`). A knee asked for a point
beside its flexion's circle ends short of it, reported, rather than twisted; a restart's random
twist does not stay. A descent gives up once its pace cannot bring it within tolerance in the
iterations it has left (:data:`STALL_WINDOW`), so an out-of-reach target costs tens of
iterations, not hundreds.
"""

from __future__ import annotations

import dataclasses
from collections import deque
from dataclasses import dataclass, field

import mujoco
import numpy as np

from freemotion.body.kinematics import KinematicModel
from freemotion.body.pose import HINGE_HI, HINGE_LO, Pose
from freemotion.body.skeleton import SKELETON

#: Stop when every end point is this close to its target (metres).
POSITION_TOLERANCE = 1e-4
#: A range-scaled descent towards the targets stops once, at the pace of its last
#: STALL_WINDOW iterations (metres of distance gained per iteration), the iterations it has
#: left cannot bring it within POSITION_TOLERANCE: a target out of reach is met within a tenth
#: of a millimetre of its closest point in 5–10 iterations, and the next hundred gain
#: micrometres. (The pose commands' plain-radian solve keeps every iteration: recorded
#: sessions replay against its answers.)
STALL_WINDOW = 5
#: Largest change of one hinge per iteration (radians), for robustness far from the solution.
MAX_STEP = 0.35
#: Restarts when a descent ends short of a target, for chains of at most this many hinges.
RESTARTS = 3
RESTART_ITERATIONS = 40
RESTART_MAX_HINGES = 9
RESTART_SEED = 0
#: The relax pass's weight for a reachable target (m² per squared scaled radian; a hinge's
#: radians are scaled by its range over the largest range in the chain): a scaled radian of
#: change weighs as 3.2 cm of distance. A knee's 5° of varus (1.3 scaled radians beside its
#: flexion) weighs as 4 cm, so a knee asked for a point 2 cm beside its flexion's circle ends
#: short of it rather than in varus. Also the least damping of a range-scaled descent.
RELAX_WEIGHT = 1e-3
RELAX_ITERATIONS = 40
#: Hinges with less than this share of the largest range in the chain (a knee's varus and
#: twist, an elbow's varus, an ankle's or a wrist's side hinges beside the hip or the
#: shoulder) stay where the relax pass leaves them while the others reach the target again.
SMALL_RANGE_SHARE = 0.5
#: Out of reach, the relax pass's weight is this share of the squared distance (m²) per
#: squared scaled radian: a change of 0.3 scaled radian must win back 9 % of the squared
#: distance (5 mm of 10 cm), so no hinge swings far to come a little closer.
FAR_RELAX_SHARE = 1.0
#: A small-range hinge moved by more than this (rad) by a descent gets the relax pass.
RELAX_MIN = np.radians(0.5)
#: A target further than this (m) after every descent is out of reach for the relax pass (the
#: pose commands report a target within 1 mm as reached).
REACHED_M = 1e-3


@dataclass(frozen=True)
class Target:
    """Drive a point of ``joint``'s body to ``position`` (MuJoCo world, metres): its origin,
    or the point ``offset`` (metres, in the body's own frame) from it (a fingertip, not the
    fingers' joint)."""

    joint: str
    position: np.ndarray
    offset: np.ndarray | None = None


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


def range_shares(hinges: list[tuple[int, int]]) -> np.ndarray:
    """Each hinge's range over the largest range among ``hinges`` (the IK's step scale)."""
    rows = np.array([h[0] for h in hinges], dtype=int)
    cols = np.array([h[1] for h in hinges], dtype=int)
    span = HINGE_HI[rows, cols] - HINGE_LO[rows, cols]
    return span / span.max()


def small_range(hinges: list[tuple[int, int]]) -> np.ndarray:
    """Mask of the chain's small-range hinges (under :data:`SMALL_RANGE_SHARE`)."""
    return range_shares(hinges) < SMALL_RANGE_SHARE


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.cross`` over the last axis of broadcast (..., 3) arrays, without its per-call
    axis bookkeeping, which costs more than the product on the IK's small arrays."""
    a1, a2, a3 = a[..., 0], a[..., 1], a[..., 2]
    b1, b2, b3 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a2 * b3 - a3 * b2, a3 * b1 - a1 * b3, a1 * b2 - a2 * b1], axis=-1)


@dataclass
class _Problem:
    """One solve: the hinges that move (``rows``, ``cols`` into ``Pose.angles``), their limits
    (rad), MuJoCo joint ids and step scales (range over the largest range among them), the
    target bodies and positions (MuJoCo world, m), and the least Levenberg–Marquardt damping."""

    work: Pose
    rows: np.ndarray
    cols: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    jnt_ids: np.ndarray
    scale: np.ndarray
    bodies: list[int]
    goal: np.ndarray
    offsets: np.ndarray | None  # (targets, 3) each point in its body's frame (m); None: origins
    min_damping: float = 1e-6

    def points(self, data: mujoco.MjData) -> np.ndarray:
        """(targets, 3) the target points where ``data`` has them (MuJoCo world, m)."""
        if self.offsets is None:  # the bodies' origins (every solve but a fingertip's)
            return data.xpos[self.bodies]
        rot = data.xmat[self.bodies].reshape(-1, 3, 3)
        return data.xpos[self.bodies] + np.einsum("tij,tj->ti", rot, self.offsets)


class PositionIK:
    """Reusable solver bound to one :class:`KinematicModel`. With ``range_scaled`` off, steps
    are plain radians and an out-of-reach target ends at the bare least-squares minimum (the
    pose commands' semantics, which recorded sessions replay against)."""

    def __init__(self, km: KinematicModel, range_scaled: bool = True):
        self.km = km
        self.range_scaled = range_scaled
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

    def _evaluate(self, pb: _Problem, q: np.ndarray) -> tuple[np.ndarray, float]:
        """(targets, 3) position errors (m) and their sum of squares with hinges ``q`` set."""
        pb.work.angles[pb.rows, pb.cols] = q
        self.km.layout.pose_to_qpos(pb.work, self.km.data.qpos)
        mujoco.mj_kinematics(self.km.model, self.km.data)
        err = pb.goal - pb.points(self.km.data)
        return err, float(np.sum(err ** 2))

    def _descend(self, pb: _Problem, q: np.ndarray, max_iterations: int,
                 anchor: np.ndarray | None = None,
                 weight: float = RELAX_WEIGHT) -> tuple[np.ndarray, float, int]:
        """Levenberg–Marquardt with step acceptance and a limit active set, in scaled hinge
        coordinates (``dq = scale * dz``). With ``anchor``, the relax pass: it also pulls the
        hinges towards ``anchor`` by ``weight`` (m² per squared scaled radian) and runs until
        it stops improving, not until the targets are reached. Returns the hinges, their
        position cost (m²) and the iterations."""
        data = self.km.data
        affects = self._affects(pb.bodies, pb.jnt_ids)
        lo, hi, scale, n = pb.lo, pb.hi, pb.scale, len(q)

        def total_of(q: np.ndarray, cost: float) -> float:  # what the descent lowers
            if anchor is None:
                return cost
            return cost + weight * float(np.sum(((anchor - q) / scale) ** 2))

        err, cost = self._evaluate(pb, q)
        total = total_of(q, cost)
        lam = 1e-2
        it = 0
        distances = deque([np.sqrt(cost)], maxlen=STALL_WINDOW + 1)  # the stall rule's window
        for it in range(1, max_iterations + 1):  # noqa: B007 - the count is returned
            if anchor is None:
                if np.sqrt(np.max(np.sum(err ** 2, axis=1))) < POSITION_TOLERANCE:
                    break
                if self.range_scaled and len(distances) == distances.maxlen:
                    pace = (distances[0] - distances[-1]) / STALL_WINDOW
                    if distances[-1] - POSITION_TOLERANCE > pace * (max_iterations - it + 1):
                        break
            points = pb.points(data)
            axes = data.xaxis[pb.jnt_ids]
            anchors = data.xanchor[pb.jnt_ids]
            jac = _cross(axes[None, :, :], points[:, None, :] - anchors[None, :, :])
            jac *= affects[:, :, None]  # a hinge moves only the targets below it
            jac = jac.transpose(0, 2, 1).reshape(-1, n) * scale[None, :]
            e = err.reshape(-1)
            accepted = False
            while lam < 1e4:
                free = np.ones(n, dtype=bool)
                dq = np.zeros(n)
                for _ in range(4):  # freeze hinges that would push past their limit
                    jf = jac[:, free]
                    dq = np.zeros(n)
                    if anchor is None:
                        dq[free] = jf.T @ np.linalg.solve(jf @ jf.T + lam * np.eye(len(e)), e)
                    else:
                        normal = jf.T @ jf + (lam + weight) * np.eye(int(free.sum()))
                        pull = ((anchor - q) / scale)[free]  # in scaled coordinates
                        dq[free] = np.linalg.solve(normal, jf.T @ e + weight * pull)
                    dq *= scale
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
                err_new, cost_new = self._evaluate(pb, q_new)
                total_new = total_of(q_new, cost_new)
                if total_new < total:
                    q, err, accepted = q_new, err_new, True
                    improvement = total - total_new
                    cost, total = cost_new, total_new
                    lam = max(lam / 3.0, pb.min_damping)
                    break
                lam *= 4.0
            if not accepted or improvement < 1e-7 * total:
                break
            distances.append(np.sqrt(cost))
        self._evaluate(pb, q)
        return q, cost, it

    @staticmethod
    def _objective(pb: _Problem, q: np.ndarray, cost: float, q0: np.ndarray,
                   small: np.ndarray) -> float:
        """Position cost (m²) plus :data:`RELAX_WEIGHT` times the small-range hinges' scaled
        distance from ``q0``."""
        return cost + RELAX_WEIGHT * float(np.sum(((q - q0) / pb.scale)[small] ** 2))

    def _relax(self, pb: _Problem, q: np.ndarray, cost: float, q0: np.ndarray,
               small: np.ndarray, restarted: bool,
               max_iterations: int) -> tuple[np.ndarray, float, int]:
        """The relax pass (module docstring), from the descents' answer ``q`` (position cost
        ``cost``, m²).

        The large-range hinges alone first, the small-range ones put back (to 0 when the
        target is out of reach, else to ``q0``), by a trade against change, not by the bare
        least squares: a large-range hinge that moves the target only through a small one's
        few degrees (a forearm's roll through the elbow's varus) would run to its limit for a
        millimetre. The trade is anchored at ``q0`` after a restart (its start was random),
        else where the descent left the hinges. Out of reach, that is the answer. A reachable
        target reached again this way is the answer too; else the trade over every hinge, and
        the large-range hinges reach again with the small-range ones where it left them, kept
        when that lowers :meth:`_objective`.
        """
        big = ~small
        sub = dataclasses.replace(pb, rows=pb.rows[big], cols=pb.cols[big], lo=pb.lo[big],
                                  hi=pb.hi[big], jnt_ids=pb.jnt_ids[big], scale=pb.scale[big])
        far = np.sqrt(cost) > REACHED_M
        out = q.copy()
        out[small] = (np.clip(0.0, pb.lo, pb.hi) if far else q0)[small]
        _, cost_b = self._evaluate(pb, out)
        # Out of reach the squared distance sets the trade's scale (FAR_RELAX_SHARE).
        weight = cost_b * FAR_RELAX_SHARE if far else RELAX_WEIGHT
        anchor = q0[big] if restarted else out[big].copy()
        out[big], cost_b, it = self._descend(sub, out[big], max_iterations, anchor=anchor,
                                             weight=weight)
        if not far:  # reach again, anchored where it starts: the least further change
            polished, cost_p, it2 = self._descend(sub, out[big], max_iterations,
                                                   anchor=out[big].copy())
            it += it2
            if np.sqrt(cost_p) > POSITION_TOLERANCE:
                q, cost, it3 = self._trade_all(pb, sub, q, cost, q0, small, max_iterations)
                return q, cost, it + it3
            out[big], cost_b = polished, cost_p
        self._evaluate(pb, out)
        return out, cost_b, it

    def _trade_all(self, pb: _Problem, sub: _Problem, q: np.ndarray, cost: float,
                   q0: np.ndarray, small: np.ndarray,
                   max_iterations: int) -> tuple[np.ndarray, float, int]:
        """A reachable target the large-range hinges do not reach alone: the trade over every
        hinge, then the large-range ones reach again; kept when :meth:`_objective` is lower
        than ``q``'s."""
        big = ~small
        relaxed, _, it2 = self._descend(pb, q, RELAX_ITERATIONS, anchor=q0)
        pb.work.angles[pb.rows, pb.cols] = relaxed
        out = relaxed.copy()
        out[big], cost2, it3 = self._descend(sub, relaxed[big], max_iterations,
                                             anchor=relaxed[big].copy())
        if self._objective(pb, out, cost2, q0, small) <= self._objective(pb, q, cost, q0, small):
            q, cost = out, cost2
        self._evaluate(pb, q)
        return q, cost, it2 + it3

    def solve(self, pose: Pose, targets: list[Target], hinges: list[tuple[int, int]],
              max_iterations: int = 100) -> IKResult:
        """Move only ``hinges`` of ``pose`` (a copy) so the targets' joints reach their targets.

        When the first descent stops short or ends against joint limits (a straight knee or
        elbow is a singular start, where the nearest solution is often a hyper-extended one),
        it is retried once with those one-sided hinges bent 40 degrees into their range; the
        result that reaches the target with fewer hinges at a limit is kept. Then the relax
        pass where it applies (module docstring).
        """
        work = pose.copy()
        rows = np.array([h[0] for h in hinges], dtype=int)
        cols = np.array([h[1] for h in hinges], dtype=int)
        lo, hi = HINGE_LO[rows, cols], HINGE_HI[rows, cols]
        span = hi - lo
        scale = range_shares(hinges) if self.range_scaled else np.ones(len(span))
        pb = _Problem(work, rows, cols, lo, hi, self._jnt[rows, cols], scale,
                      [self._body[SKELETON.index[t.joint]] for t in targets],
                      np.stack([np.asarray(t.position, dtype=float) for t in targets]),
                      None if all(t.offset is None for t in targets) else
                      np.stack([np.zeros(3) if t.offset is None
                                else np.asarray(t.offset, dtype=float) for t in targets]),
                      RELAX_WEIGHT if self.range_scaled else 1e-6)
        q0 = np.clip(work.angles[rows, cols], lo, hi)
        q, cost, it = self._descend(pb, q0, max_iterations)
        restarted = False  # the answer came from a retry or a restart
        one_sided = (span > np.radians(90)) & ((lo > -np.radians(10)) | (hi < np.radians(10)))
        n_limits = self._count_limits(q, lo, hi, q0)
        stuck = self._count_limits(q, lo, hi, q0, one_sided) > 0
        if one_sided.any() and (np.sqrt(cost) > POSITION_TOLERANCE or stuck):
            bend = np.where(lo > -np.radians(10), lo + np.radians(40), hi - np.radians(40))
            seed = q0.copy()
            far = np.abs(q0 - bend) > np.radians(20)
            seed[one_sided & far] = bend[one_sided & far]
            q2, cost2, it2 = self._descend(pb, seed, max_iterations)
            it += it2
            ok1, ok2 = np.sqrt(cost) <= POSITION_TOLERANCE, np.sqrt(cost2) <= POSITION_TOLERANCE
            better = (ok2 and not ok1) or (ok1 == ok2 and (
                (ok1 and self._count_limits(q2, lo, hi, q0) < n_limits) or
                (not ok1 and cost2 < cost - 1e-12)))
            if better:
                q, cost, restarted = q2, cost2, True
        if np.sqrt(cost) > POSITION_TOLERANCE and len(q) <= RESTART_MAX_HINGES:
            # Joint limits can trap a descent in a local minimum: a few deterministic restarts
            # from spread-out starts inside the ranges; keep the best.
            rng = np.random.default_rng(RESTART_SEED)
            for _ in range(RESTARTS):
                seed = rng.uniform(lo + 0.2 * span, hi - 0.2 * span)
                q2, cost2, it2 = self._descend(pb, seed, RESTART_ITERATIONS)
                it += it2
                if cost2 < cost - 1e-12:
                    q, cost, restarted = q2, cost2, True
                if np.sqrt(cost) <= POSITION_TOLERANCE:
                    break
        small = small_range(hinges)
        # Out of reach, the closest point is traded against the change from the start (q0), as
        # after a restart: the descents' path says nothing about which closest pose to keep.
        from_start = restarted or np.sqrt(cost) > REACHED_M
        if self.range_scaled and (from_start or np.any(small & (np.abs(q - q0) > RELAX_MIN))):
            q, cost, it3 = self._relax(pb, q, cost, q0, small, from_start, max_iterations)
            it += it3
        work.angles[rows, cols] = q
        err, _ = self._evaluate(pb, q)
        residuals = {t.joint: float(np.linalg.norm(e)) for t, e in zip(targets, err, strict=True)}
        moved = np.abs(q - pose.angles[rows, cols]) > 1e-9
        at_limit = ((q <= lo + 1e-9) | (q >= hi - 1e-9)) & moved
        limited = [f"{SKELETON.joints[r + 1].name}.{SKELETON.joints[r + 1].hinge_order[c]}"
                   for r, c, flag in zip(rows, cols, at_limit, strict=True) if flag]
        return IKResult(work, residuals, it, limited)
