"""The motion director: a long instruction → ordered sub-motions with durations and transitions.

The paper names long instructions as its limit ("walk to the chair, sit down, then wave"): one
designer conversation has to plan all of it within one keyframe cap. The director asks the same
model once (text only, ``prompts/director_v1.txt``) for a plan; the session then designs each
sub-motion (a :class:`Segment`) in turn with its own designer conversation and keyframe cap,
starting from the last pose of the one before. A one-segment plan is the paper's single pass
(the designer gets the user's instruction verbatim).

The answer format, one line per sub-motion between the plan markers::

    [start of plan]
    1. Motion: walks forward about two meters. Duration: 4 seconds. Transition: stands still.
    2. Motion: squats down once. Duration: 2 seconds. Transition: stands upright.
    [end of plan]

:func:`parse_plan` is tolerant of what a careful reader would accept (marker case, bullets or
bold labels, ``s``/``sec``/``seconds``, a missing end marker) and refuses the rest with a
one-line :class:`DirectorOutputError` that is sent back to the model once.
"""

from __future__ import annotations

import re
from dataclasses import asdict, dataclass
from typing import Any

from freemotion.agents.caller import ModelCaller
from freemotion.agents.prompts import PromptTemplate
from freemotion.errors import FreeMotionError, RunError
from freemotion.llm import Message

#: Most sub-motions in a plan.
MAX_SEGMENTS = 12
#: Longest motion of a whole run (seconds): the plan's durations and the designed intervals.
MAX_MOTION_S = 60.0
#: Accepted duration of one sub-motion (seconds).
MIN_SEGMENT_S = 0.2
MAX_SEGMENT_S = MAX_MOTION_S
#: Retries after a malformed director answer.
DIRECTOR_RETRIES = 1
#: ``auto``: words that put parts of an instruction in order ("…, then …", "after that").
_SEQUENCE = re.compile(r"\b(?:then|afterwards?|after\s+that|followed\s+by|finally|"
                       r"subsequently|and\s+later|before)\b|;", re.IGNORECASE)

_START = re.compile(r"\[\s*start\s+of\s+(?:the\s+)?plan\s*\]", re.IGNORECASE)
_END = re.compile(r"\[\s*end\s+of\s+(?:the\s+)?plan\s*\]", re.IGNORECASE)
_NUM = r"[-+]?(?:\d+\.?\d*|\.\d+)"
_LINE = re.compile(
    r"^\W*(\d+)\s*[.):]?\s*\**\s*(?:sub-?\s*motion\s*\d*\s*[:.-]?\s*)?\**\s*"
    r"motion\s*\**\s*:\s*\**\s*(?P<motion>.+?)\s*[.;,]?\s*\**\s*duration\s*\**\s*:\s*\**\s*"
    r"(?P<duration>" + _NUM + r")\s*(?P<unit>s|secs?|seconds?)?\b\s*\**\s*[.;,]?\s*\**\s*"
    r"(?:transition\s*\**\s*:\s*\**\s*(?P<transition>.*?))?\s*\**\s*$", re.IGNORECASE)


class DirectorOutputError(FreeMotionError):
    """A director answer that cannot be used (the message says what and what is allowed)."""


class DirectorError(RunError):
    """The director could not produce a usable plan (after its retry)."""


@dataclass(frozen=True)
class Segment:
    """One sub-motion of a plan: ``index`` (1-based), the ``instruction`` its designer gets,
    the planned ``duration_s`` (s; None for the single pass, which plans its own time) and the
    ``transition`` (the posture it ends in; "" when not said)."""

    index: int
    instruction: str
    duration_s: float | None = None
    transition: str = ""

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Segment:
        duration = d.get("duration_s")
        return cls(int(d["index"]), str(d["instruction"]),
                   None if duration is None else float(duration), str(d.get("transition", "")))


@dataclass(frozen=True)
class SegmentRecord:
    """A designed sub-motion: its :class:`Segment`, the keyframes it made
    (``first_keyframe``..``last_keyframe``; none when ``first > last``), its start and end times
    (s) and why its designer stopped (``done``, ``max_keyframes``, ``max_duration``)."""

    segment: Segment
    first_keyframe: int
    last_keyframe: int
    start_s: float
    end_s: float
    stop_reason: str

    @property
    def keyframes(self) -> int:
        return max(self.last_keyframe - self.first_keyframe + 1, 0)

    def to_dict(self) -> dict[str, Any]:
        return {**self.segment.to_dict(), "first_keyframe": self.first_keyframe,
                "last_keyframe": self.last_keyframe, "keyframes": self.keyframes,
                "start_s": self.start_s, "end_s": self.end_s, "stop_reason": self.stop_reason}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> SegmentRecord:
        return cls(Segment.from_dict(d), int(d["first_keyframe"]), int(d["last_keyframe"]),
                   float(d["start_s"]), float(d["end_s"]), str(d["stop_reason"]))


def single_pass(instruction: str) -> list[Segment]:
    """The paper's single pass: one segment, the instruction as given."""
    return [Segment(1, instruction)]


