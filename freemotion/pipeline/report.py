"""The typed run report (``report.json``): :class:`RunReport` and its parts.

The JSON layout is the one run folders have always had, so old folders load and a loaded report
writes back the same JSON::

    {"instruction": str, "scene": {…Scene.to_dict()…}, "tracker": str,
     "notice": str (only with the default model), "model": str,
     "agents": {…the keyframe stage's own report, freemotion.keyframe_report/1…},
     "segments": [{"index": int, "instruction": str, "duration_s": float | null,
                   "transition": str, "first_keyframe": int, "last_keyframe": int,
                   "keyframes": int, "start_s": float, "end_s": float,
                   "stop_reason": str}, …]   (the director's sub-motions, one for a single pass)
     "stages": {name: {"seconds": float}},
     "tracking": {"tracker": str, "success": bool, "mpjpe_mm": float, …} | {"tracker": "none"},
     "motion_source": "tracked" | "kinematic (no tracking requested)"
                      | "kinematic (tracking failed at frame F: REASON)",
     "plausibility": {"kinematic": {…}, "tracked": {…}},
     "outputs": {name: file name}}

Keys this module does not know are kept as they are (:attr:`RunReport.extra`), after the known
ones.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from typing import TYPE_CHECKING, Any

from freemotion.agents.director import SegmentRecord

if TYPE_CHECKING:  # pragma: no cover
    from freemotion.body.mjcf import ModelParts
    from freemotion.physics.scene import Scene

#: The tracker name that means "no tracking" (as in :mod:`freemotion.tracking.registry`).
NO_TRACKER = "none"


class MotionSource(str, Enum):
    """Which clip ``motion.npz`` and the exports hold."""

    #: The simulated clip: tracking succeeded.
    TRACKED = "tracked"
    #: The kinematic clip: no tracking was asked for (``tracker="none"``).
    NOT_TRACKED = "not_tracked"
    #: The kinematic clip: tracking ran and failed (``motion_tracked.npz`` keeps the attempt).
    TRACKING_FAILED = "tracking_failed"

    @classmethod
    def of(cls, tracking: TrackingReport | None) -> MotionSource:
        """The source a run with this tracking outcome uses."""
        if tracking is None or not tracking.ran:
            return cls.NOT_TRACKED
        return cls.TRACKED if tracking.success else cls.TRACKING_FAILED

    @classmethod
    def from_text(cls, text: str) -> MotionSource:
        """The source a ``report.json`` sentence names (see :meth:`describe`)."""
        if text == "tracked":
            return cls.TRACKED
        if text.startswith("kinematic (tracking failed"):
            return cls.TRACKING_FAILED
        if text.startswith("kinematic"):
            return cls.NOT_TRACKED
        raise ValueError(f"unknown motion source {text!r} in report.json; expected 'tracked' "
                         "or 'kinematic (…)'")

    def describe(self, tracking: TrackingReport | None) -> str:
        """The sentence ``report.json`` keeps under ``motion_source``."""
        if self is MotionSource.TRACKED:
            return "tracked"
        if self is MotionSource.NOT_TRACKED:
            return "kinematic (no tracking requested)"
        frame = tracking.failed_frame if tracking is not None else None
        reason = tracking.reason if tracking is not None and tracking.reason is not None else ""
        return f"kinematic (tracking failed at frame {frame}: {reason})"


#: The metric keys of a tracking report in the order ``tracking.json`` writes them
#: (:func:`freemotion.tracking.metrics.tracking_metrics`, then what the pipeline adds).
_TRACKING_KEYS = ("success", "mpjpe_mm", "mpjpe_local_mm", "accel_error", "max_error_m",
                  "failed_frame", "frames_compared", "frames_reference", "tracker", "reason",
                  "wall_s_per_motion_s", "cpu_s_per_motion_s")


@dataclass
class TrackingReport:
    """The tracking stage's outcome (``tracking.json`` and ``report.json["tracking"]``).

    ``tracker`` is the tracker's name (``"none"`` when no tracking was asked for; then every
    metric is None). Errors are of body positions against the kinematic clip: ``mpjpe_mm`` the
    mean (mm, world frame), ``mpjpe_local_mm`` relative to the pelvis (mm), ``max_error_m`` the
    worst frame's mean (m), ``accel_error`` mm/frame². ``failed_frame`` is the first frame that
    failed (None on success), ``reason`` the tracker's word for it, ``wall_s_per_motion_s``
    and ``cpu_s_per_motion_s`` wall and CPU seconds (all the process's threads) of computation
    per second of motion.
    """

    tracker: str
    success: bool | None = None
    mpjpe_mm: float | None = None
    mpjpe_local_mm: float | None = None
    accel_error: float | None = None
    max_error_m: float | None = None
    failed_frame: int | None = None
    frames_compared: int | None = None
    frames_reference: int | None = None
    reason: str | None = None
    wall_s_per_motion_s: float | None = None
    cpu_s_per_motion_s: float | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def ran(self) -> bool:
        """True when a tracker ran (``tracker`` is not ``"none"``)."""
        return bool(self.tracker) and self.tracker != NO_TRACKER

    @classmethod
    def none(cls) -> TrackingReport:
        """The report of a run without tracking."""
        return cls(NO_TRACKER)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> TrackingReport:
        known = {k: data[k] for k in _TRACKING_KEYS if k in data}
        extra = {k: v for k, v in data.items() if k not in _TRACKING_KEYS}
        tracker = str(known.pop("tracker", ""))
        return cls(tracker, **known, extra=extra)

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for key in _TRACKING_KEYS:
            value = getattr(self, key)
            # failed_frame is null on success; the other metrics are absent when not measured.
            if key == "tracker" or value is not None or (key == "failed_frame"
                                                          and self.success is not None):
                out[key] = value
        return {**out, **self.extra}


@dataclass
class PlausibilityReport:
    """The plausibility metrics (:func:`freemotion.motion.metrics.plausibility`, see
    docs/metrics.md) of the kinematic clip and, when a tracker ran, of the tracked one."""

    kinematic: dict[str, float]
    tracked: dict[str, float] | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> PlausibilityReport:
        return cls(dict(data.get("kinematic", {})),
                   dict(data["tracked"]) if data.get("tracked") is not None else None,
                   {k: v for k, v in data.items() if k not in ("kinematic", "tracked")})

    def clips(self) -> dict[str, dict[str, float]]:
        """Clip name (``kinematic``, ``tracked``) → its metrics, for the clips measured."""
        out = {"kinematic": self.kinematic}
        if self.tracked is not None:
            out["tracked"] = self.tracked
        return out

    def to_dict(self) -> dict[str, Any]:
        return {**self.clips(), **self.extra}


def segment_table(segments: list[SegmentRecord]) -> list[str]:
    """The segment table as text lines (a header, then one line per sub-motion)."""
    lines = [f"{'#':>2}  {'start s':>7}  {'end s':>7}  {'planned s':>9}  {'keyframes':>9}  "
             f"{'stop':<13} instruction"]
    for g in segments:
        s = g.segment
        planned = f"{s.duration_s:9.2f}" if s.duration_s is not None else f"{'-':>9}"
        frames = f"{g.first_keyframe}-{g.last_keyframe}" if g.keyframes else "none"
        lines.append(f"{s.index:>2}  {g.start_s:7.2f}  {g.end_s:7.2f}  {planned}  "
                     f"{frames:>9}  {g.stop_reason:<13} {s.instruction}")
    return lines


#: ``report.json``'s keys in the order a fresh run writes them.
@dataclass(frozen=True)
class MotionFilling:
    """The interpolation stage's settings: the :class:`~freemotion.motion.interpolate.
    Interpolation` method's name and whether the contact clean-up
    (:mod:`freemotion.motion.contacts`) ran."""

    interpolation: str = "smooth"
    contact_cleanup: bool = True

    def to_dict(self) -> dict[str, Any]:
        return {"interpolation": self.interpolation, "contact_cleanup": self.contact_cleanup}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> MotionFilling:
        return cls(str(data.get("interpolation", "smooth")),
                   bool(data.get("contact_cleanup", True)))


_REPORT_KEYS = ("instruction", "scene", "tracker", "motion_filling", "notice", "model",
                "agents", "segments",
                "stages", "tracking", "motion_source", "plausibility", "outputs")


@dataclass
class RunReport:
    """What ``report.json`` holds: the run's settings, the keyframe stage's report, stage
    timings (s of wall time), tracking, which clip is the motion, plausibility, output files.

    Fields a run has not reached yet are None (or empty)."""

    instruction: str
    #: The scene as :meth:`freemotion.physics.scene.Scene.to_dict` writes it ({} if unknown).
    scene: dict[str, Any] = field(default_factory=dict)
    #: The resolved tracker name (``auto`` already replaced); None if unknown.
    tracker: str | None = None
    #: How keyframes became the kinematic clip (:class:`MotionFilling`); None if unknown.
    motion_filling: MotionFilling | None = None
    #: Why the default model was used (only when no model was configured).
    notice: str | None = None
    model: str | None = None
    #: The keyframe stage's own report (format ``freemotion.keyframe_report/1``, docs/agents.md).
    agents: dict[str, Any] | None = None
    #: The sub-motions the keyframes were designed in (empty before the keyframe stage).
    segments: list[SegmentRecord] = field(default_factory=list)
    #: Stage name → wall time in seconds.
    stages: dict[str, float] = field(default_factory=dict)
    tracking: TrackingReport | None = None
    motion_source: MotionSource | None = None
    plausibility: PlausibilityReport | None = None
    #: Output name (``kinematic``, ``motion``, ``tracked``, ``bvh`` …) → file name in the folder.
    outputs: dict[str, str] = field(default_factory=dict)
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def motion_source_text(self) -> str | None:
        """The sentence ``report.json`` keeps under ``motion_source`` (None before the exports)."""
        if self.motion_source is None:
            return None
        return self.motion_source.describe(self.tracking)

    @property
    def tracked(self) -> bool:
        """True when ``motion.npz`` and the exports hold the tracked clip."""
        return self.motion_source is MotionSource.TRACKED

    @property
    def model_calls(self) -> int | None:
        """Requests the agents made (cached and resumed ones included), None if unknown."""
        calls = (self.agents or {}).get("model_calls")
        return None if calls is None else int(calls)

    def load_scene(self) -> Scene:
        """The run's scene (flat ground when the report does not say)."""
        from freemotion.physics.scene import Scene

        return Scene.from_dict(self.scene) if self.scene else Scene.flat()

    def scene_parts(self) -> ModelParts | None:
        """The scene's objects for a renderer, None when the report names no scene."""
        return self.load_scene().parts() if self.scene else None

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> RunReport:
        """The report of a ``report.json`` (of this or an older version of the pipeline)."""
        tracking = data.get("tracking")
        source = data.get("motion_source")
        plausibility = data.get("plausibility")
        return cls(
            instruction=str(data.get("instruction", "")),
            scene=dict(data.get("scene") or {}),
            tracker=data.get("tracker"),
            motion_filling=(MotionFilling.from_dict(data["motion_filling"])
                            if data.get("motion_filling") is not None else None),
            notice=data.get("notice"),
            model=data.get("model"),
            agents=dict(data["agents"]) if data.get("agents") is not None else None,
            segments=[SegmentRecord.from_dict(g) for g in data.get("segments") or []],
            stages={name: float(s["seconds"]) for name, s in (data.get("stages") or {}).items()},
            tracking=TrackingReport.from_dict(tracking) if tracking is not None else None,
            motion_source=MotionSource.from_text(source) if source is not None else None,
            plausibility=(PlausibilityReport.from_dict(plausibility) if plausibility is not None
                          else None),
            outputs={k: str(v) for k, v in (data.get("outputs") or {}).items()},
            extra={k: v for k, v in data.items() if k not in _REPORT_KEYS})

    def to_dict(self) -> dict[str, Any]:
        """The JSON-ready ``report.json`` (keys a run has not reached are left out)."""
        values: dict[str, Any] = {
            "instruction": self.instruction, "scene": self.scene, "tracker": self.tracker,
            "motion_filling": self.motion_filling.to_dict() if self.motion_filling else None,
            "notice": self.notice, "model": self.model, "agents": self.agents,
            "segments": [g.to_dict() for g in self.segments] or None,
            "stages": {name: {"seconds": s} for name, s in self.stages.items()} or None,
            "tracking": self.tracking.to_dict() if self.tracking is not None else None,
            "motion_source": self.motion_source_text,
            "plausibility": self.plausibility.to_dict() if self.plausibility else None,
            "outputs": self.outputs or None}
        always = ("instruction", "scene", "tracker")
        out = {k: values[k] for k in _REPORT_KEYS if k in always or values[k] is not None}
        return {**out, **self.extra}
