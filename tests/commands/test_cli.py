"""`freemotion pose` end to end: real commands, real rendered pictures, JSON reports."""

import json

import imageio.v3 as iio
import numpy as np
from typer.testing import CliRunner

from freemotion.body import SKELETON, KinematicModel, Pose
from freemotion.cli import app


def test_pose_cli_writes_pose_pictures_and_reports(tmp_path):
    cmds = tmp_path / "cmds.txt"
    cmds.write_text("# crouch, then lift the right hand\n"
                    "pelvis: command1, rotation [0, 0, 0], movement [0, -0.1, 0], "
                    "support points [left_toes, right_toes]\n"
                    "right_arm: command2, selected end effector right_fingers, "
                    "movement [0, 0.5, 0.3]\n")
    out = tmp_path / "out"
    result = CliRunner().invoke(app, ["pose", "--commands", str(cmds), "--out", str(out),
                                      "--size", "160", "--json",
                                      "--command", "pelvis: command3, rotate_degree 90"])
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout[result.stdout.index("{"):])
    assert [s["ok"] for s in data["steps"]] == [True, True, True]
    images = [iio.imread(out / f"step_{i:02d}.png") for i in range(4)]
    assert images[0].shape == (160, 160, 3)
    assert not np.array_equal(images[2], images[3])  # the camera turned
    pose = Pose.from_json(out / "pose.json")
    p = KinematicModel().joint_positions_agent(pose)
    assert p[SKELETON.index["right_fingers"], 1] > 1.2  # the hand is up
    report = json.loads((out / "step_01.json").read_text())
    assert report["report"]["reachable"] and report["report"]["residual_m"] < 1e-3


def test_pose_cli_bad_command_is_reported_and_nothing_lost(tmp_path):
    out = tmp_path / "out"
    result = CliRunner().invoke(app, [
        "pose", "--out", str(out), "--size", "96",
        "--command", "left_leg: command2, selected end effector left_toes, movement [0, 0.1, 0]",
        "--command", "left_leg: command1, selected joint right_knee, movement [0, 0.1, 0]"])
    assert result.exit_code == 1
    bad = json.loads((out / "step_02.json").read_text())
    assert not bad["ok"] and "not available" in bad["error"]
    assert (out / "pose.json").exists() and (out / "step_02.png").exists()


def test_pose_cli_rejects_malformed_file(tmp_path):
    cmds = tmp_path / "c.txt"
    cmds.write_text("this is not a command\n")
    result = CliRunner().invoke(app, ["pose", "--commands", str(cmds), "--out", str(tmp_path)])
    assert result.exit_code == 2
    assert "PART: COMMAND" in result.output