def wants_director(instruction: str) -> bool:
    """``director=None`` (auto): True when the instruction puts parts in order ("then",
    "after that", "followed by", "finally", "before", a semicolon). A model asked anyway
    answers a one-segment plan for a single movement; the check only saves that call."""
    return _SEQUENCE.search(instruction) is not None


def _short(text: str, limit: int = 60) -> str:
    text = " ".join(text.split())
    return text if len(text) <= limit else text[:limit - 1] + "…"


def parse_plan(text: str, *, max_segments: int = MAX_SEGMENTS,
               max_total_s: float = MAX_MOTION_S) -> list[Segment]:
    """The segments of a director answer (see the module docstring).

    Raises:
        DirectorOutputError: no plan block, a line that is not a sub-motion, numbers out of
            order, a duration outside ``MIN_SEGMENT_S``..``MAX_SEGMENT_S``, more than
            ``max_segments`` sub-motions or more than ``max_total_s`` seconds in all.
    """
    start = _START.search(text or "")
    if start is None:
        raise DirectorOutputError("no plan was found: write the sub-motions between "
                                  "[start of plan] and [end of plan]")
    body = text[start.end():]
    end = _END.search(body)
    lines = [line.strip() for line in (body[:end.start()] if end else body).splitlines()]
    lines = [line for line in lines if line.strip("*-• ")]
    if not lines:
        raise DirectorOutputError("the plan is empty: give at least one sub-motion as "
                                  "'1. Motion: … Duration: S seconds. Transition: …'")
    segments: list[Segment] = []
    for i, line in enumerate(lines, start=1):
        m = _LINE.match(line)
        if m is None:
            raise DirectorOutputError(
                f"line {i} of the plan is not a sub-motion ({_short(line)!r}); write "
                f"'{i}. Motion: … Duration: S seconds. Transition: …'")
        if int(m.group(1)) != i:
            raise DirectorOutputError(f"the sub-motions must be numbered 1, 2, 3 … in order; "
                                      f"line {i} is numbered {m.group(1)}")
        duration = float(m.group("duration"))
        if not MIN_SEGMENT_S <= duration <= MAX_SEGMENT_S:
            raise DirectorOutputError(
                f"sub-motion {i} lasts {duration:g} seconds; allowed: {MIN_SEGMENT_S:g} to "
                f"{MAX_SEGMENT_S:g} seconds")
        motion = m.group("motion").strip().strip("*").strip().rstrip(".")
        transition = (m.group("transition") or "").strip().strip("*").strip().rstrip(".")
        segments.append(Segment(i, motion, duration, transition))
    if len(segments) > max_segments:
        raise DirectorOutputError(f"the plan has {len(segments)} sub-motions; allowed: at most "
                                  f"{max_segments}")
    total = sum(s.duration_s or 0.0 for s in segments)
    if total > max_total_s + 1e-9:
        raise DirectorOutputError(f"the sub-motions last {total:g} seconds in all; allowed: at "
                                  f"most {max_total_s:g} seconds")
    return segments


class Director:
    """Builds the director's request and parses its answer (one retry on a malformed one)."""

    def __init__(self, template: PromptTemplate, instruction: str, *,
                 max_segments: int = MAX_SEGMENTS, max_total_s: float = MAX_MOTION_S):
        self.template = template
        self.instruction = instruction.strip().rstrip(".")
        self.max_segments = max_segments
        self.max_total_s = max_total_s

    def prompt(self) -> str:
        return self.template.render(
            "first", instruction=self.instruction, max_segments=self.max_segments,
            max_total_s=f"{self.max_total_s:g}", min_duration_s=f"{MIN_SEGMENT_S:g}",
            max_duration_s=f"{MAX_SEGMENT_S:g}")

    def plan(self, caller: ModelCaller) -> list[Segment]:
        """Ask for the plan. A one-segment plan keeps the user's instruction (the paper's
        single pass); raises :class:`DirectorError` after a second malformed answer."""
        messages = [Message("user", self.prompt())]
        for attempt in range(DIRECTOR_RETRIES + 1):
            answer = caller.ask(messages, [], agent="director", keyframe=0, turn=attempt)
            messages.append(Message("assistant", answer.text))
            try:
                segments = parse_plan(answer.text, max_segments=self.max_segments,
                                      max_total_s=self.max_total_s)
            except DirectorOutputError as e:
                caller.note("director_error", keyframe=0, turn=attempt, error=str(e))
                caller.stats.errors.append(f"director: {e}")
                if attempt == DIRECTOR_RETRIES:
                    raise DirectorError(f"the director's plan could not be used after "
                                        f"{DIRECTOR_RETRIES} retry: {e}") from None
                messages.append(Message("user", self.template.render("retry", error=str(e))))
                continue
            caller.note("plan", segments=[s.to_dict() for s in segments])
            return single_pass(self.instruction) if len(segments) == 1 else segments
        raise AssertionError("unreachable")
