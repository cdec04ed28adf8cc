"""Every command shown in the README runs, as written, in a fresh folder."""

import os
import re
import shlex
from pathlib import Path

import pytest
from typer.testing import CliRunner

from freemotion.cli import app
from freemotion.paths import shared_dir

REPO = Path(__file__).resolve().parents[1]
README = (REPO / "README.md").read_text()


def _blocks(lang: str) -> list[str]:
    return re.findall(rf"```{lang}\n(.*?)```", README, re.S)


def _commands() -> list[str]:
    lines = []
    for block in _blocks("sh"):
        for line in block.splitlines():
            line = line.split("  #")[0].strip()
            if line.startswith("freemotion "):
                lines.append(line)
    return lines


def test_readme_starts_with_the_two_make_commands():
    first = _blocks("sh")[0]
    assert [ln.split("#")[0].strip() for ln in first.strip().splitlines()] == ["make demo",
                                                                               "make test"]
    assert README.index("make demo") < README.index("## ")


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    root = tmp_path_factory.mktemp("readme")
    (root / "repo").mkdir()
    (root / "repo" / "examples").symlink_to(REPO / "examples")
    if shared_dir().exists():
        (root / "shared").symlink_to(shared_dir())
    old = os.getcwd()
    os.chdir(root / "repo")
    yield root / "repo"
    os.chdir(old)


@pytest.mark.parametrize("command", _commands())
def test_readme_command_runs(command, workdir):
    if "cmu" in command and not (workdir.parent / "shared").exists():  # needs the CMU import
        pytest.skip("the shared CMU clips are not next to this checkout")
    args = shlex.split(command)[1:]
    result = CliRunner().invoke(app, args, catch_exceptions=False)
    assert result.exit_code == 0, f"{command}\n{result.output}"


def test_readme_python_snippet_runs(workdir):
    for block in _blocks("python"):
        exec(compile(block, "README.md", "exec"), {})
    assert (workdir / "runs" / "wave-py" / "viewer.html").exists()
