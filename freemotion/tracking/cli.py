"""Commands of the tracking package: ``freemotion track``, ``freemotion bench sim``,
``freemotion bench tracking``."""

from __future__ import annotations

import json
from pathlib import Path

import typer
from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TaskID,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)

err = Console(stderr=True, soft_wrap=True)
_COLUMNS = (TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
            TimeElapsedColumn(), TimeRemainingColumn())


def parse_options(text: str) -> dict:
    """``--options``: tracker options as a JSON object (a usage error otherwise)."""
    try:
        opts = json.loads(text)
    except json.JSONDecodeError as e:
        raise typer.BadParameter(f"--options is not JSON: {e}") from None
    if not isinstance(opts, dict):
        raise typer.BadParameter("--options must be a JSON object of tracker options")
    return opts


class _StageBars:
    """Rich progress bars for :func:`~freemotion.tracking.run.track_to_folder`'s stages: a
    bar per stage, the finished one removed."""

    def __init__(self, bars: Progress):
        self.bars = bars
        self.tasks: dict[str, TaskID] = {}

    def __call__(self, stage: str, done: int, total: int | None) -> None:
        if stage not in self.tasks:
            for task in self.tasks.values():
                self.bars.remove_task(task)
            self.tasks = {stage: self.bars.add_task(stage, total=total)}
        self.bars.update(self.tasks[stage], completed=done, total=total)


def register(app: typer.Typer, *, bench_app: typer.Typer, eval_app: typer.Typer) -> None:
    @app.command()
    def track(
        clip: str = typer.Argument(..., help="Clip file (.npz, .bvh) or synthetic:NAME "
                                             "(standing, weight_shift, stepping_in_place, squat)."),
        tracker: str = typer.Option("auto", help="Tracker: auto (sampling), sampling, pd, "
                                                 "controlvae."),
        scene: str | None = typer.Option(None, help="Scene file (JSON/YAML) or a type name."),
        out: Path = typer.Option(Path("track_out"), help="Output folder."),
        samples: int | None = typer.Option(None, help="Sampling tracker: samples per CEM "
                                                         "iteration (twice that in hard windows)."),
        horizon: float | None = typer.Option(None, help="Sampling tracker: horizon (s)."),
        noise: float | None = typer.Option(None, help="Sampling tracker: knot noise (rad)."),
        iterations: int | None = typer.Option(None, help="Sampling tracker: CEM iterations."),
        seed: int | None = typer.Option(None, help="Sampling tracker: random seed."),
        video: bool = typer.Option(True, "--video/--no-video",
                                   help="Write tracking.mp4 (reference left, simulation right)."),
        video_size: int = typer.Option(384, min=16, max=2048,
                                       help="Video: pixels per side of each half."),
        policy: Path | None = typer.Option(None, show_default="the shipped one",
                                           help="controlvae tracker: checkpoint."),
        as_json: bool = typer.Option(False, "--json", help="Print the metrics as JSON."),
    ) -> None:
        """Track a clip in the simulation; write motion.npz, motion.bvh, tracking.mp4 (reference
        left, simulation right) and metrics.json."""
        from freemotion.errors import InputError
        from freemotion.physics.scene import SceneError
        from freemotion.tracking.base import TrackerError
        from freemotion.tracking.run import TrackOptions, track_to_folder

        options = TrackOptions(tracker=tracker, samples=samples, horizon=horizon, noise=noise,
                               iterations=iterations, seed=seed, policy=policy, video=video,
                               video_size=video_size)
        try:
            with Progress(*_COLUMNS, console=err, transient=True) as bars:
                run = track_to_folder(clip, out, scene=scene, options=options,
                                      progress=_StageBars(bars))
        except (InputError, SceneError, TrackerError) as e:
            raise typer.BadParameter(str(e)) from None
        if as_json:
            typer.echo(json.dumps(run.to_dict()))
            return
        for n in run.notes:
            err.print(f"[yellow]note:[/] {n}")
        err.print(f"success={run.success}  MPJPE {run.mpjpe_mm:.1f} mm  "
                  f"(local {run.mpjpe_local_mm:.1f} mm)  "
                  f"{run.wall_s_per_motion_s:.1f} wall s / motion s  → {out}")

    @bench_app.command("sim")
    def bench_sim_cmd(seconds: float = typer.Option(5.0, help="Simulated seconds per case."),
                      as_json: bool = typer.Option(False, "--json",
                                                   help="One line of JSON (else indented).")
                      ) -> None:
        """Simulated seconds per wall second (single thread), flat and height field."""
        from freemotion.tracking.bench import bench_sim

        with err.status("simulating …"):
            out = bench_sim(seconds)
        typer.echo(json.dumps(out, indent=None if as_json else 2))

    @bench_app.command("tracking")
    def bench_tracking_cmd(
        tracker: str = typer.Option("sampling", help="Tracker to measure: a name of the "
                                    "tracker registry (sampling, pd, controlvae)."),
        clips: str | None = typer.Option(None, help="Comma-separated clip names (CMU names "
                                                       "like 02_02, synthetic names)."),
        max_seconds: float | None = typer.Option(None, help="Cut every clip to this length."),
        options: str = typer.Option("{}", help="Tracker options as a JSON object, e.g. "
                                               '\'{"samples": 32, "iterations": 2}\'.'),
        as_json: bool = typer.Option(False, "--json", help="One line of JSON (else indented)."),
    ) -> None:
        """Track reference clips: success rate, MPJPE, wall seconds per motion second."""
        from freemotion.tracking.bench import bench_tracking
        from freemotion.tracking.registry import TrackerError

        names = [c.strip() for c in clips.split(",")] if clips else None
        opts = parse_options(options)
        with Progress(console=err, transient=True) as prog:
            task = prog.add_task("tracking", total=None)
            try:
                out = bench_tracking(tracker, names, max_seconds,
                                     progress=lambda n: prog.update(task, description=n), **opts)
            except (TrackerError, TypeError, ValueError) as e:
                raise typer.BadParameter(str(e)) from None
        typer.echo(json.dumps(out, indent=None if as_json else 2))
