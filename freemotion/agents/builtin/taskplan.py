"""Scene tasks for the builtin planner: read the designer's task hint, plan footsteps and contacts.

The paper tells the designer the task's constraint in the prompt ("Requirement of the task: …",
the human-scene contact pair). The builtin planner reads that text — nothing else is shared with
the task runner — and turns it into keyframes with absolute placements
(:attr:`.posture.Posture.place`):

* a **contact pair** ``"the pelvis must touch the point [x, y, z]"`` (also ``head``,
  ``right_fingers``), with ``"approach from the direction [x, 0, z]"`` (the side of the object
  to stand on) and, for a bed, ``"feet toward the direction [x, 0, z]"``, ``"W m wide"`` and
  ``"mattress top at y = h"``: walk (turning on the way) to a stand point, then sit with the
  pelvis on the seat, lie with the head on the pillow, or reach with the right fingers;
* **stepping stones** ``"stone 1 at [x, y, z]"``, ``"stone 2 at …"`` (top centres, in order):
  one footstep per stone, alternating feet, the trailing foot joining on the last stone.

Coordinates are the agent frame the designer sees (+Y up, +Z the initial forward, +X the
initial left; metres). Walking keyframes come in pairs: the swing foot lifted half-way, then
landed; the pelvis sits as high over the feet as the legs reach (:func:`pelvis_height`).
The way to the object goes around it: the text's sizes give its :class:`Footprint` and
:func:`route` leads the walk by its corners when the straight way would cross it. This is a
procedural baseline: it sees no object but the target one.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, replace

import numpy as np
import numpy.typing as npt

from freemotion.agents.builtin.catalog import (
    END_REACH,
    START_LEAN_DEG,
    START_REACH,
    WALK_STEP_S,
    Step,
    Style,
)
from freemotion.agents.builtin.posture import Posture
from freemotion.body.skeleton import SKELETON

#: Distance between successive footsteps along the path (m): at the catalogue walk's cadence
#: (:data:`~.catalog.WALK_STEP_S` per keyframe, two keyframes a step) about 1.1 m/s. The first
#: and last steps are shorter (the walk's :data:`~.catalog.START_REACH` and
#: :data:`~.catalog.END_REACH`): a body gathers speed and brakes over two steps.
STEP_M = 0.55
#: Largest heading change per footstep (degrees) while walking / turning on the spot.
TURN_WALKING_DEG = 30.0
TURN_IN_PLACE_DEG = 45.0
#: Keyframe interval of a step on the spot (a turn, a closing step) and of the first lift,
#: which starts from standing (s).
STEP_IN_PLACE_S = 0.35
#: Half the lateral gap between the ankles when standing (m).
FOOT_HALF_GAP = 0.09
#: Standing: ankle height, pelvis height, ankle behind the pelvis, hip below/beside the pelvis,
#: hip-to-ankle length (m; the SMPL-neutral rest pose of freemotion.body).
ANKLE_Y = 0.081
PELVIS_Y = 0.945
ANKLE_BACK = 0.054
HIP_DROP = 0.091
HIP_SIDE = 0.071
LEG_M = 0.775
#: Fraction of the leg length used at most (knees never locked).
LEG_REACH = 0.97
#: Ankle lift above the higher of the two ground heights during a swing (m).
SWING_LIFT = 0.14
#: Within this distance (m) of the object walked to (:attr:`Walker.keep_clear`) the arms
#: swing this share of a walk's swing: a hand swinging 0.19 m ahead of the shoulder cut 3–7 cm
#: into a table top at hand height (0.75–0.95 m) over the last steps up to it.
NEAR_OBJECT_M = 0.5
NEAR_ARM_SWING = 0.25
#: The foot's centre lies this far ahead of the ankle (m): stones are aimed at with it.
FOOT_CENTRE_AHEAD = 0.06
#: Half the foot's length (m): the heel 0.06 m behind the ankle to the toe tip 0.18 m ahead.
FOOT_HALF_LENGTH = 0.12
#: A foot stepping down onto a stone lands with its heel this far beyond the edge of the
#: higher stone it left (m), room for the shin, and its toes at most this far over the stone's
#: own far edge.
STONE_EDGE_CLEARANCE = 0.03
TOES_OVER_EDGE = 0.06
#: … and it is lifted this far of the way to its landing spot (:meth:`Walker.step`).
OVERHANG_SWING_AT = 0.9
#: Sitting: ankles this far in front of the seat point (m); the pelvis joint this high above
#: the seat surface (m): the hip joints' drop plus the thighs' radius, the body resting on its
#: thighs (a lower pelvis would sink the thighs into the seat).
SIT_FEET_AHEAD = 0.42
#: … and the pelvis at most this far behind the seat's front edge (m: the thighs rest on the
#: seat over about their first half), so a deep sofa is sat on toward its front.
THIGH_ON_SEAT = 0.3
#: … and the ankles at least this far in front of the seat's front edge (m), the shins clear
#: of a seat that goes down to the floor (a sofa's base).
SIT_FEET_BEYOND_EDGE = 0.22
#: … and a foot that cannot reach the floor hangs at least this far above its standing height
#: (m): above the contact clean-up's plant clearance (3 cm, ``motion.contacts``), which would
#: take a foot hanging lower for one on the floor and pull it down, the thighs into the seat.
SEATED_FOOT_HANG = 0.04
#: A seat's back is taken to stand this far (m) behind the seat as deep as its front edge is
#: ahead of the seat point.
SEAT_BACK = 0.1
THIGH_RADIUS = SKELETON.joints[SKELETON.index["left_hip"]].segments[0].radius
SEAT_CLEARANCE = HIP_DROP + THIGH_RADIUS
#: Thigh (hip to knee) and shin (knee to ankle) lengths (m; the rest pose of freemotion.body).
THIGH_M, SHANK_M = 0.363, 0.415
#: Reaching: stand this far from the object, the right shoulder in line with it (m) …
REACH_STAND = 0.36
SHOULDER_SIDE = 0.17
#: … and this far (m) from the table's edge where the arm reaches the object from there
#: (:func:`reach_lean`), else nearer, down to the least clearance (the body's front at a
#: table top's height, the pelvis and the thighs, is 0.11 m ahead of the ankles' centre;
#: standing REACH_STAND from a ball 0.37 m in from the edge put the thighs 17 cm into the
#: table top). Over the last steps the swinging thigh and hands come 0.2 m further ahead:
#: 0.14 m left them 1–5 cm in the tops of ten tables, 0.25 m clear of them.
REACH_EDGE_CLEAR = 0.25
REACH_EDGE_CLEAR_MIN = 0.14
#: The torso leans forward (deg, about the spine joint) until the shoulder is within this
#: share of the arm's length of the target, at most :data:`REACH_LEAN_MAX`.
REACH_ARM_SHARE = 0.95
REACH_LEAN_MAX = 45.0
#: Lying: head to pelvis along the body (m); sit this far in from the bed's side edge; the
#: pillow is taken to lie this far in from the bed's head end (m).
HEAD_TO_PELVIS = 0.58
EDGE_IN = 0.18
#: Sitting down on the bed's edge, the crouch on the way puts the pelvis this share of the way
#: back over the mattress (half way down): a high, sharp-edged seat that the pelvis reaches
#: moving back as much as down caught the tracked buttocks on its edge, 4-7 cm short of the
#: seat, and the reference went on without them.
EDGE_SIT_BACK_FIRST = 0.75
PILLOW_IN = 0.2
#: … and the body pauses this long (s) seated with the legs on the mattress before lying back.
LIE_PAUSE_S = 0.3
#: Seated on the bed's edge, the body draws the knees up over this long (s) turning this
#: share of the way round (the feet rise over the mattress before the legs swing over it),
#: then turns the rest of the way to face the foot end over this long (s; a faster turn left
#: the tracked pelvis 17° behind: its seat pivots on the mattress against friction).
LIE_KNEES_UP_S = 0.5
LIE_TURN_FIRST = 0.25
LIE_TURN_S = 1.5
#: Lying back from sitting, the pelvis rolls back onto the sacrum and its joint moves this
#: far (m) toward the head (0.137 m in a tracked lie): the body sits that much further toward
#: the foot end, and the head lands on its target.
LIE_ROLL = 0.13
#: … then scoots sideways to the bed's middle line (:func:`_scoot`): at most this far per
#: scoot (m), the pelvis lifted this much (m), the torso leaning back this much (deg) with
#: the hands this far behind the hips and out to either side of the move's middle (m; the
#: arms, 0.60 m from shoulder to fingers, reach the mattress only so: sitting upright the
#: shoulders are 0.61 m above it), and it stops this far (m) short of the middle line.
SCOOT_M = 0.15
SCOOT_LIFT = 0.05
SCOOT_LEAN_DEG = -20.0
SCOOT_HAND_BACK = 0.25
SCOOT_HAND_OUT = 0.22
SCOOT_KEEP = 0.05
#: A hand pushing on a surface, fingers down, has its fingers' joint this high above it (m):
#: the fingers' capsule (:data:`~freemotion.body.skeleton.SKELETON`) reaches that far.
_FINGERS = SKELETON.joints[SKELETON.index["right_fingers"]].segments[0]
FINGERS_UP = float(np.linalg.norm(SKELETON.landmark_agent(SKELETON.bone_end("right_fingers"))
                                  - SKELETON.landmark_agent("right_fingers"))
                   - _FINGERS.inset + _FINGERS.radius)
#: Standing upright (agent frame, m): the spine joint's height (where the torso leans), the
#: right shoulder above it, and the arm from the shoulder to the fingers' joint.
_SPINE_Y = PELVIS_Y + float(SKELETON.landmark_agent("spine")[1]
                            - SKELETON.landmark_agent("pelvis")[1])
_SHOULDER_OVER_SPINE = float(SKELETON.landmark_agent("right_shoulder")[1]
                             - SKELETON.landmark_agent("spine")[1])
_SHOULDER_Y = _SPINE_Y + _SHOULDER_OVER_SPINE
_ARM_M = float(np.linalg.norm(SKELETON.landmark_agent("right_fingers")
                              - SKELETON.landmark_agent("right_shoulder")))
#: The way to an object (:func:`route`) keeps this much free space (m) around its
#: :class:`Footprint` until the last stretch in to the stand point; an object whose size the
#: text does not give is taken as a square of half side :data:`OBJECT_RADIUS` (m).
OBJECT_MARGIN = 0.35
OBJECT_RADIUS = 0.5
#: A waypoint counts as passed within this distance (m); the walk then heads for the next.
WAYPOINT_M = 0.3

_VEC = r"\[([^\]]+)\]"
_CONTACT = re.compile(r"\b(pelvis|head|right_fingers|left_fingers)\b must (?:touch|reach|be at|"
                      r"rest on) the point " + _VEC, re.IGNORECASE)
_APPROACH = re.compile(r"approach from the direction " + _VEC, re.IGNORECASE)
_FEET = re.compile(r"feet toward the direction " + _VEC, re.IGNORECASE)
_WIDE = re.compile(r"(\d+(?:\.\d+)?) m wide", re.IGNORECASE)
_LONG = re.compile(r"(\d+(?:\.\d+)?) m long", re.IGNORECASE)
_TABLE_IN = re.compile(r"(\d+(?:\.\d+)?) m in from the table's edge", re.IGNORECASE)
_TABLE_TOP = re.compile(r"table top measures (\d+(?:\.\d+)?) m along that edge by "
                        r"(\d+(?:\.\d+)?) m across, centred at " + _VEC, re.IGNORECASE)
_EDGE = re.compile(r"front\s+edge is (\d+(?:\.\d+)?) m in front", re.IGNORECASE)
_MATTRESS = re.compile(r"mattress top (?:is )?at y = (-?\d+(?:\.\d+)?)", re.IGNORECASE)
_STONE = re.compile(r"\bstone (\d+) (?:at|is at|:)\s*" + _VEC, re.IGNORECASE)
_PLATFORM = re.compile(r"start platform of (\d+(?:\.\d+)?) m by (\d+(?:\.\d+)?) m",
                       re.IGNORECASE)

Vec = tuple[float, float, float]


@dataclass(frozen=True)
class TaskHint:
    """What the builtin planner understood of a task text (agent frame, metres)."""

    joint: str | None = None
    point: Vec | None = None
    approach: Vec | None = None
    feet_toward: Vec | None = None
    width: float | None = None
    length: float | None = None
    front_edge: float | None = None  # the seat's front edge ahead of the seat point (m)
    table_in: float | None = None  # the reach target's distance in from the table's edge (m)
    #: the table top's size along the approach edge and across it (m), and its centre
    table_top: tuple[float, float] | None = None
    table_centre: Vec | None = None
    mattress_y: float | None = None
    stones: tuple[Vec, ...] = ()
    platform: tuple[float, float] | None = None  # the start platform's length, width (m)

    @property
    def usable(self) -> bool:
        return bool(self.stones) or (self.joint is not None and self.point is not None)


def _vec(text: str) -> Vec:
    values = [float(v) for v in text.split(",")]
    if len(values) != 3:
        raise ValueError(f"expected [x, y, z], got [{text}]")
    return (values[0], values[1], values[2])


def parse_hint(text: str | None) -> TaskHint:
    """The contact pair, directions and stones of a task text (missing pieces are None)."""
    if not text:
        return TaskHint()
    contact = _CONTACT.search(text)
    approach, feet = _APPROACH.search(text), _FEET.search(text)
    wide, long, mattress = _WIDE.search(text), _LONG.search(text), _MATTRESS.search(text)
    edge, table_in, top = _EDGE.search(text), _TABLE_IN.search(text), _TABLE_TOP.search(text)
    stones = sorted((int(m.group(1)), _vec(m.group(2))) for m in _STONE.finditer(text))
    platform = _PLATFORM.search(text)
    return TaskHint(
        joint=contact.group(1).lower() if contact else None,
        point=_vec(contact.group(2)) if contact else None,
        approach=_vec(approach.group(1)) if approach else None,
        feet_toward=_vec(feet.group(1)) if feet else None,
        width=float(wide.group(1)) if wide else None,
        length=float(long.group(1)) if long else None,
        front_edge=float(edge.group(1)) if edge else None,
        table_in=float(table_in.group(1)) if table_in else None,
        table_top=(float(top.group(1)), float(top.group(2))) if top else None,
        table_centre=_vec(top.group(3)) if top else None,
        mattress_y=float(mattress.group(1)) if mattress else None,
        stones=tuple(v for _, v in stones),
        platform=(float(platform.group(1)), float(platform.group(2))) if platform else None)


# --- geometry on the ground plane (agent x = left, z = forward) -----------------------------
def heading_of(v: np.ndarray) -> float:
    """Heading (deg, to the left of +Z) of a horizontal agent-frame direction."""
    return math.degrees(math.atan2(float(v[0]), float(v[2])))


def forward_of(h: float) -> np.ndarray:
    r = math.radians(h)
    return np.array([math.sin(r), 0.0, math.cos(r)])


def left_of(h: float) -> np.ndarray:
    r = math.radians(h)
    return np.array([math.cos(r), 0.0, -math.sin(r)])


def wrap(deg: float) -> float:
    return (deg + 180.0) % 360.0 - 180.0


def _flat(v: npt.ArrayLike) -> np.ndarray:
    a = np.array(v, dtype=float)
    a[1] = 0.0
    n = np.linalg.norm(a)
    return a / n if n > 1e-9 else np.array([0.0, 0.0, 1.0])


def pelvis_height(pelvis_xz: np.ndarray, ankles: list[np.ndarray], heading: float) -> float:
    """Highest pelvis (agent y, m) over ``pelvis_xz`` from which every ankle in ``ankles`` is
    within :data:`LEG_REACH` of the leg length, and no higher than standing on the highest one.

    ``ankles`` are (x, y, z) agent points, left first when both are given."""
    side = left_of(heading)
    best = max(a[1] for a in ankles) - ANKLE_Y + PELVIS_Y - 0.005
    for k, a in enumerate(ankles):
        sign = 1.0 if (len(ankles) == 2 and k == 0) else -1.0 if len(ankles) == 2 else 0.0
        hip = pelvis_xz + sign * HIP_SIDE * side
        r = float(np.hypot(a[0] - hip[0], a[2] - hip[2]))
        reach = LEG_REACH * LEG_M
        v = math.sqrt(max(reach * reach - r * r, 0.25 * reach * reach))
        best = min(best, a[1] + v + HIP_DROP)
    return best


@dataclass(frozen=True)
class Footprint:
    """What an object covers on the ground, as the planner reads it from the task text: a
    rectangle (agent frame, metres) about ``centre`` with half sizes ``half`` along ``axis``
    (a unit horizontal direction) and across it."""

    centre: np.ndarray
    axis: np.ndarray
    half: tuple[float, float]

    def _local(self, p: np.ndarray) -> np.ndarray:
        d = p - self.centre
        across = np.array([self.axis[2], 0.0, -self.axis[0]])
        return np.array([float(d @ self.axis), float(d @ across)])

    def inside(self, p: np.ndarray, margin: float) -> bool:
        u, v = np.abs(self._local(p))
        return bool(u < self.half[0] + margin and v < self.half[1] + margin)

    def crosses(self, a: np.ndarray, b: np.ndarray, margin: float) -> bool:
        """Whether the segment a-b enters the rectangle grown by ``margin`` (slab test)."""
        p, q = self._local(a), self._local(b)
        lo, hi = 0.0, 1.0
        for k in range(2):
            h = self.half[k] + margin
            d = q[k] - p[k]
            if abs(d) < 1e-12:
                if abs(p[k]) >= h:
                    return False
                continue
            t0, t1 = sorted(((-h - p[k]) / d, (h - p[k]) / d))
            lo, hi = max(lo, t0), min(hi, t1)
            if lo >= hi:
                return False
        return True

    def corners(self, margin: float) -> list[np.ndarray]:
        """The rectangle's corners grown by ``margin`` and pushed out diagonally by as much
        again (a walk cuts the corner it turns at), counter-clockwise seen from above."""
        across = np.array([self.axis[2], 0.0, -self.axis[0]])
        out = []
        for su, sv in ((1, 1), (-1, 1), (-1, -1), (1, -1)):
            u, v = su * (self.half[0] + margin), sv * (self.half[1] + margin)
            push = margin * np.array([su, sv]) / math.sqrt(2.0)
            out.append(self.centre + (u + push[0]) * self.axis + (v + push[1]) * across)
        return out


def route(start: np.ndarray, stand: np.ndarray, approach: np.ndarray,
          footprint: Footprint) -> list[np.ndarray]:
    """Waypoints (agent x, 0, z), the last being ``stand``, of a way from ``start`` that
    keeps :data:`OBJECT_MARGIN` clear of ``footprint`` until it comes in to ``stand`` along
    ``approach`` (unit, from the object toward where one comes from): straight to the entry
    point (``stand`` moved out along ``approach`` past the margin) when that is clear, else
    around the object's corners by the shorter way."""
    start, stand, approach = (np.array([v[0], 0.0, v[2]], dtype=float)
                              for v in (start, stand, approach))
    approach = _flat(approach)
    entry = stand.copy()
    for _ in range(100):
        if not footprint.inside(entry, OBJECT_MARGIN):
            break
        entry = entry + 0.05 * approach
    tail = [entry, stand] if float(np.linalg.norm(entry - stand)) > 0.1 else [stand]
    if footprint.inside(start, OBJECT_MARGIN) or not footprint.crosses(start, entry,
                                                                     OBJECT_MARGIN * 0.9):
        return tail
    corners = footprint.corners(OBJECT_MARGIN)
    best: list[np.ndarray] | None = None
    best_len = math.inf
    for first in range(4):
        for turn in (1, -1):
            for count in range(1, 5):
                via = [corners[(first + turn * k) % 4] for k in range(count)]
                way = [start, *via, entry]
                if any(footprint.crosses(way[k], way[k + 1], OBJECT_MARGIN * 0.9)
                       for k in range(len(way) - 1)):
                    continue
                length = sum(float(np.linalg.norm(way[k + 1] - way[k]))
                             for k in range(len(way) - 1))
                if length < best_len:
                    best, best_len = via, length
    return [*(best or []), *tail]


