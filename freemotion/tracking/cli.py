"""Commands of the tracking package: ``freemotion track``, ``freemotion bench sim``,
``freemotion bench tracking``."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Optional

import typer
from rich.console import Console

err = Console(stderr=True)


def _load_clip(spec: str):
    from freemotion.motion.clip import Clip, ClipError

    if spec.startswith("synthetic:"):
        from freemotion.tracking.synthetic import SYNTHETIC_CLIPS

        name = spec.split(":", 1)[1]
        if name not in SYNTHETIC_CLIPS:
            raise typer.BadParameter(f"unknown synthetic clip {name!r}; choose from "
                                     f"{', '.join(SYNTHETIC_CLIPS)}")
        return SYNTHETIC_CLIPS[name]()
    if spec.lower().endswith(".bvh"):
        from freemotion.motion.bvh import read_bvh
        from freemotion.motion.retarget import retarget

        try:
            clip = retarget(read_bvh(spec))
        except (OSError, ValueError) as e:
            raise typer.BadParameter(f"cannot import {spec}: {e}") from None
        clip.meta.setdefault("name", Path(spec).stem)
        return clip
    try:
        return Clip.load(spec)
    except ClipError as e:
        raise typer.BadParameter(str(e)) from None


def _write_bvh(clip, path: Path) -> bool:
    """Write a BVH with the motion package's exporter; False when it is not there."""
    try:
        from freemotion.motion.export_bvh import export_bvh
    except ImportError:
        try:
            from freemotion.motion.bvh import write_bvh as export_bvh  # the brief's name
        except ImportError:
            return False
    export_bvh(clip, path)
    return True


