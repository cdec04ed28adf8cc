"""Retargeting a BVH skeleton onto FreeMotion's 24-joint humanoid.

Name maps (:data:`NAME_MAPS`) say which source joint drives each of our joints, for the CMU
"cgspeed" conversion, its older subject-131 variant, Mixamo (with or without the ``mixamorig:``
namespace), LaFAN1 and FreeMotion's own BVH export. :func:`detect_map` picks the map whose
required joints are all present (most matched names wins).

Rotations are transferred as *rest-pose-corrected global rotations*. With ``G_s(t)`` the global
rotation of a mapped source joint (forward kinematics of the file, converted to the Y-up agent
frame by ``C``), our global rotation is

    G_ours(t) = C · G_s(t) · C⁻¹ · K_j,

where ``K_j`` is the constant rotation that takes our rest (T-pose) bone to the source's bone in
its zero pose (all channels zero). Then every bone of ours points where the source's bone
points, whatever the source's rest pose is (the cgspeed zero pose has the legs 20° apart; the
subject-131 zero pose has the arms hanging down; LaFAN's is not human-like at all).
``K_j`` is built down the tree: the pelvis and the upper chest align two directions (up the
spine and across the hips or shoulders); every other joint applies the smallest rotation that
turns its parent's ``K`` applied to our bone onto the source bone, so twist is inherited from the
parent. A source bone is measured to the joint that drives our bone's end (so zero-length
helper joints such as ``LHipJoint`` or ``Neck`` do not matter) or, for leaves, to the end site.
Joints the map leaves out (optional fingers, toes, collars) keep the identity local rotation.
Local rotations follow as ``L_j = G_parent⁻¹ G_j`` and become hinge angles on a continuous Euler
branch.

The root follows the source's root joint, scaled by ``scale`` metres per file unit. By default
the scale is our leg length over the source's (hip to knee to ankle, zero pose), so the motion
fits our body's proportions (for the CMU subjects this gives 0.052–0.059 m/unit; CMU's nominal
unit is 0.056444 m). Then, unless ``keep_global``, the clip is turned about the vertical so that
the pelvis faces +X at frame 0, moved so it starts above the origin, and shifted vertically so
that a low percentile (:data:`GROUND_PERCENTILE`) of the per-frame lowest geometry point is at
z = 0 (a percentile, not the minimum, so that one bad frame does not lift the rest), and its
planted feet are put flat on the ground by IK on the legs (:func:`fit_feet_to_ground`; our
foot is not the source's, so a capture's standing foot may otherwise tilt or float).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from itertools import pairwise

import numpy as np
from scipy.spatial.transform import Rotation

from freemotion.body.frames import (
    YUP_FROM_ZUP,
    agent_to_mj,
    quat_xyzw_to_wxyz,
    rotmat_agent_to_mj,
)
from freemotion.body.skeleton import END_SITES, SKELETON
from freemotion.errors import InputError
from freemotion.motion.bvh import ROTATION_CHANNELS, Bvh
from freemotion.motion.clip import Clip
from freemotion.motion.contacts import FOOT_EFFECTORS, MOCAP_RULES, clean_contacts
from freemotion.motion.euler import align_quat_signs, angles_from_matrices
from freemotion.motion.interpolate import DEFAULT_FPS, resample

#: Percentile (of the per-frame lowest geometry point over the clip) placed at z = 0.
GROUND_PERCENTILE = 5.0
#: Floor levelling: only for clips whose pelvis covers this much ground (m), and only for
#: fitted tilts up to this angle (degrees).
LEVEL_MIN_EXTENT_M = 1.0
LEVEL_MAX_TILT_DEG = 5.0
#: A first frame is a T-pose reference line when its root rotation is zero and at most this
#: fraction of the other rotation channels is non-zero.
TPOSE_NONZERO_FRACTION = 0.2
#: … and when it stands apart from the motion: some rotation channel jumps by more than this
#: (degrees) into frame 2, and by more than TPOSE_JUMP_RATIO times the motion's own largest
#: frame-to-frame steps (their 99th percentile). CMU's reference lines jump 80–160° where their
#: motions step under 26°; a clip that starts from a standing pose (our own exports) steps a few
#: degrees.
TPOSE_JUMP_DEG = 30.0
TPOSE_JUMP_RATIO = 3.0


#: A source foot bone counts as "standing flat" in the zero pose when the sine of its pitch is
#: below this (35°); then only its heading is matched.
FLAT_FOOT_MAX_SIN = float(np.sin(np.radians(35.0)))


class RetargetError(InputError):
    """A skeleton that cannot be mapped onto ours (unknown or missing joints, no up axis)."""


@dataclass(frozen=True)
class NameMap:
    """Our joint name -> source joint name(s) (alternatives, first found wins)."""

    name: str
    joints: dict[str, tuple[str, ...]]
    optional: frozenset[str] = field(default_factory=frozenset)

    def required(self) -> list[str]:
        return [j for j in self.joints if j not in self.optional]


def _sided(name: str, centre: dict[str, str | tuple[str, ...]],
           left: dict[str, str | tuple[str, ...]], optional: set[str]) -> NameMap:
    def alts(v: str | tuple[str, ...]) -> tuple[str, ...]:
        return (v,) if isinstance(v, str) else tuple(v)

    def to_right(s: str) -> str:
        return (s.replace("Left", "Right").replace("left", "right").replace("lhand", "rhand"))

    joints: dict[str, tuple[str, ...]] = {k: alts(v) for k, v in centre.items()}
    for ours, src in left.items():
        joints[f"left_{ours}"] = alts(src)
        joints[f"right_{ours}"] = tuple(to_right(s) for s in alts(src))
    opt = {o for o in optional if o in joints}
    opt |= {f"{s}_{o}" for o in optional for s in ("left", "right")}
    return NameMap(name, {j: joints[j] for j in SKELETON.names if j in joints}, frozenset(opt))


_LIMB = ("collar", "fingers", "toes")
#: The name map of FreeMotion's own BVH export (its skeleton is ours).
OWN_MAP = "freemotion"
NAME_MAPS: tuple[NameMap, ...] = (
    _sided("cmu", dict(pelvis="Hips", spine="LowerBack", chest="Spine", upper_chest="Spine1",
                       neck="Neck", head="Head"),
           dict(hip="LeftUpLeg", knee="LeftLeg", ankle="LeftFoot", toes="LeftToeBase",
                collar="LeftShoulder", shoulder="LeftArm", elbow="LeftForeArm",
                wrist="LeftHand", fingers="LeftFingerBase"), set(_LIMB)),
    _sided("cmu131", dict(pelvis="Hips", spine="lowerback", chest="Chest", upper_chest="Chest2",
                          neck="lowerneck", head="Head"),
           dict(hip="LeftHip", knee="LeftKnee", ankle="LeftAnkle", toes="LeftToe",
                collar="LeftCollar", shoulder="LeftShoulder", elbow="LeftElbow",
                wrist="LeftWrist", fingers="lhand"), set(_LIMB)),
    _sided("mixamo", dict(pelvis="Hips", spine="Spine", chest="Spine1", upper_chest="Spine2",
                          neck="Neck", head="Head"),
           dict(hip="LeftUpLeg", knee="LeftLeg", ankle="LeftFoot", toes="LeftToeBase",
                collar="LeftShoulder", shoulder="LeftArm", elbow="LeftForeArm",
                wrist="LeftHand", fingers=("LeftHandMiddle1", "LeftHandIndex1")), set(_LIMB)),
    _sided("lafan", dict(pelvis="Hips", spine="Spine", chest="Spine1", upper_chest="Spine2",
                         neck="Neck", head="Head"),
           dict(hip="LeftUpLeg", knee="LeftLeg", ankle="LeftFoot", toes="LeftToe",
                collar="LeftShoulder", shoulder="LeftArm", elbow="LeftForeArm",
                wrist="LeftHand"), set(_LIMB)),
    NameMap(OWN_MAP, {n: (n,) for n in SKELETON.names}, frozenset()),
)
MAPS_BY_NAME = {m.name: m for m in NAME_MAPS}


def normalize_name(name: str) -> str:
    """Joint name without a namespace (``mixamorig:Hips`` -> ``hips``), lower case."""
    return name.rsplit(":", 1)[-1].strip().lower()


def detect_map(bvh: Bvh, name: str | None = None) -> tuple[NameMap, dict[str, int]]:
    """The name map that fits ``bvh`` and our joint -> source joint index for it."""
    found = {normalize_name(n): i for i, n in enumerate(bvh.names)}
    candidates = [MAPS_BY_NAME[name]] if name else list(NAME_MAPS)
    if name and name not in MAPS_BY_NAME:
        raise RetargetError(f"unknown name map {name!r}; maps: {', '.join(MAPS_BY_NAME)}")
    report = []
    best: tuple[int, NameMap, dict[str, int]] | None = None
    for m in candidates:
        idx: dict[str, int] = {}
        for ours, alts in m.joints.items():
            for a in alts:
                if a.lower() in found:
                    idx[ours] = found[a.lower()]
                    break
        missing = [m.joints[j][0] for j in m.required() if j not in idx]
        if missing:
            report.append(f"{m.name}: missing {', '.join(missing)}")
        elif best is None or len(idx) > best[0]:
            best = (len(idx), m, idx)
    if best is None:
        raise RetargetError(
            "no joint-name map fits this skeleton. Joints found: " + ", ".join(bvh.names)
            + ". " + "; ".join(report))
    return best[1], best[2]


def has_tpose_line(bvh: Bvh) -> bool:
    """True when frame 1 is a reference T-pose line (as in the CMU cgspeed files): zero root
    rotation, few non-zero rotation channels, a second frame that is not like that, and a jump
    into it that the motion itself never makes (:data:`TPOSE_JUMP_DEG`)."""
    if bvh.num_frames < 2:
        return False
    root = bvh.joints[0]
    rot_cols = [j.channel_start + i for j in bvh.joints for i, c in enumerate(j.channels)
                if c in ROTATION_CHANNELS]
    root_rot = [root.channel_start + i for i, c in enumerate(root.channels)
                if c in ROTATION_CHANNELS]
    other = [c for c in rot_cols if c not in root_rot]
    if not other or np.any(bvh.motion[0, root_rot] != 0.0):
        return False
    nz0 = np.count_nonzero(bvh.motion[0, other])
    nz1 = np.count_nonzero(bvh.motion[1, other])
    if not (nz0 <= TPOSE_NONZERO_FRACTION * len(other) and nz1 > nz0):
        return False
    jump = float(np.abs(bvh.motion[1, rot_cols] - bvh.motion[0, rot_cols]).max())
    steps = np.abs(np.diff(bvh.motion[1:, rot_cols], axis=0)).max(axis=1)
    own = float(np.percentile(steps, 99)) if len(steps) else 0.0
    return jump > max(TPOSE_JUMP_DEG, TPOSE_JUMP_RATIO * own)


def _unit(v: np.ndarray) -> np.ndarray | None:
    n = float(np.linalg.norm(v))
    return v / n if n > 1e-9 else None


def _min_rotation(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Smallest rotation matrix taking unit vector ``a`` onto unit vector ``b``."""
    axis = np.cross(a, b)
    s, c = float(np.linalg.norm(axis)), float(np.dot(a, b))
    if s < 1e-12:
        if c > 0:
            return np.eye(3)
        perp = np.cross(a, [1.0, 0.0, 0.0])
        if np.linalg.norm(perp) < 1e-6:
            perp = np.cross(a, [0.0, 1.0, 0.0])
        return Rotation.from_rotvec(np.pi * perp / np.linalg.norm(perp)).as_matrix()
    return Rotation.from_rotvec(axis / s * np.arctan2(s, c)).as_matrix()


