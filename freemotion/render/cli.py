"""Commands of the render package: ``freemotion bench render``."""

from __future__ import annotations

import json
from functools import partial

import typer

from freemotion.render.renderer import (
    DEFAULT_HEIGHT,
    DEFAULT_OFFSAMPLES,
    DEFAULT_SHADOW_SIZE,
    DEFAULT_WIDTH,
)


def register(app: typer.Typer, *, bench_app: typer.Typer, eval_app: typer.Typer) -> None:
    """Add the render package's commands (only a benchmark for now)."""

    @bench_app.command("render")
    def bench_render_cmd(
        frames: int = typer.Option(40, min=1, help="Timed frames (after one warm-up frame)."),
        width: int = typer.Option(DEFAULT_WIDTH, min=1, help="Picture width, pixels."),
        height: int = typer.Option(DEFAULT_HEIGHT, min=1, help="Picture height, pixels."),
        shadow_size: int = typer.Option(DEFAULT_SHADOW_SIZE, min=0,
                                        help="Shadow-map side, texels (0: no shadows)."),
        offsamples: int = typer.Option(DEFAULT_OFFSAMPLES, min=0, max=16,
                                       help="MSAA samples of the offscreen buffer."),
        labels: bool = typer.Option(False, help="Also draw every joint's name."),
        seed: int = typer.Option(0, help="Seed of the random standing-ish poses."),
        as_json: bool = typer.Option(False, "--json", help="Print one JSON object."),
    ) -> None:
        """Milliseconds per rendered picture (and per PNG encoding)."""
        from rich.console import Console
        from rich.progress import Progress, SpinnerColumn, TextColumn
        from rich.table import Table

        from freemotion.render.bench import bench_render

        measure = partial(bench_render, frames=frames, width=width, height=height,
                          shadow_size=shadow_size, offsamples=offsamples, labels=labels, seed=seed)
        if as_json:
            typer.echo(json.dumps(measure()))
            return
        console = Console()
        with Progress(SpinnerColumn(), TextColumn("{task.description}"), console=console,
                      transient=True) as progress:
            progress.add_task(f"rendering {frames + 1} frames of {width}x{height}", total=None)
            result = measure()
        table = Table(title="freemotion bench render")
        table.add_column("key")
        table.add_column("value", justify="right")
        for k, v in result.items():
            table.add_row(k, str(v))
        console.print(table)
