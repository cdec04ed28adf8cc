"""``freemotion import``, ``freemotion export``, ``freemotion eval plausibility`` and
``freemotion bench motion``."""

from __future__ import annotations

import json
from enum import Enum
from pathlib import Path

import typer
from rich.console import Console
from rich.table import Table


class ExportFormat(str, Enum):
    bvh = "bvh"
    humanml3d = "humanml3d"
    smpl = "smpl"
    mp4 = "mp4"
    gif = "gif"


class Names(str, Enum):
    ours = "ours"
    mixamo = "mixamo"


class Up(str, Enum):
    auto = "auto"
    y = "y"
    z = "z"


def _fail(message: str) -> None:
    Console(stderr=True).print(f"[red]error:[/red] {message}")
    raise typer.Exit(code=2)


def load_clip(path: Path, fps: float | None = 20.0):
    """A clip from ``.npz`` (FreeMotion clip) or ``.bvh`` (imported with the defaults)."""
    from freemotion.motion.bvh import read_bvh
    from freemotion.motion.clip import Clip
    from freemotion.motion.retarget import retarget

    if path.suffix.lower() == ".bvh":
        return retarget(read_bvh(path), fps=fps)
    return Clip.load(path)


def register(app: typer.Typer, *, bench_app: typer.Typer, eval_app: typer.Typer) -> None:
    @app.command("import")
    def import_cmd(
        file: Path = typer.Argument(..., help="BVH file to import."),
        out: Path = typer.Option(..., "--out", help="Clip (.npz) to write."),
        scale: float | None = typer.Option(None, help="Metres per file unit (default: our leg "
                                           "length over the file's)."),
        up: Up = typer.Option(Up.auto, help="The file's up axis."),
        fps: float = typer.Option(20.0, help="Output frame rate (slerp resampling)."),
        keep_global: bool = typer.Option(False, "--keep-global", help="Keep the file's "
                                         "placement and heading (no grounding, no turn to +X)."),
        name_map: str | None = typer.Option(None, "--map", help="Joint-name map (default: "
                                            "detect): cmu, cmu131, mixamo, lafan, freemotion."),
        as_json: bool = typer.Option(False, "--json", help="Print a JSON summary."),
    ) -> None:
        """Import a BVH file onto our skeleton and save it as a clip."""
        from freemotion.motion.bvh import BvhError, read_bvh
        from freemotion.motion.retarget import RetargetError, retarget

        try:
            clip = retarget(read_bvh(file), scale=scale, up=up.value, fps=fps,
                            keep_global=keep_global, name_map=name_map)
        except (BvhError, RetargetError) as e:
            _fail(str(e))
        clip.save(out)
        summary = {"out": str(out), "frames": clip.num_frames, "fps": clip.fps,
                   "duration_s": clip.duration, **clip.meta}
        if as_json:
            typer.echo(json.dumps(summary))
        else:
            Console().print(f"wrote {out}: {clip.num_frames} frames at {clip.fps:g} fps "
                            f"(map {clip.meta['name_map']}, scale "
                            f"{clip.meta['scale_m_per_unit']:.4f} m/unit)")

    @app.command("export")
    def export_cmd(
        clip_path: Path = typer.Argument(..., metavar="CLIP", help="Clip (.npz or .bvh)."),
        fmt: ExportFormat = typer.Option(..., "--format", help="Output format."),
        out: Path = typer.Option(..., "--out", help="File to write."),
        names: Names = typer.Option(Names.ours, help="BVH joint names."),
        fps: float | None = typer.Option(None, help="Video frame rate (default: the clip's)."),
        width: int = typer.Option(512, help="Video width (px)."),
        height: int = typer.Option(512, help="Video height (px)."),
        max_frames: int | None = typer.Option(None, help="Video: only the first frames."),
    ) -> None:
        """Export a clip as BVH, HumanML3D joints, SMPL-style npz or a video."""
        from freemotion.motion.bvh import BvhError
        from freemotion.motion.clip import ClipError

        try:
            clip = load_clip(clip_path)
        except (ClipError, BvhError, ValueError) as e:
            _fail(str(e))
        if fmt is ExportFormat.bvh:
            from freemotion.motion.export_bvh import export_bvh

            written = export_bvh(clip, out, names.value)
        elif fmt is ExportFormat.humanml3d:
            from freemotion.motion.export_humanml3d import export_humanml3d

            written = export_humanml3d(clip, out)
        elif fmt is ExportFormat.smpl:
            from freemotion.motion.export_smpl import export_smpl

            written = export_smpl(clip, out)
        else:
            from freemotion.motion.video import export_video

            target = out if fmt is ExportFormat.mp4 else out.with_suffix(".gif")
            written = export_video(clip, target, fps=fps, width=width, height=height,
                                   max_frames=max_frames)
        Console().print(f"wrote {written}")

    @eval_app.command("plausibility")
    def plausibility_cmd(
        clip_path: Path = typer.Argument(..., metavar="CLIP", help="Clip (.npz or .bvh)."),
        as_json: bool = typer.Option(False, "--json", help="Print one JSON object."),
    ) -> None:
        """Ground penetration, floating, foot skating, jitter (docs/metrics.md)."""
        from freemotion.motion.bvh import BvhError
        from freemotion.motion.clip import ClipError
        from freemotion.motion.metrics import plausibility

        try:
            result = plausibility(load_clip(clip_path))
        except (ClipError, BvhError, ValueError) as e:
            _fail(str(e))
        if as_json:
            typer.echo(json.dumps(result))
            return
        table = Table(title=f"plausibility of {clip_path.name}")
        table.add_column("metric")
        table.add_column("value", justify="right")
        for k, v in result.items():
            table.add_row(k, f"{v:.4g}" if isinstance(v, float) else str(v))
        Console().print(table)

    @bench_app.command("motion")
    def bench_cmd(
        folder: Path = typer.Option(Path("/work/shared/mocap/cmu"), help="Folder of BVH files."),
        as_json: bool = typer.Option(True, "--json/--table", help="JSON (default) or a table."),
    ) -> None:
        """Import every BVH of a folder; timings, speeds and plausibility metrics."""
        from freemotion.motion.bench import bench_cmu

        result = bench_cmu(folder)
        if as_json:
            typer.echo(json.dumps(result))
        else:
            Console().print_json(json.dumps(result))