def _frame(up: np.ndarray, across: np.ndarray) -> np.ndarray:
    """Orthonormal frame (columns across, up, forward) from an up and an across direction."""
    u = up / np.linalg.norm(up)
    x = across - np.dot(across, u) * u
    x /= np.linalg.norm(x)
    return np.stack([x, u, np.cross(x, u)], axis=1)


class _Rest:
    """Rest directions of both skeletons (agent/Y-up frame) for building the K_j."""

    def __init__(self, bvh: Bvh, idx: dict[str, int], conv: np.ndarray):
        self.bvh, self.idx = bvh, idx
        self.src = bvh.rest_positions() @ conv.T
        self.conv = conv
        self.ours = {n: SKELETON.landmark_agent(n) for n in (*SKELETON.names, *END_SITES)}

    def src_leaf(self, s: int) -> np.ndarray | None:
        """Direction of a source leaf bone: its end site, else its first non-zero descendant."""
        j = self.bvh.joints[s]
        if j.end_site is not None and _unit(j.end_site) is not None:
            return _unit(self.conv @ j.end_site)
        for c in self.bvh.children(s):
            d = _unit(self.src[c] - self.src[s])
            if d is None:
                d = self.src_leaf(c)
            if d is not None:
                return d
        return None

    def src_dir(self, ours_from: str, ours_to: list[str]) -> tuple[np.ndarray, np.ndarray] | None:
        """(our direction, source direction) from joint ``ours_from`` to the first landmark of
        ``ours_to`` whose source joint is mapped and away from it (end sites: the leaf)."""
        s = self.idx[ours_from]
        for t in ours_to:
            mine = _unit(self.ours[t] - self.ours[ours_from])
            if t in self.idx:
                d = _unit(self.src[self.idx[t]] - self.src[s])
            elif t in END_SITES:
                d = self.src_leaf(s)
            else:
                continue
            if d is not None and mine is not None:
                return mine, d
        return None


