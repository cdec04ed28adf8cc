"""The builtin planner's catalogue: parametric motions and style modifiers.

A :class:`Motion` is a list of keyframe :class:`Step` s (a :class:`~.posture.Posture`, an
interval in seconds and a general description); :class:`Style` s change amplitudes, tempo and
posture. The 12 HumanAct12 actions and the paper's 8 styles are covered, plus stand, squat,
wave, kick, lie down and reach. Instructions are recognised by keywords and synonyms
(:func:`recognise`); anything else is refused with the catalogue listed — this is a baseline
for offline runs and tests, not an open-set model.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from freemotion.agents.builtin.posture import Posture
from freemotion.errors import InputError


class CatalogueError(InputError):
    """An instruction outside the builtin catalogue."""


@dataclass(frozen=True)
class Step:
    posture: Posture
    interval_s: float
    general: str


@dataclass(frozen=True)
class Motion:
    name: str
    pattern: str  # regex of keywords and synonyms
    variants: tuple[tuple[Step, ...], ...]
    summary: str

    def matches(self, text: str) -> bool:
        return re.search(self.pattern, text) is not None


#: Posture angles scaled by a style's amplitude (the rest are offsets/placement). Not the
#: ankles: they pitch the foot against the ground (the heel strikes toes up, the push-off is
#: on the toes) whatever the stride; a flatter foot of a shorter stride came down toes first
#: and skimmed the ground before and after its contacts.
DYNAMIC = ("hip_l", "hip_r", "knee_l", "knee_r", "sh_l", "sh_r", "sh_out_l", "sh_out_r",
           "elb_l", "elb_r", "spine", "spine_twist", "chest", "neck")


@dataclass(frozen=True)
class Style:
    """``tempo`` multiplies intervals (a slow one not those of a flight: a slower runner spends
    longer on the ground, not in the air, and at 1.5 times the run's 0.2 s a thrown pelvis
    rises 11 cm, twice as high); ``amplitude`` multiplies the :data:`DYNAMIC` angles (and
    steps); ``offsets`` are added to every keyframe; ``sway`` alternates a sideways lean (deg)
    and ``bounce`` an extra knee bend (deg) from keyframe to keyframe."""

    name: str
    pattern: str
    phrase: str
    tempo: float = 1.0
    amplitude: float = 1.0
    arm_amplitude: float = 1.0
    offsets: dict[str, float] = field(default_factory=dict)
    sway: float = 0.0
    bounce: float = 0.0

    def apply(self, step: Step, index: int, flight: bool = False) -> Step:
        """``step`` (the ``index``-th) in this style; ``flight``: its interval ends in or starts
        from a keyframe in flight (:attr:`Posture.flight`)."""
        angles: dict[str, float] = {}
        for k, v in step.posture.angles.items():
            scale = self.amplitude * (self.arm_amplitude if k.startswith(("sh", "elb")) else 1.0)
            angles[k] = v * scale if k in DYNAMIC else v
        for k, v in self.offsets.items():
            angles[k] = angles.get(k, 0.0) + v
        sign = 1.0 if index % 2 == 0 else -1.0
        if self.sway:
            angles["spine_side"] = angles.get("spine_side", 0.0) + sign * self.sway
            angles["neck_side"] = angles.get("neck_side", 0.0) - sign * 0.6 * self.sway
        if self.bounce and index % 2 == 0:
            for k in ("knee_l", "knee_r"):
                angles[k] = angles.get(k, 0.0) + self.bounce
        p = step.posture
        posture = replace(p, angles=angles, advance=p.advance * self.amplitude,
                          side=p.side + (sign * 0.04 if self.sway and p.anchor is None else 0.0))
        general = step.general.rstrip(".") + f", {self.phrase}." if self.phrase else step.general
        tempo = min(self.tempo, 1.0) if flight else self.tempo
        return Step(posture, round(step.interval_s * tempo, 3), general)


NEUTRAL = Style("neutral", r"(?!)", "")

STYLES: tuple[Style, ...] = (
    Style("happy", r"happ|joyful|cheerful|excited|glad|joyous", "happily, with bouncy arms",
          tempo=0.9, arm_amplitude=1.4, offsets={"neck": -5, "spine": -3, "elb_l": 15,
                                                 "elb_r": 15}, bounce=8),
    Style("proud", r"proud|confident|arrogant|haught", "proudly, chest up and head high",
          tempo=1.1, offsets={"spine": -8, "chest": -5, "neck": -12}),
    Style("angry", r"angr|furious|\bmad\b|rage|annoyed", "angrily, fast and forceful",
          tempo=0.8, amplitude=1.25, offsets={"spine": 8, "neck": 5, "elb_l": 25, "elb_r": 25}),
    Style("childlike", r"child|\bkids?\b|toddler|little (?:girl|boy)",
          "like a child, bouncy and quick", tempo=0.8, amplitude=1.15, arm_amplitude=1.2,
          offsets={"neck": -5}, bounce=10),
    Style("depressed", r"depress|\bsad|gloom|dejected|upset|miserable",
          "depressed, head down and slow", tempo=1.4, amplitude=0.5,
          offsets={"neck": 30, "spine": 12, "chest": 5}),
    Style("drunk", r"drunk|tipsy|intoxicated|wasted", "like a drunk, swaying from side to side",
          tempo=1.25, amplitude=0.9, offsets={"spine": 5, "hip_out_l": 4, "hip_out_r": 4},
          sway=10),
    Style("old", r"\bold\b|elder|\baged\b|grandp|grandm|senior",
          "like an old person, slow with a bent back", tempo=1.5, amplitude=0.6,
          offsets={"spine": 22, "neck": -8, "knee_l": 10, "knee_r": 10, "hip_l": 6,
                   "hip_r": 6, "elb_l": 15, "elb_r": 15}),
    Style("heavy", r"heav|\bfat\b|overweight|obese|\bbig\b",
          "heavily, with a wide stance and slow steps", tempo=1.3, amplitude=0.8,
          offsets={"hip_out_l": 7, "hip_out_r": 7, "knee_l": 6, "knee_r": 6, "sh_out_l": 15,
                   "sh_out_r": 15, "spine": 4}),
)


def P(anchor: str | None = "left", **kw: Any) -> Posture:  # noqa: N802 - a table helper
    place = {k: kw.pop(k) for k in ("advance", "side", "lift", "yaw", "pitch", "feet_follow",
                                     "flight") if k in kw}
    return Posture(angles=kw, anchor=anchor, **place)


STAND: dict[str, float] = {}
ARMS_REST: dict[str, float] = {}


#: Neutral gaits, chosen against the CMU walks and run (bench/results/2026-12-23-motion.md,
#: 2026-12-24-run-jitter.md, 2026-12-24-run-from-standing.md): a walk of about 1.35 m/s at 120
#: steps/min (1.25 m/s with its shorter first and last steps) and a run that reaches about
#: 2.6 m/s at 150 steps/min from standing over three steps and brakes over three.
WALK_STEP_S = 0.25  # per keyframe on average, two keyframes a step
#: Where in a step (heel strike to the other heel strike) the passing keyframe falls: people
#: pass the feet at the swing leg's mid-swing, 30 % into the gait cycle (the other foot's
#: toe-off at 10 %, its heel strike at 50 %), so 60 % into the step. The pelvis then goes
#: slower from the heel strike to the passing and faster from the passing to the next heel
#: strike, as a walker's centre of mass does; halves of 50 % kept its speed flat within every
#: step (the pelvis's jerk a third of the CMU walk's).
WALK_PASSING_SHARE = 0.6
#: The stance thigh at the passing (deg, negative: back), so the pelvis is a little ahead of
#: the supporting foot and covers about as much of the step before the passing (0.6 of the
#: time) as its even speed gives. Upright, it went 1.0 m/s there and 1.9 m/s into the heel
#: strike (pelvis surge 0.18 against the CMU walk's 0.09); the tracked walk lost no seed of 8
#: with 4° (bench/results/2026-12-25-pelvis-surge.md).
WALK_PASSING_HIP_DEG = -4.0
WALK_STEPS = 5  # full steps between the first (shorter) one and the terminal step
#: The first steps from standing are shorter (gait initiation, as a fraction of a full step):
#: the body cannot reach full speed in one step. A full first stride asked the tracker for more
#: push than the feet can give; reaching full speed in the second step still left the tracked
#: pelvis 0.15-0.25 m behind by the third.
START_REACH = (0.6, 0.85)
#: The last steps are shorter too (gait termination; the last one is the terminal step after
#: which the rear foot closes): people brake over about two steps. Stopping dead at the last
#: passing asked the tracked body to lose 1.3 m/s in 0.15 s, and it pitched forward; braking
#: over one short step still left it 0.24 m past the reference, stumbling on.
END_REACH = (0.8, 0.6)
#: Gait initiation leans the pelvis this far (stance thigh back, deg) ahead of the supporting
#: foot before the first contact, so the pelvis gains speed over two keyframes, not one.
START_LEAN_DEG = 8.0
#: The run: its full steps (a stance and a flight each) between those that speed up and slow
#: down, and the interval between its keyframes (landing, mid-stance, push-off, apex: 0.4 s a
#: step, 150 steps/min as CMU 02_03).
RUN_STEPS = 3
RUN_PHASE_S = 0.1
#: The neutral run's full-step speed (m/s; its full gait cycles go at 2.52, CMU 02_03 2.51):
#: the sampling tracker holds it on about one seed in two, as it holds 2.55 (cycles at 2.45)
#: on seeds its parameters were not chosen on; at 3 m/s it fell 0.5 m behind
#: (2026-12-24-run-from-standing.md, 2026-12-24-swing-paths.md).
RUN_SPEED = 2.62
#: The speed (m/s) of a step at full pace: a stance leg's sweep from landing to push-off
#: carries the pelvis about 0.6 m in the 0.2 s of the stance, and a flight goes as fast.
RUN_SWEEP_SPEED = 3.0
#: The first and the last steps' fractions of the full step (run initiation, braking): a
#: push from standing straight into full-speed flight asked the tracked body for 8 m/s² and
#: it fell behind the reference within a step.
RUN_START_PACE = (0.4, 0.6, 0.8)
RUN_STOP_PACE = (0.75, 0.5)
#: The braking step's time (s) from the last mid-stance to the heel strike ahead: at 0.15 s
#: the pelvis went from 0.15 to 1.5 m/s and back in the last 0.4 s (jitter 600-800 there).
RUN_BRAKE_S = 0.25
#: The last landing before the braking step puts the foot ahead as a step at this pace does
#: (its hip flexion 28° times it), and the body then takes ``RUN_BRAKE_MID_S`` (s) to pass
#: over it: a runner brakes on a foot planted ahead. At the slowing step's own short reach
#: the pelvis was over the foot 7.5 cm after landing at 1.6 m/s, 11 m/s² of braking in 0.1 s,
#: and the tracked run lost a bound there on 2 seeds of 8 (bench/results/2026-12-25-*.md).
RUN_BRAKE_REACH = 0.7
RUN_BRAKE_MID_S = 0.2
#: The body leans forward this far (deg) per unit change of pace over the next step (back
#: when it slows down), at most ``RUN_LEAN_MAX_DEG``: a foot pushes the body forward only from
#: behind its centre of mass, and brakes it only from ahead of it.
RUN_LEAN_PER_PACE = 40.0
RUN_LEAN_MAX_DEG = 6.0
#: The arms swing furthest this long (s) after a push-off, when the legs are furthest apart
#: (at the push-off itself they led the legs by 70° and the arm-leg correlation read -0.2).
RUN_ARM_LAG_S = 0.15
#: The run's arms swing about this shoulder angle by this much (deg), as a cosine over each
#: step: forward at the push-off of the arm's own leg, back at the other's.
ARM_MID_DEG, ARM_SWING_DEG = 2.0, 45.0


def _walk(step: float = 30.0, back: float = 23.0, arm: float = 39.0) -> tuple[Step, ...]:
    def contact(front: str, dt: float, reach: float = 1.0) -> Step:
        f, b = front[0], ("r" if front == "left" else "l")
        stance = "right" if front == "left" else "left"
        return Step(P(stance, **{f"hip_{f}": step * reach, f"knee_{f}": 4, f"ankle_{f}": 8,
                                 f"hip_{b}": -back * reach, f"knee_{b}": 14,
                                 f"ankle_{b}": -14 * reach, f"sh_{b}": arm * reach,
                                 f"sh_{f}": -arm * 0.8 * reach, f"elb_{b}": 25,
                                 f"elb_{f}": 12, "spine": 3}), dt,
                    f"The {front} heel touches the ground one step ahead while the other foot "
                    f"pushes off behind; the arms swing opposite to the legs")

    def passing(swing: str, dt: float, reach: float = 1.0,
                stance_hip: float = WALK_PASSING_HIP_DEG, general: str | None = None) -> Step:
        s, t = swing[0], ("r" if swing == "left" else "l")
        stance = "right" if swing == "left" else "left"
        # The stance thigh at :data:`WALK_PASSING_HIP_DEG`: the pelvis passes the supporting
        # foot just before the passing, and its speed stays nearly even within the step.
        return Step(P(stance, **{f"hip_{s}": 30 * reach, f"knee_{s}": 65 * reach,
                                 f"ankle_{s}": 12, f"hip_{t}": stance_hip, f"knee_{t}": 3,
                                 "elb_l": 15, "elb_r": 15, "spine": 3}), dt,
                    general or f"The {swing} leg swings forward past the standing "
                    f"{'right' if swing == 'left' else 'left'} "
                    f"leg with the knee bent, the body passes over the supporting foot")

    # The first step starts by lifting the right foot with the body already leaning onto the
    # left one, so the pelvis gathers speed before the first contact; the terminal passing
    # lifts the rear foot so that it closes beside the front one in the air, not by sliding.
    steps: list[Step] = [passing("right", 0.35, stance_hip=-START_LEAN_DEG)]
    # One reach per contact: the shorter first steps, the full ones, the shorter last steps.
    reaches = (*START_REACH, *(1.0,) * (WALK_STEPS + 1 - len(START_REACH) - len(END_REACH)),
               *END_REACH)
    front = "right"
    for i, reach in enumerate(reaches):
        front = "right" if i % 2 == 0 else "left"
        rear = "left" if front == "right" else "right"
        steps.append(contact(front, 2 * WALK_STEP_S * (1.0 - WALK_PASSING_SHARE), reach))
        if i < len(reaches) - 1:
            steps.append(passing(rear, 2 * WALK_STEP_S * WALK_PASSING_SHARE))
        else:  # braking: the rear foot lifts only to close, over a longer interval
            steps.append(passing(rear, 1.2 * WALK_STEP_S, 0.6, stance_hip=8.0,
                                 general=f"The body slows down over the {front} foot while "
                                 f"the {rear} foot lifts to come forward"))
    # Both thighs a little back: the pelvis ends over the front of the feet as a standing
    # person's centre of mass is (a few centimetres ahead of the ankles).
    stop = Step(P(front, hip_l=-1, hip_r=-1), 0.4,
                "The lifted foot closes beside the standing one and the humanoid stands upright "
                "with the arms relaxed")
    return (*steps, stop)


def _run(speed: float = RUN_SPEED) -> tuple[Step, ...]:
    """A run from standing to standing at about ``speed`` (m/s): a lean and a short first
    step, steps at :data:`RUN_START_PACE` of the full one, :data:`RUN_STEPS` full steps,
    steps at :data:`RUN_STOP_PACE` and a braking step. Each step is a landing, mid-stance (the
    pelvis at its lowest, the knee most bent), a push-off and the flight's apex,
    :data:`RUN_PHASE_S` apart, so the pelvis sinks and rises within the stance as a runner's
    centre of mass does and flies ballistically between push-off and landing (the apex is
    placed on that arc, :attr:`Posture.flight`). The body leans into a change of pace
    (:data:`RUN_LEAN_PER_PACE`)."""
    arms = {"elb_l": 80, "elb_r": 80, "spine": 8}
    phase_s = RUN_PHASE_S
    step_s = 4 * phase_s
    full = speed / RUN_SWEEP_SPEED  # the full step's pace; shorter steps scale sweep and flight

    def arm(t: float) -> float:
        """Shoulder angle (deg) of the arm that swings forward with a push-off, ``t`` s after
        it (furthest forward :data:`RUN_ARM_LAG_S` after it)."""
        return ARM_MID_DEG + ARM_SWING_DEG * math.cos(math.pi * (t - RUN_ARM_LAG_S) / step_s)

    def swing_arms(f: str, b: str, t: float) -> dict[str, float]:
        """Shoulders ``t`` s after the push-off of ``b``'s leg: its arm forward, ``f``'s back."""
        return {f"sh_{f}": arm(t), f"sh_{b}": 2 * ARM_MID_DEG - arm(t)}

    # A short step (``short``: 1 - its pace over the full step's) stays lower at its push-off
    # and passes its mid-stance a little further ahead, so that the pelvis keeps an even pace
    # through the stance (the jitter of the steps that speed up: 354 -> 253; on the steps that
    # slow down, the pelvis stood still over the last landing foot and then lurched 0.2 m in
    # 0.15 s into the braking step).
    def apex(front: str, pace: float, pitch: float) -> Step:
        f, b = front[0], ("r" if front == "left" else "l")
        return Step(P(None, advance=RUN_SWEEP_SPEED * pace * phase_s, pitch=pitch, flight=True,
                      **{f"hip_{f}": 35 * pace, f"knee_{f}": 35, f"hip_{b}": -15 * pace,
                         f"knee_{b}": 60, **swing_arms(b, f, phase_s), **arms}), phase_s,
                    f"Both feet are off the ground in the flight phase, the {front} knee "
                    f"drives forward and the rear heel folds up")

    def land(front: str, pace: float, pitch: float, dt: float = phase_s,
             reach: float | None = None) -> Step:
        f, b = front[0], ("r" if front == "left" else "l")
        return Step(P(None, advance=RUN_SWEEP_SPEED * pace * dt, pitch=pitch,
                      **{f"hip_{f}": 28 * (pace if reach is None else reach), f"knee_{f}": 14,
                         f"ankle_{f}": 5,
                         f"hip_{b}": -8 * pace, f"knee_{b}": 90,
                         **swing_arms(b, f, 2 * phase_s), **arms}), dt,
                    f"Running: the {front} foot lands a little ahead of the body, the knee "
                    f"slightly bent, the rear heel folded up; the arms pump opposite to the legs")

    def mid(front: str, pace: float, pitch: float, short: float, dt: float = phase_s) -> Step:
        f, b = front[0], ("r" if front == "left" else "l")
        return Step(P(front, pitch=pitch, **{f"hip_{f}": 20 - 9 * short, f"knee_{f}": 40,
                                             f"ankle_{f}": 0, f"hip_{b}": 22 * pace,
                                             f"knee_{b}": 100, **swing_arms(b, f, 3 * phase_s),
                                             **arms}), dt,
                    f"Mid-stance: the body passes over the flat {front} foot, its knee bent "
                    f"most, as the other leg swings through folded")

    def push(front: str, pace: float, pitch: float, short: float) -> Step:
        f, b = front[0], ("r" if front == "left" else "l")
        return Step(P(front, pitch=pitch, **{f"hip_{f}": -20 * pace, f"knee_{f}": 10 + 20 * short,
                                             f"ankle_{f}": -25, f"hip_{b}": 45 * pace,
                                             f"knee_{b}": 80, **swing_arms(f, b, 0.0),
                                             **arms}), phase_s,
                    f"The {front} leg extends behind and pushes off from the toes while the "
                    f"other thigh drives forward and up")

    paces = tuple(full * p for p in (*RUN_START_PACE, *(1.0,) * RUN_STEPS, *RUN_STOP_PACE))
    # The pace at each keyframe of the steps (four a step, changing linearly from a step's to
    # the next's), and the lean at each from its change over the next step: a lean that
    # jumped from step to step turned the body about its anchored foot and jerked the pelvis
    # back 0.1 m.
    after = (*paces[1:], paces[-1] / 2)  # the braking step: half the last step
    at = np.concatenate([np.linspace(a, b, 4, endpoint=False)
                         for a, b in zip(paces, after, strict=True)])
    ahead = np.concatenate([at[4:], np.full(4, after[-1])])
    lean = np.clip(RUN_LEAN_PER_PACE * (ahead - at), -RUN_LEAN_MAX_DEG, RUN_LEAN_MAX_DEG)
    # Run initiation: lean onto the left foot while the right knee comes up, and a short first
    # step.
    steps: list[Step] = [
        Step(P("left", pitch=float(lean[0]) / 2, **{"hip_r": 30, "knee_r": 60, "ankle_r": 5,
                                                     "hip_l": -START_LEAN_DEG, "knee_l": 10,
                                                     "sh_l": 25, "sh_r": -20, **arms}), 0.45,
             "The humanoid leans forward onto the left foot and the right knee comes up to "
             "start running")]
    front = "right"
    steps.append(land(front, paces[0], float(lean[0]), 0.2))
    for i in range(len(paces)):
        nxt = "left" if front == "right" else "right"
        k = 4 * i
        steps += [mid(front, float(at[k]), float(lean[k]), 1 - float(at[k]) / full),
                  push(front, float(at[k + 1]), float(lean[k + 1]), 1 - float(at[k + 1]) / full),
                  apex(nxt, float(at[k + 2]), float(lean[k + 2])),
                  land(nxt, float(at[k + 3]), float(lean[k + 3]),
                       reach=RUN_BRAKE_REACH if i == len(paces) - 1 else None)]
        front = nxt
    # Braking (a runner stops over a step, not on the landing foot): after the slower last
    # steps the body passes over the last landing foot while the rear leg swings through,
    # the rear heel touches down a step as short as the last ahead, and the other foot lifts
    # to close.
    s, r = front[0], ("r" if front == "left" else "l")
    other = "right" if front == "left" else "left"
    last = paces[-1] / full
    steps += [
        mid(front, paces[-1], float(lean[-1]), 1 - last, RUN_BRAKE_MID_S),
        Step(P(front, **{f"hip_{r}": 30 * last, f"knee_{r}": 5, f"ankle_{r}": 8,
                         f"hip_{s}": -20 * last, f"knee_{s}": 10, f"ankle_{s}": -20 * last,
                         "elb_l": 40, "elb_r": 40, "spine": 4}), RUN_BRAKE_S,
             f"The {other} heel touches the ground a short step ahead, braking"),
        Step(P(other, **{f"hip_{s}": 12, f"knee_{s}": 25, f"ankle_{s}": 12, f"hip_{r}": 8,
                         f"knee_{r}": 3, "elb_l": 15, "elb_r": 15, "spine": 3}), 0.25,
             f"The body comes to rest over the {other} foot while the {front} foot lifts to "
             "come forward"),
        Step(P(other, hip_l=-1, hip_r=-1), 0.4,
             "The lifted foot closes beside the standing one and the humanoid stands upright"),
    ]
    return tuple(steps)


def _jump(advance: float = 0.0) -> tuple[Step, ...]:
    return (
        Step(P("left", hip_l=55, hip_r=55, knee_l=85, knee_r=85, spine=35, sh_l=-40, sh_r=-40,
               elb_l=10, elb_r=10), 0.5,
             "The humanoid crouches to prepare the jump, knees and hips bent, arms swung back"),
        Step(P("left", ankle_l=-25, ankle_r=-25, sh_l=150, sh_r=150, spine=5), 0.2,
             "The humanoid pushes off, legs extended, rising onto the toes with the arms swinging "
             "up"),
        Step(P(None, advance=advance, flight=True, hip_l=35, hip_r=35, knee_l=60,
               knee_r=60, sh_l=120, sh_r=120, spine=10), 0.25,
             "The humanoid is in the air at the top of the jump with the knees tucked"),
        Step(P(None, advance=advance * 0.3, hip_l=45, hip_r=45, knee_l=70, knee_r=70, spine=25,
               sh_l=40, sh_r=40, elb_l=20, elb_r=20), 0.25,
             "The humanoid lands softly on both feet, knees bent to absorb the impact"),
        Step(P("left"), 0.5, "The humanoid straightens up and stands with the arms relaxed"),
    )


def _hand_to_mouth(head_back: float, rest_elbow: float) -> tuple[Step, ...]:
    return (
        Step(P("left", sh_r=50, sh_out_r=8, elb_r=140), 0.8,
             "The right hand rises to the mouth, the elbow bent and close to the body"),
        Step(P("left", sh_r=62, sh_out_r=8, elb_r=145, neck=-head_back), 0.7,
             "The right hand stays at the mouth while the head tilts"),
        Step(P("left", sh_r=25, elb_r=rest_elbow), 0.6,
             "The right hand lowers to the front of the belly"),
        Step(P("left", sh_r=50, sh_out_r=8, elb_r=140, neck=-head_back * 0.5), 0.6,
             "The right hand rises to the mouth again"),
        Step(P("left"), 0.7, "The right arm lowers and the humanoid stands relaxed"),
    )


def _warm_up_horizontal() -> tuple[Step, ...]:
    return (
        Step(P("left", sh_out_l=75, sh_out_r=75), 0.8,
             "Both arms extend horizontally to the sides at shoulder height"),
        Step(P("left", sh_out_l=75, sh_out_r=75, spine_twist=30), 0.8,
             "With the arms extended the torso twists to the left"),
        Step(P("left", sh_out_l=75, sh_out_r=75, spine_twist=-30), 1.0,
             "With the arms extended the torso twists to the right"),
        Step(P("left", sh_out_l=75, sh_out_r=75), 0.8,
             "The torso turns back to the front, arms still horizontal"),
        Step(P("left"), 0.8, "The arms lower to the sides and the humanoid stands relaxed"),
    )


def _warm_up_vertical() -> tuple[Step, ...]:
    return (
        Step(P("left", sh_l=160, sh_r=160), 0.8, "Both arms swing forward and up above the head"),
        Step(P("left", sh_l=-35, sh_r=-35, knee_l=15, knee_r=15, hip_l=10, hip_r=10), 0.8,
             "The arms swing down and back while the knees bend slightly"),
        Step(P("left", sh_l=160, sh_r=160), 0.8, "The arms swing up above the head again"),
        Step(P("left"), 0.8, "The arms come down to the sides and the humanoid stands relaxed"),
    )


MOTIONS: tuple[Motion, ...] = (
    Motion("turn steering wheel", r"steer|wheel|\bdriv", (
        (Step(P("left", sh_l=60, sh_r=60, elb_l=50, elb_r=50, sh_out_l=5, sh_out_r=5), 0.7,
              "Both hands reach forward and hold a steering wheel at chest height"),
         Step(P("left", sh_l=78, sh_r=42, elb_l=55, elb_r=45, spine_twist=-4), 0.7,
              "The hands turn the wheel to the right: the left hand rises, the right lowers"),
         Step(P("left", sh_l=42, sh_r=78, elb_l=45, elb_r=55, spine_twist=4), 0.9,
              "The hands turn the wheel to the left: the right hand rises, the left lowers"),
         Step(P("left", sh_l=60, sh_r=60, elb_l=50, elb_r=50), 0.6,
              "The wheel is back in the centre, both hands level"),
         Step(P("left"), 0.7, "The hands let go and the arms rest at the sides")),),
        "both hands turn a steering wheel right, then left"),
    Motion("lift dumbbell", r"dumbbell|barbell|weights?\b|bicep|\bcurl|\blift", (
        (Step(P("left", elb_l=130, elb_r=130, sh_l=10, sh_r=10, knee_l=5, knee_r=5), 0.8,
              "Both forearms curl the dumbbells up to the shoulders, elbows by the sides"),
         Step(P("left", elb_l=10, elb_r=10, knee_l=5, knee_r=5), 0.8,
              "The dumbbells lower until the arms are almost straight"),
         Step(P("left", elb_l=130, elb_r=130, sh_l=10, sh_r=10, knee_l=5, knee_r=5), 0.8,
              "The dumbbells curl up again"),
         Step(P("left"), 0.8, "The arms lower and the humanoid stands relaxed")),),
        "two dumbbell curls"),
    Motion("warm up", r"warm[\s_-]*up|warmup|stretch|exercis|calisthen",
           (_warm_up_horizontal(), _warm_up_vertical()),
           "arms extended horizontally with torso twists, or arms swung vertically"),
    Motion("lie down", r"\blie\b|\blies\b|\blying\b|\blay\b(?!\s+up)|\blays\b|reclin", (
        (Step(P("left", hip_l=80, hip_r=80, knee_l=115, knee_r=115, spine=40, sh_l=40,
                sh_r=40), 1.0, "The humanoid crouches down low, hands forward"),
         Step(P(None, advance=0.0, hip_l=85, hip_r=85, knee_l=25, knee_r=25, spine=5, sh_l=-25,
                sh_r=-25), 1.0,
              "The humanoid sits on the ground with the legs stretched forward and the hands "
              "behind"),
         Step(P(None, pitch=-88, feet_follow=True, sh_l=5, sh_r=5), 1.2,
              "The pelvis tilts 88 degrees backward and the humanoid lies on its back, legs "
              "straight and arms along the body")),),
        "crouch, sit on the ground, lie on the back"),
    Motion("sit", r"\bsit|\bsat\b|chair|\bseat|bench|stool", (
        (Step(P("left", hip_l=40, hip_r=40, knee_l=45, knee_r=45, spine=25, sh_l=30, sh_r=30),
              0.7, "The humanoid bends the knees and hips and leans forward to sit down"),
         Step(P("left", hip_l=85, hip_r=85, knee_l=90, knee_r=90, spine=15, sh_l=15, sh_r=15,
                elb_l=30, elb_r=30), 0.8,
              "The humanoid sits, thighs horizontal, knees bent 90 degrees, hands on the thighs"),
         Step(P("left", hip_l=85, hip_r=85, knee_l=90, knee_r=90, sh_l=15, sh_r=15, elb_l=30,
                elb_r=30), 0.8, "The humanoid sits upright and rests")),),
        "sit down on a seat"),
    Motion("reach", r"reach|grab|\bpick|touch", (
        (Step(P("left", sh_r=88, elb_r=5, spine=20, sh_l=-10, knee_l=8, knee_r=8, hip_l=8,
                hip_r=8), 0.8, "The humanoid leans forward and reaches out with the right hand"),
         Step(P("left", sh_r=95, elb_r=0, spine=25, sh_l=-10, knee_l=8, knee_r=8, hip_l=8,
                hip_r=8), 0.5, "The right hand stretches a little further to touch the target"),
         Step(P("left"), 0.8, "The humanoid straightens up and lowers the arm")),),
        "reach forward with the right hand"),
    Motion("phone", r"phone|\bcall|cellphone|mobile", (
        (Step(P("left", sh_r=25, sh_out_r=35, elb_r=150, neck_side=-8), 0.8,
              "The right hand raises a phone to the right ear"),
         Step(P("left", sh_r=25, sh_out_r=35, elb_r=150, neck_side=-8, neck=8, neck_turn=-10),
              1.0, "The humanoid talks on the phone, head slightly down and turned"),
         Step(P("left"), 0.8, "The right arm lowers and the humanoid stands relaxed")),),
        "hold a phone to the ear"),
    Motion("drink", r"drink|\bsip|\bcup\b|glass|bottle", (_hand_to_mouth(20, 80),),
           "raise a cup to the mouth twice"),
    Motion("eat", r"\beat|\bate\b|food|\bbite|snack|meal", (_hand_to_mouth(-10, 100),),
           "bring food to the mouth twice, head slightly down"),
    Motion("boxing", r"\bbox|punch|\bjab|fight|spar", (
        (Step(P("left", sh_l=55, sh_r=55, sh_out_l=10, sh_out_r=10, elb_l=120, elb_r=120,
                knee_l=15, knee_r=15, hip_l=10, hip_r=10, spine=10), 0.5,
              "The humanoid raises the fists in a boxing guard, knees slightly bent"),
         Step(P("left", sh_l=85, sh_r=55, elb_l=10, elb_r=120, sh_out_r=10, knee_l=15,
                knee_r=15, hip_l=10, hip_r=10, spine=10, spine_twist=-12), 0.25,
              "The left fist jabs straight forward while the right guards the chin"),
         Step(P("left", sh_l=55, sh_r=55, sh_out_l=10, sh_out_r=10, elb_l=120, elb_r=120,
                knee_l=15, knee_r=15, hip_l=10, hip_r=10, spine=10), 0.25,
              "The left fist returns to the guard"),
         Step(P("left", sh_l=55, sh_r=85, elb_l=120, elb_r=10, sh_out_l=10, knee_l=15,
                knee_r=15, hip_l=10, hip_r=10, spine=10, spine_twist=15), 0.25,
              "The right fist punches forward with the torso turning into the cross"),
         Step(P("left", sh_l=55, sh_r=55, sh_out_l=10, sh_out_r=10, elb_l=120, elb_r=120,
                knee_l=15, knee_r=15, hip_l=10, hip_r=10, spine=10), 0.3,
              "Both fists are back in the guard"),
         Step(P("left"), 0.6, "The humanoid lowers the fists and stands relaxed")),),
        "guard, left jab, right cross"),
    # Sports synonyms (the paper's Olympic sports that are throws): explicit, see docs/tasks.md.
    Motion("throw", r"throw|threw|toss|hurl|\bpitch|javelin|discus|frisbee|handball", (
        (Step(P("right", sh_r=-30, sh_out_r=70, elb_r=90, sh_l=60, spine_twist=-25, spine=-5),
              0.7, "The right arm winds up behind the head while the left arm points forward and "
                   "the torso turns to the right"),
         # The stepping foot lifts on its way (a swing, not a slide along the ground)
         Step(P("right", hip_l=35, knee_l=50, ankle_l=10, hip_r=-5, knee_r=10, sh_r=-30,
                sh_out_r=70, elb_r=90, sh_l=55, spine_twist=-22), 0.2,
              "The left knee lifts as the left foot swings forward, the arm still cocked"),
         Step(P("right", hip_l=22, knee_l=10, hip_r=-12, knee_r=10, sh_r=-30, sh_out_r=70,
                elb_r=90, sh_l=50, spine_twist=-20), 0.2,
              "The left foot steps forward with the throwing arm still cocked back"),
         Step(P("left", hip_l=15, knee_l=15, hip_r=-20, knee_r=15, ankle_r=-15, sh_r=130,
                elb_r=15, sh_l=-10, spine_twist=20, spine=20), 0.2,
              "The right arm whips forward over the shoulder and releases the ball"),
         Step(P("left", hip_l=15, knee_l=20, hip_r=-20, knee_r=20, ankle_r=-15, sh_r=40,
                elb_r=15, spine_twist=25, spine=30), 0.3,
              "The throwing arm follows through down across the body, torso bent forward"),
         Step(P("left", hip_l=10, knee_l=12, hip_r=25, knee_r=50, ankle_r=5, sh_r=10,
                spine=12), 0.35,
              "The right foot swings forward, its knee lifting, as the torso comes up"),
         Step(P("left"), 0.4, "The humanoid recovers and stands upright")),),
        "wind up, step, overhand throw, follow through"),
    # Sports synonyms (kicking sports): explicit, see docs/tasks.md.
    Motion("kick", r"kick|taekwondo|football|soccer", (
        (Step(P("left", hip_r=60, knee_r=90, sh_l=40, sh_r=40, elb_l=90, elb_r=90), 0.45,
              "The right knee lifts high in a chamber, the arms up in a guard"),
         Step(P("left", hip_r=80, knee_r=0, ankle_r=-20, spine=-10, sh_l=40, sh_r=40, elb_l=90,
                elb_r=90), 0.2, "The right leg snaps forward in a front kick"),
         Step(P("left", hip_r=60, knee_r=90, sh_l=40, sh_r=40, elb_l=90, elb_r=90), 0.25,
              "The right leg retracts to the chamber"),
         Step(P("left"), 0.5, "The right foot returns to the ground beside the left")),),
        "a right front kick"),
    Motion("jump", r"jump|\bhop|leap", (_jump(),), "crouch, take off, flight, landing"),
    Motion("run", r"\brun|\bjog|sprint|dash", (_run(),),
           "a run from standing: three steps to speed up, three full ones, three to stop"),
    Motion("walk", r"walk|stroll|march|\bstep|strut|stride|wander|\bpace", (_walk(),),
           "two walking cycles forward, then the feet close"),
    Motion("squat", r"squat|crouch|knee bend|deep knee", (
        (Step(P("left", hip_l=90, hip_r=90, knee_l=110, knee_r=110, spine=35, sh_l=80, sh_r=80),
              0.9, "The humanoid squats down, thighs horizontal, arms stretched forward"),
         Step(P("left"), 0.9, "The humanoid stands back up"),
         Step(P("left", hip_l=90, hip_r=90, knee_l=110, knee_r=110, spine=35, sh_l=80, sh_r=80),
              0.9, "The humanoid squats down again"),
         Step(P("left"), 0.9, "The humanoid stands back up with the arms relaxed")),),
        "two squats"),
    Motion("wave", r"wave|waving|greet|hello|\bhi\b|goodbye|bye", (
        (Step(P("left", sh_out_r=130, elb_r=40), 0.6,
              "The right arm rises sideways above the shoulder with the elbow bent"),
         Step(P("left", sh_out_r=145, elb_r=10), 0.3, "The right hand waves outward"),
         Step(P("left", sh_out_r=125, elb_r=60), 0.3, "The right hand waves inward"),
         Step(P("left", sh_out_r=145, elb_r=10), 0.3, "The right hand waves outward again"),
         Step(P("left"), 0.6, "The right arm lowers to the side")),),
        "raise the right hand and wave"),
    Motion("stand", r"\bstand|\bidle|\bstill\b|\bstay|\bwait", (
        (Step(P("left", spine_side=3, neck=5, hip_out_l=2), 1.0,
              "The humanoid stands and shifts its weight slightly to the left"),
         Step(P("left"), 1.0, "The humanoid stands upright and still")),),
        "stand and shift the weight"),
)


def catalogue_text() -> str:
    """The catalogue as one line (for error messages and docs)."""
    return ("motions: " + ", ".join(m.name for m in MOTIONS) + "; styles: "
            + ", ".join(s.name for s in STYLES))


def recognise(instruction: str) -> tuple[Motion, Style]:
    """The catalogue motion and style an instruction asks for.

    Raises:
        CatalogueError: no motion of the catalogue is recognised.
    """
    text = " " + re.sub(r"[_\s]+", " ", instruction.lower()) + " "
    motion = next((m for m in MOTIONS if m.matches(text)), None)
    if motion is None:
        raise CatalogueError(
            f"the builtin planner does not know the motion {instruction.strip()!r}: it is an "
            f"offline baseline with a fixed catalogue ({catalogue_text()}); configure a "
            "multimodal model with --llm (e.g. openai:gpt-4o) for open-set instructions")
    style = next((s for s in STYLES if re.search(s.pattern, text)), NEUTRAL)
    return motion, style


def plan_steps(instruction: str, variant: int = 0) -> tuple[Motion, Style, list[Step]]:
    """The styled keyframe steps of an instruction (``variant`` picks among the motion's
    variants, modulo their number)."""
    motion, style = recognise(instruction)
    steps = motion.variants[variant % len(motion.variants)]
    forward = re.search(r"forward|over|across|ahead|long jump", instruction.lower())
    if motion.name == "jump" and forward:
        steps = _jump(advance=0.5)
    return motion, style, [style.apply(s, i, s.posture.flight
                                       or (i > 0 and steps[i - 1].posture.flight))
                           for i, s in enumerate(steps)]
