"""The four tasks end to end: build the cases, run them, evaluate, write the tables.

``run_task("hsi", out="runs/hsi")`` is what ``freemotion task hsi --out runs/hsi`` does. The
defaults depend on the model: with the builtin planner they are sized to finish on a 2-core CPU
machine in well under an hour per task (fewer HSI trials and stepping-stone runs, a coarser d
sweep); with a real model they are the paper's (see docs/tasks.md).
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

from freemotion.body.kinematics import KinematicModel
from freemotion.tasks import hsi, stepping
from freemotion.tasks.cases import TASKS, Case, TaskError, select
from freemotion.tasks.metrics import contact_metrics, stepping_metrics
from freemotion.tasks.runner import (
    CaseProgress,
    RunSettings,
    evaluated_clip,
    read_row,
    resolve_llm,
    run_case,
    run_cases,
)
from freemotion.tasks.synthesis import style_cases, synthesis_cases
from freemotion.tasks.tables import TABLES

if TYPE_CHECKING:  # pragma: no cover
    from freemotion.motion.clip import Clip
    from freemotion.pipeline.report import RunReport

TABLE_JSON = "table.json"
TABLE_MD = "table.md"
#: The settings a task folder was made with (a folder never mixes runs of different settings).
SETTINGS_FILE = "task.json"


def _check_folder(folder: Path, settings: dict) -> None:
    path = folder / SETTINGS_FILE
    if path.exists():
        old = json.loads(path.read_text())
        diff = {k: (old.get(k), v) for k, v in settings.items() if old.get(k) != v}
        if diff:
            said = ", ".join(f"{k} {a!r} → {b!r}" for k, (a, b) in diff.items())
            raise TaskError(f"{folder} holds runs made with other settings ({said}); choose "
                            "another --out for these settings")
    path.write_text(json.dumps(settings, indent=2))


def _kinematic(folder: Path) -> Clip:
    from freemotion.motion.clip import Clip

    return Clip.load(folder / "motion_kinematic.npz")


def _require_tracking(metrics: dict, which: str, report: RunReport) -> None:
    """A tracked clip whose tracking failed is no success: the run's motion is then the
    kinematic clip, not a simulated one (HSI and stepping stones alike)."""
    if which == "tracked" and not (report.tracking is not None and report.tracking.success):
        metrics["success"] = False
        metrics["tracking_failed"] = True


def evaluate_hsi(case: Case, folder: Path, report: RunReport) -> dict:
    """Contact metrics of a HSI trial (see :mod:`freemotion.tasks.metrics`)."""
    clip, which = evaluated_clip(folder, report)
    joint, target = case.meta["joint"], case.meta["target"]
    km = KinematicModel()
    m = contact_metrics(clip, joint, target, km)
    _require_tracking(m, which, report)
    kin = contact_metrics(_kinematic(folder), joint, target, km)
    return {"clip": which, **m, "kinematic": {
        k: kin[k] for k in ("contact_error_m", "joint_distance_m", "success")}}


def evaluate_stepping(case: Case, folder: Path, report: RunReport) -> dict:
    """Stones reached and falls of a stepping-stone run."""
    from freemotion.physics.scene import Scene

    scene = Scene.from_dict(case.scene)
    clip, which = evaluated_clip(folder, report)
    m = stepping_metrics(clip, scene)
    _require_tracking(m, which, report)
    kin = stepping_metrics(_kinematic(folder), scene)
    return {"clip": which, **m, "kinematic": {k: kin[k] for k in ("stones_reached", "success")}}


def default_trials(task: str, builtin: bool) -> int:
    """HSI trials per task (stepping stones: runs per d) when ``--trials`` is not given."""
    if task == "hsi":
        return hsi.BUILTIN_TRIALS if builtin else hsi.PAPER_TRIALS
    if task == "stepping-stones":
        return stepping.BUILTIN_RUNS if builtin else stepping.PAPER_RUNS
    raise TaskError(f"--trials applies to hsi and stepping-stones, not {task}")


def task_cases(task: str, *, trials: int | None = None, builtin: bool = True,
               seed: int = 0) -> list[Case]:
    """Every case of ``task`` (for stepping stones: every setting at every d of the default
    sweep — the runner stops each setting's sweep early)."""
    if task == "synthesis":
        return synthesis_cases()
    if task == "style":
        return style_cases()
    if task == "hsi":
        n = trials or default_trials(task, builtin)
        return [c for k in hsi.HSI_TASKS for c in hsi.hsi_cases(k, n, seed=seed)]
    if task == "stepping-stones":
        n = trials or default_trials(task, builtin)
        ds = stepping.distances(stepping.BUILTIN_DISTANCES if builtin
                                else stepping.PAPER_DISTANCES)
        return [stepping.stepping_case(s, d, r) for s in stepping.SETTINGS for d in ds
                for r in range(n)]
    raise TaskError(f"unknown task {task!r}; tasks are: {', '.join(TASKS)}")


def _run_stepping(cases: list[Case], out: Path, settings: RunSettings, progress: bool
                  ) -> list[dict]:
    """Run the sweep setting by setting, d ascending; stop a setting at the first d where
    every run failed (the rest are recorded as not run)."""
    spec, builtin = resolve_llm(settings.llm)
    rows: list[dict] = []
    with CaseProgress(len(cases), enabled=progress, title="stepping-stones") as bar:
        for key in dict.fromkeys(c.group for c in cases):
            mine = [c for c in cases if c.group == key]
            stopped_at = None
            for d in sorted({c.meta["d"] for c in mine}):
                ok = []
                for case in (c for c in mine if c.meta["d"] == d):
                    if stopped_at is not None:
                        bar.advance()
                        continue
                    folder = out / case.name
                    row = read_row(folder)
                    if row is None or row.get("status") == "failed":
                        row = run_case(case, folder, settings, spec=spec, builtin=builtin,
                                       evaluate=evaluate_stepping, say=bar.case(case.name))
                    rows.append(row)
                    ok.append(row.get("status") == "done"
                              and bool(row.get("evaluation", {}).get("success")))
                    bar.advance()
                if stopped_at is None and ok and not any(ok):
                    stopped_at = d
    return rows


def run_task(task: str, *, out: str | Path, llm: str | None = None, trials: int | None = None,
             cases: str | None = None, tracker: str = "auto", ablation: str | None = None,
             image_size: int | None = None, preview: bool = False, no_cache: bool = False,
             distances: str | None = None, seed: int = 0, progress: bool = True) -> dict:
    """Run ``task`` into ``out`` and write ``out/table.json`` and ``out/table.md``.

    Args:
        task: ``synthesis``, ``style``, ``hsi`` or ``stepping-stones``.
        out: the task folder; each case runs in ``out/<case>/`` (resumable).
        llm: model spec (default: the configured one, else the builtin planner).
        trials: HSI trials per task / stepping-stone runs per d (default: see
            :func:`default_trials`).
        cases: comma-separated case names, labels or groups (default: all).
        tracker: ``auto``, ``controlvae``, ``sampling`` or ``none``.
        ablation: ``no-body-part-descriptions`` or ``no-visual-feedback``.
        distances: stepping-stone d sweep, ``"start:stop:step"`` or ``"0.5,0.8"``.
    Returns:
        the table (``table.json``'s content).
    """
    if task not in TASKS:
        raise TaskError(f"unknown task {task!r}; tasks are: {', '.join(TASKS)}")
    if trials is not None and trials < 1:
        raise TaskError("--trials must be at least 1")
    spec, builtin = resolve_llm(llm)
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    all_cases = task_cases(task, trials=trials, builtin=builtin, seed=seed)
    if task == "stepping-stones" and distances:
        try:
            ds = stepping.distances(distances)
        except ValueError as e:
            raise TaskError(f"--distances: {e}") from None
        n = trials or default_trials(task, builtin)
        all_cases = [stepping.stepping_case(s, d, r) for s in stepping.SETTINGS for d in ds
                     for r in range(n)]
    chosen = select(all_cases, cases)
    settings = RunSettings(llm=spec, tracker=tracker, ablation=ablation, image_size=image_size,
                           preview=preview, no_cache=no_cache)
    _check_folder(folder, {"task": task, "llm": spec, "tracker": tracker, "ablation": ablation})
    t0 = time.perf_counter()
    if task == "stepping-stones":
        rows = _run_stepping(chosen, folder, settings, progress)
    else:
        rows = run_cases(chosen, folder, settings, progress=progress, title=task,
                         evaluate=evaluate_hsi if task == "hsi" else None)
    info: dict[str, Any] = {"llm": spec, "builtin": builtin, "tracker": tracker,
                            "ablation": ablation, "wall_s": round(time.perf_counter() - t0, 1),
                            "case_wall_s": round(sum(r.get("wall_s", 0.0) for r in rows), 1)}
    if task in ("hsi", "stepping-stones"):
        info["trials"] = trials or default_trials(task, builtin)
    data, md = TABLES[task](rows, info)
    (folder / TABLE_JSON).write_text(json.dumps(data, indent=2, default=float))
    (folder / TABLE_MD).write_text(md)
    return data
