"""Every command shown in the README runs, as written, in a fresh folder, and writes what the
README says it writes."""

import json
import math
import os
import re
import shlex
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from freemotion.cli import app
from freemotion.motion.bvh import read_bvh
from freemotion.motion.clip import Clip
from freemotion.paths import shared_dir
from tests.support.groups import ONE_RAY_AT_A_TIME
from tests.support.shared import require

pytestmark = ONE_RAY_AT_A_TIME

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


def _run_folder_files() -> list[str]:
    """The files of the README's "The run folder holds" table."""
    table = README.split("The run folder holds:")[1].strip().split("\n\n")[0]
    return [name for row in table.splitlines()[2:]
            for name in re.findall(r"`([^`]+)`", row.split("|")[1])]


def _out(args: list[str]) -> Path:
    return Path(args[args.index("--out") + 1])


def _json(stdout: str) -> dict:
    return json.loads(stdout[stdout.index("{"):])


def _check_generate(args, result) -> None:
    """The run folder holds the README table's files (no simulated clip without tracking);
    motion.npz is the tracked clip when tracking succeeded, else the kinematic one."""
    folder = _out(args)
    untracked = "--tracker" in args and args[args.index("--tracker") + 1] == "none"
    simulated = {"motion_tracked.npz", "tracking.json"}
    for name in _run_folder_files():
        if name == "preview.mp4":  # GIF where ffmpeg is missing
            assert (folder / name).exists() or (folder / "preview.gif").exists()
        elif name in simulated and untracked:
            assert not (folder / name).exists(), name
        else:
            assert (folder / name).exists(), name
    report = json.loads((folder / "report.json").read_text())
    if "--json" in args:
        assert _json(result.stdout) == report
    motion = Clip.load(folder / "motion.npz")
    if untracked:
        assert report["motion_source"] == "kinematic (no tracking requested)"
        source = "motion_kinematic.npz"
    else:
        tracking = json.loads((folder / "tracking.json").read_text())
        assert tracking["success"] == report["tracking"]["success"]
        assert (report["motion_source"] == "tracked") == tracking["success"]
        source = "motion_tracked.npz" if tracking["success"] else "motion_kinematic.npz"
    np.testing.assert_array_equal(motion.angles, Clip.load(folder / source).angles)
    assert read_bvh(folder / "motion.bvh").num_frames == motion.num_frames


def _check_pose(args, result) -> None:
    """A picture and a report per command of the file, and the final pose."""
    commands = [ln for ln in Path(args[args.index("--commands") + 1]).read_text().splitlines()
                if ln.strip() and not ln.startswith("#")]
    folder = _out(args)
    assert len(list(folder.glob("step_*.png"))) == len(commands) + 1  # and the start pose
    for i in range(1, len(commands) + 1):
        assert json.loads((folder / f"step_{i:02d}.json").read_text())["ok"], i
    assert (folder / "pose.json").is_file()


def _check_import(args, result) -> None:
    clip = Clip.load(_out(args))
    assert clip.fps == 20.0 and clip.num_frames > 20
    assert clip.meta["source"].endswith(Path(args[1]).name)


def _check_export(args, result) -> None:
    frames = Clip.load(args[1]).num_frames
    fmt = args[args.index("--format") + 1]
    if fmt == "glb":
        from tests.support.gltf import read_glb

        scene = read_glb(_out(args))
        assert len(scene.key_times()) == frames and len(scene.doc.skins[0].joints) == 24
        return
    assert fmt == "bvh", f"no check of what --format {fmt} writes"
    bvh = read_bvh(_out(args))
    assert bvh.num_frames == frames
    assert bvh.names[:3] == ["Hips", "LeftUpLeg", "LeftLeg"]  # --names mixamo


def _check_eval(args, result) -> None:
    metrics = _json(result.stdout)
    for key in ("penetration_mm", "float_mm", "skating_mm", "jitter"):
        assert math.isfinite(metrics[key]) and metrics[key] >= 0.0, key


def _check_scene(args, result) -> None:
    from freemotion.physics.scene import Scene

    assert Scene.load(_out(args)).to_dict() == Scene(args[1]).to_dict()


def _check_view(args, result) -> None:
    html = _out(args).read_text()
    data = json.loads(html.split('<script type="application/json" id="fm-data">')[1]
                      .split("</script>")[0])
    assert [c["name"] for c in data["clips"]] == ["kinematic"]
    assert data["clips"][0]["num_frames"] == Clip.load(args[1]).num_frames


def _check_batch(args, result) -> None:
    """A done run per instruction of the prompts file, with its dataset view."""
    prompts = [ln for ln in Path(args[1]).read_text().splitlines()
               if ln.strip() and not ln.startswith("#")]
    dataset = _out(args)
    rows = [json.loads(ln) for ln in (dataset / "manifest.jsonl").read_text().splitlines()]
    assert [r["text"] for r in rows] == prompts
    for row in rows:
        assert row["status"] == "done", row
        joints = np.load(dataset / row["paths"]["joints"])
        assert joints.shape == (row["metrics"]["frames"], 22, 3)
        assert (dataset / row["paths"]["text"]).read_text().startswith(row["text"] + "#")
        assert (dataset / row["paths"]["amass"]).is_file()
    assert json.loads((dataset / "summary.json").read_text())["done"] == len(prompts)


#: What each README command promises, by its subcommand (a new one needs a check here).
CHECKS = {"generate": _check_generate, "pose": _check_pose, "import": _check_import,
          "export": _check_export, "eval": _check_eval, "scene": _check_scene,
          "view": _check_view, "batch": _check_batch}


@pytest.mark.parametrize("command", _commands())
def test_readme_command_runs(command, workdir):
    if "cmu" in command:  # the CMU import and the commands on its clip
        require("cmu")
    args = shlex.split(command)[1:]
    assert args[0] in CHECKS, f"no check of what {command!r} writes"
    result = CliRunner().invoke(app, args, catch_exceptions=False)
    assert result.exit_code == 0, f"{command}\n{result.output}"
    CHECKS[args[0]](args, result)


def test_readme_python_snippet_runs(workdir):
    for block in _blocks("python"):
        exec(compile(block, "README.md", "exec"), {})
    assert (workdir / "runs" / "wave-py" / "viewer.html").exists()
