"""The plain PD baseline: targets are the reference's hinge angles, nothing else.

It falls or drifts on anything but the gentlest motions; that is the point of it (the baseline
the sampling tracker must beat).
"""

from __future__ import annotations

from freemotion.motion.clip import Clip
from freemotion.physics.scene import Scene
from freemotion.tracking.base import Progress, TrackResult
from freemotion.tracking.reference import Reference, run_tracking


class PDTracker:
    """PD to the reference hinge angles at the end of each control window."""

    name = "pd"

    def __init__(self, stop_on_failure: bool = True):
        self.stop_on_failure = stop_on_failure

    def track(self, clip: Clip, scene: Scene | None = None, *,
              progress: Progress | None = None) -> TrackResult:
        """Track ``clip`` in ``scene`` (default flat ground)."""
        ref = Reference(clip, scene)
        return run_tracking(ref, lambda sim, window: ref.window_targets(window, 1)[0],
                            stop_on_failure=self.stop_on_failure, name=self.name,
                            progress=progress)


__all__ = ["PDTracker"]
