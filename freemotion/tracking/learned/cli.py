"""``freemotion train-tracker`` and ``freemotion bench controlvae``."""

from __future__ import annotations

import json
import sys
import time
from contextlib import AbstractContextManager, ExitStack
from enum import Enum
from pathlib import Path
from typing import TYPE_CHECKING, Any

import typer
from rich.console import Console
from rich.markup import escape
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

from freemotion.tracking.learned.run import TrainObserver

if TYPE_CHECKING:
    from freemotion.tracking.learned.train import IterationLog


class ConfigName(str, Enum):
    cpu = "cpu"
    paper = "paper"
    tiny = "tiny"


class ActionModeName(str, Enum):
    absolute = "absolute"
    residual = "residual"
    feedforward = "feedforward"


class MethodName(str, Enum):
    controlvae = "controlvae"
    distill = "distill"
    ppo = "ppo"


class DeviceName(str, Enum):
    cpu = "cpu"
    cuda = "cuda"


def _fail(message: str) -> None:
    Console(stderr=True, soft_wrap=True).print(f"[red]error:[/red] {escape(str(message))}")
    raise typer.Exit(code=2)


class _TrainingDisplay(TrainObserver):
    """A spinner while the tasks are built, resume lines, then a bar over the run's minutes
    with the latest losses and success rates. A context manager: leaving it ends the bar."""

    def __init__(self, console: Console, minutes: float):
        self.console, self.seconds = console, minutes * 60.0
        self.stack = ExitStack()
        self.t0 = time.perf_counter()

    def __enter__(self) -> _TrainingDisplay:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stack.close()

    def preparing(self, tasks: int) -> AbstractContextManager[Any]:
        return self.console.status(f"preparing {tasks} clip × scene tasks")

    def message(self, text: str) -> None:
        self.console.print(text)

    def start(self, iteration: int) -> None:
        self.t0 = time.perf_counter()
        self.bar = self.stack.enter_context(Progress(
            TextColumn("[bold]train[/bold] it {task.fields[it]}"), BarColumn(),
            TextColumn("{task.fields[stats]}"), TimeElapsedColumn(), console=self.console,
            transient=False))
        self.job = self.bar.add_task("train", total=self.seconds, it=iteration,
                                     stats="collecting…")

    def iteration(self, log: IterationLog, row: dict[str, Any]) -> None:
        ev = row.get("eval_success", float("nan"))
        stats = (f"world {log.world_loss:.3f} policy {log.track_loss:.3f} "
                 f"kl {log.kl:.1f} ep-success {log.episode_success:.0%}"
                 + (f" eval {ev:.0%}" if ev == ev else ""))
        self.bar.update(self.job, completed=min(time.perf_counter() - self.t0, self.seconds),
                        it=log.iteration, stats=stats)


