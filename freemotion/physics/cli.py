"""Commands of the physics package: ``freemotion scene``."""

from __future__ import annotations

import json
from pathlib import Path

import typer
from rich.console import Console

err = Console(stderr=True, soft_wrap=True)


def register(app: typer.Typer, *, bench_app: typer.Typer, eval_app: typer.Typer) -> None:
    @app.command("scene")
    def scene_cmd(
        type: str = typer.Argument(..., help="flat, terrain, stepping_stones or objects."),
        out: Path = typer.Option(..., help="Scene file to write (.json or .yaml)."),
        seed: int = typer.Option(0, help="Seed of the scene's random layout (terrain, stones, "
                                 "objects)."),
        params: str = typer.Option("{}", help="Parameters as a JSON object."),
    ) -> None:
        """Write a scene file (type, params, seed) after checking that it builds."""
        from freemotion.physics.scene import Scene, SceneError

        try:
            sc = Scene(type, json.loads(params), seed)
        except (SceneError, json.JSONDecodeError) as e:
            raise typer.BadParameter(str(e)) from None
        sc.save(out)
        err.print(f"wrote {out}")
