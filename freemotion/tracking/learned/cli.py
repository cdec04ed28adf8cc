"""``freemotion train-tracker`` and ``freemotion bench controlvae``."""

from __future__ import annotations

import json
import sys
from enum import Enum
from pathlib import Path
from typing import Optional

import typer
from rich.console import Console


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
    Console(stderr=True).print(f"[red]error:[/red] {message}")
    raise typer.Exit(code=2)


def register(app: typer.Typer, *, bench_app: typer.Typer, eval_app: typer.Typer) -> None:
    import freemotion.tracking.learned.policy_tracker  # noqa: F401  (registers the controlvae tracker)

    @app.command("train-tracker")
    def train_tracker(
        clips: list[Path] = typer.Argument(..., help="Clip files (.npz, .bvh) or folders of them."),
        out: Path = typer.Option(..., "--out", help="Checkpoint file to write (and resume)."),
        scene: list[str] = typer.Option(["flat"], "--scene",
                                        help="Scene(s) every clip is trained in: flat, terrain, "
                                             "stepping_stones, objects or a scene file; repeat."),
        minutes: float = typer.Option(10.0, help="Wall-clock minutes to train in this run."),
        max_iters: Optional[int] = typer.Option(None, "--max-iters",
                                                help="Stop at this many iterations in total."),
        device: DeviceName = typer.Option(DeviceName.cpu, help="Where the networks train."),
        workers: int = typer.Option(0, help="Rollout worker processes (0: collect in process)."),
        resume: bool = typer.Option(False, "--resume", help="Continue from --out if it exists."),
        config: ConfigName = typer.Option(ConfigName.cpu, help="Network sizes and schedule (tiny: smoke tests only)."),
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
        export: Optional[Path] = typer.Option(None, help="Also write a small copy without "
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
        seed: int = typer.Option(0),
        threads: int = typer.Option(0, help="torch threads for training (0: torch's default)."),
    ) -> None:
        """Train the ControlVAE-style tracker (policy + world model) on clips in scenes."""
        import time

        import torch
        from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

        from freemotion.physics.scene import Scene, SceneError
        from freemotion.tracking.learned.checkpoint import TrackingCheckpointError
        from freemotion.tracking.learned.config import ConfigError, get_config
        from freemotion.tracking.learned.data import Task, TrackingDataError, find_clips, load_clip
        from freemotion.tracking.learned.manifest import export_checkpoint
        from freemotion.tracking.learned.train import RunOptions, Trainer, TrainingError, train

        if threads:
            torch.set_num_threads(threads)
        try:
            model_cfg, train_cfg = get_config(config.value, action.value)
            scenes = [Scene.parse(s) for s in scene]
            paths = find_clips(clips)
            loaded = [(p, load_clip(p)) for p in paths]
        except (ConfigError, SceneError, TrackingDataError) as e:
            _fail(str(e))
        console = Console(stderr=True)
        min_frames = train_cfg.policy_rollout + 1
        tasks = []
        with console.status(f"preparing {len(loaded) * len(scenes)} clip × scene tasks"):
            for p, c in loaded:
                for sc in scenes:
                    tasks.append(Task.build(c, sc, min_frames=min_frames,
                                            name=f"{p.stem}@{sc.type}"))
        try:
            # PPO keeps its own rollout workers; the trainer then evaluates in this process.
            trainer = Trainer(tasks, model_cfg, train_cfg, device=device.value,
                              workers=0 if method == MethodName.ppo else workers,
                              seed=seed, config_name=config.value)
            if resume and out.exists():
                trainer.load(out, buffer=keep_buffer)
                console.print(f"resumed {out} at iteration {trainer.counters.iteration} "
                              f"({trainer.counters.env_steps} transitions, "
                              f"{len(trainer.buffer)} in the buffer)")
        except (TrainingError, TrackingCheckpointError) as e:
            _fail(str(e))
        t0 = time.perf_counter()
        with Progress(TextColumn("[bold]train[/bold] it {task.fields[it]}"), BarColumn(),
                      TextColumn("{task.fields[stats]}"), TimeElapsedColumn(),
                      console=console, transient=False) as bar:
            job = bar.add_task("train", total=minutes * 60.0, it=trainer.counters.iteration,
                               stats="collecting…")

            def on_iteration(log, row) -> None:
                ev = row.get("eval_success", float("nan"))
                stats = (f"world {log.world_loss:.3f} policy {log.track_loss:.3f} "
                         f"kl {log.kl:.1f} ep-success {log.episode_success:.0%}"
                         + (f" eval {ev:.0%}" if ev == ev else ""))
                bar.update(job, completed=min(time.perf_counter() - t0, minutes * 60.0),
                           it=log.iteration, stats=stats)

            step = on_save = None
            ppo = None
            if method == MethodName.distill:
                from freemotion.tracking.learned.distill import Distiller

                distiller = Distiller(trainer)
                if resume and out.exists():
                    try:
                        n = distiller.load(out)
                    except TrackingCheckpointError as e:
                        _fail(str(e))
                    console.print(f"resumed {n} expert-labelled states")
                step, on_save = distiller.iteration, distiller.save
            elif method == MethodName.ppo:
                from freemotion.tracking.learned.ppo import PPO, PPO_CONFIGS

                ppo = PPO(trainer, PPO_CONFIGS[config.value], workers=workers)
                if resume and out.exists():
                    try:
                        if ppo.load(out):
                            console.print("resumed the PPO value network and action std")
                    except TrackingCheckpointError as e:
                        _fail(str(e))
                step, on_save = ppo.iteration, ppo.save
            try:
                ev = train(trainer, out, RunOptions(minutes=minutes, max_iters=max_iters,
                                                    checkpoint_minutes=checkpoint_minutes,
                                                    eval_every=eval_every,
                                                    keep_buffer=keep_buffer),
                           on_iteration=on_iteration, step=step, on_save=on_save)
            finally:
                if ppo is not None:
                    ppo.close()
        summary = {"checkpoint": str(out), "iteration": trainer.counters.iteration,
                   "env_steps": trainer.counters.env_steps,
                   "train_wall_s": round(trainer.counters.train_wall_s, 1),
                   "eval_success": ev.get("eval_success"), "eval_mpjpe_mm": ev.get("eval_mpjpe_mm")}
        if export is not None:
            from freemotion.tracking.learned.train import best_path

            src = best_path(out) if export_best and best_path(out).is_file() else out
            export_checkpoint(src, export, command=sys.argv, clips=loaded, scenes=scenes)
            summary["exported_from"] = str(src)
            summary["export"] = str(export)
        typer.echo(json.dumps(summary))

    @bench_app.command("controlvae")
    def bench_cmd(
        policy: Optional[Path] = typer.Option(None, help="Checkpoint (default: the shipped one)."),
        cmu: Optional[Path] = typer.Option(None, help="Folder of CMU BVH clips (default: "
                                                      "mocap/cmu in the shared folder)."),
        terrain: bool = typer.Option(True, "--terrain/--flat-only",
                                     help="Also run every clip on rough terrain and stones."),
        max_clips: Optional[int] = typer.Option(None, help="Use at most this many CMU clips."),
        tracker: str = typer.Option("controlvae", help="Tracker to measure on the same runs: "
                                                       "controlvae, sampling or pd (side by "
                                                       "side)."),
        as_json: bool = typer.Option(False, "--json", help="Print one JSON object."),
    ) -> None:
        """Success rate, MPJPE and speed of the controlvae tracker (or ``--tracker``) on CMU
        and interpolated clips, with and without terrain."""
        from freemotion.tracking.base import TrackerError
        from freemotion.tracking.learned.bench import bench_tracking
        from freemotion.tracking.learned.checkpoint import TrackingCheckpointError

        try:
            res = bench_tracking(tracker, policy=policy, cmu_dir=cmu, terrain=terrain,
                                 max_clips=max_clips)
        except (TrackingCheckpointError, TrackerError) as e:
            _fail(str(e))
        if as_json:
            typer.echo(json.dumps(res))
        else:
            for k, v in res.items():
                if k != "runs":
                    typer.echo(f"{k}: {v}")

    @bench_app.command("distill-labels")
    def labels_cmd(
        clip: Optional[Path] = typer.Option(None, help="Clip (.bvh, .npz) whose expert run is "
                                                       "probed (default: CMU 02_02 in the "
                                                       "shared folder)."),
        seeds: int = typer.Option(6, help="Re-plans per probed state."),
        every: int = typer.Option(5, help="Probe every N control windows."),
        data: Optional[Path] = typer.Option(None, help="A <ckpt>.distill.npz: also measure how "
                                                       "much of its labels an MLP predicts "
                                                       "from the student's inputs."),
        as_json: bool = typer.Option(False, "--json", help="Print one JSON object."),
    ) -> None:
        """Label noise of the sampling tracker as a distillation expert (see
        freemotion.tracking.learned.label_study)."""
        from freemotion.paths import cmu_dir
        from freemotion.tracking.learned.checkpoint import TrackingCheckpointError
        from freemotion.tracking.learned.data import TrackingDataError, load_clip
        from freemotion.tracking.learned.label_study import label_predictability, label_spread

        path = clip if clip is not None else cmu_dir() / "02_02.bvh"
        try:
            res = {"spread": label_spread(load_clip(path), seeds=seeds, every=every)}
            if data is not None:
                res["predictability"] = label_predictability(data)
        except (TrackingDataError, TrackingCheckpointError) as e:
            _fail(str(e))
        typer.echo(json.dumps(res) if as_json else "\n".join(f"{k}: {v}" for k, v in res.items()))
