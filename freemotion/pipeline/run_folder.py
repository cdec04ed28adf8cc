"""The run folder: its file names, opening it, reading and writing ``report.json``, and the
checks that tell a resumed run which stages are finished.

A stage is finished when its output files exist and none is older than the files it was made
from (a stage that is redone rewrites its outputs, so every later stage is redone too), and
when the settings it depends on are the same (see :mod:`freemotion.pipeline.stages`).
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

from freemotion.errors import FreeMotionError
from freemotion.pipeline.report import RunReport

#: The run folder's files, named once.
KEYFRAMES = "keyframes.json"
STATE = "state.json"
KINEMATIC = "motion_kinematic.npz"
MOTION = "motion.npz"
TRACKED = "motion_tracked.npz"
TRACKING = "tracking.json"
REPORT = "report.json"
OUTPUTS = {
    "bvh": "motion.bvh",
    "humanml3d": "motion_humanml3d.npy",
    "smpl": "motion_smpl.npz",
    "preview": "preview.mp4",
    "viewer": "viewer.html",
}
#: What :func:`freemotion.motion.video.export_video` writes where ffmpeg is missing.
PREVIEW_GIF = "preview.gif"
#: A keyframes.json whose stage has not ended says so with this stop reason (a checkpoint).
RUNNING = "running"


class PipelineError(FreeMotionError, RuntimeError):
    """A stage of the pipeline that cannot run (bad tracker name, unreadable run folder)."""


@dataclass(frozen=True)
class RunFolder:
    """One run's folder (:mod:`freemotion.api` lists what it holds)."""

    path: Path

    @classmethod
    def open(cls, out: str | Path | None, *, resume: bool) -> RunFolder:
        """The folder ``out`` (default ``runs/<timestamp>``), created. Without ``resume`` it
        must be new or empty: nothing of another run is overwritten."""
        path = Path(out) if out is not None else Path("runs") / time.strftime("%Y%m%d-%H%M%S")
        if path.exists() and any(path.iterdir()) and not resume:
            raise PipelineError(f"{path} already holds files; pass resume=True (--resume) to "
                                "continue that run, or choose another folder")
        path.mkdir(parents=True, exist_ok=True)
        return cls(path)

    def __truediv__(self, name: str) -> Path:
        return self.path / name

    def exists(self, name: str) -> bool:
        return (self.path / name).exists()

    def keyframes_done(self) -> bool:
        """True when the keyframe stage ended (designer said "Done" or the limit was reached);
        an interrupted stage leaves ``stop_reason: "running"``."""
        if not (self.exists(KEYFRAMES) and self.exists(STATE)):
            return False
        stop = json.loads((self / KEYFRAMES).read_text()).get("stop_reason")
        return stop not in (None, "", RUNNING)

    def up_to_date(self, outputs: Iterable[str], inputs: Iterable[str]) -> bool:
        """True when every file of ``outputs`` exists and none is older than an existing file
        of ``inputs`` (modification times)."""
        made = []
        for name in outputs:
            p = self / name
            if not p.exists():
                return False
            made.append(p.stat().st_mtime_ns)
        used = [(self / n).stat().st_mtime_ns for n in inputs if self.exists(n)]
        return not used or not made or min(made) >= max(used)

    def preview_file(self) -> str | None:
        """The preview video's name (MP4, or GIF where ffmpeg was missing), None if none."""
        for name in (OUTPUTS["preview"], PREVIEW_GIF):
            if self.exists(name):
                return name
        return None

    def read_report(self) -> RunReport | None:
        """The pipeline's ``report.json``, or None when there is none yet (the keyframe stage
        writes its own report under the same name until the pipeline's replaces it)."""
        from freemotion.agents.session import REPORT_FORMAT

        if not self.exists(REPORT):
            return None
        try:
            data = json.loads((self / REPORT).read_text())
        except json.JSONDecodeError as e:
            raise PipelineError(f"{self / REPORT} is not valid JSON ({e}); delete it to make "
                                "it again with resume") from None
        if not isinstance(data, dict) or data.get("format") == REPORT_FORMAT:
            return None
        return RunReport.from_dict(data)

    def write_report(self, report: RunReport) -> Path:
        """Write ``report.json`` (atomically: a reader never sees half a file)."""
        path = self / REPORT
        tmp = path.with_suffix(".json.tmp")
        tmp.write_text(json.dumps(report.to_dict(), indent=2, default=float))
        os.replace(tmp, path)
        return path
