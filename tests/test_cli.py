"""The top-level command line (freemotion/cli.py): ``freemotion version`` and ``--version``."""

from __future__ import annotations

from importlib.metadata import version

import pytest
from typer.testing import CliRunner

import freemotion
from freemotion.cli import app


@pytest.mark.parametrize("args", [["version"], ["--version"]])
def test_version_prints_the_installed_version(args):
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    assert result.stdout == f"{freemotion.__version__}\n"
    # The package's own number is the one pip installed (pyproject.toml's).
    assert freemotion.__version__ == version("freemotion")