def _nearest_correction(k: list[np.ndarray | None], joint: int) -> np.ndarray:
    """``K`` of ``joint`` or of its nearest mapped ancestor; the identity above the root."""
    while joint >= 0:
        kj = k[joint]
        if kj is not None:
            return kj
        joint = SKELETON.parents[joint]
    return np.eye(3)


def rest_corrections(bvh: Bvh, idx: dict[str, int], conv: np.ndarray) -> list[np.ndarray | None]:
    """``K_j`` (3, 3) per our joint (None for joints the map leaves out); see the module doc."""
    rest = _Rest(bvh, idx, conv)
    k: list[np.ndarray | None] = [None] * len(SKELETON.names)
    spine_up = ["spine", "chest", "upper_chest", "neck", "head", "head_top"]
    for i, name in enumerate(SKELETON.names):
        kp = _nearest_correction(k, SKELETON.parents[i])
        if name not in idx:
            continue
        if name in ("pelvis", "upper_chest"):
            ups = spine_up[spine_up.index("neck"):] if name == "upper_chest" else spine_up
            pair = ("left_hip", "right_hip") if name == "pelvis" else ("left_shoulder",
                                                                        "right_shoulder")
            up = rest.src_dir(name, ups)
            if up is not None and all(p in idx for p in pair):
                across_src = rest.src[idx[pair[0]]] - rest.src[idx[pair[1]]]
                across_ours = rest.ours[pair[0]] - rest.ours[pair[1]]
                k[i] = _frame(up[1], across_src) @ _frame(up[0], across_ours).T
                continue
        dirs = rest.src_dir(name, [SKELETON.bone_end(name)])
        if dirs is None:
            k[i] = kp
            continue
        mine, src = dirs
        if name.endswith(("_ankle", "_toes")) and abs(src[1]) < FLAT_FOOT_MAX_SIN:
            # A foot stands flat in both rest poses once the leg above is straightened (its K
            # inherited): match its heading only. The ankle's height above the sole differs
            # between skeletons, so matching the bone's pitch would tilt our sole.
            flat = np.array([1.0, 0.0, 1.0])
            mine_h, src_h = _unit((kp @ mine) * flat), _unit(src * flat)
            k[i] = kp if mine_h is None or src_h is None else _min_rotation(mine_h, src_h) @ kp
        else:
            k[i] = _min_rotation(kp @ mine, src) @ kp
    return k


