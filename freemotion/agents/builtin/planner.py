"""The ``builtin`` chat model: an offline, deterministic procedural planner.

It answers the two agents' prompts the way a multimodal model would, in their text formats:

* **designer** prompts: it recognises the instruction (:func:`.catalog.recognise`), plans the
  styled keyframes as target poses (:class:`.posture.PostureBuilder`), and answers keyframe
  *k* (counted from its earlier answers in the conversation) with an analysis and a
  ``[Start of description] … [End of description]`` block — general and body-part
  descriptions, whose target joint positions are written out (``left_knee at [x, y, z]``),
  the pelvis movement measured from the coordinates in the prompt, and the interval — and
  with "Done" after the last one.
* **director** prompts (a long instruction): it splits the instruction at its sequence words
  and commas ("…, then …", "after that"), recognises a catalogue motion in each part (a part
  it cannot tell is kept with the one before), carries the subject ("an old man") to the later
  parts, and answers the plan with each part's catalogue duration and its last posture as the
  transition. Its designer then plans each part from where the one before ended (the pelvis
  position and heading read from the coordinates of the designer's first prompt).
* **animator** prompts: it reads its part, the targets in the part's description and the
  current joint coordinates *from the prompt text* (the first turn, then each feedback), and
  answers one command toward the targets (joint movements down the chain, an end-effector
  movement when a joint cannot get there or a hand is not yet within
  :data:`FINE_TOLERANCE_M`, pelvis movement with the planted feet as support points), or
  "Done" once every target is within :data:`TOLERANCE_M`.

With a task text in the designer prompt ("Requirement of the task: …": a contact pair or
stepping stones) the keyframes come from :mod:`.taskplan` instead: footsteps to the object or
over the stones, then the contact.

Nothing is shared with the session but text, so parsing, commands and IK are exercised for
real. Variants and small amplitude changes come from the request's seed unless the temperature
is 0. It is a baseline for a fixed catalogue, not an open-set model.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence
from functools import lru_cache

import numpy as np
from scipy.spatial.transform import Rotation

from freemotion.agents.builtin.catalog import CatalogueError, Step, catalogue_text, plan_steps
from freemotion.agents.builtin.posture import (
    PostureBuilder,
    ballistic_flights,
    takeoff_velocity,
)
from freemotion.agents.builtin.taskplan import parse_hint, plan_task
from freemotion.agents.coordinates import format_vector, parse_joint_coordinates
from freemotion.agents.spec import (
    DESCRIBED_PARTS,
    PART_LABELS,
    DesignDone,
    KeyframeSpec,
    PelvisMovement,
    PelvisRotation,
)
from freemotion.body.frames import agent_to_mj, quat_xyzw_to_wxyz, rotmat_agent_to_mj
from freemotion.body.pose import Pose
from freemotion.body.skeleton import SKELETON
from freemotion.commands import CommandError, format_command, parse_command, part_commands
from freemotion.commands.types import (
    Command,
    EndEffectorMovement,
    JointMovement,
    JointRoll,
    PelvisWithoutSupport,
    PelvisWithSupport,
)
from freemotion.llm import ChatModel, Completion, GenerationParams, LLMResponseError, Message


def _vec3(v: np.ndarray, digits: int) -> tuple[float, float, float]:
    """A command's 3-vector, rounded to ``digits`` decimals."""
    x, y, z = (round(float(c), digits) for c in v)
    return (x, y, z)


#: Picture side (px) for runs with this planner: it reads the coordinates in the prompts, not
#: the pictures, so small renders are enough (the tasks and batches use it).
PICTURE_PX = 96
#: A target counts as reached within this distance (metres) …
TOLERANCE_M = 0.02
#: … these joints' within this one: a hand's wrist and fingers (what reaches and touches: the
#: fingers' joint left 2 cm off put the fingertip 1.0–1.5 cm from a reached object; an
#: arm's end-effector movement then brings the fingers there) and the upper chest, on which
#: the neck and head ride (9 mm off there put the neck 4.7 cm and the head 3.6 cm from their
#: places lying on a bed). (The feet are placed on the ground by the contact clean-up.)
FINE_TOLERANCE_M = 0.005
FINE_JOINTS = ("left_wrist", "left_fingers", "right_wrist", "right_fingers", "upper_chest")
#: Joint movements tried per joint before moving on.
TRIES_PER_JOINT = 2
#: An ankle below this height (m) is planted: a support point of the pelvis command, unless
#: the pelvis's move takes its hip further from it than this share of the straight leg (the
#: rear foot of a step, which lifts: as a support it would stretch the leg and twist it).
PLANTED_ANKLE_M = 0.15
SUPPORT_REACH = 0.98
#: Joints whose targets each part chases, proximal first (their parents are in the part).
PART_TARGETS: dict[str, tuple[str, ...]] = {
    part: part_commands(part)[0].choices for part in DESCRIBED_PARTS}