class Walker:
    """Footstep keyframes: the feet's state and the heading, one :class:`Step` pair per step."""

    def __init__(self, tempo: float = 1.0):
        self.feet = {"left": np.array([FOOT_HALF_GAP, ANKLE_Y, -ANKLE_BACK]),
                     "right": np.array([-FOOT_HALF_GAP, ANKLE_Y, -ANKLE_BACK])}
        self.heading = 0.0
        self.planned_heading = 0.0  # the heading the builder has after the steps so far
        self.steps: list[Step] = []
        self.tempo = tempo
        self.next_side = "right"
        self.path = np.zeros(3)  # the centre-line point of the latest footstep (agent, y = 0)
        #: the object walked up to: near it the arms swing less (:data:`NEAR_OBJECT_M`)
        self.keep_clear: Footprint | None = None

    def centre(self) -> np.ndarray:
        """Ground point between the feet, moved to under the pelvis (agent x, 0, z)."""
        c = (self.feet["left"] + self.feet["right"]) / 2 + ANKLE_BACK * forward_of(self.heading)
        c[1] = 0.0
        return c

    def _yaw(self, heading: float) -> float:
        yaw = wrap(heading - self.planned_heading)
        self.planned_heading += yaw
        return yaw

    def step(self, side: str, ankle: np.ndarray, heading: float, text: str = "", *,
             dt: float, lean_m: float = 0.0, swing_at: float = 0.5) -> None:
        """Move the ``side`` ankle to ``ankle`` (agent point) and turn to ``heading``: a lift
        and a landing keyframe ``dt`` s apart each (times the tempo); ``lean_m`` moves the
        pelvis that far ahead (m) at the lift (gait initiation); the lifted foot is
        ``swing_at`` of the way from its start to ``ankle`` (over the landing spot at 1: it
        then comes straight down, past an edge it must not cut)."""
        other = "left" if side == "right" else "right"
        start, stance = self.feet[side], self.feet[other]
        dt = round(self.tempo * dt, 3)
        s, o = side[0], other[0]
        mid_h = self.heading + wrap(heading - self.heading) / 2
        swing = start + swing_at * (np.asarray(ankle, dtype=float) - start)
        swing[1] = max(start[1], ankle[1], stance[1]) + SWING_LIFT
        pel = stance * 0.65 + swing * 0.35 + (ANKLE_BACK + lean_m) * forward_of(mid_h)
        pel[1] = pelvis_height(pel, [stance], mid_h)
        places = ((f"{other}_ankle", tuple(stance)), (f"{side}_ankle", tuple(swing)))
        arms = self._arm_swing(pel)
        lift = Posture({f"hip_{s}": 25, f"knee_{s}": 55, f"hip_{o}": -3, f"knee_{o}": 5,
                        f"sh_{o}": 15 * arms, f"sh_{s}": -12 * arms, "elb_l": 15, "elb_r": 15,
                        "spine": 3},
                       anchor=None, yaw=self._yaw(mid_h),
                       place=(("pelvis", tuple(pel)),) + places)
        self.steps.append(Step(lift, dt, text or f"The {side} foot lifts and swings toward its "
                               "next footstep while the other leg supports the body"))
        self.feet[side] = np.asarray(ankle, dtype=float)
        self.heading = heading
        both = [self.feet["left"], self.feet["right"]]
        pel = (both[0] + both[1]) / 2 + ANKLE_BACK * forward_of(heading)
        pel[1] = pelvis_height(pel, both, heading)
        arms = self._arm_swing(pel)
        land = Posture({f"hip_{s}": 18, f"knee_{s}": 5, f"hip_{o}": -12, f"knee_{o}": 10,
                        f"sh_{o}": 18 * arms, f"sh_{s}": -18 * arms, "elb_l": 15, "elb_r": 15,
                        "spine": 3},
                       anchor=None, yaw=self._yaw(heading),
                       place=(("pelvis", tuple(pel)), ("left_ankle", tuple(both[0])),
                              ("right_ankle", tuple(both[1]))))
        self.steps.append(Step(land, dt, f"The {side} foot lands on its footstep and the weight "
                               "moves between both feet"))
        self.next_side = other

    def _arm_swing(self, pelvis: np.ndarray) -> float:
        """The share of a walk's arm swing at a step with the pelvis over ``pelvis``."""
        near = self.keep_clear is not None and self.keep_clear.inside(pelvis, NEAR_OBJECT_M)
        return NEAR_ARM_SWING if near else 1.0

    def foot_spot(self, side: str, centre: np.ndarray, heading: float, ground: float = 0.0,
                  half_gap: float = FOOT_HALF_GAP) -> np.ndarray:
        sign = 1.0 if side == "left" else -1.0
        p = centre + sign * half_gap * left_of(heading) - ANKLE_BACK * forward_of(heading)
        p[1] = ground + ANKLE_Y
        return p

    def _walking_step(self, heading: float, advance: float, first: bool) -> None:
        """One footstep ``advance`` m along ``heading`` (the first leans into the walk)."""
        self.path = self.path + advance * forward_of(heading)
        side = self.next_side
        lean = 0.5 * LEG_M * math.sin(math.radians(START_LEAN_DEG)) if first else 0.0
        self.step(side, self.foot_spot(side, self.path, heading), heading,
                  f"The humanoid walks toward the target; the {side} foot steps forward",
                  dt=STEP_IN_PLACE_S if first else WALK_STEP_S, lean_m=lean)

    def walk_to(self, goal: np.ndarray, final_heading: float,
                via: tuple[np.ndarray, ...] | list[np.ndarray] = ()) -> None:
        """Walk the pelvis' ground point through the waypoints ``via`` (without stopping)
        to ``goal`` (agent x, z) and end facing ``final_heading`` with the feet side by side.

        Footsteps are :data:`STEP_M` apart along the path (less while turning by more than
        :data:`TURN_WALKING_DEG`), at the catalogue walk's cadence, shorter over the first
        two steps (leaning into the first) and the last two; at the goal the feet step
        around it by up to :data:`TURN_IN_PLACE_DEG` each until the heading is reached, then
        close."""
        goal = np.array([goal[0], 0.0, goal[2]])
        targets = [np.array([v[0], 0.0, v[2]], dtype=float) for v in via]
        ending = (1.0, *END_REACH)  # the reach of the last full step and of the braking ones
        tail: list[float] = []
        first = True
        for n in range(60):
            while targets and float(np.hypot(*(targets[0] - self.path)[[0, 2]])) < WAYPOINT_M:
                targets.pop(0)  # a waypoint is passed, not stood on
            toward = targets[0] if targets else goal
            dist = float(np.hypot(*(toward - self.path)[[0, 2]]))
            if not targets and dist < 0.08:
                break
            turn = wrap(heading_of(toward - self.path) - self.heading)
            h = wrap(self.heading + float(np.clip(turn, -TURN_WALKING_DEG, TURN_WALKING_DEG)))
            reach = START_REACH[n] if n < len(START_REACH) else 1.0
            sharp = abs(turn) > TURN_WALKING_DEG
            if targets:
                # a sharp turn toward a waypoint is made on the spot, not around it
                advance = 0.0 if sharp else min(STEP_M * reach, dist)
            else:
                if not tail and dist <= STEP_M * sum(ending) and not sharp:
                    # near the goal: what is left in steps shaped like the walk's end
                    tail = [dist * r / sum(ending) for r in ending]
                advance = min(tail.pop(0) if tail else STEP_M * reach, dist)
                if sharp:  # near the goal a turning walk would circle it: turn on the spot
                    advance = 0.0 if dist < 2 * STEP_M else min(0.25, advance)
            self._walking_step(h, advance, first)
            first = False
        self.path = goal
        turn = wrap(final_heading - self.heading)
        if abs(turn) >= 5:
            self.next_side = "left" if turn > 0 else "right"  # lead with the foot on that side
        for _ in range(8):
            turn = wrap(final_heading - self.heading)
            if abs(turn) < 5:
                break
            h = self.heading + float(np.clip(turn, -TURN_IN_PLACE_DEG, TURN_IN_PLACE_DEG))
            side = self.next_side
            self.step(side, self.foot_spot(side, goal, h), h,
                      f"The humanoid turns on the spot; the {side} foot steps around",
                      dt=STEP_IN_PLACE_S)
        for _ in range(2):
            side = self.next_side
            spot = self.foot_spot(side, goal, final_heading)
            if np.linalg.norm(spot - self.feet[side]) > 0.03:
                self.step(side, spot, final_heading,
                          f"The {side} foot closes beside the other; the humanoid stands",
                          dt=STEP_IN_PLACE_S)
            else:
                self.next_side = "left" if side == "right" else "right"