def detect_up(bvh: Bvh, idx: dict[str, int], positions: np.ndarray) -> str:
    """``"y"`` or ``"z"``: the file axis along which the head is above the ankles on average."""
    head = positions[:, idx["head"]]
    feet = 0.5 * (positions[:, idx["left_ankle"]] + positions[:, idx["right_ankle"]])
    v = (head - feet).mean(axis=0)
    axis = int(np.argmax(np.abs(v)))
    if axis == 1 and v[1] > 0:
        return "y"
    if axis == 2 and v[2] > 0:
        return "z"
    raise RetargetError(f"cannot tell the up axis (head minus ankles = {np.round(v, 3).tolist()} "
                        "in file units); pass up='y' or up='z'")


def leg_length_scale(bvh: Bvh, idx: dict[str, int]) -> float:
    """Metres per file unit that give the source our leg length (hip-knee-ankle, zero pose)."""
    src = bvh.rest_positions()
    ours = SKELETON.rest_agent
    total_src = total_ours = 0.0
    for s in ("left", "right"):
        chain = [SKELETON.index[f"{s}_{n}"] for n in ("hip", "knee", "ankle")]
        for a, b in pairwise(chain):
            total_ours += float(np.linalg.norm(ours[b] - ours[a]))
            total_src += float(np.linalg.norm(src[idx[SKELETON.names[b]]]
                                              - src[idx[SKELETON.names[a]]]))
    if total_src < 1e-9:
        raise RetargetError("the source legs have zero length; pass an explicit scale")
    return total_ours / total_src


