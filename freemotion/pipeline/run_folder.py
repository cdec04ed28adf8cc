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
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from freemotion.atomic import temporary_owner, write_text
from freemotion.errors import FreeMotionError, InputError, RunError
from freemotion.pipeline.report import RunReport

#: The run folder's files, named once.
KEYFRAMES = "keyframes.json"
STATE = "state.json"
KINEMATIC = "motion_kinematic.npz"
MOTION = "motion.npz"
TRACKED = "motion_tracked.npz"
TRACKING = "tracking.json"
REPORT = "report.json"
#: The lock file of a folder a run is working in (removed when it ends).
LOCK = ".freemotion.lock"
#: How long (s) a run waits for the process holding its folder's lock to end before it refuses
#: to start (see :func:`_ends_within`).
LOCK_GRACE_S = 3.0
OUTPUTS = {
    "bvh": "motion.bvh",
    "glb": "motion.glb",
    "humanml3d": "motion_humanml3d.npy",
    "smpl": "motion_smpl.npz",  # AMASS SMPL-H layout, Z-up
    "smpl_yup": "motion_smpl_yup.npz",  # plain SMPL (T, 72), Y-up
    "preview": "preview.mp4",
    "viewer": "viewer.html",
}
#: What :func:`freemotion.motion.video.export_video` writes where ffmpeg is missing.
PREVIEW_GIF = "preview.gif"
#: A keyframes.json whose stage has not ended says so with this stop reason (a checkpoint).
RUNNING = "running"


class FolderInUse(RunError):
    """Another live process runs in this run folder (its lock file names the pid)."""


class RunFolderError(InputError):
    """A run folder that cannot be used (``--out`` names a file or a folder that holds files
    without resume, its ``report.json`` is
    damaged): a usage error, exit code 2, as a damaged ``state.json`` is."""


class ResumeError(InputError):
    """A run folder that cannot be resumed with this request (no run there, another instruction
    or scene): a usage error, exit code 2."""


def _lock_pid(path: Path) -> int | None:
    try:
        return int(path.read_text().strip())
    except (OSError, ValueError):
        return None


def _alive(pid: int) -> bool:
    """Whether a process ``pid`` runs (on this machine). A zombie does not: a killed worker
    stays one until its parent reaps it, and a batch's retry of its run comes sooner."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's process
        return True
    return not _zombie(pid)


def _ends_within(pid: int, seconds: float) -> bool:
    """Whether ``pid`` is gone (or a zombie) within ``seconds``: a process killed with
    SIGKILL is still alive for a moment, and on a loaded machine a batch's retry of its run
    came within that moment."""
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        time.sleep(0.05)
        if not _alive(pid):
            return True
    return False


def _zombie(pid: int) -> bool:
    """Whether ``pid`` has exited but is not yet reaped (Linux ``/proc``; False elsewhere)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    # The state follows the command name, which is in parentheses and may hold spaces.
    return stat[stat.rfind(")") + 1:].split()[:1] == ["Z"]


class PipelineError(FreeMotionError, RuntimeError):
    """A stage of the pipeline that cannot run (bad tracker name, unreadable run folder)."""