def _seated_ankle(ankle: np.ndarray, seat: np.ndarray, front: np.ndarray) -> np.ndarray:
    """Where a planted ``ankle`` goes once the body sits with level thighs on ``seat`` (its
    top point, facing ``front``): on the floor where the shin reaches it, else hanging as low
    as the shin reaches, and at least :data:`SEATED_FOOT_HANG` up. A seat higher than the
    lower leg is long (the hips 0.065 m above it, shins 0.415 m, ankles 0.081 m high: above
    0.43 m) leaves the feet off the floor, or the thighs would slope down into the seat's
    front edge."""
    hip_y = seat[1] + THIGH_RADIUS
    ahead = float((ankle - seat) @ front) - THIGH_M  # the shin's horizontal reach, from the knee
    drop = math.sqrt(max(SHANK_M ** 2 - max(ahead, 0.0) ** 2, 0.0))
    out = ankle.copy()
    if hip_y - drop > ankle[1]:  # the feet hang: clearly, not as if almost on the floor
        out[1] = max(hip_y - drop, ankle[1] + SEATED_FOOT_HANG)
    return out


def _sit(hint: TaskHint, w: Walker) -> None:
    point = np.array(hint.point)
    front = _flat(hint.approach if hint.approach is not None else w.centre() - point)
    edge = hint.front_edge if hint.front_edge is not None else 0.0
    shift = max(0.0, edge - THIGH_ON_SEAT)  # toward the front of a deep seat
    seat = point + shift * front
    h = heading_of(front)
    stand = point + max(SIT_FEET_AHEAD + shift, edge + SIT_FEET_BEYOND_EDGE) * front
    # the seat from its front edge back to about as far behind the point (its back)
    reach_back = edge if hint.front_edge is not None else OBJECT_RADIUS
    half_w = hint.width / 2 if hint.width is not None else OBJECT_RADIUS
    seat_print = Footprint(point + (edge - reach_back - SEAT_BACK) / 2 * front,
                           front, ((edge + reach_back + SEAT_BACK) / 2, half_w))
    way = route(w.path, stand, front, seat_print)
    w.walk_to(stand, h, via=way[:-1])
    _sit_down(w, seat, front, "the seat", rest=True)