def retarget(bvh: Bvh, *, scale: float | None = None, up: str = "auto",
             fps: float | None = DEFAULT_FPS, keep_global: bool = False,
             drop_tpose: bool | None = None, name_map: str | None = None,
             fit_feet: bool | None = None) -> Clip:
    """A :class:`Clip` of our humanoid performing the BVH's motion (see the module docstring).

    ``scale``: metres per file unit (default: leg-length ratio). ``up``: ``"y"``, ``"z"`` or
    ``"auto"``. ``fps``: output frame rate (None keeps the file's). ``drop_tpose``: drop a T-pose
    reference first line (None: detect it). ``fit_feet`` (on the ground, so not with
    ``keep_global``): planted feet flat on the ground (:func:`fit_feet_to_ground`); None: unless
    the file's skeleton is FreeMotion's own (its feet are ours already)."""
    m, idx = detect_map(bvh, name_map)
    tpose = has_tpose_line(bvh) if drop_tpose is None else bool(drop_tpose)
    motion = bvh.with_motion(bvh.motion[1:]) if tpose and bvh.num_frames > 1 else bvh
    pos, glob = motion.forward_kinematics()
    if up == "auto":
        up = detect_up(bvh, idx, pos)
    if up not in ("y", "z"):
        raise RetargetError(f"up must be 'y', 'z' or 'auto', got {up!r}")
    conv = np.eye(3) if up == "y" else YUP_FROM_ZUP
    pos = pos @ conv.T
    glob = conv @ glob @ conv.T
    if scale is None:
        scale = leg_length_scale(bvh, idx)
    if not (np.isfinite(scale) and scale > 0):
        raise RetargetError(f"scale must be a positive number of metres per unit, got {scale!r}")
    ks = rest_corrections(bvh, idx, conv)
    n_f = len(pos)
    g_ours = np.empty((n_f, len(SKELETON.names), 3, 3))
    for i, name in enumerate(SKELETON.names):
        if ks[i] is not None:
            g_ours[:, i] = glob[:, idx[name]] @ ks[i]
        else:
            g_ours[:, i] = g_ours[:, SKELETON.parents[i]]
    local = np.empty_like(g_ours)
    local[:, 0] = g_ours[:, 0]
    for i in range(1, len(SKELETON.names)):
        local[:, i] = np.swapaxes(g_ours[:, SKELETON.parents[i]], 1, 2) @ g_ours[:, i]
    local_mj = rotmat_agent_to_mj(local)
    root_quat = quat_xyzw_to_wxyz(Rotation.from_matrix(local_mj[:, 0]).as_quat())
    angles = angles_from_matrices(local_mj[:, 1:])
    root_pos = agent_to_mj(scale * pos[:, idx["pelvis"]])
    meta = {"source": str(bvh.meta.get("source")), "name_map": m.name,
            "scale_m_per_unit": float(scale), "up": up, "dropped_tpose_line": bool(tpose),
            "source_fps": float(bvh.fps), "source_frames": int(bvh.num_frames),
            "missing_joints": [j for j in SKELETON.names if j not in idx]}
    clip = Clip(float(bvh.fps), root_pos, root_quat, angles, meta)
    if fps is not None:
        clip = resample(clip, float(fps))
    if not keep_global:
        clip = place_on_ground(face_plus_x(clip))
        if fit_feet or (fit_feet is None and m.name != OWN_MAP):
            clip = fit_feet_to_ground(clip)
    return clip