_INSTRUCTION = re.compile(r"The motion needs to do is:\s*(.*?)\.\s*The current posture",
                          re.DOTALL)
_TASK = re.compile(r"Requirement of the task:\s*(.*?)\s*The motion needs to do is:", re.DOTALL)
_PART = re.compile(r"adjust the humanoid's (.+?) pose")
_GENERAL = re.compile(r"The general target pose description is:\s*(.*?)\s*The partial "
                      r"description of his", re.DOTALL)
_PARTIAL = re.compile(r"The partial description of his .+? is:\s*(.*?)\s*The humanoid's current "
                      r"joint list", re.DOTALL)
_TARGET = re.compile(r"\b([a-z_]+) at \[([^\]]+)\]")
_PITCH = re.compile(r"pelvis tilts (\d+(?:\.\d+)?) degrees (backward|forward)", re.IGNORECASE)
_MOVE = re.compile(r"moves\s+(.*?)(?:\.\s|\.$)", re.DOTALL)
_DIRECTED = re.compile(r"The motion needs to do is:\s*(.*?)\.?\s*$", re.DOTALL)
#: Where a long instruction is cut into parts: sequence words, commas, semicolons, sentences.
_CLAUSE_CUT = re.compile(r"\s*(?:[,;]\s*(?:and\s+)?(?:then\b|after\s+that\b|afterwards\b|"
                         r"finally\b)?|\.\s+|\s+(?:and\s+)?then\b|\s+after\s+that\b|"
                         r"\s+afterwards\b|\s+followed\s+by\b|\s+finally\b)\s*,?\s*",
                         re.IGNORECASE)
_SUBJECT = re.compile(r"^\s*((?:an?|the)\s+(?:[a-z-]+\s+){0,3}?(?:person|man|woman|humanoid|"
                      r"boy|girl|child|kid|player|lady|guy|figure|people))\b", re.IGNORECASE)
_ARTICLE = re.compile(r"^\s*(?:an?|the|he|she|they|it)\b", re.IGNORECASE)
#: A segment starting this close (m, deg) to the initial standing pose plans from it exactly.
_START_EPS_M = 0.01
_START_EPS_DEG = 0.5


def _words(deg: float, pos: str, neg: str) -> str | None:
    if abs(deg) < 3:
        return None
    return f"{pos if deg > 0 else neg} about {abs(deg):.0f} degrees"


