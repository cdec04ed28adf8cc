"""The tracker interface: anything with ``track(clip, scene) -> TrackResult``, and a registry.

``freemotion track --tracker NAME`` looks NAME up in :data:`TRACKERS` (``"module:attribute"``
strings, imported on use, so the physics package never imports the learned trackers). Other
packages add theirs with :func:`register_tracker`.

:class:`PDTracker` is the plain baseline: PD targets are the reference's hinge angles, nothing
else (it falls or drifts on anything but the gentlest motions; that is the point of it).
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from typing import Callable, Protocol, runtime_checkable

from freemotion.motion.clip import Clip
from freemotion.physics.scene import Scene


@dataclass
class TrackResult:
    """A simulated clip (the reference's frame rate, frames up to the end or to the failure) and
    how the run went. ``failed_frame`` is the reference frame at which tracking failed (the mean
    body error went over 0.5 m, the character fell out of the scene, or the simulation diverged),
    ``reason`` says which; ``wall_s`` is the wall time of the run and ``motion_s`` the simulated
    seconds of motion; ``info`` has tracker-specific numbers."""

    clip: Clip
    success: bool
    failed_frame: int | None = None
    reason: str = ""
    wall_s: float = 0.0
    motion_s: float = 0.0
    info: dict = field(default_factory=dict)

    @property
    def wall_s_per_motion_s(self) -> float:
        return self.wall_s / max(self.motion_s, 1e-9)


@runtime_checkable
class Tracker(Protocol):
    name: str

    def track(self, clip: Clip, scene: Scene) -> TrackResult: ...


TRACKERS: dict[str, str | Callable[..., Tracker]] = {
    "sampling": "freemotion.physics.sampling_tracker:SamplingTracker",
    "pd": "freemotion.physics.tracker:PDTracker",
    "controlvae": "freemotion.tracking.tracker:ControlVAETracker",
}


class TrackerError(ValueError):
    """An unknown or unavailable tracker."""


def register_tracker(name: str, factory: str | Callable[..., Tracker]) -> None:
    """Add (or replace) a tracker: a factory or a ``"module:attribute"`` string."""
    TRACKERS[name] = factory


def make_tracker(name: str, **options) -> Tracker:
    """Build the tracker registered as ``name`` with keyword ``options``."""
    if name not in TRACKERS:
        raise TrackerError(f"unknown tracker {name!r}; trackers are: {', '.join(sorted(TRACKERS))}")
    factory = TRACKERS[name]
    if isinstance(factory, str):
        module, _, attr = factory.partition(":")
        try:
            factory = getattr(importlib.import_module(module), attr)
        except (ImportError, AttributeError) as e:
            raise TrackerError(f"tracker {name!r} is not available ({factory}: {e})") from None
    return factory(**options)


class PDTracker:
    """Plain PD to the reference: targets are the reference hinge angles at the end of each
    control window. The baseline the sampling tracker must beat."""

    name = "pd"

    def __init__(self, stop_on_failure: bool = True):
        self.stop_on_failure = stop_on_failure

    def track(self, clip: Clip, scene: Scene) -> TrackResult:
        from freemotion.physics.reference import Reference, run_tracking

        ref = Reference(clip, scene)
        return run_tracking(ref, lambda sim, step: ref.window_targets(step, 1)[0],
                            stop_on_failure=self.stop_on_failure, name=self.name)


__all__ = ["PDTracker", "TRACKERS", "TrackResult", "Tracker", "TrackerError", "make_tracker",
           "register_tracker"]