def register(app: typer.Typer, *, bench_app: typer.Typer, eval_app: typer.Typer) -> None:
    @app.command("train-tracker")
    def train_tracker(
        clips: list[Path] = typer.Argument(..., help="Clip files (.npz, .bvh) or folders of them."),
        out: Path = typer.Option(..., "--out", help="Checkpoint file to write (and resume)."),
        scene: list[str] = typer.Option(["flat"], "--scene",
                                        help="Scene(s) every clip is trained in: flat, terrain, "
                                             "stepping_stones, objects or a scene file; repeat."),
        minutes: float = typer.Option(10.0, help="Wall-clock minutes to train in this run."),
        max_iters: int | None = typer.Option(None, "--max-iters",
                                                help="Stop at this many iterations in total."),
        device: DeviceName = typer.Option(DeviceName.cpu, help="Where the networks train."),
        workers: int = typer.Option(0, help="Rollout worker processes (0: collect in process)."),
        resume: bool = typer.Option(False, "--resume", help="Continue from --out if it exists."),
        config: ConfigName = typer.Option(ConfigName.cpu,
                                          help="Network sizes and schedule (tiny: smoke "
                                               "tests only)."),
        action: ActionModeName = typer.Option(ActionModeName.absolute,
                                              help="PD targets absolute (paper), residual to "
                                                   "the reference pose, or residual to the "
                                                   "reference plus the inverse-dynamics "
                                                   "feed-forward (feedforward)."),
        checkpoint_minutes: float = typer.Option(3.0, help="Checkpoint every this many minutes."),
        eval_every: int = typer.Option(10, help="Full-clip evaluation every N iterations (0: "
                                                "only at the end)."),
        keep_buffer: bool = typer.Option(True, "--keep-buffer/--no-buffer",
                                         help="Save the replay buffer beside the checkpoint."),
        export: Path | None = typer.Option(None, help="Also write a small copy without "
                                                         "optimiser states, and its manifest "
                                                         "(.json) beside it."),
        export_best: bool = typer.Option(True, "--export-best/--export-last",
                                         help="Export the best-evaluated checkpoint "
                                              "(<stem>.best.pt) or the last one."),
        method: MethodName = typer.Option(MethodName.controlvae,
                                          help="controlvae: model-based (world model); distill: "
                                               "behaviour cloning of the sampling tracker with "
                                               "DAgger relabelling; ppo: model-free PPO on "
                                               "the simulation (--workers rollout "
                                               "processes)."),
        seed: int = typer.Option(0, help="Seed of the networks, the sampling and the rollouts."),
        threads: int = typer.Option(0, help="torch threads for training (0: torch's own "
                                    "choice)."),
    ) -> None:
        """Train the ControlVAE-style tracker (policy + world model) on clips in scenes."""
        from freemotion.errors import InputError
        from freemotion.physics.scene import SceneError
        from freemotion.tracking.learned.checkpoint import TrackingCheckpointError
        from freemotion.tracking.learned.config import ConfigError
        from freemotion.tracking.learned.data import TrackingDataError
        from freemotion.tracking.learned.run import TrainRunOptions
        from freemotion.tracking.learned.run import train_tracker as run_training
        from freemotion.tracking.learned.train import TrainingError

        opts = TrainRunOptions(
            clips=tuple(clips), out=out, scenes=tuple(scene), minutes=minutes,
            max_iters=max_iters, device=device.value, workers=workers, resume=resume,
            config=config.value, action=action.value, checkpoint_minutes=checkpoint_minutes,
            eval_every=eval_every, keep_buffer=keep_buffer, export=export,
            export_best=export_best, method=method.value, seed=seed, threads=threads,
            command=tuple(sys.argv))
        display = _TrainingDisplay(Console(stderr=True, soft_wrap=True), minutes)
        try:
            with display:
                summary = run_training(opts, display)
        except (ConfigError, SceneError, TrackingDataError, InputError, TrainingError,
                TrackingCheckpointError) as e:
            _fail(str(e))
        typer.echo(json.dumps(summary.to_dict()))

    @bench_app.command("controlvae")
    def bench_cmd(
        policy: Path | None = typer.Option(None, show_default="the shipped one",
                                           help="Checkpoint."),
        cmu: Path | None = typer.Option(None, show_default="mocap/cmu in the shared folder",
                                        help="Folder of CMU BVH clips."),
        terrain: bool = typer.Option(True, "--terrain/--flat-only",
                                     help="Also run every clip on rough terrain and stones."),
        max_clips: int | None = typer.Option(None, help="Use at most this many CMU clips."),
        clips: str | None = typer.Option(None, help="Only these clips (comma-separated CMU "
                                                       "stems like 131_01, synthetic names)."),
        tracker: str = typer.Option("controlvae", help="Tracker to measure on the same runs: "
                                                       "controlvae, sampling or pd (side by "
                                                       "side)."),
        options: str = typer.Option("{}", help="Tracker options as a JSON object, e.g. "
                                               '\'{"seed": 1}\'.'),
        results: Path | None = typer.Option(None, help="JSON-lines file: each run is "
                                                        "appended as it ends; the runs "
                                                        "already there are not run again."),
        as_json: bool = typer.Option(False, "--json", help="Print one JSON object."),
    ) -> None:
        """Success rate, MPJPE and speed of the controlvae tracker (or --tracker) on CMU
        and interpolated clips, with and without terrain."""
        from freemotion.errors import InputError
        from freemotion.motion.io import ClipReadError
        from freemotion.tracking.base import TrackerError
        from freemotion.tracking.cli import parse_options
        from freemotion.tracking.learned.bench import bench_tracking
        from freemotion.tracking.learned.checkpoint import TrackingCheckpointError

        opts = parse_options(options)
        console = Console(stderr=True, soft_wrap=True)
        with Progress(TextColumn("{task.description}"), BarColumn(),
                      TextColumn("{task.completed}/{task.total} runs"), TimeElapsedColumn(),
                      console=console, transient=True) as bar:
            job = bar.add_task(f"bench {tracker}", total=None)

            def show(done: int, total: int, run: str) -> None:
                bar.update(job, completed=done, total=total, description=f"{tracker}: {run}")

            try:
                res = bench_tracking(tracker, policy=policy, cmu_dir=cmu, terrain=terrain,
                                     max_clips=max_clips, tracker_options=opts,
                                     clips=[c.strip() for c in clips.split(",")] if clips
                                     else None,
                                     results=results, progress=show)
            except (TrackingCheckpointError, TrackerError, ClipReadError, InputError) as e:
                _fail(str(e))
        if as_json:
            typer.echo(json.dumps(res))
        else:
            for k, v in res.items():
                if k != "runs":
                    typer.echo(f"{k}: {v}")

    @bench_app.command("distill-labels")
    def labels_cmd(
        clip: Path | None = typer.Option(None, show_default="CMU 02_02 in the shared folder",
                                         help="Clip (.bvh, .npz) whose expert run is probed."),
        seeds: int = typer.Option(6, help="Re-plans per probed state."),
        every: int = typer.Option(5, help="Probe every N control windows."),
        data: Path | None = typer.Option(None, help="A <ckpt>.distill.npz: also measure how "
                                                       "much of its labels an MLP predicts "
                                                       "from the student's inputs."),
        as_json: bool = typer.Option(False, "--json", help="Print one JSON object."),
    ) -> None:
        """Label noise of the sampling tracker as a distillation expert (see
        freemotion.tracking.learned.label_study)."""
        from freemotion.motion.io import ClipReadError, load_clip
        from freemotion.paths import cmu_dir
        from freemotion.tracking.learned.checkpoint import TrackingCheckpointError
        from freemotion.tracking.learned.label_study import label_predictability, label_spread

        path = clip if clip is not None else cmu_dir() / "02_02.bvh"
        try:
            res = {"spread": label_spread(load_clip(path), seeds=seeds, every=every)}
            if data is not None:
                res["predictability"] = label_predictability(data)
        except (ClipReadError, TrackingCheckpointError) as e:
            _fail(str(e))
        typer.echo(json.dumps(res) if as_json else "\n".join(f"{k}: {v}" for k, v in res.items()))