def _sit_down(w: Walker, seat: np.ndarray, front: np.ndarray, what: str, *,
              rest: bool, back_first: float = 0.5) -> np.ndarray:
    """Sit from standing onto ``seat`` (the surface point under the pelvis, agent frame),
    facing ``front``: a crouch that lowers the pelvis back toward it, then seated with level
    thighs resting on the surface (the pelvis :data:`SEAT_CLEARANCE` above it) and the feet
    where the shins reach (:func:`_seated_ankle`); with ``rest``, a keyframe seated upright.
    Returns the seated pelvis's place."""
    feet = (("left_ankle", tuple(w.feet["left"])), ("right_ankle", tuple(w.feet["right"])))
    target = seat + np.array([0.0, SEAT_CLEARANCE, 0.0])
    now = w.centre() + np.array([0.0, PELVIS_Y, 0.0])
    half = now + (target - now) * np.array([back_first, 0.5, back_first])
    half[1] -= 0.03
    w.steps.append(Step(Posture({"hip_l": 45, "hip_r": 45, "knee_l": 50, "knee_r": 50,
                                 "spine": 25, "sh_l": 30, "sh_r": 30}, anchor=None,
                                place=(("pelvis", tuple(half)),) + feet), 0.8,
                        "The humanoid bends the knees and hips, leans forward and lowers the "
                        f"pelvis back toward {what}"))
    sit: dict[str, float] = {"hip_l": 85, "hip_r": 85, "knee_l": 90, "knee_r": 90,
                             "sh_l": 15, "sh_r": 15, "elb_l": 30, "elb_r": 30}
    seated_feet = tuple((name, tuple(_seated_ankle(np.array(p), seat, front)))
                        for name, p in feet)
    w.steps.append(Step(Posture({**sit, "spine": 12}, anchor=None, exact=True,
                                place=(("pelvis", tuple(target)),) + seated_feet), 0.9,
                        f"The humanoid sits down with the pelvis on {what}, hands on the "
                        "thighs"))
    if rest:
        w.steps.append(Step(Posture(sit, anchor=None, exact=True,
                                    place=(("pelvis", tuple(target)),) + seated_feet),
                            0.8, f"The humanoid sits upright on {what} and rests"))
    return target


