"""Contact clean-up of a keyframe clip: planted feet and hands stay put, nothing goes underground.

Between keyframes an interpolated foot drifts (skating) and dips (penetration).
:func:`clean_contacts`
repairs a clip in four passes, all in the MuJoCo world frame (Z up, metres):

1. **Detect** the contacts of each end effector (:data:`EFFECTORS`: the feet and the hands).
   Its clearance is the lowest point of its geometry above the surface under it (a capsule's
   also along its axis: a thigh sloping over a seat's edge). A keyframe
   holds the effector *down* when that clearance is below :data:`PLANT_CLEARANCE_M`; two
   consecutive keyframes that hold it down at (nearly) the same place, less than
   :data:`PLANT_SLIDE_M` apart, plant it for the whole interval between them. Frames where it
   is low and slower than :data:`PLANT_SPEED_M_S` are planted too (clips without keyframes).
   Frames where the whole body is more than :data:`AIRBORNE_CLEARANCE_M` above the surface
   (a flight phase) are never planted: a jump stays a jump; nor is a foot whose toes point
   up more than :data:`TOES_UP_MAX_DEG` (a lying body's heel). These thresholds
   are a keyframe clip's; :class:`ContactRules` holds them, and :data:`MOCAP_RULES` are those
   of a retargeted capture, whose standing feet may float: down within 10 cm and still (3-D
   speed), in flight only above that, its feet kept on their own path and not flattened
   when on their toes.
2. **Lift the body** where a part that is no end effector (a knee, the pelvis) is under the
   surface: the root rises by a smooth bump that covers the deficit (no pop). Then **seat
   it** (keyframe clips): where the pelvis and thighs rest on a surface the root goes straight
   from one seated keyframe's place to the next (:func:`_seat`).
3. **Plant** by IK on the limb (:class:`~freemotion.body.ik.PositionIK` on the hip and knee, or
   the shoulder and elbow): a planted effector is held at one world point for the whole
   contact (where a keyframe put it), a planted foot flat (level, its own heading) with its sole
   on the surface; over :data:`EASE_S` before and after a contact the position target blends
   from the interpolated pose to the planted one and back (smoothstep), except in flight
   frames. The sole turns flat over the first :data:`EASE_S` of the contact and back over its
   last (heel strike to foot flat, heel rise to toe-off; not at the clip's first and last
   frames, where a contact neither starts nor ends), turning about the end of the sole that
   stays down (the heel while the toes are up, the toes while the heel is up), so it never
   slaps down in the air nor digs in. The horizontal position blends over the longer
   :data:`HORIZONTAL_EASE_S` (next to a flight phase over :data:`EASE_S` too): a foot lifts
   before it swings away. From the last keyframe that swings an effector away from its next
   contact's spot, it follows a swing path (:func:`_swing_paths`) to the spot and comes down
   onto it from above; no blend reaches over a keyframe that puts the effector away from its
   spot, so such keyframes stay where they are. Between two keyframes
   that put an effector at the same place (down at one of them) its frames that are not
   planted keep that horizontal position, their height and orientation interpolated (a heel
   rising before toe-off does not slide). Where a planted limb cannot reach down to its
   target, the root sinks by a smooth profile of the shortfall and the limbs are solved again.
4. **Clear the ground**: a foot or hand whose geometry dips under the surface outside a contact
   is raised by IK on its limb; what IK cannot clear is covered by a last root lift.

Surfaces come in as data: ``surface`` maps (N, 3) world points to the (N,) heights of the
highest solid surface at or under each (the pipeline passes the scene's
:meth:`~freemotion.physics.scene.Scene.surface_under`; flat ground z = 0 by default), so this
module needs no physics. A point under a table's top is not on it. Each geom is tested at its
centre's x, y, which can be over an object its lowest point is beside, so a part more than
:data:`SURFACE_DEPTH_M` below the surface under it is left alone.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import mujoco
import numpy as np
from scipy.spatial.transform import Rotation

from freemotion.body.ik import PositionIK, Target, hinges_of
from freemotion.body.kinematics import KinematicModel, colliding_geoms, geom_lowest_z
from freemotion.body.pose import HINGE_HI, HINGE_LO, Pose
from freemotion.body.skeleton import SKELETON
from freemotion.motion.clip import Clip, shared_kinematics
from freemotion.motion.splines import hermite_curve

#: (N, 3) world points (m) → (N,) height (m) of the highest solid surface at or under each,
#: MuJoCo frame (:meth:`~freemotion.physics.scene.Scene.surface_under`): a table's top counts
#: for a hand on it or in it, not for a hand under it.
Surface = Callable[[np.ndarray], np.ndarray]

#: An effector is down at a keyframe when its geometry is this close to the surface (m).
PLANT_CLEARANCE_M = 0.03
#: Two keyframes hold one contact when the effector moved less than this between them (m).
PLANT_SLIDE_M = 0.06
#: Between keyframes (or without them) a low effector slower than this is planted (m/s).
PLANT_SPEED_M_S = 0.3
#: A frame whose whole body is this far above the surface is in flight (m).
AIRBORNE_CLEARANCE_M = 0.03
#: Blend time into and out of a contact (s).
EASE_S = 0.15
#: Blend time of the horizontal position into and out of a contact (s): longer than the
#: height's, so a foot is over its spot before it comes down and lifts before it swings away
#: (blending both together slid a low foot the last few centimetres along the ground).
HORIZONTAL_EASE_S = 2 * EASE_S
#: Planted runs shorter than this many frames are dropped; gaps this short are closed.
MIN_RUN_FRAMES = 2
#: A point deeper than this under the surface below it is taken to be beside or under a
#: taller object (a table top, a backrest), not in it: it is neither planted on that surface
#: nor lifted out of it (m).
SURFACE_DEPTH_M = 0.12
#: A foot whose toes point up more than this above the level (degrees, heel to toe tip) is
#: never planted: the body lies or reclines on its heel, and flattening the foot would turn it
#: into the surface and lift the body. The builtin catalogue's planted feet point their toes
#: up 25° at most (a heel strike); its lying body's 88°. (A foot pointing its toes down as it
#: steps down onto a lower stone is planted, and flattened, as before.)
TOES_UP_MAX_DEG = 45.0
#: Points along a capsule's axis (its ends excluded: its lowest point covers them) under
#: which its clearance is tested too (:meth:`_Geometry.clearance`).
CAPSULE_SAMPLES = 15
AXIS_SHARES = np.linspace(-1.0, 1.0, CAPSULE_SAMPLES + 2)[1:-1]
#: Deficits (under the surface, or a planted limb short of its target) smaller than this are
#: left alone: IK tolerance, not a defect (m).
CLEAR_TOL_M = 0.001
#: Root lifts are spread over this time on each side of a deficit (s).
LIFT_SPREAD_S = 0.15
#: The bodies a seated (or lying) body rests on: the pelvis and the thighs.
SEAT_BODIES = ("pelvis", "left_hip", "right_hip")
#: A swinging effector comes down onto its next contact no lower than its height above the
#: spot at its last keyframe times (share of that keyframe's horizontal distance from the
#: spot still to go) ** this. Its path comes to rest at the spot, the distance left falling as
#: the square of the time left, so 0.5 brings the heel down at a steady vertical speed (a heel
#: strike); 1 (a straight line) floated it down the last centimetres with the toes low and
#: still moving, and a height kept until 27 degrees from the spot (a slope) dropped it late.
DESCENT_POWER = 0.5


def descent(share: float) -> float:
    """Height share (of the last keyframe's above the spot) below which a swinging effector
    does not come while ``share`` of its horizontal distance to the spot is left."""
    return float(np.clip(share, 0.0, 1.0)) ** DESCENT_POWER


@dataclass(frozen=True)
class ContactRules:
    """How :func:`detect_contacts` tells a planted effector and a flight phase (m, m/s).

    The defaults are a keyframe clip's: its feet are on the ground where a keyframe put them.
    :data:`MOCAP_RULES` are a retargeted capture's, whose feet may stand centimetres above or
    below the ground (the source's foot is not ours)."""

    plant_clearance_m: float = PLANT_CLEARANCE_M  # down when the geometry is this close
    plant_speed_m_s: float = PLANT_SPEED_M_S  # planted when also slower than this …
    vertical_speed: bool = False  # … counting the vertical speed too (a take-off rises)
    airborne_clearance_m: float = AIRBORNE_CLEARANCE_M  # flight when the whole body is higher
    #: hold a planted effector at one place (a keyframe clip's feet drift between keyframes);
    #: False keeps its own horizontal path and fixes only its height and sole (a capture's feet
    #: are where the subject put them)
    hold_place: bool = True
    #: a foot whose sole is tilted more than this from level (degrees) is not planted flat (a
    #: captured foot on its toes or its edge stays as it was)
    flat_max_tilt_deg: float = 180.0
    #: a foot whose toes point up more than this (degrees) is not planted (a lying body's heel)
    toes_up_max_deg: float = TOES_UP_MAX_DEG


#: Rules for retargeted motion capture: a foot standing still (3-D speed: a take-off rises
#: slowly sideways) up to 10 cm above the ground is planted, as a subject's foot standing 5 cm
#: higher than ours over a whole clip was measured; a low flight's feet are too fast to plant.
MOCAP_RULES = ContactRules(plant_clearance_m=0.10, vertical_speed=True,
                           airborne_clearance_m=0.10, hold_place=False, flat_max_tilt_deg=45.0)


@dataclass(frozen=True)
class Effector:
    """An end point that can hold a contact: ``joint`` (whose origin is held), the joints whose
    hinges the IK moves, the bodies whose geometry touches, and whether it is held flat."""

    joint: str
    chain: tuple[str, ...]
    bodies: tuple[str, ...]
    flat: bool


EFFECTORS: tuple[Effector, ...] = (
    Effector("left_ankle", ("left_hip", "left_knee"), ("left_ankle", "left_toes"), True),
    Effector("right_ankle", ("right_hip", "right_knee"), ("right_ankle", "right_toes"), True),
    Effector("left_wrist", ("left_shoulder", "left_elbow"), ("left_wrist", "left_fingers"), False),
    Effector("right_wrist", ("right_shoulder", "right_elbow"), ("right_wrist", "right_fingers"),
             False),
)
#: The feet alone (what a capture's clean-up plants: its hands rarely touch the ground).
FOOT_EFFECTORS: tuple[Effector, ...] = tuple(e for e in EFFECTORS if e.flat)


@dataclass(frozen=True)
class ContactSpan:
    """Frames ``start`` … ``end`` (inclusive) in which ``effector`` is planted at ``point``
    (MuJoCo world, m; a seated pelvis's: its horizontal place and the surface's height)."""

    effector: str
    start: int
    end: int
    point: tuple[float, float, float]


@dataclass
class ContactReport:
    """What :func:`clean_contacts` did: the contacts, the frames the root was lifted in (parts
    under the surface) and lowered in (a planted limb too short to reach), the largest
    distance of a contact's holding point from where it is planted (:func:`plant_errors`, m)
    and the ground penetration left (m, positive = under the surface)."""

    spans: list[ContactSpan] = field(default_factory=list)
    #: the pelvis resting on a surface (:data:`SEAT_BODIES`, effector ``"pelvis"``)
    seated: list[ContactSpan] = field(default_factory=list)
    lifted_frames: int = 0
    lowered_frames: int = 0
    max_plant_error_m: float = 0.0
    residual_penetration_m: float = 0.0

    def to_dict(self) -> dict:
        return {"spans": [[s.effector, s.start, s.end] for s in self.spans],
                "seated": [[s.start, s.end] for s in self.seated],
                "lifted_frames": self.lifted_frames, "lowered_frames": self.lowered_frames,
                "max_plant_error_mm": round(1000.0 * self.max_plant_error_m, 3),
                "residual_penetration_mm": round(1000.0 * self.residual_penetration_m, 3)}


def _flat_ground(points: np.ndarray) -> np.ndarray:
    return np.zeros(len(points))


class _Geometry:
    """Per-geom lowest points of the humanoid, grouped by effector."""

    def __init__(self, km: KinematicModel):
        m = km.model
        self.geoms = colliding_geoms(m)
        body_of = {int(km.layout.body_ids[SKELETON.index[n]]): n for n in SKELETON.names}
        names = [body_of.get(int(m.geom_bodyid[g]), "") for g in self.geoms]
        self.of_effector = {e.joint: np.array([n in e.bodies for n in names]) for e in EFFECTORS}
        self.seat = np.array([n in SEAT_BODIES for n in names])
        capsule = int(mujoco.mjtGeom.mjGEOM_CAPSULE)
        self.capsules = np.flatnonzero(m.geom_type[self.geoms] == capsule)
        size = m.geom_size[self.geoms[self.capsules]]
        self.capsule_radius, self.capsule_half = size[:, 0], size[:, 1]
        self.km = km

    def lowest(self, pose: Pose) -> tuple[np.ndarray, np.ndarray]:
        """(G,) lowest z and (G, 2) x, y of each geom for ``pose``."""
        km = self.km
        km.set_pose(pose)
        z = geom_lowest_z(km.model, km.data, self.geoms)
        return z, km.data.geom_xpos[self.geoms, :2].copy()

    def clearance(self, pose: Pose, surface: Surface) -> np.ndarray:
        """(G,) height of each geom's lowest point above the surface under it (m); +inf where
        it is more than :data:`SURFACE_DEPTH_M` below (beside or under a taller object).

        A capsule is also tested above :data:`CAPSULE_SAMPLES` points of its axis, by the
        lower edge of its side there (``r / cos(slope)`` under the axis): its lowest point can
        lie beside an object that its middle cuts (a thigh sloping down over a bed's edge, the
        knee beyond the edge)."""
        z, xy = self.lowest(pose)
        c = z - surface(np.column_stack([xy, z]))
        c = np.where(c < -SURFACE_DEPTH_M, np.inf, c)
        if self.capsules.size:
            d = self.km.data
            g = self.geoms[self.capsules]
            axis = d.geom_xmat[g].reshape(-1, 3, 3)[:, :, 2]  # (C, 3) world
            pts = (d.geom_xpos[g][:, None, :] + (self.capsule_half[:, None, None]
                                                 * AXIS_SHARES[None, :, None]) * axis[:, None, :])
            level = np.maximum(np.hypot(axis[:, 0], axis[:, 1]), 1e-6)
            edge = np.maximum(pts[..., 2] - (self.capsule_radius / level)[:, None],
                              z[self.capsules][:, None])  # (C, S), never under the lowest point
            cs = edge - surface(np.concatenate([pts[..., :2], edge[..., None]], axis=-1)
                                .reshape(-1, 3)).reshape(edge.shape)
            cs = np.where(cs < -SURFACE_DEPTH_M, np.inf, cs).min(axis=1)
            c[self.capsules] = np.minimum(c[self.capsules], cs)
        return c


def airborne_keyframes(poses: Sequence[Pose], surface: Surface | None = None,
                       clearance_m: float = AIRBORNE_CLEARANCE_M) -> np.ndarray:
    """(K,) True where a keyframe's whole body is more than ``clearance_m`` above the surface
    (flat ground by default): a flight phase."""
    geo = _Geometry(shared_kinematics())
    surf = surface or _flat_ground
    return np.array([float(geo.clearance(p, surf).min()) > clearance_m for p in poses])


def _keyframe_frames(clip: Clip) -> list[int]:
    """The clip's keyframe frames (``meta["keyframe_frames"]``) that lie in it, in order."""
    n = clip.num_frames
    return sorted(int(k) for k in clip.meta.get("keyframe_frames", []) if 0 <= int(k) < n)


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """Inclusive (start, end) of each run of True."""
    edges = np.diff(np.concatenate([[0], mask.astype(int), [0]]))
    return list(zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1, strict=True))


def _tidy(mask: np.ndarray, blocked: np.ndarray) -> np.ndarray:
    """Close gaps of fewer than MIN_RUN_FRAMES frames (not across blocked frames), then drop
    runs shorter than MIN_RUN_FRAMES."""
    out = mask.copy()
    runs = _runs(out)
    for (_, e0), (s1, _) in zip(runs[:-1], runs[1:], strict=True):
        if s1 - e0 - 1 < MIN_RUN_FRAMES and not blocked[e0 + 1:s1].any():
            out[e0 + 1:s1] = True
    for s, e in _runs(out):
        if e - s + 1 < MIN_RUN_FRAMES:
            out[s:e + 1] = False
    return out


def _smoothstep(x: np.ndarray) -> np.ndarray:
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def _ramp(f: int, start: int, end: int, before: int, after: int) -> float:
    """Weight of frame ``f`` for a contact over frames ``start`` … ``end``: 1 within it, a
    smoothstep from 0 over ``before`` frames before it and back to 0 over ``after`` after."""
    if f < start:
        x = (f - (start - before - 1)) / (before + 1)
    elif f > end:
        x = ((end + after + 1) - f) / (after + 1)
    else:
        return 1.0
    return float(_smoothstep(np.array(x)))


def _lift_profile(deficit: np.ndarray, fps: float) -> np.ndarray:
    """(T,) smooth root lift ≥ ``deficit`` (T,): each frame's deficit spread as a smooth bump of
    half-width LIFT_SPREAD_S, the envelope of the bumps."""
    n = len(deficit)
    if not np.any(deficit > 0):
        return np.zeros(n)
    half = max(1, int(round(LIFT_SPREAD_S * fps)))
    t = np.arange(n)
    out = np.zeros(n)
    for i in np.flatnonzero(deficit > 0):
        bump = deficit[i] * _smoothstep(1.0 - np.abs(t - i) / (half + 1))
        out = np.maximum(out, bump)
    return out


def _flat_rotation(world: np.ndarray) -> np.ndarray:
    """The level rotation with the heading of ``world`` (3, 3): a yaw about world Z."""
    yaw = np.arctan2(world[1, 0], world[0, 0])
    return Rotation.from_euler("z", yaw).as_matrix()


class _Solver:
    def __init__(self, km: KinematicModel):
        self.km = km
        self.ik = PositionIK(km)

    def set_world_rotation(self, pose: Pose, joint: str, world: np.ndarray) -> None:
        rots = self.km.body_rotations(pose)
        parent = SKELETON.index[SKELETON.joint(joint).parent]  # type: ignore[index]
        row = SKELETON.index[joint] - 1
        order = SKELETON.joint(joint).hinge_order
        local = Rotation.from_matrix(rots[parent].T @ world)
        pose.angles[row] = np.clip(local.as_euler(order.upper()), HINGE_LO[row], HINGE_HI[row])

    def reach(self, pose: Pose, eff: Effector, point: np.ndarray,
              rotation: np.ndarray | None) -> Pose:
        """``pose`` with ``eff``'s chain moved so its joint reaches ``point`` (and its body
        turned to ``rotation``, world, when given)."""
        out = self.ik.solve(pose, [Target(eff.joint, point)], hinges_of(eff.chain)).pose
        if rotation is not None:
            self.set_world_rotation(out, eff.joint, rotation)
        return out


def detect_contacts(clip: Clip, surface: Surface | None = None,
                    effectors: Sequence[Effector] = EFFECTORS,
                    rules: ContactRules = ContactRules()) -> dict[str, np.ndarray]:
    """(T,) planted mask of each effector (module docstring, pass 1; thresholds from
    ``rules``)."""
    surf = surface or _flat_ground
    geo = _Geometry(shared_kinematics())
    n = clip.num_frames
    clear = np.stack([geo.clearance(clip.pose(i), surf) for i in range(n)])  # (T, G)
    airborne = clear.min(axis=1) > rules.airborne_clearance_m
    joints = clip.joint_positions()
    keys = _keyframe_frames(clip)
    out: dict[str, np.ndarray] = {}
    for eff in effectors:
        c = clear[:, geo.of_effector[eff.joint]].min(axis=1)
        at = joints[:, SKELETON.index[eff.joint], :3 if rules.vertical_speed else 2]
        xy = at[:, :2]
        low = c < rules.plant_clearance_m
        speed = np.zeros(n)
        if n > 1:
            step = np.linalg.norm(np.diff(at, axis=0), axis=1) * clip.fps
            speed[1:] = step
            speed[:-1] = np.maximum(speed[:-1], step)
        planted = low & (speed < rules.plant_speed_m_s)
        for a, b in zip(keys[:-1], keys[1:], strict=True):
            if low[a] and low[b] and np.linalg.norm(xy[b] - xy[a]) < PLANT_SLIDE_M:
                planted[a:b + 1] = True
        if eff.flat:
            rots = _world_rotations([clip.pose(f) for f in range(n)], eff.joint)
            if rules.flat_max_tilt_deg < 180.0:
                planted &= _sole_tilt_deg(rots, eff) <= rules.flat_max_tilt_deg
            planted &= _toes_up_deg(rots, eff) <= rules.toes_up_max_deg
        planted &= ~airborne
        out[eff.joint] = _tidy(planted, airborne)
    return out


def clean_contacts(clip: Clip, surface: Surface | None = None,
                   effectors: Sequence[Effector] = EFFECTORS,
                   rules: ContactRules = ContactRules()) -> tuple[Clip, ContactReport]:
    """The clip with its contacts cleaned up (module docstring) and what was done; ``rules``
    say how contacts are told (:data:`MOCAP_RULES` for motion capture). The input is not
    changed; the result's ``meta["contacts"]`` holds :meth:`ContactReport.to_dict`."""
    surf = surface or _flat_ground
    km = shared_kinematics()
    geo = _Geometry(km)
    solver = _Solver(km)
    n, fps = clip.num_frames, clip.fps
    poses = [clip.pose(i) for i in range(n)]
    report = ContactReport()
    planted = detect_contacts(clip, surf, effectors, rules)
    clear0 = np.stack([geo.clearance(p, surf) for p in poses])
    airborne = clear0.min(axis=1) > rules.airborne_clearance_m

    # pass 2: parts that are no end effector under the surface lift the root
    limb = np.zeros(len(geo.geoms), dtype=bool)
    for eff in effectors:
        limb |= geo.of_effector[eff.joint]
    deficit = np.maximum(0.0, -clear0[:, ~limb].min(axis=1)) if (~limb).any() else np.zeros(n)
    lift = _lift_profile(deficit, fps)
    for i in np.flatnonzero(lift > 0):
        poses[i].root_pos[2] += lift[i]
    lifted = lift > 0
    keys = _keyframe_frames(clip)
    if rules.hold_place:  # a keyframe clip's pelvis rests where its keyframes seat it
        _seat(poses, keys, clip.fps, geo, surf, airborne, report)

    # pass 3: plant
    rest = _rest_sole_offsets(km, geo, effectors)
    pivots = _sole_pivots(km, effectors)
    holds = {eff.joint: _held_frames(clip, clear0[:, geo.of_effector[eff.joint]].min(axis=1),
                                     planted[eff.joint], airborne, eff) for eff in effectors}
    joints = np.stack([km.joint_positions(p) for p in poses])  # (T, 24, 3) before planting
    plans = {eff.joint: _plan(eff, poses, joints[:, SKELETON.index[eff.joint]],
                              planted[eff.joint],
                              clear0[:, geo.of_effector[eff.joint]].min(axis=1), airborne, keys,
                              surf, rest[eff.joint], holds[eff.joint], rules, fps, report)
             for eff in effectors}

    def plant(base: list[Pose]) -> tuple[list[Pose], np.ndarray]:
        """The poses with every plan reached by IK, and per frame how far (m) the planted
        effectors stayed above their targets (a limb too short to reach down)."""
        out = [q.copy() for q in base]
        short = np.zeros(n)
        for eff in effectors:
            plan = plans[eff.joint]
            w, w_rot, goal, rot_goal, w_h, goal_h = (plan.w, plan.w_rot, plan.goal,
                                                     plan.rot_goal, plan.w_h, plan.goal_h)
            ji = SKELETON.index[eff.joint]
            held_at = holds[eff.joint]
            sw = plan.swings
            swing = ~np.isnan(sw.path[:, 0])
            for f in np.flatnonzero((w > 0) | (held_at >= 0) | (w_h > 0) | swing):
                have = km.joint_positions(out[f])[ji]
                have_rot = km.body_rotations()[ji]
                rot_t: np.ndarray | None = None
                want = goal[f]
                if w[f] <= 0.0:  # held in place or easing sideways only: the interpolated
                    want, rot_t = goal_h[f], have_rot  # height and sole
                elif eff.flat:
                    pair = Rotation.from_matrix(np.stack([have_rot, rot_goal[f]]))
                    rot_t = (pair[0] * Rotation.from_rotvec(
                        w_rot[f] * (pair[0].inv() * pair[1]).as_rotvec())).as_matrix()
                    # the end of the sole that stays down (the heel while the toes are up,
                    # the toes while the heel is up) stays where the flat foot puts it
                    heel, toe = pivots[eff.joint]
                    up = (rot_t @ (toe - heel))[2] - (rot_goal[f] @ (toe - heel))[2]
                    pivot = heel if up >= 0.0 else toe
                    want = goal[f] + rot_goal[f] @ pivot - rot_t @ pivot
                target = w[f] * want + (1.0 - w[f]) * have
                if swing[f]:  # on the swing's path (the sole's pivot as it comes down),
                    target[:2] = sw.path[f] + w[f] * (want[:2] - goal[f][:2])  # from above
                    left = float(np.linalg.norm(target[:2] - sw.spot[f, :2])) / sw.reach[f]
                    target[2] = max(target[2], sw.spot[f, 2] + sw.rise[f] * descent(left))
                else:
                    target[:2] = w_h[f] * want[:2] + (1.0 - w_h[f]) * have[:2]
                if held_at[f] >= 0:
                    target[:2] = km.joint_positions(out[held_at[f]])[ji][:2]
                out[f] = solver.reach(out[f], eff, target, rot_t)
                if w[f] >= 1.0:
                    reached = km.joint_positions(out[f])[ji]
                    short[f] = max(short[f], float(reached[2] - target[2]))
        return out, short

    planted_poses, short = plant(poses)
    if short.max() > CLEAR_TOL_M:  # the pelvis sinks where a planted leg cannot reach down
        drop = _lift_profile(np.where(short > CLEAR_TOL_M, short, 0.0), fps)
        for i in np.flatnonzero(drop > 0):
            poses[i].root_pos[2] -= drop[i]
        planted_poses, short = plant(poses)
        report.lowered_frames = int((drop > 0).sum())
    poses = planted_poses
    weights = {k: v.w for k, v in plans.items()}

    # pass 4: effectors outside their contacts clear the surface by IK, then a last root lift
    for eff in effectors:
        sel = geo.of_effector[eff.joint]
        ji = SKELETON.index[eff.joint]
        for f in range(n):
            if weights[eff.joint][f] >= 1.0:
                continue
            dip = -float(geo.clearance(poses[f], surf)[sel].min())
            if dip <= 0.0:
                continue
            have = km.joint_positions(poses[f])[ji]
            keep = km.body_rotations()[ji]
            poses[f] = solver.reach(poses[f], eff, have + np.array([0.0, 0.0, dip + 1e-4]),
                                    keep)
    final = np.stack([geo.clearance(p, surf) for p in poses])
    rest_deficit = np.maximum(0.0, -final.min(axis=1))
    last = _lift_profile(np.where(rest_deficit > CLEAR_TOL_M, rest_deficit, 0.0), fps)
    for i in np.flatnonzero(last > 0):
        poses[i].root_pos[2] += last[i]
    lifted |= last > 0
    report.lifted_frames = int(lifted.sum())
    final = np.stack([geo.clearance(p, surf) for p in poses])
    report.residual_penetration_m = float(max(0.0, -final.min()))

    out = Clip(fps, np.stack([p.root_pos for p in poses]), np.stack([p.root_quat for p in poses]),
               np.stack([p.angles for p in poses]), dict(clip.meta))
    for span in report.spans if rules.hold_place else ():  # else the feet move as they did
        report.max_plant_error_m = max(report.max_plant_error_m,
                                       float(plant_errors(out, span).max()))
    out.meta["contacts"] = report.to_dict()
    return out, report



@dataclass(frozen=True)
class _Plan:
    """What pass 3 asks of one effector, per frame: the weight (T,) of its planted target
    ``goal`` (T, 3) (world, m) and of the flat sole's rotation ``rot_goal`` (T, 3, 3), the
    weight (T,) of the horizontal target ``goal_h`` (T, 3), and its swings."""

    w: np.ndarray
    w_rot: np.ndarray
    goal: np.ndarray
    rot_goal: np.ndarray
    w_h: np.ndarray
    goal_h: np.ndarray
    swings: _Swings


def _plan(eff: Effector, poses: list[Pose], raw: np.ndarray, planted: np.ndarray,
          clearance: np.ndarray, airborne: np.ndarray, keys: Sequence[int], surface: Surface,
          rest: float, held: np.ndarray, rules: ContactRules, fps: float,
          report: ContactReport) -> _Plan:
    """Pass 3's targets for ``eff`` (module docstring): its contacts (``planted``, (T,);
    ``clearance`` (T,), its lowest geometry above the surface, m; ``raw`` (T, 3), its joint's
    world position in ``poses``) become spans appended to ``report``, each held where a
    keyframe puts it (``rest``: the flat sole's ankle height over the surface, m), eased in
    and out, and the swings between them."""
    km = shared_kinematics()
    n = len(poses)
    ease = max(1, int(round(EASE_S * fps)))
    ease_h_long = max(ease, int(round(HORIZONTAL_EASE_S * fps)))
    ji = SKELETON.index[eff.joint]
    # a foot that keeps its own path keeps its own heading too
    own = None if rules.hold_place or not eff.flat else _world_rotations(poses, eff.joint)
    w = np.zeros(n)
    w_rot = np.zeros(n)
    goal = np.zeros((n, 3))
    rot_goal = np.tile(np.eye(3), (n, 1, 1))
    w_h = np.zeros(n)
    goal_h = np.zeros((n, 3))
    easing_in = np.zeros(n, dtype=bool)  # w_h is a blend towards the next contact
    keyset = set(keys)
    runs = _runs(planted)
    for r, (s, e) in enumerate(runs):
        frames = range(s, e + 1)
        at = next((f for f in frames if f in keyset), None)
        if at is None:
            at = min(frames, key=lambda f: float(clearance[f]))
        rot = _flat_rotation(km.body_rotations(poses[at])[ji]) if eff.flat else None
        point = raw[at].copy()
        if eff.flat:
            point[2] = float(surface(point[None])[0]) + rest
        report.spans.append(ContactSpan(eff.joint, int(s), int(e),
                                        (float(point[0]), float(point[1]), float(point[2]))))
        # A side next to a flight phase eases as fast as the height (no long ramp cut
        # off by the flight); between two contacts of one effector each side takes at
        # most half the gap (overlapping ramps toward two places would jump between them).
        gap_in = s - runs[r - 1][1] - 1 if r > 0 else n
        gap_out = runs[r + 1][0] - e - 1 if r + 1 < len(runs) else n
        ease_in = ease if airborne[max(0, s - ease_h_long):s].any() else max(
            ease, min(ease_h_long, gap_in // 2))
        ease_out = ease if airborne[e + 1:e + ease_h_long + 1].any() else max(
            ease, min(ease_h_long, gap_out // 2))
        # a keyframe that has the effector away from here is where the keyframe put it:
        # no blend towards this contact reaches over it, before or after
        away = [k for k in keys if s - gap_in - 1 < k < s or e < k < e + gap_out + 1
                if np.linalg.norm(raw[k, :2] - point[:2]) > PLANT_SLIDE_M]
        if any(k < s for k in away):
            ease_in = min(ease_in, s - max(k for k in away if k < s) - 1)
        if any(k > e for k in away):
            ease_out = min(ease_out, min(k for k in away if k > e) - e - 1)
        for f in range(max(0, s - ease_in), min(n - 1, e + ease_out) + 1):
            wh = 0.0 if airborne[f] and not (s <= f <= e) else _ramp(f, s, e, ease_in,
                                                                     ease_out)
            if wh > w_h[f] and rules.hold_place:
                w_h[f], goal_h[f] = wh, point
                easing_in[f] = f < s
        lo, hi = max(0, s - ease), min(n - 1, e + ease)
        for f in range(lo, hi + 1):
            wf = 0.0 if airborne[f] and not (s <= f <= e) else _ramp(f, s, e, ease, ease)
            # The sole turns flat only once planted (heel strike, then foot flat) and
            # turns back before the contact ends (heel rise): no foot slap in the air.
            # A contact that holds from the clip's first frame or to its last has no
            # strike or rise there: the sole stays flat.
            into = f - s + 1 if s > 0 else ease + 1
            out_of = e - f + 1 if e < n - 1 else ease + 1
            wr = float(_smoothstep(np.array(min(into, out_of) / (ease + 1)))) \
                if s <= f <= e else 0.0
            if wf > w[f]:
                w[f], w_rot[f] = wf, wr
                goal[f] = point
                if rot is not None:  # one heading, or the foot's own when it may pivot
                    rot_goal[f] = rot if own is None else _flat_rotation(own[f])
    swings = _Swings.none(n)
    if rules.hold_place:
        swings = _swing_paths(runs, report.spans[-len(runs):] if runs else [], held, keys, raw,
                              fps)
        w_h[easing_in & swings.between] = 0.0  # the path leads it to its spot: no blend there
    return _Plan(w, w_rot, goal, rot_goal, w_h, goal_h, swings)


def _seat(poses: list[Pose], keys: Sequence[int], fps: float, geo: _Geometry,
          surface: Surface, airborne: np.ndarray, report: ContactReport) -> None:
    """Rest the pelvis where the keyframes (frames ``keys``) seat it. In place.

    Two consecutive keyframes seat the body when the lowest of its :data:`SEAT_BODIES` is
    within :data:`PLANT_CLEARANCE_M` of the surface under it at both and its pelvis moved less
    than :data:`PLANT_SLIDE_M` between them (never in flight). Over each run of such
    intervals the root goes straight from one keyframe's place to the next, blended in and
    out over :data:`EASE_S` (smoothstep): the interpolation's curves slid a seated pelvis
    2-6 cm over the seat and bobbed it 1-6 cm between keyframes that put it at one place."""
    n = len(poses)
    clear = np.array([float(geo.clearance(p, surface)[geo.seat].min()) for p in poses])
    root = np.stack([p.root_pos for p in poses])
    seated = np.zeros(n, dtype=bool)
    for a, b in zip(keys[:-1], keys[1:], strict=True):
        if (clear[a] < PLANT_CLEARANCE_M and clear[b] < PLANT_CLEARANCE_M
                and np.linalg.norm(root[b, :2] - root[a, :2]) < PLANT_SLIDE_M
                and not airborne[a:b + 1].any()):
            seated[a:b + 1] = True
    ease = max(1, int(round(EASE_S * fps)))
    weight = np.zeros(n)
    for s, e in _runs(seated):
        inside = [k for k in keys if s <= k <= e]  # s and e are keyframes
        frames = np.arange(max(0, s - ease), min(n - 1, e + ease) + 1)
        place = np.stack([np.interp(frames, inside, root[inside, i]) for i in range(3)], axis=1)
        for f, want in zip(frames, place, strict=True):
            wf = 0.0 if airborne[f] else _ramp(int(f), s, e, ease, ease)
            if wf > weight[f]:
                weight[f] = wf
                poses[f].root_pos = (1.0 - wf) * root[f] + wf * want
        at = root[s]
        report.seated.append(ContactSpan("pelvis", int(s), int(e), (
            float(at[0]), float(at[1]), float(surface(at[None])[0]))))


@dataclass(frozen=True)
class _Swings:
    """Where one effector comes down onto its contacts (:func:`_swing_paths`), per frame:
    its horizontal path (T, 2) (world x, y, m; NaN where there is none), the spot it comes
    down onto (T, 3), its last keyframe's height above that spot (T,) and horizontal distance
    from it (T,) (m), and the frames between two contacts that have a path (T,)."""

    path: np.ndarray
    spot: np.ndarray
    rise: np.ndarray
    reach: np.ndarray
    between: np.ndarray

    @classmethod
    def none(cls, n: int) -> _Swings:
        return cls(np.full((n, 2), np.nan), np.full((n, 3), np.nan), np.zeros(n), np.ones(n),
                   np.zeros(n, dtype=bool))


def _swing_paths(runs: list[tuple[int, int]], spans: Sequence[ContactSpan], held: np.ndarray,
                 keys: Sequence[int], raw: np.ndarray, fps: float) -> _Swings:
    """How an effector comes down onto each of its contacts after the first.

    From the last keyframe before a contact that puts the effector more than
    :data:`PLANT_SLIDE_M` from the contact's spot to the contact's first frame, the effector
    follows a cubic Hermite curve from where that keyframe put it, at its interpolated
    velocity there (``raw``, (T, 3): its interpolated positions), to the spot, reached at
    rest: it passes that keyframe exactly and comes over the spot as it comes down. It comes
    down from above, no lower than :func:`descent` of the share of the keyframe's horizontal
    distance from the spot still to go, times the keyframe's height above the spot, so it
    does not glide in along the ground."""
    n = len(raw)
    out = _Swings.none(n)
    for r in range(len(runs) - 1):
        a, b = runs[r][1], runs[r + 1][0]
        while b - 1 > a and held[b - 1] >= 0:
            b -= 1
        spot = np.array(spans[r + 1].point)
        away = [k for k in keys
                if a < k < b and np.linalg.norm(raw[k, :2] - spot[:2]) > PLANT_SLIDE_M]
        if not away:
            continue
        out.between[a + 1:runs[r + 1][0]] = True
        last = away[-1]
        v = (raw[min(last + 1, n - 1), :2] - raw[max(last - 1, 0), :2]) * fps / 2.0
        frames = np.arange(last + 1, b)
        out.path[frames] = hermite_curve(np.array([last, b]) / fps,
                                         np.stack([raw[last, :2], spot[:2]]),
                                         np.stack([v, np.zeros(2)]), frames / fps)
        out.spot[frames] = spot
        out.rise[frames] = max(0.0, float(raw[last, 2] - spot[2]))
        out.reach[frames] = max(float(np.linalg.norm(raw[last, :2] - spot[:2])), 1e-9)
    return out


def _held_frames(clip: Clip, clearance: np.ndarray, planted: np.ndarray, airborne: np.ndarray,
                 eff: Effector) -> np.ndarray:
    """(T,) for each frame the frame whose horizontal position ``eff`` keeps, or -1.

    Between two consecutive keyframes that put the effector at (nearly) the same place
    (less than :data:`PLANT_SLIDE_M` apart, down at the first or the last), frames that are
    not planted keep it over the earlier keyframe's place: the keyframes say it stays there
    (a heel rising before toe-off, a foot put down where it lifted), and interpolated joint
    angles would swing it to and fro in between. Only its height and orientation follow the
    interpolation, so no contact is invented; intervals with flight frames are left alone."""
    n = clip.num_frames
    out = np.full(n, -1)
    keys = _keyframe_frames(clip)
    xy = clip.joint_positions()[:, SKELETON.index[eff.joint], :2]
    low = clearance < PLANT_CLEARANCE_M
    for a, b in zip(keys[:-1], keys[1:], strict=True):
        inner = slice(a + 1, b)
        if (b - a < 2 or not (low[a] or low[b]) or airborne[a:b + 1].any()
                or np.linalg.norm(xy[b] - xy[a]) >= PLANT_SLIDE_M):
            continue
        free = np.flatnonzero(~planted[inner]) + a + 1
        out[free] = a
    return out

def planted_points(clip: Clip, span: ContactSpan) -> np.ndarray:
    """(F, 3) the point of ``span.effector`` that holds the contact in each of its frames: for a
    foot the heel in the first half and the toe tip in the second (what it turns about), for a
    hand its joint (MuJoCo world, m)."""
    km = shared_kinematics()
    ji = SKELETON.index[span.effector]
    eff = next(e for e in EFFECTORS if e.joint == span.effector)
    out = []
    for f in range(span.start, span.end + 1):
        pos = km.joint_positions(clip.pose(f))[ji]
        if eff.flat:
            side = span.effector.split("_")[0]
            first = 2 * f < span.start + span.end
            pos = km.site_position(f"{side}_heel" if first else f"{side}_toes_tip")
        out.append(pos)
    return np.array(out)


def plant_errors(clip: Clip, span: ContactSpan) -> np.ndarray:
    """(F,) distance (m) of the contact's holding point (:func:`planted_points`) in each frame of
    ``span`` from where it is planted (its position in the middle frame, where a foot is flat and
    both its heel and toe tip are down)."""
    pts = planted_points(clip, span)
    mid = (span.end - span.start) // 2
    km = shared_kinematics()
    eff = next(e for e in EFFECTORS if e.joint == span.effector)
    f = span.start + mid
    if not eff.flat:
        return np.linalg.norm(pts - pts[mid], axis=1)
    km.set_pose(clip.pose(f))
    side = span.effector.split("_")[0]
    heel, toe = km.site_position(f"{side}_heel"), km.site_position(f"{side}_toes_tip")
    first = 2 * np.arange(span.start, span.end + 1) < span.start + span.end
    return np.linalg.norm(pts - np.where(first[:, None], heel, toe), axis=1)


def _world_rotations(poses: Sequence[Pose], joint: str) -> np.ndarray:
    """(T, 3, 3) world rotation of ``joint``'s body in each pose (MuJoCo frame)."""
    km = shared_kinematics()
    ji = SKELETON.index[joint]
    return np.stack([km.body_rotations(p)[ji] for p in poses])


def _sole_tilt_deg(rots: np.ndarray, eff: Effector) -> np.ndarray:
    """(T,) angle (degrees) between the sole of foot ``eff`` and the level, per frame, from the
    foot body's (T, 3, 3) world rotations (the standing pose's foot is level)."""
    level = _world_rotations([Pose.standing()], eff.joint)[0]
    up = rots @ level.T[:, 2]
    return np.degrees(np.arccos(np.clip(up[:, 2], -1.0, 1.0)))


def _toes_up_deg(rots: np.ndarray, eff: Effector) -> np.ndarray:
    """(T,) elevation (degrees) of foot ``eff``'s heel-to-toe-tip line above the level, per
    frame, from the foot body's (T, 3, 3) world rotations: positive with the toes up."""
    heel, toe = _sole_pivots(shared_kinematics(), [eff])[eff.joint]
    along = rots @ (toe - heel)
    return np.degrees(np.arcsin(np.clip(along[:, 2] / np.linalg.norm(along, axis=1), -1, 1)))


def _rest_sole_offsets(km: KinematicModel, geo: _Geometry,
                       effectors: Sequence[Effector]) -> dict[str, float]:
    """Height of each effector's joint above its lowest geometry in the standing pose (m): a
    flat foot's ankle is this high above the surface it stands on."""
    pose = Pose.standing()
    z, _ = geo.lowest(pose)
    pos = km.joint_positions(pose)
    return {e.joint: float(pos[SKELETON.index[e.joint], 2] - z[geo.of_effector[e.joint]].min())
            for e in effectors}


def _sole_pivots(km: KinematicModel, effectors: Sequence[Effector]
                 ) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Heel and toe-tip points (the centres of the sole's rounded ends, so turning about them
    keeps the sole's lowest point in place) of each flat effector in its body frame (from the
    standing pose)."""
    pose = Pose.standing()
    pos = km.joint_positions(pose)
    rots = km.body_rotations()
    out: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    for e in effectors:
        if not e.flat:
            continue
        side = e.joint.split("_")[0]
        ji = SKELETON.index[e.joint]
        heel = km.site_position(f"{side}_heel") - pos[ji]
        toe = km.site_position(f"{side}_toes_tip") - pos[ji]  # the end of the sole
        out[e.joint] = (rots[ji].T @ heel, rots[ji].T @ toe)
    return out
