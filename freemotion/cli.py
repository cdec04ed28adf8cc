"""The ``freemotion`` command line.

Each package that offers commands has a ``cli.py`` with ``register(app)``; this module only
assembles them, so the command modules stay next to the code they drive.
"""

from __future__ import annotations

import importlib

import typer

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="FreeMotion: text to physically plausible humanoid motion.")
#: ``freemotion bench …``: benchmarks that print JSON (see bench/README.md).
bench_app = typer.Typer(no_args_is_help=True, help="Benchmarks (JSON on stdout).")
#: ``freemotion eval …``: metrics of clips.
eval_app = typer.Typer(no_args_is_help=True, help="Evaluate clips.")
app.add_typer(bench_app, name="bench")
app.add_typer(eval_app, name="eval")

_COMMAND_MODULES = (
    "freemotion.commands.cli",
    "freemotion.render.cli",
    "freemotion.motion.cli",
    "freemotion.physics.cli",
    "freemotion.tracking.cli",
    "freemotion.agents.cli",
    "freemotion.tasks.cli",
)


@app.command()
def version() -> None:
    """Print the version."""
    from freemotion import __version__

    typer.echo(__version__)


@app.command()
def demo(out: str = typer.Option("out/demo", "--out", help="Output folder.")) -> None:
    """The offline demo run by `make demo`."""
    from importlib.resources import files
    from pathlib import Path

    from freemotion.body.pose import Pose
    from freemotion.commands.cli import read_command_lines, run_pose_session

    lines = (files("freemotion.commands") / "demo_commands.txt").read_text().splitlines()
    folder = Path(out)
    reports, _ = run_pose_session(read_command_lines(lines), folder, Pose.standing(),
                                  log=typer.echo)
    typer.echo(f"Pictures of each step: {folder.resolve()}/step_00.png … "
               f"step_{len(reports):02d}.png; final pose: {folder.resolve() / 'pose.json'}")


def _register_all() -> None:
    for name in _COMMAND_MODULES:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as e:
            if e.name == name:  # that package has no commands (yet)
                continue
            raise
        module.register(app, bench_app=bench_app, eval_app=eval_app)


_register_all()