def _reach(hint: TaskHint, w: Walker) -> None:
    point = np.array(hint.point)
    away = _flat(hint.approach if hint.approach is not None else w.centre() - point)
    h = heading_of(-away)
    edge = hint.table_in if hint.table_in is not None else OBJECT_RADIUS
    clear = REACH_EDGE_CLEAR
    while clear > REACH_EDGE_CLEAR_MIN and reach_lean(edge + clear, float(point[1])) is None:
        clear = max(REACH_EDGE_CLEAR_MIN, clear - 0.01)
    distance = max(REACH_STAND, edge + clear)
    stand = point + distance * away + SHOULDER_SIDE * left_of(h)
    if hint.table_top is not None and hint.table_centre is not None:
        along, across = hint.table_top
        table = Footprint(np.array(hint.table_centre), away, (across / 2, along / 2))
    else:  # a square of the table's edge nearest the object
        table = Footprint(point + (edge - OBJECT_RADIUS) * away, away, (OBJECT_RADIUS,) * 2)
    way = route(w.path, stand, away, table)
    w.keep_clear = table
    w.walk_to(stand, h, via=way[:-1])
    w.keep_clear = None
    need = reach_lean(distance, float(point[1]))
    lean = max(float(np.clip((1.2 - point[1]) * 60.0, 0.0, 35.0)),
               REACH_LEAN_MAX if need is None else need)
    shoulder = w.centre() + np.array([0.0, _SHOULDER_Y, 0.0]) - SHOULDER_SIDE * left_of(h)
    halfway = (shoulder + point) / 2 + np.array([0.0, 0.05, 0.0]) - 0.1 * forward_of(h)
    feet = (("left_ankle", tuple(w.feet["left"])), ("right_ankle", tuple(w.feet["right"])))
    # the fingertip's end sphere rests on the point: the fingers' joint there put the fingers
    # into the object, and the contact clean-up lifted the whole body off the floor to clear them
    touch = ("right_fingertip", tuple(point + np.array([0.0, _FINGERS.radius, 0.0])))
    w.steps.append(Step(Posture({"sh_r": 60, "elb_r": 40, "spine": lean * 0.5, "knee_l": 5,
                                 "knee_r": 5}, anchor="left",
                                place=feet + (("right_fingers", tuple(halfway)),)), 0.7,
                        "The right arm rises toward the object while the torso leans toward it"))
    w.steps.append(Step(Posture({"sh_r": 80, "elb_r": 10, "spine": lean, "sh_l": -10,
                                 "knee_l": 8, "knee_r": 8, "hip_l": 8, "hip_r": 8},
                                anchor="left", place=feet + (touch,)),
                        0.6, "The right fingers touch the target point on the object"))
    w.steps.append(Step(Posture({"sh_r": 80, "elb_r": 10, "spine": lean, "sh_l": -10,
                                 "knee_l": 8, "knee_r": 8, "hip_l": 8, "hip_r": 8},
                                anchor="left", place=feet + (touch,)),
                        0.5, "The right fingers stay on the target"))


