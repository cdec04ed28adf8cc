"""Run a task's cases with :func:`freemotion.generate`, resumably, and evaluate each run.

Every case gets its own run folder ``OUT/<case>/`` (all of the pipeline's outputs are kept);
when it is finished its row is written to ``OUT/<case>/case.json``. Running again skips the
cases with a row (a failed case is run again), and resumes an interrupted one with
``generate(resume=True)`` (the agents skip the model requests already answered).

With the builtin planner, instructions outside its catalogue are not run: their row says
``status: "skipped"`` with the reason — never a made-up motion. The builtin planner does not
look at the pictures, so its runs render them at :data:`BUILTIN_IMAGE_SIZE` px (the keyframes
are generated first with :func:`freemotion.agents.generate_keyframes`, which has that option,
then :func:`freemotion.generate` resumes from them).
"""

from __future__ import annotations

import json
import time
import traceback
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import TYPE_CHECKING, Any

from freemotion.agents.builtin.planner import PICTURE_PX
from freemotion.atomic import write_text
from freemotion.tasks.cases import Case

if TYPE_CHECKING:  # pragma: no cover
    from freemotion.motion.clip import Clip
    from freemotion.pipeline.report import RunReport
    from freemotion.progress import Progress

CASE_FILE = "case.json"
ERROR_FILE = "error.txt"
#: Picture size for the builtin planner's runs (it reads coordinates, not pictures).
BUILTIN_IMAGE_SIZE = PICTURE_PX
#: The plausibility metrics kept in the tables, per clip.
PLAUSIBILITY_KEYS = ("penetration_mm", "float_mm", "skating_mm", "skating_ratio")

#: ``evaluate(case, folder, report)``: a task's metrics of a finished run (a JSON-ready dict).
Evaluate = Callable[[Case, Path, "RunReport"], dict]


@dataclass(frozen=True)
class RunSettings:
    """What every case of a task run shares (see :func:`freemotion.generate`)."""

    llm: str | None = None
    tracker: str = "auto"
    ablation: str | None = None
    image_size: int | None = None
    preview: bool = False
    no_cache: bool = False
    temperature: float | None = None


def resolve_llm(llm: str | None) -> tuple[str, bool]:
    """The model spec the runs will use and whether it is the builtin planner."""
    import freemotion.agents.builtin  # noqa: F401  (registers the builtin backend)
    from freemotion.llm.config import resolve_config
    from freemotion.llm.registry import parse_spec

    config, _ = resolve_config(llm)
    return config.spec, parse_spec(config.spec)[0] == "builtin"


def _write_json(path: Path, data: Any) -> None:
    write_text(path, json.dumps(data, indent=2, default=float))


def read_row(folder: Path) -> dict | None:
    """The finished row of a case folder, or None."""
    p = folder / CASE_FILE
    return json.loads(p.read_text()) if p.exists() else None


def _plausibility(report: RunReport) -> dict:
    out = {}
    clips = report.plausibility.clips() if report.plausibility is not None else {}
    for clip, values in clips.items():
        out[clip] = {k: float(values[k]) for k in PLAUSIBILITY_KEYS if k in values}
    return out


def result_summary(folder: Path, report: RunReport) -> dict:
    """Keyframes, duration, tracking and plausibility of a finished run folder."""
    from freemotion.motion.clip import Clip

    kin = Clip.load(folder / "motion_kinematic.npz")
    tr = report.tracking
    tracking = {}
    if tr is not None and tr.ran:  # without tracking the row keeps no tracking numbers
        tracking = {"success": tr.success, "mpjpe_mm": tr.mpjpe_mm,
                    "failed_frame": tr.failed_frame, "reason": tr.reason}
    keyframes = json.loads((folder / "keyframes.json").read_text()).get("keyframes", [])
    stages = dict(report.stages)
    agents_s = float((report.agents or {}).get("wall_time_s", 0.0))
    # the stages' own seconds, kept in report.json when a resumed run skips them (the agents'
    # wall counts once: the keyframe stage includes it when it ran them)
    compute_s = max(stages.pop("keyframes", 0.0), agents_s) + sum(stages.values())
    return {
        "compute_s": round(compute_s, 2),
        "keyframes": max(0, len(keyframes) - 1),
        "duration_s": round(kin.num_frames / kin.fps, 3),
        "tracker": tr.tracker if tr is not None else None,
        "tracking": tracking,
        "motion_source": report.motion_source_text,
        "plausibility": _plausibility(report),
        "model_calls": report.model_calls,
    }


def evaluated_clip(folder: Path, report: RunReport) -> tuple[Clip, str]:
    """The clip a task's metric is computed on and its name: the tracked clip when a tracker
    ran (``motion_tracked.npz``, up to its failure when it failed), else the kinematic one."""
    from freemotion.motion.clip import Clip

    if report.tracking is not None and report.tracking.ran and \
            (folder / "motion_tracked.npz").exists():
        return Clip.load(folder / "motion_tracked.npz"), "tracked"
    return Clip.load(folder / "motion_kinematic.npz"), "kinematic"


