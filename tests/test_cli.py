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


def test_an_unwritable_output_path_is_a_one_line_error(tmp_path):
    from freemotion.tracking.synthetic import standing

    clip = standing(0.5).save(tmp_path / "c.npz")
    (tmp_path / "afile").write_text("a file where a folder should be")
    for out in (tmp_path, tmp_path / "afile" / "x.bvh"):  # a folder; through a file
        result = CliRunner().invoke(app, ["export", str(clip), "--format", "bvh", "--out",
                                          str(out)])
        assert result.exit_code == 1, result.output
        lines = result.output.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("error: ") and str(tmp_path) in lines[0]


def test_a_commands_file_that_is_not_utf8_is_a_one_line_usage_error(tmp_path):
    bad = tmp_path / "commands.txt"
    bad.write_bytes(b"\xff\xfe\x00not text")
    result = CliRunner().invoke(app, ["pose", "--commands", str(bad), "--out",
                                      str(tmp_path / "p")])
    assert result.exit_code == 2, result.output
    assert "is not UTF-8 text" in result.output and "Traceback" not in result.output


def test_the_command_line_starts_without_the_optional_pytorch():
    """PyTorch (the learned tracker's extra, seconds to import) is loaded only when used."""
    import subprocess
    import sys

    code = "import sys; import freemotion.cli; print('torch' in sys.modules)"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True)
    assert done.stdout.strip() == "False"


@pytest.mark.parametrize("command", ["scene", "export"])
def test_a_written_path_is_printed_whole_on_a_narrow_terminal(tmp_path, monkeypatch, command):
    # a user copies the path from the terminal: rich must not break it at the console width
    from freemotion.tracking.synthetic import standing

    monkeypatch.setenv("COLUMNS", "40")
    folder = tmp_path / ("a_folder_name_longer_than_the_terminal_is_wide" * 2)
    folder.mkdir()
    if command == "scene":
        out, args = folder / "scene.json", ["scene", "flat"]
    else:
        out = folder / "clip.bvh"
        args = ["export", str(standing(0.5).save(tmp_path / "c.npz")), "--format", "bvh"]
    result = CliRunner().invoke(app, [*args, "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert out.exists()
    assert str(out) in result.output, result.output