@dataclass(frozen=True)
class RunFolder:
    """One run's folder (:mod:`freemotion.api` lists what it holds)."""

    path: Path

    @classmethod
    def open(cls, out: str | Path | None, *, resume: bool) -> RunFolder:
        """The folder ``out`` (default ``runs/<timestamp>``), created. Without ``resume`` it
        must be new or empty: nothing of another run is overwritten; with ``resume`` it must
        exist (:meth:`check_resume` then checks what it holds)."""
        path = Path(out) if out is not None else Path("runs") / time.strftime("%Y%m%d-%H%M%S")
        if path.exists() and not path.is_dir():
            raise RunFolderError(f"{path} is a file; a run needs a folder (--out DIR)")
        if resume and not path.is_dir():
            raise ResumeError(f"nothing to resume: {path} does not exist; drop --resume to "
                              "start a new run")
        if path.exists() and any(path.iterdir()) and not resume:
            raise RunFolderError(f"{path} already holds files; pass resume=True (--resume) "
                                 "to continue that run, or choose another folder")
        path.mkdir(parents=True, exist_ok=True)
        return cls(path)

    @contextmanager
    def locked(self) -> Iterator[None]:
        """Hold the folder's lock file (:data:`LOCK`, with this process's pid) while the block
        runs. Raises :class:`FolderInUse` while another live process holds it; a lock left by a
        process that is gone (killed) is taken over."""
        path = self / LOCK
        for _ in range(2):
            try:
                fd = os.open(path, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
            except FileExistsError:
                pid = _lock_pid(path)
                if pid is not None and _alive(pid) and not _ends_within(pid, LOCK_GRACE_S):
                    raise FolderInUse(f"{self.path} is in use by another FreeMotion run (pid "
                                      f"{pid}, {path}); wait for it to end or stop it") from None
                path.unlink(missing_ok=True)  # stale: its process is gone
                continue
            with os.fdopen(fd, "w") as f:
                f.write(str(os.getpid()))
            break
        else:
            raise FolderInUse(f"{self.path}: could not take the lock {path}")
        self._remove_dead_temporaries()
        try:
            yield
        finally:
            path.unlink(missing_ok=True)

    def _remove_dead_temporaries(self) -> None:
        """Remove the temporary files that writers killed mid-write left (their pid is gone);
        the folder's lock is held, so no live run of this folder writes them."""
        for p in self.path.rglob(".*"):
            pid = temporary_owner(p)
            if pid is not None and p.is_file() and not _alive(pid):
                p.unlink(missing_ok=True)

    def remove_if_empty(self) -> None:
        """Remove the folder (and its empty subfolders) when it holds no file."""
        if self.path.is_dir() and not any(p.is_file() for p in self.path.rglob("*")):
            for p in sorted(self.path.rglob("*"), reverse=True):
                p.rmdir()
            self.path.rmdir()

    def has_run(self) -> bool:
        """True when the folder holds (part of) a run: its report or the agents' state."""
        return self.exists(REPORT) or self.exists(STATE)

    def check_resume(self, instruction: str, scene: dict[str, Any],
                     model: str | None = None) -> RunReport | None:
        """Before resuming: the folder holds a run of this ``instruction`` in this ``scene``
        (a :meth:`Scene.to_dict <freemotion.physics.scene.Scene.to_dict>`) and, when ``model``
        (a model spec) is given, its keyframes are that model's; returns its report (None when
        only the agents' state was written). Raises :class:`ResumeError` naming what differs,
        so that keyframes made for one request never serve another."""
        if not self.has_run():
            raise ResumeError(f"nothing to resume in {self.path}: it holds no FreeMotion run "
                              f"({REPORT} or {STATE}); drop --resume to start a new run there")
        report = self.read_report()
        if report is not None:
            was, where = report.instruction, self.path / REPORT
        else:
            try:
                was = str(json.loads((self / STATE).read_text())["settings"]["instruction"])
            except (OSError, ValueError, KeyError, TypeError) as e:
                raise ResumeError(f"cannot resume {self.path}: {self / STATE} is unreadable "
                                  f"({e})") from None
            where = self / STATE
        if was != instruction:
            raise ResumeError(f"cannot resume {self.path} with another instruction: it was made "
                              f"for {was!r} ({where}), not {instruction!r}; choose another "
                              "folder for a new run")
        made_by = report.model if report is not None else None
        if not made_by:
            made_by = self._state_model()
        if model and made_by and model != made_by:
            raise ResumeError(f"cannot resume {self.path} with another model: its keyframes "
                              f"were made by {made_by!r}, not {model!r}; resume without --llm "
                              f"(or with --llm {made_by}), or choose another folder")
        if report is not None and report.scene and report.scene != scene:
            raise ResumeError(f"cannot resume {self.path} in another scene: its keyframes were "
                              f"made in {report.scene}, not {scene}; choose another folder")
        return report

    def _state_model(self) -> str | None:
        """The model spec the agents' state names (None when unreadable or absent)."""
        try:
            return str(json.loads((self / STATE).read_text())["model"]) or None
        except (OSError, ValueError, KeyError, TypeError):
            return None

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
            raise RunFolderError(f"{self / REPORT} is not valid JSON ({e}); delete it to make "
                                 "it again with resume") from None
        if not isinstance(data, dict) or data.get("format") == REPORT_FORMAT:
            return None
        return RunReport.from_dict(data)

    def write_report(self, report: RunReport) -> Path:
        """Write ``report.json`` (atomically: a reader never sees half a file)."""
        return write_text(self / REPORT, json.dumps(report.to_dict(), indent=2, default=float))
