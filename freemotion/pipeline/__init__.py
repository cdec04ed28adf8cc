"""The stages of a run over a run folder, and the typed run report.

* :mod:`~freemotion.pipeline.run_folder`: the folder's file names, opening it, ``report.json``
  in and out, and the checks that tell a resumed run which stages are finished;
* :mod:`~freemotion.pipeline.report`: :class:`RunReport` (``report.json``), with
  :class:`TrackingReport`, :class:`PlausibilityReport` and :class:`MotionSource`;
* :mod:`~freemotion.pipeline.stages`: one resumable function per stage (``keyframes``,
  ``interpolate``, ``track``, ``export``, ``view``); :func:`freemotion.generate` runs them in
  turn.
"""

from freemotion.pipeline.report import MotionSource, PlausibilityReport, RunReport, TrackingReport
from freemotion.pipeline.run_folder import PipelineError, RunFolder

__all__ = ["MotionSource", "PipelineError", "PlausibilityReport", "RunFolder", "RunReport",
           "TrackingReport"]