class BuiltinPlanner(ChatModel):
    """See the module docstring. ``name`` is ``"builtin"``."""

    def __init__(self, name: str = "builtin") -> None:
        self.name = name
        self.builder = PostureBuilder()
        # A cache per planner (not on the method, which would keep every planner alive).
        self._plan = lru_cache(maxsize=64)(self._make_plan)

    # --- dispatch ----------------------------------------------------------------------------
    def complete(self, messages: Sequence[Message], params: GenerationParams) -> Completion:
        first = next((m.text for m in messages if m.role == "user"), "")
        if "human motion animation designer" in first:
            text = self._designer(messages, params)
        elif "human motion director" in first:
            text = self._director(first)
        elif "humanoid motion animator" in first:
            text = self._animator(messages)
        else:
            raise LLMResponseError("the builtin planner only answers FreeMotion's director, "
                                   "keyframe designer and animator prompts")
        return Completion(text=text, model=self.name, input_tokens=sum(
            len(m.text.split()) for m in messages), output_tokens=len(text.split()),
            latency_s=0.0, cached=False, attempts=0, stop_reason="stop")

    # --- director ----------------------------------------------------------------------------
    def _director(self, prompt: str) -> str:
        m = _DIRECTED.search(prompt)
        instruction = m.group(1).strip() if m else ""
        parts: list[str] = []
        for piece in (p.strip() for p in _CLAUSE_CUT.split(instruction)):
            if not piece:
                continue
            try:
                plan_steps(piece)
            except CatalogueError:  # not a motion of its own: part of the one before
                if parts:
                    parts[-1] = f"{parts[-1]}, {piece}"
                    continue
            parts.append(piece)
        subject = _SUBJECT.match(parts[0]) if parts else None
        if subject is not None:
            parts = [parts[0]] + [p if _ARTICLE.match(p) else f"{subject.group(1)} {p}"
                                  for p in parts[1:]]
        lines, names = [], []
        for i, part in enumerate(parts, start=1):
            try:
                motion, style, steps = plan_steps(part)
            except CatalogueError:
                raise LLMResponseError(
                    f"the builtin planner does not know the motion {part!r}: it is an offline "
                    f"baseline with a fixed catalogue ({catalogue_text()})") from None
            names.append(motion.name if style.name == "neutral"
                         else f"{motion.name} ({style.name})")
            duration = round(sum(s.interval_s for s in steps), 2)
            end = steps[-1].general.rstrip(".")
            lines.append(f"{i}. Motion: {part.rstrip('.')}. Duration: {duration:g} seconds. "
                         f"Transition: {end[0].lower()}{end[1:]}.")
        return (f"The instruction has {len(parts)} part(s) in order: {', '.join(names)}. Each "
                "part lasts as long as its catalogue keyframes.\n\n[start of plan]\n"
                + "\n".join(lines) + "\n[end of plan]")

    def _start(self, coordinates: dict[str, np.ndarray]) -> tuple[float, float, float]:
        """Where a designer conversation starts: the pelvis's horizontal offset (m, agent x
        and z) from the initial standing pose, and the heading (deg left of +Z) of the hips;
        (0, 0, 0) at the initial pose."""
        if not {"pelvis", "left_hip", "right_hip"} <= coordinates.keys():
            return (0.0, 0.0, 0.0)
        home = self.builder.km.joint_positions_agent(Pose.standing())
        d = coordinates["pelvis"] - home[0]

        def facing(left_hip: np.ndarray, right_hip: np.ndarray) -> float:
            side = left_hip - right_hip
            return float(np.degrees(np.arctan2(-side[2], side[0])))

        # relative to the standing pose, whose rest hips are not quite level front to back
        heading = facing(coordinates["left_hip"], coordinates["right_hip"]) - facing(
            home[SKELETON.index["left_hip"]], home[SKELETON.index["right_hip"]])
        heading = (heading + 180.0) % 360.0 - 180.0
        if max(abs(d[0]), abs(d[2])) < _START_EPS_M and abs(heading) < _START_EPS_DEG:
            return (0.0, 0.0, 0.0)
        return (round(float(d[0]), 3), round(float(d[2]), 3), round(heading, 1))

    @staticmethod
    def _start_pose(start: tuple[float, float, float]) -> Pose:
        """The standing pose moved by ``start`` (see :meth:`_start`)."""
        pose = Pose.standing()
        dx, dz, heading = start
        if start == (0.0, 0.0, 0.0):
            return pose
        yaw = Rotation.from_rotvec(np.radians(heading) * np.array([0.0, 1.0, 0.0]))
        root = Rotation.from_matrix(rotmat_agent_to_mj(yaw.as_matrix()))
        turned = root * Rotation.from_quat(np.roll(pose.root_quat, -1))
        pose.root_quat = quat_xyzw_to_wxyz(turned.as_quat())
        pose.root_pos = pose.root_pos + agent_to_mj(np.array([dx, 0.0, dz]))
        return pose
    def plan(self, instruction: str, variant: int = 0) -> tuple[str, str, list[Step], list[Pose]]:
        """The motion's and style's names, the styled steps and the target keyframe poses the
        planner designs for ``instruction`` (greedy: no jitter), without the agents; the start
        pose is :meth:`Pose.standing`. Raises :class:`CatalogueError` outside the catalogue."""
        return self._plan(instruction, variant, 1.0, "")

    # --- designer ----------------------------------------------------------------------------
    def _make_plan(self, instruction: str, variant: int, jitter: float, task: str = "",
                   start: tuple[float, float, float] = (0.0, 0.0, 0.0)
                   ) -> tuple[str, str, list[Step], list[Pose]]:
        motion, style, steps = plan_steps(instruction, variant)
        hint = parse_hint(task)
        if hint.usable:  # a scene task: footsteps and contacts from the task text
            steps = plan_task(motion.name, style, hint) or steps
        if jitter != 1.0:
            from dataclasses import replace

            steps = [s if s.posture.exact else
                     Step(replace(s.posture, angles={k: v * jitter for k, v in
                                                     s.posture.angles.items()}),
                          s.interval_s, s.general) for s in steps]
        first = self._start_pose(start)
        poses: list[Pose] = []
        prev, heading = first, start[2]
        carried: np.ndarray | None = None  # a flight's horizontal velocity (m/s, world x, y)
        for i, s in enumerate(steps):
            pose = self.builder.build(s.posture, prev, heading)
            after_flight = i > 0 and steps[i - 1].posture.flight
            if s.posture.anchor is None and (s.posture.flight or after_flight):
                if carried is None:  # the take-off: the body's velocity as it leaves
                    carried = takeoff_velocity(self.builder.km, poses[i - 2] if i > 1 else first,
                                               prev, steps[i - 1].interval_s if i > 0 else 1.0)
                self.builder.carry(pose, prev, carried, s.interval_s)
            else:
                carried = None
            heading += s.posture.yaw
            poses.append(pose)
            prev = pose
        ballistic_flights([s.posture for s in steps], [s.interval_s for s in steps], poses, first)
        return motion.name, style.name, steps, poses

    def _designer(self, messages: Sequence[Message], params: GenerationParams) -> str:
        m = _INSTRUCTION.search(messages[0].text)
        instruction = m.group(1).strip() if m else ""
        t = _TASK.search(messages[0].text)
        sampled = params.temperature is None or params.temperature > 0
        rng = np.random.default_rng(params.seed if sampled and params.seed is not None else 0)
        variant = int(rng.integers(0, 1 << 16)) if sampled else 0
        jitter = float(1.0 + 0.08 * rng.uniform(-1, 1)) if sampled else 1.0
        try:
            motion, style, steps, poses = self._plan(
                instruction, variant, round(jitter, 4), t.group(1) if t else "",
                self._start(parse_joint_coordinates(messages[0].text)))
        except CatalogueError as e:
            raise LLMResponseError(str(e)) from None
        k = sum(1 for x in messages if x.role == "assistant"
                and "[Start of description]" in x.text)
        body_parts = "Left leg next-keyframe posture" in messages[0].text
        style_text = "" if style == "neutral" else f" in the style '{style}'"
        if k >= len(steps):
            return (f"The {motion} motion{style_text} has been completed after {len(steps)} "
                    "keyframes.\n\nDone")
        current = parse_joint_coordinates(messages[-1].text)
        step, pose = steps[k], poses[k]
        spec = self._spec(step, pose, current.get("pelvis"), body_parts, k)
        analysis = (f"The instruction asks for the motion '{motion}'{style_text}. I decompose it "
                    f"into {len(steps)} keyframes; this is keyframe {k + 1}: "
                    f"{step.general[0].lower()}{step.general[1:]}")
        return f"{analysis}\n\n{spec.to_text(body_parts=body_parts)}\n"

    def _spec(self, step: Step, pose: Pose, pelvis_now: np.ndarray | None, body_parts: bool,
              k: int) -> KeyframeSpec:
        pos = self.builder.km.joint_positions_agent(pose)
        target_pelvis = pos[0]
        now = pelvis_now if pelvis_now is not None else target_pelvis
        d = target_pelvis - now
        movement = (PelvisMovement(up=round(float(d[1]), 3), forward=round(float(d[2]), 3),
                                   left=round(float(d[0]), 3))
                    if np.abs(d).max() > 0.005 else None)
        yaw = step.posture.yaw
        rotation = PelvisRotation(abs(yaw), "left" if yaw > 0 else "right") if abs(yaw) > 0.5 \
            else None
        general = step.general
        parts: dict[str, str] = {}
        if body_parts:
            a = step.posture.get
            for part in DESCRIBED_PARTS:
                parts[part] = self._describe(part, a) + " Target joint positions: " + ", ".join(
                    f"{j} at {format_vector(pos[SKELETON.index[j]])}" for j in PART_TARGETS[part]
                ) + "."
        else:
            general += " Target joint positions: " + ", ".join(
                f"{j} at {format_vector(pos[SKELETON.index[j]])}"
                for part in DESCRIBED_PARTS for j in PART_TARGETS[part]) + "."
        return KeyframeSpec(general=general, interval_s=step.interval_s, parts=parts,
                            pelvis_rotation=rotation, pelvis_movement=movement)

    @staticmethod
    def _describe(part: str, a: Callable[[str], float]) -> str:
        bits: list[str | None]
        if part.endswith("_leg"):
            s = part[0]
            bits = [_words(a(f"hip_{s}"), "the thigh swings forward", "the thigh swings back"),
                    _words(a(f"hip_out_{s}"), "the leg spreads outward", "the leg moves inward"),
                    _words(a(f"knee_{s}"), "the knee bends", "the knee straightens"),
                    _words(a(f"ankle_{s}"), "the toes point up", "the toes point down")]
        elif part.endswith("_arm"):
            s = part[0]
            bits = [_words(a(f"sh_{s}"), "the arm swings forward and up", "the arm swings back"),
                    _words(a(f"sh_out_{s}"), "the arm rises sideways", "the arm moves inward"),
                    _words(a(f"elb_{s}"), "the elbow bends", "the elbow straightens")]
        elif part == "torso":
            bits = [_words(a("spine"), "the torso leans forward", "the torso leans back"),
                    _words(a("spine_side"), "the torso leans to its left",
                           "the torso leans to its right"),
                    _words(a("spine_twist"), "the torso turns to its left",
                           "the torso turns to its right")]
        else:
            bits = [_words(a("neck"), "the head bends down", "the head tilts up"),
                    _words(a("neck_turn"), "the head turns to its left",
                           "the head turns to its right"),
                    _words(a("neck_side"), "the head tilts to its left",
                           "the head tilts to its right")]
        words = [b for b in bits if b]
        label = PART_LABELS[part]
        if not words:
            return f"The {label} is in a relaxed neutral position."
        text = ", ".join(words)
        return f"For the {label}, {text}."

    # --- animator ----------------------------------------------------------------------------
    def _animator(self, messages: Sequence[Message]) -> str:
        first = messages[0].text
        m = _PART.search(first)
        label = m.group(1) if m else ""
        part = next((p for p, lab in PART_LABELS.items() if lab == label), None)
        if part is None:
            raise LLMResponseError(f"the builtin planner cannot tell the body part of this "
                                   f"animator prompt ({label!r})")
        current = parse_joint_coordinates(messages[-1].text) or parse_joint_coordinates(first)
        issued = []
        for x in messages:
            if x.role != "assistant" or "[start of command]" not in x.text:
                continue
            body = x.text.split("[start of command]", 1)[1].split("[end of command]", 1)[0]
            try:
                issued.append(parse_command(body.strip(), part))
            except CommandError:
                pass
        command: Command | None
        if part == "pelvis":
            command = self._pelvis(first, parse_joint_coordinates(first), current, issued)
        else:
            command = self._limb(part, first, current, issued)
        if command is None:
            return f"The {label} fits the description now.\n\nDone"
        text = format_command(command, part)
        return (f"I compare the current coordinates of the {label} with the targets and move "
                f"toward them.\n\n[start of command]\n{text}\n[end of command]")

    @staticmethod
    def _targets(text: str) -> dict[str, np.ndarray]:
        out = {}
        for m in _TARGET.finditer(text):
            if m.group(1) in SKELETON.index:
                out[m.group(1)] = np.array([float(v) for v in m.group(2).split(",")])
        return out

    def _pelvis(self, first: str, start: dict[str, np.ndarray], current: dict[str, np.ndarray],
                issued: list[Command]) -> PelvisWithSupport | PelvisWithoutSupport | None:
        partial = _PARTIAL.search(first)
        general = _GENERAL.search(first)
        text = partial.group(1) if partial else ""
        spec_text = "[Start of description]\nGeneral next-keyframe description: x\n"
        for line in text.split(". "):
            if "rotates" in line:
                spec_text += f"Pelvis next-keyframe rotation: {line}.\n"
            elif "moves" in line:
                spec_text += f"Pelvis next-keyframe movement: {line}.\n"
        from freemotion.agents.spec import parse_designer_output

        spec = parse_designer_output(spec_text + "The time interval between the current state "
                                     "and the predicted next keyframe is 1 seconds.")
        if isinstance(spec, DesignDone):  # the text above always states a keyframe
            return None
        move = np.array(spec.pelvis_movement.vector_agent() if spec.pelvis_movement
                        else (0.0, 0.0, 0.0))
        yaw = spec.pelvis_rotation.yaw_left_deg() if spec.pelvis_rotation else 0.0
        pm = _PITCH.search(general.group(1) if general else "")
        pitch = (float(pm.group(1)) * (1 if pm.group(2).lower() == "forward" else -1)
                 if pm else 0.0)
        target = start["pelvis"] + move
        error = target - current["pelvis"]
        rotated = bool(issued)
        if np.linalg.norm(error) <= TOLERANCE_M and (rotated or (yaw == 0 and pitch == 0)):
            return None
        if len(issued) >= 2:
            return None
        # The command's rotation vector is about the fixed agent axes: a tilt is about the
        # body's own left axis (from the hips), a turn about +Y.
        side = current["left_hip"] - current["right_hip"]
        side[1] = 0.0
        side = side / max(float(np.linalg.norm(side)), 1e-9)
        rotation = (0.0, 0.0, 0.0) if rotated else _vec3(
            pitch * side + np.array([0.0, yaw, 0.0]), 1)
        movement = _vec3(error, 3)
        support = tuple(f"{s}_ankle" for s in ("left", "right")
                        if current[f"{s}_ankle"][1] < PLANTED_ANKLE_M
                        and np.linalg.norm(current[f"{s}_ankle"] - current[f"{s}_hip"] - error)
                        <= SUPPORT_REACH * _leg_length(s))
        if support and abs(pitch) < 20:
            return PelvisWithSupport(rotation, movement, support)
        return PelvisWithoutSupport(rotation, movement)

    def _limb(self, part: str, first: str, current: dict[str, np.ndarray], issued: list[Command]
              ) -> JointMovement | JointRoll | EndEffectorMovement | None:
        partial = _PARTIAL.search(first)
        general = _GENERAL.search(first)
        targets = self._targets(partial.group(1) if partial else "")
        if not targets and general:
            targets = self._targets(general.group(1))
        chain = [j for j in PART_TARGETS[part] if j in targets]
        tried = [c.joint for c in issued if isinstance(c, JointMovement)]
        rolled = any(isinstance(c, JointRoll) for c in issued)
        rollable = next((c.choices for c in part_commands(part) if c.kind == "joint_roll"), ())
        for i, joint in enumerate(chain):
            error = targets[joint] - current[joint]
            if np.linalg.norm(error) <= _tolerance(joint):
                continue
            if i >= 1 and tried.count(joint) >= 1 and not rolled and part != "torso":
                roll = self._twist(chain[i - 1], joint, current, targets[joint], rollable)
                if roll is not None:
                    return roll
            if tried.count(joint) < TRIES_PER_JOINT:
                return JointMovement(joint, _vec3(error, 3))
        effectors = part_commands(part)[1].choices if part.endswith(("_leg", "_arm")) else ()
        used_effector = any(isinstance(c, EndEffectorMovement) for c in issued)
        for effector in effectors:
            if effector in targets and not used_effector:
                error = targets[effector] - current[effector]
                if np.linalg.norm(error) > _tolerance(effector):
                    return EndEffectorMovement(effector, _vec3(error, 3))
        return None


    @staticmethod
    def _twist(mid: str, joint: str, current: dict[str, np.ndarray], target: np.ndarray,
               rollable: tuple[str, ...]) -> JointRoll | None:
        """Roll the limb root (hip/shoulder) about its bone so that ``joint`` (ankle/wrist)
        turns toward ``target`` around the upper bone."""
        root = SKELETON.joint(mid).parent
        if root is None or root not in current or root not in rollable:
            return None
        axis = current[mid] - current[root]
        axis = axis / np.linalg.norm(axis)
        v1 = current[joint] - current[mid]
        v2 = target - current[mid]
        v1, v2 = v1 - (v1 @ axis) * axis, v2 - (v2 @ axis) * axis
        if min(np.linalg.norm(v1), np.linalg.norm(v2)) < 0.03:
            return None
        deg = float(np.degrees(np.arctan2(axis @ np.cross(v1, v2), v1 @ v2)))
        return JointRoll(root, round(deg, 1)) if abs(deg) > 3 else None


@lru_cache(maxsize=2)
def _tolerance(joint: str) -> float:
    """How close (m) the animator brings ``joint`` to its target (:data:`FINE_JOINTS`)."""
    return FINE_TOLERANCE_M if joint in FINE_JOINTS else TOLERANCE_M


def _leg_length(side: str) -> float:
    """Hip to ankle of the straight standing leg (m)."""
    rest = SKELETON.rest_agent
    return float(np.linalg.norm(rest[SKELETON.index[f"{side}_ankle"]]
                                - rest[SKELETON.index[f"{side}_hip"]]))


def builtin_factory(argument: str | None, config: object) -> BuiltinPlanner:
    """The ``register_backend`` factory (the spec's argument is ignored)."""
    return BuiltinPlanner()