def reach_lean(forward: float, height: float) -> float | None:
    """The smallest forward lean of the torso (deg, in whole degrees, at most
    :data:`REACH_LEAN_MAX`) that brings the right shoulder of a body standing upright within
    :data:`REACH_ARM_SHARE` of the arm's length of a point ``forward`` m ahead of the shoulder
    (horizontally) and ``height`` m above the ground (agent frame, y up); None when no lean
    up to the largest does."""
    for deg in range(int(REACH_LEAN_MAX) + 1):
        a = math.radians(deg)
        fwd, up = _SHOULDER_OVER_SPINE * math.sin(a), _SPINE_Y + _SHOULDER_OVER_SPINE * math.cos(a)
        if math.hypot(forward - fwd, up - height) <= REACH_ARM_SHARE * _ARM_M:
            return float(deg)
    return None


def _scoot(w: Walker, sitting: Posture, pelvis: np.ndarray, facing: np.ndarray,
           inward: np.ndarray, distance: float, top: float) -> None:
    """Shift a body sitting with stretched legs (facing ``facing``) ``distance`` (m) sideways
    toward ``inward`` (unit horizontal agent-frame vectors) in scoots of at most
    :data:`SCOOT_M`. Per scoot the torso leans back and the hands go down on the mattress (its
    top at height ``top``) behind the hips, either side of the move's middle; the arms take
    the weight while the pelvis rises :data:`SCOOT_LIFT`, moves and sits down again. A seated
    pelvis pressed on the mattress cannot slide (the tracked lie that slid it to the middle
    line while lying back lay where it sat)."""
    n = math.ceil(distance / SCOOT_M - 1e-9)
    if n <= 0:
        return
    # Full scoots first: the outer hand of the first stays on the mattress (the seat is
    # EDGE_IN from its edge, the hand SCOOT_HAND_OUT out from the middle of the move).
    lengths = [SCOOT_M] * (n - 1) + [distance - SCOOT_M * (n - 1)]
    up = np.array([0.0, SCOOT_LIFT, 0.0])
    back = -SCOOT_HAND_BACK * facing
    out = -SCOOT_HAND_OUT * left_of(heading_of(facing))  # to the body's right
    leaning = replace(sitting, angles={**sitting.angles, "spine": SCOOT_LEAN_DEG})
    at = pelvis
    for length in lengths:
        step = length * inward
        mid = at + step / 2 + back
        hands = (("left_fingers", _on(mid - out, top)), ("right_fingers", _on(mid + out, top)))
        w.steps.append(Step(replace(leaning, place=(("pelvis", tuple(at)),) + hands), 0.4,
                            "The humanoid leans back and puts both hands on the mattress "
                            "behind the hips"))
        for place, dt, text in (
                (at + up, 0.3, "pushes on the hands and lifts the pelvis off the mattress"),
                (at + step + up, 0.35, "moves the lifted pelvis sideways toward the middle "
                 "of the bed"),
                (at + step, 0.3, "sits down again, further in")):
            w.steps.append(Step(replace(leaning, place=(("pelvis", tuple(place)),) + hands), dt,
                                f"The humanoid {text}"))
        at = at + step


