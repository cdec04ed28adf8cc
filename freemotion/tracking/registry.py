"""The one table of trackers, their default options, and how to build one by name.

Every door (``freemotion generate``, ``freemotion track``, the tasks, the benchmarks and
:func:`freemotion.generate`) resolves a tracker name here:

* ``auto`` is the recommended tracker (:data:`DEFAULT_TRACKER`);
* ``none`` tracks nothing (the kinematic clip is the motion);
* every other name is a row of :data:`TRACKERS`, built with that row's ``defaults`` updated by
  the caller's options.

To add a tracker, write a class that satisfies :class:`~freemotion.tracking.base.Tracker` and call
:func:`register_tracker` with a :class:`TrackerSpec` (or add a row below).
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from freemotion.tracking.base import Tracker, TrackerError
from freemotion.tracking.pd import PDTracker
from freemotion.tracking.sampling import SamplingTracker

AUTO = "auto"
NONE = "none"
#: What ``auto`` runs: the training-free sampling tracker. Measured on this project's benchmarks
#: it tracks CMU walk/run/jump clips to the end, while the shipped learned checkpoint (a short CPU
#: training) does not (bench/results/).
DEFAULT_TRACKER = "sampling"


@dataclass(frozen=True)
class TrackerSpec:
    """A row of the tracker table: its name, a one-line summary, a factory taking keyword
    options, and the options every door uses unless the caller overrides them."""

    name: str
    summary: str
    factory: Callable[..., Tracker]
    defaults: Mapping[str, Any] = field(default_factory=dict)


def _controlvae(**options: Any) -> Tracker:
    # The learned tracker needs PyTorch, an optional extra: import it only when asked for.
    try:
        from freemotion.tracking.learned.policy_tracker import ControlVAETracker
    except ImportError as e:
        raise TrackerError(f"the controlvae tracker needs PyTorch ({e}); install it with "
                           "pip install 'freemotion[tracker]'") from None
    return ControlVAETracker(**options)


TRACKERS: dict[str, TrackerSpec] = {
    "sampling": TrackerSpec(
        "sampling", "training-free sampling MPC (CEM over PD-target plans)", SamplingTracker,
        # Keyframe clips are rougher than mocap: on the builtin walk 32 samples fell at frame 65
        # of 68 while 64 tracked it to the end. CEM refines only where the search is hard: windows
        # that start off the reference or see a flight ahead get two more iterations of 24
        # samples (scaled as their first draw is); plain windows keep the first draw alone, a
        # quarter less work on a plain walk for the same success on the CMU walk/run/jump and
        # the builtin walk, seeds 0-2 (bench/results/2026-12-24-tracking.md).
        {"samples": 64, "refine_samples": 24, "iterations": 1, "boost_iterations": 2}),
    "pd": TrackerSpec("pd", "plain PD to the reference angles (the baseline)", PDTracker),
    "controlvae": TrackerSpec(
        "controlvae", "the learned ControlVAE-style policy (a checkpoint; needs PyTorch)",
        _controlvae),
}


def tracker_names(*, special: bool = True) -> tuple[str, ...]:
    """The names a user may pass: ``auto``, every registered tracker, then ``none``."""
    names = tuple(TRACKERS)
    return (AUTO, *names, NONE) if special else names


def resolve_tracker(name: str) -> str:
    """``name`` checked and with ``auto`` replaced by :data:`DEFAULT_TRACKER` (``none`` stays)."""
    if name == AUTO:
        return DEFAULT_TRACKER
    if name == NONE or name in TRACKERS:
        return name
    raise TrackerError(f"unknown tracker {name!r}; choose one of: {', '.join(tracker_names())}")


def tracker_options(name: str, options: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The options ``name`` is built with: its row's defaults updated by ``options``."""
    spec = TRACKERS[resolve_tracker(name)]
    return {**spec.defaults, **(options or {})}


def check_tracker_options(name: str, options: Mapping[str, Any] | None) -> None:
    """Raise :class:`TrackerError` when the tracker ``name`` does not take ``options`` (before
    any work; a factory taking ``**options`` checks them when it builds)."""
    resolved = resolve_tracker(name)
    if resolved == NONE or not options:
        return
    try:
        inspect.signature(TRACKERS[resolved].factory).bind(**tracker_options(resolved, options))
    except TypeError as e:
        raise TrackerError(f"bad options for tracker {resolved!r}: {e}") from None


def make_tracker(name: str, **options: Any) -> Tracker:
    """Build the tracker ``name`` (``auto`` allowed) with its defaults updated by ``options``."""
    resolved = resolve_tracker(name)
    if resolved == NONE:
        raise TrackerError("tracker 'none' tracks nothing; there is no tracker to build")
    spec = TRACKERS[resolved]
    try:
        return spec.factory(**tracker_options(resolved, options))
    except TypeError as e:  # an option the tracker does not take
        raise TrackerError(f"bad options for tracker {resolved!r}: {e}") from None


def register_tracker(spec: TrackerSpec) -> None:
    """Add (or replace) a row of :data:`TRACKERS`."""
    if spec.name in (AUTO, NONE):
        raise TrackerError(f"{spec.name!r} is reserved; choose another tracker name")
    TRACKERS[spec.name] = spec


__all__ = ["AUTO", "DEFAULT_TRACKER", "NONE", "TRACKERS", "TrackerSpec", "check_tracker_options",
           "make_tracker",
           "register_tracker", "resolve_tracker", "tracker_names", "tracker_options"]
