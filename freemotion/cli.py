"""The ``freemotion`` command line."""

from __future__ import annotations

import typer

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="FreeMotion: text to physically plausible humanoid motion.")


@app.command()
def version() -> None:
    """Print the version."""
    from freemotion import __version__

    typer.echo(__version__)
