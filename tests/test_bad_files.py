"""Broken input files through the command line: random bytes, truncations and mutations of real
BVH, clip and commands files. Every outcome is a success or a one-line error with exit code 1
or 2 (never a traceback), and a failed command leaves no output file behind.

The suite runs a few dozen examples per door (``hypothesis`` profile ``suite``, derandomised);
``--hypothesis-profile fuzz`` runs thousands (see tests/README.md)."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from freemotion.cli import app
from freemotion.motion.export_bvh import export_bvh
from freemotion.tracking.synthetic import weight_shift

CLIP = weight_shift(1.0)
BVH_BYTES = export_bvh(CLIP, Path(__file__).parent / ".fuzz_seed.bvh").read_bytes()
Path(__file__).parent.joinpath(".fuzz_seed.bvh").unlink()
COMMANDS = (b"left_arm: command1, selected joint left_elbow, movement [0.1, 0.1, 0]\n"
            b"pelvis: command3, rotate_degree 30\n")
#: A few dozen examples per door in the suite; the fuzz profile's own (thousands) otherwise.
EXAMPLES = settings(max_examples=min(40, settings.default.max_examples)
                    if settings.default.max_examples <= 300 else settings.default.max_examples,
                    suppress_health_check=[HealthCheck.function_scoped_fixture])


def _npz_bytes(tmp: Path) -> bytes:
    return CLIP.save(tmp / "seed.npz").read_bytes()


@st.composite
def broken(draw: st.DrawFn, seed: bytes) -> bytes:
    """``seed`` truncated, with bytes flipped or spliced in, or replaced by random bytes."""
    kind = draw(st.sampled_from(["truncate", "flip", "splice", "random"]))
    if kind == "random":
        return draw(st.binary(max_size=2000))
    if kind == "truncate":
        return seed[:draw(st.integers(0, len(seed) - 1))]
    data = bytearray(seed)
    for _ in range(draw(st.integers(1, 8))):
        i = draw(st.integers(0, len(data) - 1))
        if kind == "flip":
            data[i] = draw(st.integers(0, 255))
        else:
            data[i:i] = draw(st.binary(min_size=1, max_size=16))
    return bytes(data)


def _check(result, out: Path | None) -> None:
    assert "Traceback" not in result.output, result.output
    if result.exit_code == 0:
        return
    assert result.exit_code in (1, 2), (result.exit_code, result.output, result.exception)
    assert result.output.startswith("error: "), result.output
    assert len(result.output.strip().splitlines()) == 1, result.output
    if out is not None:
        assert not out.exists(), f"a failed command left {out}"


@EXAMPLES
@given(data=broken(BVH_BYTES))
def test_import_of_a_broken_bvh(tmp_path_factory, data):
    tmp = tmp_path_factory.mktemp("bvh")
    src, out = tmp / "in.bvh", tmp / "out.npz"
    src.write_bytes(data)
    _check(CliRunner().invoke(app, ["import", str(src), "--out", str(out)]), out)


@EXAMPLES
@given(seed=st.just(None), data=st.data())
def test_eval_and_export_of_a_broken_clip(tmp_path_factory, seed, data):
    tmp = tmp_path_factory.mktemp("npz")
    blob = data.draw(broken(_npz_bytes(tmp)))
    src, out = tmp / "in.npz", tmp / "out.bvh"
    src.write_bytes(blob)
    _check(CliRunner().invoke(app, ["eval", "plausibility", str(src), "--json"]), None)
    _check(CliRunner().invoke(app, ["export", str(src), "--format", "bvh", "--out", str(out)]),
           out)


@EXAMPLES
@given(data=broken(COMMANDS))
def test_pose_with_a_broken_commands_file(tmp_path_factory, data):
    tmp = tmp_path_factory.mktemp("cmd")
    src = tmp / "commands.txt"
    src.write_bytes(data)
    result = CliRunner().invoke(app, ["pose", "--commands", str(src), "--out", str(tmp / "p"),
                                      "--size", "24"])
    assert "Traceback" not in result.output, result.output
    if (tmp / "p" / "pose.json").exists():
        # The session ran: each bad command is reported on its step and skipped (exit 1 when
        # any failed), as docs/commands.md says.
        assert result.exit_code in (0, 1), result.output
    else:  # the file was refused as a whole, before anything was written
        _check(result, tmp / "p")
        assert result.exit_code == 2


@pytest.mark.parametrize("name", ["in.bvh", "in.npz"])
def test_an_empty_file_is_a_one_line_error(tmp_path, name):
    (tmp_path / name).write_bytes(b"")
    args = (["import", str(tmp_path / name), "--out", str(tmp_path / "o.npz")]
            if name.endswith(".bvh") else ["eval", "plausibility", str(tmp_path / name)])
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 2
    _check(result, tmp_path / "o.npz")


def test_a_clip_whose_zip_entries_claim_encryption_is_a_one_line_error(tmp_path):
    # Found by the fuzz profile: one flipped flag bit makes zipfile raise RuntimeError.
    data = bytearray(_npz_bytes(tmp_path))
    at = data.find(b"PK\x01\x02")
    while at >= 0:  # every central-directory entry: general-purpose flag bit 0 (encrypted)
        data[at + 8] |= 1
        at = data.find(b"PK\x01\x02", at + 4)
    src = tmp_path / "enc.npz"
    src.write_bytes(bytes(data))
    result = CliRunner().invoke(app, ["eval", "plausibility", str(src)])
    assert result.exit_code == 2
    _check(result, None)
    assert "cannot read clip" in result.output