def _on(p: np.ndarray, top: float) -> tuple[float, float, float]:
    """A hand's fingers resting on a surface at height ``top`` under ``p`` (agent frame)."""
    return (float(p[0]), top + FINGERS_UP, float(p[2]))


def _lie(hint: TaskHint, w: Walker) -> None:
    head = np.array(hint.point)
    toward = _flat(hint.feet_toward if hint.feet_toward is not None else w.centre() - head)
    side = _flat(hint.approach if hint.approach is not None else np.cross(toward, [0, 1.0, 0]))
    half_w = (hint.width or 1.0) / 2
    top = hint.mattress_y if hint.mattress_y is not None else head[1] - 0.1
    # Sit on the side edge, LIE_ROLL further toward the foot end than the lying pelvis. The
    # body turns on the seat without moving it (a seated body cannot slide on a mattress: the
    # plan that shifted the pelvis 35 % of the way to the middle line while turning lost the
    # tracked pelvis there), then scoots to near the middle line (:func:`_scoot`) and lies
    # back.
    seat = head + (HEAD_TO_PELVIS + LIE_ROLL) * toward + (half_w - EDGE_IN) * side
    seat[1] = top
    h = heading_of(side)
    length = hint.length or 2.0
    centre = head + (length / 2 - PILLOW_IN) * toward
    stand = seat + SIT_FEET_AHEAD * side
    way = route(w.path, stand, side, Footprint(centre, toward, (length / 2, half_w)))
    w.walk_to(stand, h, via=way[:-1])
    seated = _sit_down(w, seat, side, "the edge of the bed", rest=False,
                       back_first=EDGE_SIT_BACK_FIRST)
    on_seat = (("pelvis", tuple(seated)),)
    # Turn on the seat and put the legs on the mattress (a yaw only: the animator's pelvis
    # command applies one rotation, so the turn and the tilt back are separate keyframes),
    # then lie back with the head on the target. Every pose below rests on the bed (MuJoCo's
    # collision: bench/results/2026-12-24-lie-on-the-bed.md): the knees are drawn up before
    # most of the turn so that the feet pass over the mattress's edge (turning the seated legs
    # straight round swept the shins 11 cm through it; turning with the heels on the mattress
    # left the tracked pelvis 22° short of the turn), the hands by the thighs; seated, the
    # legs lie straight on the mattress (hip flexion a little past 90°, feet following the
    # shins, toes up); lying, the pelvis is on the mattress and the upper back and head are
    # raised onto the pillow, the head tilted back onto it (level legs and a straight body
    # sank 4.5 cm into the mattress and 5.5 cm into the pillow, and the contact clean-up
    # lifted the whole reference that far over the bed the simulated body lay on).
    yaw = wrap(heading_of(toward) - w.heading)
    knees_up = Posture({"hip_l": 130, "hip_r": 130, "knee_l": 60, "knee_r": 60, "spine": -5,
                        "sh_l": 10, "sh_r": 10}, anchor=None, yaw=LIE_TURN_FIRST * yaw,
                       place=on_seat)
    w.steps.append(Step(knees_up, LIE_KNEES_UP_S, "The humanoid draws the knees up, lifting "
                        "the feet over the mattress, and starts to turn on the bed"))
    w.steps.append(Step(replace(knees_up, yaw=(1.0 - LIE_TURN_FIRST) * yaw), LIE_TURN_S,
                        "The humanoid turns on the bed to face its foot end, knees drawn up"))
    sitting = Posture({"hip_l": 94, "hip_r": 94, "spine": 5, "sh_l": -20, "sh_r": -20},
                      anchor=None, feet_follow=True, place=on_seat, exact=True)
    w.steps.append(Step(sitting, 0.6, "The humanoid stretches the legs onto the mattress, "
                        "sitting with the legs stretched toward the foot end"))
    # A pause seated before lying back: every angle comes to rest, so the hips straighten as
    # the pelvis tilts back (the knees carried on down from the swing, 12 cm into the mattress).
    w.steps.append(Step(sitting, LIE_PAUSE_S,
                        "The humanoid sits still on the bed, legs stretched"))
    _scoot(w, sitting, seated, toward, -side, half_w - EDGE_IN - SCOOT_KEEP, top)
    lie = Posture({"sh_l": 5, "sh_r": 5, "hip_l": 3, "hip_r": 3, "spine": 24, "chest": -10,
                   "neck": -35}, anchor=None, pitch=-88.0, feet_follow=True, lift=top,
                  place=(("head_centre", (float(head[0]), float("nan"), float(head[2]))),),
                  exact=True)
    w.steps.append(Step(lie, 1.2, "The pelvis tilts 88 degrees backward: the humanoid lies "
                        "back on the bed, upper back and head on the pillow, legs straight"))
    # The tilt sentence is read as a rotation from the current posture: said once only.
    w.steps.append(Step(lie, 0.8, "The humanoid rests lying on its back on the bed"))