def run_case(case: Case, folder: Path, settings: RunSettings, *, spec: str, builtin: bool,
             evaluate: Evaluate | None = None,
             say: Callable[[str, str], None] | None = None) -> dict:
    """Run one case in ``folder`` (resuming what is there) and return its row (also written to
    ``folder/case.json``). Errors of the run become a ``failed`` row with the message."""
    from freemotion.physics.scene import Scene
    from freemotion.pipeline.run import generate

    row: dict[str, Any] = {"name": case.name, "label": case.label, "group": case.group,
                           "instruction": case.instruction, "meta": dict(case.meta)}
    folder.mkdir(parents=True, exist_ok=True)
    if builtin:
        from freemotion.agents.builtin import CatalogueError, recognise

        try:
            motion, style = recognise(case.instruction)
            row["builtin"] = {"motion": motion.name, "style": style.name}
        except CatalogueError:
            row.update(status="skipped", reason="not in the builtin catalogue")
            _write_json(folder / CASE_FILE, row)
            return row
    t0 = time.perf_counter()
    try:
        scene = Scene.from_dict(case.scene) if case.scene else Scene.flat()
        size = settings.image_size or (BUILTIN_IMAGE_SIZE if builtin else None)
        started = (folder / "state.json").exists()
        if size is not None:
            from freemotion.pipeline.run_folder import RunFolder

            if not RunFolder(folder).keyframes_done():
                from freemotion.agents import generate_keyframes

                generate_keyframes(case.instruction, llm=spec, out_dir=folder,
                                   max_keyframes=case.max_keyframes, seed=case.seed,
                                   temperature=settings.temperature, ablation=settings.ablation,
                                   task=case.task, image_size=size, resume=started,
                                   no_cache=settings.no_cache, scene=scene.parts(),
                                   progress=_text_progress(say))
        with warnings.catch_warnings():  # e.g. scipy's gimbal-lock notes of the BVH export
            warnings.simplefilter("ignore", UserWarning)
            result = generate(case.instruction, llm=spec, scene=scene, out=folder,
                              tracker=settings.tracker, resume=any(folder.iterdir()),
                              max_keyframes=case.max_keyframes, seed=case.seed,
                              temperature=settings.temperature, ablation=settings.ablation,
                              task=case.task, preview=settings.preview,
                              no_cache=settings.no_cache, progress=_text_progress(say))
        row.update(status="done", **result_summary(folder, result.report))
        if evaluate is not None:
            row["evaluation"] = evaluate(case, folder, result.report)
    except KeyboardInterrupt:
        raise
    except Exception as e:  # noqa: BLE001 - a failed case is a row, the run goes on
        (folder / ERROR_FILE).write_text(traceback.format_exc())
        row.update(status="failed", reason=f"{type(e).__name__}: {e}")
    row["wall_s"] = round(time.perf_counter() - t0, 2)
    _write_json(folder / CASE_FILE, row)
    return row


def _text_progress(say: Callable[[str, str], None] | None) -> Progress | None:
    """The pipeline's progress events as ``say(stage, line)`` calls (the case progress bar)."""
    if say is None:
        return None
    return lambda event: say(event.stage, str(event))


class CaseProgress:
    """A rich progress bar over cases; the current case and pipeline stage in its text."""

    def __init__(self, total: int, *, enabled: bool = True, title: str = "cases"):
        from rich.console import Console
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            TextColumn,
            TimeElapsedColumn,
        )

        self.enabled = enabled
        self.progress = Progress(TextColumn("[bold]{task.fields[title]}"), BarColumn(),
                                 MofNCompleteColumn(), TimeElapsedColumn(),
                                 TextColumn("{task.description}"),
                                 console=Console(stderr=True), disable=not enabled)
        self.task = self.progress.add_task("", total=total, title=title)

    def __enter__(self) -> CaseProgress:
        self.progress.__enter__()
        return self

    def __exit__(self, kind: type[BaseException] | None, error: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.progress.__exit__(kind, error, tb)

    def case(self, name: str) -> Callable[[str, str], None]:
        self.progress.update(self.task, description=name)

        def say(stage: str, line: str) -> None:
            self.progress.update(self.task, description=f"{name}: {stage} {line[:60]}")
        return say

    def advance(self) -> None:
        self.progress.advance(self.task)


def run_cases(cases: list[Case], out: Path, settings: RunSettings, *,
              evaluate: Evaluate | None = None, progress: bool = True,
              title: str = "cases") -> list[dict]:
    """Run ``cases`` into ``out/<case>/`` (finished ones are read back, not run)."""
    spec, builtin = resolve_llm(settings.llm)
    rows = []
    with CaseProgress(len(cases), enabled=progress, title=title) as bar:
        for case in cases:
            say = bar.case(case.name)
            folder = out / case.name
            row = read_row(folder)
            if row is None or row.get("status") == "failed":
                row = run_case(case, folder, settings, spec=spec, builtin=builtin,
                               evaluate=evaluate, say=say)
            rows.append(row)
            bar.advance()
    return rows
