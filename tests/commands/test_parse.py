"""The command parser on good and bad text, including property-based fuzzing."""

import pytest
from hypothesis import given
from hypothesis import strategies as st

from freemotion.body import BODY_PART_ORDER
from freemotion.commands import (
    CameraRotation,
    CommandError,
    EndEffectorMovement,
    JointMovement,
    JointRoll,
    PelvisWithoutSupport,
    PelvisWithSupport,
    format_command,
    parse_command,
    part_commands,
)


@pytest.mark.parametrize("text, part, expected", [
    ("command2, selected end effector right_toes, movement [0, 0.1, 0.1]", "right_leg",
     EndEffectorMovement("right_toes", (0, 0.1, 0.1))),
    ("command1, selected joint right_knee, movement [0.05, -0.1, 0.2]", "right_leg",
     JointMovement("right_knee", (0.05, -0.1, 0.2))),
    ("[start of command]\ncommand3, selected joint right_hip, roll_degree -15\n[end of command]",
     "right_leg", JointRoll("right_hip", -15)),
    ("command4, rotate_degree 45", "left_arm", CameraRotation(45)),
    ("command1, rotation [0, 20, 0], movement [0, -0.1, 0.05], support points [left_toes, "
     "right_ankle]", "pelvis",
     PelvisWithSupport((0, 20, 0), (0, -0.1, 0.05), ("left_toes", "right_ankle"))),
    ("command2, rotation [10, 0, 0], movement [0, 0.3, 0]", "pelvis",
     PelvisWithoutSupport((10, 0, 0), (0, 0.3, 0))),
    ("Command 1, selected joint {CHOICE: head}, movement {[dx, dy, dz]: [0, 0.02, 0.05]}", "head",
     JointMovement("head", (0, 0.02, 0.05))),
    ('{"command": "joint_roll", "joint": "chest", "degrees": 12}', "torso", JointRoll("chest", 12)),
    ('{"command": "command2", "effector": "left_fingers", "movement": [0.1, 0, 0]}', "left_arm",
     EndEffectorMovement("left_fingers", (0.1, 0, 0))),
])
def test_parse_good(text, part, expected):
    assert parse_command(text, part) == expected


@pytest.mark.parametrize("text, part, fragment", [
    ("", "left_leg", "empty command"),
    ("move the knee up", "left_leg", "no 'commandN'"),
    ("command9, rotate_degree 5", "left_leg", "does not exist"),
    ("command1, selected joint left_tail, movement [0, 0, 0]", "left_leg", "not a joint"),
    ("command1, selected joint right_knee, movement [0, 0, 0]", "left_leg", "not available"),
    ("command1, selected joint left_knee, movement [0, 0]", "left_leg", "exactly three"),
    ("command1, selected joint left_knee, movement [0, x, 0]", "left_leg", "not a number"),
    ("command1, selected joint left_knee, movement [0, inf, 0]", "left_leg", "not finite"),
    ("command1, selected joint left_knee, movement [0, 2, 0]", "left_leg", "at most 1.5 m"),
    ("command1, rotation [0, 0, 0], movement [0, -0.1, 0]", "pelvis", "support point"),
    ("command1, rotation [0, 0, 0], movement [0, 0, 0], support points [left_tail]", "pelvis",
     "unknown support point"),
    ("command1, rotation [0, 400, 0], movement [0, 0, 0], support points [left_toes]", "pelvis",
     "too large"),
    ("command3, selected joint left_knee, roll_degree", "left_leg", "degrees"),
    ('{"command": "fly"}', "left_leg", "unknown command"),
    ('{"command": ', "left_leg", "malformed"),
])
def test_parse_bad(text, part, fragment):
    with pytest.raises(CommandError, match=fragment):
        parse_command(text, part)


def test_end_effector_not_for_torso():
    with pytest.raises(CommandError, match="not available for the torso"):
        parse_command('{"command": "end_effector_movement", "joint": "chest", '
                      '"movement": [0, 0, 0]}', "torso")


def test_paper_correspondence_table():
    kinds = {p: [c.kind for c in part_commands(p)] for p in BODY_PART_ORDER}
    assert kinds["pelvis"] == ["pelvis_with_support", "pelvis_without_support", "camera_rotation"]
    assert kinds["right_leg"] == ["joint_movement", "end_effector_movement", "joint_roll",
                                  "camera_rotation"]
    assert kinds["torso"] == kinds["head"] == ["joint_movement", "joint_roll", "camera_rotation"]
    leg = part_commands("right_leg")
    assert leg[0].choices == ("right_knee", "right_ankle", "right_toes")
    assert leg[1].choices == ("right_toes",)
    assert leg[2].choices == ("right_hip", "right_knee", "right_ankle", "right_toes")


@pytest.mark.parametrize("part", BODY_PART_ORDER)
def test_format_parse_round_trip(part):
    for c in part_commands(part):
        cmd = {
            "joint_movement": lambda c=c: JointMovement(c.choices[0], (0.1, -0.2, 0.05)),
            "end_effector_movement": lambda c=c: EndEffectorMovement(c.choices[0], (0, 0.1, 0.1)),
            "joint_roll": lambda c=c: JointRoll(c.choices[-1], -22.5),
            "camera_rotation": lambda: CameraRotation(30),
            "pelvis_with_support": lambda: PelvisWithSupport((0, 5, 0), (0, -0.1, 0),
                                                             ("left_toes", "right_toes")),
            "pelvis_without_support": lambda: PelvisWithoutSupport((1, 2, 3), (0, 0.2, 0)),
        }[c.kind]()
        assert parse_command(format_command(cmd, part), part) == cmd


_fuzz_text = st.one_of(
    st.text(max_size=120),
    st.builds(lambda n, body: f"command{n}, {body}", st.integers(-2, 12), st.text(max_size=80)),
    st.builds(lambda n, j, a, b, c: f"command{n}, selected joint {j}, movement [{a}, {b}, {c}]",
              st.integers(0, 5), st.sampled_from(["left_knee", "right_toes", "head", "x", ""]),
              st.floats(allow_nan=True, allow_infinity=True), st.floats(), st.text(max_size=5)),
)


# Examples and seed from the profile of tests/conftest.py: 300 fixed ones in the suite, many
# fresh ones with --hypothesis-profile=fuzz.
@given(text=_fuzz_text, part=st.sampled_from(BODY_PART_ORDER))
def test_parser_fuzz_only_raises_command_error(text, part):
    try:
        parse_command(text, part)
    except CommandError:
        pass