def stone_aim(c: np.ndarray, heading: float, length: float, prev: np.ndarray,
              prev_heading: float, prev_size: tuple[float, float] | None) -> float:
    """How far ahead of the stone's top centre ``c`` (m, along ``heading``, deg; the stone
    ``length`` m long) the foot's centre lands: 0, unless the stone or platform it comes from
    (top centre ``prev``, heading ``prev_heading``, ``prev_size`` (length, width) m; None when
    unknown) is higher. That one then hangs over this stone's near part (a steep step down:
    0.4 m at -50° is 0.26 m ahead), where no foot fits: the heel lands just beyond its far
    edge, the toes at most a little over this stone's own far edge."""
    if prev_size is None or prev[1] <= c[1]:
        return 0.0
    turn = math.radians(heading - prev_heading)
    far_edge = (float(np.dot(prev - c, forward_of(heading)))
                + 0.5 * prev_size[0] * abs(math.cos(turn))
                + 0.5 * prev_size[1] * abs(math.sin(turn)))
    lo = far_edge + STONE_EDGE_CLEARANCE + FOOT_HALF_LENGTH
    return max(0.0, min(lo, 0.5 * length - FOOT_HALF_LENGTH + TOES_OVER_EDGE))


def _to_platform_edge(hint: TaskHint, w: Walker) -> None:
    """Step up to the start platform's edge toward stone 1 (both feet, the toes
    :data:`STONE_EDGE_CLEARANCE` short of it, and short of a higher first stone that hangs over
    it), so that the first step onto a stone is no longer than the gap between stones: from the
    platform's centre it would be d + 0.35 m (a step of 0.75 m from standing at d = 0.4).
    Nothing when the platform's size is not known or the feet are within 10 cm of the edge."""
    if hint.platform is None or not hint.stones:
        return
    first = np.array(hint.stones[0])
    h = heading_of(first)
    r = math.radians(h)  # the platform is square to the start heading (agent +z)
    c, s = abs(math.cos(r)), abs(math.sin(r))
    edge = min(0.5 * hint.platform[0] / c if c > 1e-9 else math.inf,
               0.5 * hint.platform[1] / s if s > 1e-9 else math.inf)
    if first[1] > 0.0 and hint.length:
        edge = min(edge, float(np.hypot(first[0], first[2])) - 0.5 * hint.length)
    # the ankle along the heading: the toe tip lies FOOT_CENTRE_AHEAD + FOOT_HALF_LENGTH ahead
    ankle = edge - STONE_EDGE_CLEARANCE - FOOT_CENTRE_AHEAD - FOOT_HALF_LENGTH
    if ankle + ANKLE_BACK < 0.1:
        return
    centre = (ankle + ANKLE_BACK) * forward_of(h)
    for k in range(2):
        side = w.next_side
        w.step(side, w.foot_spot(side, centre, h), h,
               f"The {side} foot steps forward to the edge of the start platform" if k == 0
               else f"The {side} foot joins it at the edge, facing the first stone",
               dt=STEP_IN_PLACE_S)


def _stones(hint: TaskHint, w: Walker) -> None:
    _to_platform_edge(hint, w)
    prev = np.zeros(3)
    prev_h = w.heading
    last = len(hint.stones) - 1
    size = (hint.length, hint.width) if hint.length and hint.width else None
    prev_size = hint.platform
    for i, stone in enumerate(hint.stones):
        c = np.array(stone)
        h = heading_of(c - prev) if np.hypot(*(c - prev)[[0, 2]]) > 1e-6 else w.heading
        side = w.next_side
        sign = 1.0 if side == "left" else -1.0
        aim = stone_aim(c, h, size[0], prev, prev_h, prev_size) if size is not None else 0.0
        ankle = c + (aim - FOOT_CENTRE_AHEAD) * forward_of(h) + sign * 0.05 * left_of(h)
        ankle[1] = c[1] + ANKLE_Y
        # the walk's cadence, slower for the steps longer than a walking one, the first
        # measured from where the feet stand (it starts from standing, without the approach
        # walk's lean: the step onto a stone already carries the pelvis forward)
        start = (prev if i > 0 else (w.feet["left"] + w.feet["right"]) / 2
                 + FOOT_CENTRE_AHEAD * forward_of(h))
        gap = float(np.hypot(*(c - start)[[0, 2]]))
        dt = WALK_STEP_S * math.sqrt(max(1.0, gap / STEP_M))
        # Down onto a stone under the one it leaves: the foot clears that one's edge first.
        swing = {"swing_at": OVERHANG_SWING_AT} if aim > 0 else {}
        w.step(side, ankle, h, f"The {side} foot steps onto stone {i + 1}",
               dt=max(dt, STEP_IN_PLACE_S) if i == 0 else dt, **swing)
        if i == last:
            other = w.next_side
            s2 = 1.0 if other == "left" else -1.0
            spot = c + (aim - FOOT_CENTRE_AHEAD) * forward_of(h) + s2 * 0.13 * left_of(h)
            spot[1] = c[1] + ANKLE_Y
            w.step(other, spot, h, f"The {other} foot joins on the last stone",
                   dt=STEP_IN_PLACE_S, **swing)
        prev, prev_h, prev_size = c, h, size


def plan_task(motion: str, style: Style, hint: TaskHint) -> list[Step] | None:
    """Keyframe steps for ``motion`` under ``hint``, or None when the hint does not apply
    (the catalogue's own steps are used then)."""
    w = Walker()  # the style's tempo is applied to every step below
    if hint.stones:
        _stones(hint, w)
    elif hint.joint == "pelvis" and hint.point is not None and motion == "sit":
        _sit(hint, w)
    elif hint.joint == "head" and hint.point is not None and motion == "lie down":
        _lie(hint, w)
    elif hint.joint in ("right_fingers",) and hint.point is not None and motion == "reach":
        _reach(hint, w)
    else:
        return None
    return [style.apply(s, i) for i, s in enumerate(w.steps)]
