"""``freemotion import``, ``freemotion export`` and ``freemotion eval plausibility``
(``freemotion bench motion`` needs the planner: :mod:`freemotion.pipeline.cli`)."""

from __future__ import annotations

import json
from enum import Enum
from pathlib import Path

import typer
from rich.console import Console
from rich.table import Table

from freemotion.motion.io import ExportFormat


class Names(str, Enum):
    ours = "ours"
    mixamo = "mixamo"


class Up(str, Enum):
    auto = "auto"
    y = "y"
    z = "z"


class FirstFrame(str, Enum):
    """What ``import`` does with a T-pose reference line in frame 1."""

    auto = "auto"  # drop it when it is one (retarget.has_tpose_line)
    drop = "drop"
    keep = "keep"


def register(app: typer.Typer, *, bench_app: typer.Typer, eval_app: typer.Typer) -> None:
    @app.command("import")
    def import_cmd(
        file: Path = typer.Argument(..., help="BVH file to import."),
        out: Path = typer.Option(..., "--out", help="Clip (.npz) to write."),
        scale: float | None = typer.Option(None, show_default="our leg length over the file's",
                                           help="Metres per file unit."),
        up: Up = typer.Option(Up.auto, help="The file's up axis."),
        fps: float = typer.Option(20.0, help="Output frame rate (slerp resampling)."),
        keep_global: bool = typer.Option(False, "--keep-global", help="Keep the file's "
                                         "placement and heading (no grounding, no turn to +X)."),
        name_map: str | None = typer.Option(None, "--map", metavar="NAME", show_default="detect",
                                            help="Joint-name map: cmu, cmu131, mixamo, lafan, "
                                            "freemotion."),
        first_frame: FirstFrame = typer.Option(
            FirstFrame.auto, "--first-frame", help="Frame 1 as a T-pose reference line: drop "
            "it when it is one (auto), always drop it, or keep it."),
        fit_feet: bool | None = typer.Option(
            None, "--fit-feet/--no-fit-feet", show_default="on unless the file is FreeMotion's",
            help="Put the planted feet flat on the ground (IK on the legs): the file's foot is "
            "not ours."),
        as_json: bool = typer.Option(False, "--json", help="Print a JSON summary."),
    ) -> None:
        """Import a BVH file onto our skeleton and save it as a clip."""
        from freemotion.motion.io import import_bvh

        drop = {FirstFrame.auto: None, FirstFrame.drop: True, FirstFrame.keep: False}
        # the feet's fit takes seconds on a long capture (IK per planted frame)
        with Console(stderr=True, soft_wrap=True).status(f"importing {file.name}"):
            clip = import_bvh(file, scale=scale, up=up.value, fps=fps, keep_global=keep_global,
                              name_map=name_map, drop_tpose=drop[first_frame],
                              fit_feet=fit_feet)
        clip.save(out)
        summary = {"out": str(out), "frames": clip.num_frames, "fps": clip.fps,
                   "duration_s": clip.duration, **clip.meta}
        if as_json:
            typer.echo(json.dumps(summary))
        else:
            # soft_wrap: a path is printed whole, never broken at the terminal's width
            Console(soft_wrap=True).print(
                f"wrote {out}: {clip.num_frames} frames at {clip.fps:g} fps "
                f"(map {clip.meta['name_map']}, scale {clip.meta['scale_m_per_unit']:.4f} m/unit)")

    @app.command("export")
    def export_cmd(
        clip_path: Path = typer.Argument(..., metavar="CLIP", help="Clip (.npz or .bvh)."),
        fmt: ExportFormat = typer.Option(..., "--format", help="Output format."),
        out: Path = typer.Option(..., "--out", help="File to write."),
        names: Names = typer.Option(Names.ours, help="BVH joint names."),
        fps: float | None = typer.Option(None, show_default="the clip's",
                                         help="Video frame rate."),
        width: int = typer.Option(512, help="Video width (px)."),
        height: int = typer.Option(512, help="Video height (px)."),
        max_frames: int | None = typer.Option(None, help="Video: only the first frames."),
        target_skeleton: Path | None = typer.Option(
            None, "--target-skeleton", metavar="FILE", help="BVH: write the motion on this "
            "rig's hierarchy, rest pose and bone names (a Mixamo-named BVH; docs/motion.md)."),
    ) -> None:
        """Export a clip as BVH, glTF (.glb), FBX (through Blender), HumanML3D joints, AMASS
        SMPL-H npz (smpl), plain SMPL Y-up npz (smpl-yup) or a video."""
        from freemotion.motion.io import export_clip, load_clip

        clip = load_clip(clip_path)
        if target_skeleton is not None:
            from freemotion.errors import InputError
            from freemotion.motion.export_target import export_target_bvh

            if fmt is not ExportFormat.bvh:
                raise InputError(f"--target-skeleton writes BVH only; got --format {fmt.value}")
            written = export_target_bvh(clip, target_skeleton, out)
        else:
            written = export_clip(clip, fmt, out, names=names.value, fps=fps, width=width,
                                  height=height, max_frames=max_frames)
        Console(soft_wrap=True).print(f"wrote {written}")

    @eval_app.command("plausibility")
    def plausibility_cmd(
        clip_path: Path = typer.Argument(..., metavar="CLIP", help="Clip (.npz or .bvh)."),
        as_json: bool = typer.Option(False, "--json", help="Print one JSON object."),
    ) -> None:
        """Ground penetration, floating, foot skating, jitter (docs/metrics.md)."""
        from freemotion.motion.io import load_clip
        from freemotion.motion.metrics import plausibility

        result = plausibility(load_clip(clip_path))
        if as_json:
            typer.echo(json.dumps(result))
            return
        table = Table(title=f"plausibility of {clip_path.name}")
        table.add_column("metric")
        table.add_column("value", justify="right")
        for k, v in result.items():
            table.add_row(k, f"{v:.4g}" if isinstance(v, float) else str(v))
        Console().print(table)