def fit_feet_to_ground(clip: Clip) -> Clip:
    """The clip with its planted feet flat on the ground (z = 0), by the contact clean-up of
    :mod:`freemotion.motion.contacts` with :data:`~freemotion.motion.contacts.MOCAP_RULES`
    (IK on the legs; the root sinks only where a leg cannot reach down).

    Our foot is not the source's: its sole, its ankle height and its rest pitch differ, so the
    rotations a capture gives can leave a standing foot tilted (the toes 10–17° up over a whole
    CMU clip) or above the ground (5 cm for seconds), and a tracker standing that foot on the
    ground loses its balance. Flight phases are left alone."""
    return clean_contacts(clip, effectors=FOOT_EFFECTORS, rules=MOCAP_RULES)[0]


def face_plus_x(clip: Clip) -> Clip:
    """The clip turned about the vertical so the pelvis faces +X at frame 0 and moved so the
    pelvis starts above the origin (MuJoCo frame)."""
    r0 = Rotation.from_quat(clip.root_quat[0][[1, 2, 3, 0]]).as_matrix()
    yaw = float(np.arctan2(r0[1, 0], r0[0, 0]))
    turn = Rotation.from_euler("z", -yaw)
    pos = clip.root_pos - np.array([clip.root_pos[0, 0], clip.root_pos[0, 1], 0.0])
    pos = turn.apply(pos)
    q = (turn * Rotation.from_quat(clip.root_quat[:, [1, 2, 3, 0]])).as_quat()
    q = quat_xyzw_to_wxyz(q)
    meta = dict(clip.meta, heading_turn_deg=float(np.degrees(-yaw)))
    return Clip(clip.fps, pos, align_quat_signs(q), clip.angles, meta)


def ground_slope(h: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """Slope (dz/dx, dz/dy) of the floor the clip was captured on, fitted to the lower envelope
    of the per-frame lowest points ``h`` (T,) against the pelvis position ``xy`` (T, 2).

    Some capture floors are not level with the file's up axis (CMU 02_02 climbs 9 cm over its
    2.3 m walk). Returns zeros when the clip covers less than :data:`LEVEL_MIN_EXTENT_M` or the
    fit is steeper than :data:`LEVEL_MAX_TILT_DEG`."""
    xy = np.asarray(xy, dtype=float)
    if len(h) < 10:
        return np.zeros(2)
    # fit only along the principal directions the pelvis actually covers (a walk along a line
    # says nothing about the floor's slope across it)
    centred = xy - xy.mean(axis=0)
    _, _, vt = np.linalg.svd(centred, full_matrices=False)
    u = centred @ vt.T
    axes = [k for k in range(2) if float(np.ptp(u[:, k])) >= LEVEL_MIN_EXTENT_M]
    if not axes:
        return np.zeros(2)
    a = np.column_stack([np.ones(len(h)), u[:, axes]])
    keep = np.ones(len(h), dtype=bool)
    for _ in range(4):
        coef = np.linalg.lstsq(a[keep], h[keep], rcond=None)[0]
        r = h - a @ coef
        keep = r <= np.percentile(r, 40.0)
    slope_u = np.zeros(2)
    slope_u[axes] = coef[1:]
    slope = vt.T @ slope_u
    if np.degrees(np.arctan(np.linalg.norm(slope))) > LEVEL_MAX_TILT_DEG:
        return np.zeros(2)
    return slope


def place_on_ground(clip: Clip, percentile: float = GROUND_PERCENTILE,
                    level: bool = True) -> Clip:
    """The clip shifted vertically so the ``percentile`` of its per-frame lowest geometry point
    is at z = 0; with ``level``, a tilted capture floor (:func:`ground_slope`) is removed first
    by lowering each frame by the floor's height under the pelvis (a shear of the root path
    only: poses are unchanged)."""
    from freemotion.motion.metrics import lowest_points

    h = lowest_points(clip)
    slope = ground_slope(h, clip.root_pos[:, :2]) if level else np.zeros(2)
    floor = clip.root_pos[:, :2] @ slope
    dz = -float(np.percentile(h - floor, percentile))
    pos = clip.root_pos.copy()
    pos[:, 2] += dz - floor
    meta = dict(clip.meta, ground_shift_m=dz,
                ground_tilt_deg=float(np.degrees(np.arctan(np.linalg.norm(slope)))))
    return Clip(clip.fps, pos, clip.root_quat, clip.angles, meta)
