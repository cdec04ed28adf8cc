"""Everything that turns a reference clip into a simulated one.

* :mod:`~freemotion.tracking.base`: the :class:`Tracker` protocol and :class:`TrackResult`;
* :mod:`~freemotion.tracking.registry`: the one table of trackers and their defaults;
* :mod:`~freemotion.tracking.reference`, :mod:`~freemotion.tracking.feedforward`: the reference at
  the simulation rate, the shared tracking loop, inverse-dynamics feed-forward;
* :mod:`~freemotion.tracking.sampling`, :mod:`~freemotion.tracking.pd`: the trackers;
* :mod:`~freemotion.tracking.metrics`: tracking metrics and the success test;
* :mod:`freemotion.tracking.learned`: the ControlVAE-style learned tracker (needs PyTorch).
"""

from freemotion.tracking.base import Progress, Tracker, TrackerError, TrackResult
from freemotion.tracking.registry import (
                                          TRACKERS,
                                          TrackerSpec,
                                          make_tracker,
                                          register_tracker,
                                          resolve_tracker,
                                          tracker_names,
)

__all__ = ["Progress", "TRACKERS", "TrackResult", "Tracker", "TrackerError", "TrackerSpec",
           "make_tracker", "register_tracker", "resolve_tracker", "tracker_names"]
