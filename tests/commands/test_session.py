"""Pose sessions: command lines read from text or JSON, and the steps of a real session."""

import json

import numpy as np
import pytest

from freemotion.body import Pose
from freemotion.commands.errors import CommandError
from freemotion.commands.session import (
    PartCommandText,
    read_command_lines,
    read_commands,
    run_pose_session,
)


def test_lines_skip_blanks_and_comments():
    lines = ["# a comment", "", "  head: command3, rotate_degree 30  ",
             "pelvis: command3, rotate_degree 90"]
    assert read_command_lines(lines) == [PartCommandText("head", "command3, rotate_degree 30"),
                                         PartCommandText("pelvis", "command3, rotate_degree 90")]


def test_a_json_list_is_read_and_object_commands_kept_as_json():
    text = json.dumps([{"part": "head", "command": "command3, rotate_degree 30"},
                       {"part": "pelvis", "command": {"command": 3, "degree": 90}}])
    items = read_command_lines([text])
    assert items[0] == PartCommandText("head", "command3, rotate_degree 30")
    assert json.loads(items[1].text) == {"command": 3, "degree": 90}


@pytest.mark.parametrize("lines, message", [
    (["head command3"], "line 1: expected 'PART: COMMAND' with PART one of pelvis"),
    (["", "tail: command3"], "line 2: expected 'PART: COMMAND'"),
    (["[{\"part\": \"head\"}]"], "item 0 must be an object with 'part' and 'command'"),
    (["[{\"part\": "], "commands file is malformed JSON at line 1"),
])
def test_malformed_lines_name_what_is_wrong(lines, message):
    with pytest.raises(CommandError, match=message):
        read_command_lines(lines)


def test_file_commands_come_before_the_extra_lines(tmp_path):
    f = tmp_path / "c.txt"
    f.write_text("head: command3, rotate_degree 30\n")
    items = read_commands(f, ["pelvis: command3, rotate_degree 90"])
    assert [i.part for i in items] == ["head", "pelvis"]
    assert read_commands(None, []) == []
    with pytest.raises(OSError):
        read_commands(tmp_path / "none.txt")


def test_a_session_reports_each_step_and_skips_a_bad_command(tmp_path):
    items = [PartCommandText("pelvis", "command3, rotate_degree 90"),
             PartCommandText("left_leg",
                             "command1, selected joint right_knee, movement [0, 0.1, 0]")]
    lines: list[str] = []
    session = run_pose_session(items, tmp_path / "s", Pose.standing(), size=48, log=lines.append)
    assert session.failures == 1 and [s.ok for s in session.steps] == [True, False]
    assert lines[0].startswith("1 pelvis: ") and lines[1].startswith("2 left_leg: error: ")
    first, second = (json.loads((tmp_path / "s" / f"step_0{i}.json").read_text()) for i in (1, 2))
    assert list(first) == ["step", "part", "command", "ok", "report", "feedback", "image"]
    assert list(second) == ["step", "part", "command", "ok", "error", "image"]
    assert second == session.steps[1].to_dict() and "not available" in second["error"]
    assert sorted(p.name for p in (tmp_path / "s").glob("*.png")) == [
        "step_00.png", "step_01.png", "step_02.png"]
    assert Pose.from_json(tmp_path / "s" / "pose.json").root_quat == pytest.approx(
        session.pose.root_quat)


def test_the_pose_is_written_after_every_step_so_an_interruption_keeps_it(tmp_path):
    items = [PartCommandText("left_leg",
                             "command1, selected joint left_knee, movement [0, 0.1, 0]"),
             PartCommandText("right_leg",
                             "command1, selected joint right_knee, movement [0, 0.1, 0]")]
    out = tmp_path / "s"
    seen: list[Pose | None] = []

    def log(line: str) -> None:  # told before step N's files: pose.json is step N-1's pose
        seen.append(Pose.from_json(out / "pose.json") if (out / "pose.json").exists() else None)

    session = run_pose_session(items, out, Pose.standing(), size=32, log=log)
    assert seen[0] is None and seen[1] is not None and all(s.ok for s in session.steps)
    # After the first command the saved pose is the left knee's move: not the start, not the end.
    assert not np.allclose(seen[1].angles, Pose.standing().angles)
    assert not np.allclose(seen[1].angles, session.pose.angles)
    np.testing.assert_allclose(Pose.from_json(out / "pose.json").angles, session.pose.angles)


def test_a_session_takes_at_most_the_documented_number_of_commands(tmp_path):
    from freemotion.commands.session import MAX_POSE_COMMANDS

    items = [PartCommandText("pelvis", "command3, rotate_degree 1")] * (MAX_POSE_COMMANDS + 1)
    with pytest.raises(CommandError, match=f"at most {MAX_POSE_COMMANDS}"):
        run_pose_session(items, tmp_path / "s", Pose.standing(), size=32)
    assert not (tmp_path / "s").exists()
