"""What every tracker is: ``track(clip, scene, *, progress) -> TrackResult``.

A tracker turns a reference :class:`~freemotion.motion.clip.Clip` into a simulated one in a
:class:`~freemotion.physics.scene.Scene`. Trackers are built by name from the one table in
:mod:`freemotion.tracking.registry`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

from freemotion.errors import InputError
from freemotion.motion.clip import Clip
from freemotion.physics.scene import Scene

#: ``progress(done, total)``: control windows done out of all, told after each window.
Progress = Callable[[int, int], None]


class TrackerError(InputError):
    """An unknown or unavailable tracker, or bad tracker options."""


@dataclass
class TrackResult:
    """A simulated clip (the reference's frame rate, frames up to the end or to the failure) and
    how the run went. ``failed_frame`` is the reference frame at which tracking failed (the mean
    body error went over 0.5 m, the character fell out of the scene, or the simulation diverged),
    ``reason`` says which; ``wall_s`` is the wall time of the run, ``cpu_s`` the CPU time this
    process spent in it (all its threads: the rollouts run on several) and ``motion_s`` the
    simulated seconds of motion; ``info`` has tracker-specific numbers."""

    clip: Clip
    success: bool
    failed_frame: int | None = None
    reason: str = ""
    wall_s: float = 0.0
    motion_s: float = 0.0
    cpu_s: float = 0.0
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def wall_s_per_motion_s(self) -> float:
        """Wall seconds spent per simulated second of motion."""
        return self.wall_s / max(self.motion_s, 1e-9)

    @property
    def cpu_s_per_motion_s(self) -> float:
        """CPU seconds (all of this process's threads) per simulated second of motion."""
        return self.cpu_s / max(self.motion_s, 1e-9)


@runtime_checkable
class Tracker(Protocol):
    """Anything that tracks a clip in a scene; ``progress`` is told after each control window."""

    name: str

    def track(self, clip: Clip, scene: Scene | None = None, *,
              progress: Progress | None = None) -> TrackResult: ...


__all__ = ["Progress", "TrackResult", "Tracker", "TrackerError"]