def register(app: typer.Typer, *, bench_app: typer.Typer, eval_app: typer.Typer) -> None:
    @app.command()
    def track(
        clip: str = typer.Argument(..., help="Clip file (.npz, .bvh) or synthetic:NAME "
                                             "(standing, weight_shift, stepping_in_place, squat)."),
        tracker: str = typer.Option("auto", help="Tracker: auto (sampling), sampling, pd, "
                                                 "controlvae."),
        scene: Optional[str] = typer.Option(None, help="Scene file (JSON/YAML) or a type name."),
        out: Path = typer.Option(Path("track_out"), help="Output folder."),
        samples: Optional[int] = typer.Option(None, help="Sampling tracker: samples per CEM "
                                                         "iteration (twice that in hard windows)."),
        horizon: Optional[float] = typer.Option(None, help="Sampling tracker: horizon (s)."),
        noise: Optional[float] = typer.Option(None, help="Sampling tracker: knot noise (rad)."),
        iterations: Optional[int] = typer.Option(None, help="Sampling tracker: CEM iterations."),
        seed: Optional[int] = typer.Option(None, help="Sampling tracker: random seed."),
        video: bool = typer.Option(True, "--video/--no-video",
                                   help="Write tracking.mp4 (reference left, simulation right)."),
        video_size: int = typer.Option(384, min=16, max=2048,
                                       help="Video: pixels per side of each half."),
        policy: Optional[Path] = typer.Option(None, help="controlvae tracker: checkpoint "
                                                         "(default: the shipped one)."),
        as_json: bool = typer.Option(False, "--json", help="Print the metrics as JSON."),
    ) -> None:
        """Track a clip in the simulation; write motion.npz, motion.bvh, tracking.mp4 (reference
        left, simulation right) and metrics.json."""
        from freemotion.tracking.metrics import clip_metrics
        from freemotion.physics.scene import Scene, SceneError
        from freemotion.tracking.registry import TrackerError, make_tracker, resolve_tracker

        ref = _load_clip(clip)
        try:
            sc = Scene.parse(scene)
        except SceneError as e:
            raise typer.BadParameter(str(e)) from None
        opts = {k: v for k, v in dict(samples=samples, horizon=horizon, noise=noise,
                                      iterations=iterations, seed=seed).items() if v is not None}
        try:
            name = resolve_tracker(tracker)
            if name == "controlvae":
                opts = {"policy": policy} if policy is not None else {}
            elif name != "sampling":
                opts = {}
            trk = make_tracker(name, **opts)
        except TrackerError as e:
            raise typer.BadParameter(str(e)) from None
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn
        from rich.progress import TimeElapsedColumn, TimeRemainingColumn

        columns = (TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                   TimeElapsedColumn(), TimeRemainingColumn())
        with Progress(*columns, console=err, transient=True) as prog:
            task = prog.add_task(f"tracking {ref.duration:.1f} s ({tracker})", total=None)
            res = trk.track(ref, sc, progress=lambda done, total: prog.update(
                task, completed=done, total=total))
        out.mkdir(parents=True, exist_ok=True)
        res.clip.save(out / "motion.npz")
        notes = []
        if not _write_bvh(res.clip, out / "motion.bvh"):
            notes.append("motion.bvh not written: the BVH exporter (freemotion.motion) is not "
                         "available")
        video_path = None
        if video:
            from freemotion.physics.video import export_side_by_side

            n = ref.num_frames
            with Progress(*columns, console=err, transient=True) as prog:
                task = prog.add_task("rendering tracking.mp4", total=n)
                video_path = export_side_by_side(ref, res.clip, out / "tracking.mp4",
                                                 parts=sc.parts(), width=video_size,
                                                 height=video_size,
                                                 on_frame=lambda: prog.advance(task))
        metrics = clip_metrics(ref, res.clip)
        metrics.update(success=bool(res.success and metrics["success"]), tracker=tracker,
                       reason=res.reason, wall_s=res.wall_s, motion_s=res.motion_s,
                       wall_s_per_motion_s=res.wall_s_per_motion_s, scene=sc.to_dict(),
                       video=video_path.name if video_path else None, notes=notes)
        (out / "metrics.json").write_text(json.dumps(metrics, indent=2))
        if as_json:
            typer.echo(json.dumps(metrics))
        else:
            for n in notes:
                err.print(f"[yellow]note:[/] {n}")
            err.print(f"success={metrics['success']}  MPJPE {metrics['mpjpe_mm']:.1f} mm  "
                      f"(local {metrics['mpjpe_local_mm']:.1f} mm)  "
                      f"{res.wall_s_per_motion_s:.1f} wall s / motion s  → {out}")

    @bench_app.command("sim")
    def bench_sim_cmd(seconds: float = typer.Option(5.0, help="Simulated seconds per case."),
                      as_json: bool = typer.Option(False, "--json")) -> None:
        """Simulated seconds per wall second (single thread), flat and height field."""
        from freemotion.tracking.bench import bench_sim

        with err.status("simulating …"):
            out = bench_sim(seconds)
        typer.echo(json.dumps(out, indent=None if as_json else 2))

    @bench_app.command("tracking")
    def bench_tracking_cmd(
        tracker: str = typer.Option("sampling"),
        clips: Optional[str] = typer.Option(None, help="Comma-separated clip names (CMU names "
                                                       "like 02_02, synthetic names)."),
        max_seconds: Optional[float] = typer.Option(None, help="Cut every clip to this length."),
        options: str = typer.Option("{}", help="Tracker options as a JSON object, e.g. "
                                               '\'{"samples": 32, "iterations": 2}\'.'),
        as_json: bool = typer.Option(False, "--json"),
    ) -> None:
        """Track reference clips: success rate, MPJPE, wall seconds per motion second."""
        from rich.progress import Progress

        from freemotion.tracking.bench import bench_tracking

        from freemotion.tracking.registry import TrackerError

        names = [c.strip() for c in clips.split(",")] if clips else None
        try:
            opts = json.loads(options)
        except json.JSONDecodeError as e:
            raise typer.BadParameter(f"--options is not JSON: {e}") from None
        if not isinstance(opts, dict):
            raise typer.BadParameter("--options must be a JSON object of tracker options")
        with Progress(console=err, transient=True) as prog:
            task = prog.add_task("tracking", total=None)
            try:
                out = bench_tracking(tracker, names, max_seconds,
                                     progress=lambda n: prog.update(task, description=n), **opts)
            except (TrackerError, TypeError, ValueError) as e:
                raise typer.BadParameter(str(e)) from None
        typer.echo(json.dumps(out, indent=None if as_json else 2))
