"""The builtin planner: every catalogue motion and style gives a valid keyframe sequence."""

from __future__ import annotations

import numpy as np
import pytest

from freemotion.agents import DesignDone, KeyframeSpec, generate_keyframes, parse_designer_output
from freemotion.agents.builtin import MOTIONS, STYLES, BuiltinPlanner, recognise
from freemotion.agents.builtin.catalog import P, plan_steps
from freemotion.agents.builtin.posture import PostureBuilder, ballistic_flights
from freemotion.agents.designer import KeyframeDesigner
from freemotion.agents.prompts import load_prompt
from freemotion.agents.session import DEFAULT_MAX_KEYFRAMES
from freemotion.body.frames import GRAVITY
from freemotion.body.kinematics import KinematicModel
from freemotion.body.pose import Pose
from freemotion.body.skeleton import SKELETON
from freemotion.llm import GenerationParams, LLMResponseError, Message, create_model
from tests.agents.conftest import SIZE

PLANNER = BuiltinPlanner()
COORDS = "(coordinates omitted)"
GREEDY = GenerationParams(temperature=0)


def _designer_sequence(instruction: str, params=GREEDY) -> list:
    designer = KeyframeDesigner(load_prompt("designer_v1"), instruction,
                                max_keyframes=DEFAULT_MAX_KEYFRAMES)
    messages = [Message("user", designer.first_prompt(COORDS))]
    answers = []
    for k in range(DEFAULT_MAX_KEYFRAMES + 4):
        text = PLANNER.complete(messages, params).text
        answer = parse_designer_output(text)
        answers.append(answer)
        if isinstance(answer, DesignDone):
            return answers
        messages += [Message("assistant", text),
                     Message("user", designer.next_prompt(k + 1, answer.general, COORDS))]
    raise AssertionError("the planner never said Done")


@pytest.mark.parametrize("motion", [m.name for m in MOTIONS])
def test_every_motion_designs_a_valid_sequence(motion):
    answers = _designer_sequence(motion)
    specs = answers[:-1]
    assert isinstance(answers[-1], DesignDone) and 2 <= len(specs) <= DEFAULT_MAX_KEYFRAMES
    for spec in specs:
        assert isinstance(spec, KeyframeSpec)
        assert 0.1 <= spec.interval_s <= 2.0
        assert all(spec.parts[p] for p in ("left_leg", "right_leg", "torso", "head", "left_arm",
                                           "right_arm"))
        assert "Target joint positions" in spec.parts["left_arm"]


@pytest.mark.parametrize("style", [s.name for s in STYLES])
def test_every_style_changes_the_walk(style):
    plain = _designer_sequence("a person walks")[:-1]
    styled = _designer_sequence(f"a person walks, {style}" if style != "old"
                                else "walk like an old man")[:-1]
    assert recognise(f"walk {style}")[1].name == style
    assert len(styled) == len(plain)
    assert styled[0].general != plain[0].general
    assert ([s.parts["torso"] + s.parts["head"] + s.parts["left_arm"] for s in styled]
            != [s.parts["torso"] + s.parts["head"] + s.parts["left_arm"] for s in plain])
    if style in ("old", "depressed", "drunk", "heavy"):
        assert sum(s.interval_s for s in styled) > sum(s.interval_s for s in plain)
    if style in ("angry", "childlike"):
        assert sum(s.interval_s for s in styled) < sum(s.interval_s for s in plain)


@pytest.mark.parametrize("text, motion, style", [
    ("a person walks forward", "walk", "neutral"), ("Walk", "walk", "neutral"),
    ("A person jumps happily", "jump", "happy"), ("walk like an old man", "walk", "old"),
    ("sit on the chair", "sit", "neutral"), ("warm_up", "warm up", "neutral"),
    ("lift_dumbbell", "lift dumbbell", "neutral"), ("Turn steering wheel", "turn steering wheel",
                                                      "neutral"),
])
def test_recognises_instructions(text, motion, style):
    m, s = recognise(text)
    assert (m.name, s.name) == (motion, style)


def test_unknown_instruction_fails_clearly():
    designer = KeyframeDesigner(load_prompt("designer_v1"), "a person dances salsa",
                                max_keyframes=16)
    with pytest.raises(LLMResponseError, match="catalogue.*walk"):
        PLANNER.complete([Message("user", designer.first_prompt(COORDS))], GenerationParams())


def test_seeds_give_diverse_warm_ups():
    firsts = {_designer_sequence("warm up", GenerationParams(seed=s))[0].general
              for s in range(6)}
    assert len(firsts) == 2  # arms horizontal, or arms swung vertically


def test_builtin_is_registered_and_default():
    assert create_model("builtin").name == "builtin"


def test_walking_moves_forward_with_alternating_feet(tmp_path):
    run = generate_keyframes("a person walks forward", llm="builtin", out_dir=tmp_path,
                             image_size=SIZE)
    # start, a lifted first step, five steps of contact and passing, the terminal step, the close
    assert run.stop_reason == "done" and len(run.keyframes) == 15
    km = KinematicModel()
    pos = np.stack([km.joint_positions_agent(k.pose) for k in run.keyframes])
    lo = np.array([km.lowest_point(k.pose) for k in run.keyframes])
    assert pos[-1, 0, 2] - pos[0, 0, 2] > 3.0  # the pelvis travels forward (+Z)
    advance = np.diff(pos[:, 0, 2])
    speed = advance / np.array([k.interval_s for k in run.keyframes[1:]])  # m/s per interval
    # gait initiation: the pelvis leans ahead, then shorter first steps gather speed
    assert 0.08 < advance[0] and speed[1] < speed[3] < speed[5]
    # full steps: the pelvis goes at an even speed from heel strike to passing and from
    # passing to heel strike (the passing is 0.6 into the step; upright over the stance foot
    # it went 1.1 then 1.8 m/s), and the steps of gait termination brake down to the close
    # without a step back
    full = speed[5:9]
    assert full.min() > 1.2 and np.ptp(full) < 0.1 * full.mean()
    assert speed[11] < speed[9] < full.min() and advance[12] < 0.2 and advance[13] > -0.005
    assert np.all(np.abs(lo) < 0.03)  # something always touches the ground
    la, ra = SKELETON.index["left_ankle"], SKELETON.index["right_ankle"]
    contacts = [2, 4, 6, 8, 10, 12]
    ahead = np.sign(pos[contacts, ra, 2] - pos[contacts, la, 2])
    assert list(ahead) == [1, -1, 1, -1, 1, -1]  # right, left, … foot in front
    steps = np.abs(pos[contacts, ra, 2] - pos[contacts, la, 2])
    assert 0.3 < steps[0] < 0.55 and 0.3 < steps[-1] < 0.55  # the first and the last
    assert np.all((steps[2:4] > 0.6) & (steps[2:4] < 0.9))  # mocap walks: ~0.7 m at 1.3 m/s
    final = pos[-1]
    # it ends standing with the feet side by side under the pelvis
    assert abs(final[ra, 2] - final[la, 2]) < 0.05 and 0.0 < final[0, 2] - final[la, 2] < 0.1
    # about 115 steps a minute: two keyframes of ~0.26 s a step
    assert all(0.2 <= k.interval_s <= 0.5 for k in run.keyframes[1:])
    assert run.report["command_errors"] == 0
    # the legs bend as the planner's do: the knees flex without varus or twist and the thighs
    # do not roll (the animator's IK reached the last steps' targets with the knees at their
    # 5° and 20° limits and the hips rolled 29°)
    for k in run.keyframes:
        for side in ("left", "right"):
            knee, hip = k.pose.joint_angles(f"{side}_knee"), k.pose.joint_angles(f"{side}_hip")
            assert max(abs(knee["x"]), abs(knee["z"]), abs(hip["z"])) < np.radians(2.0)


@pytest.mark.parametrize("instruction", ["A person jumps happily", "sit on the chair",
                                         "lie down"])
def test_full_sessions_reach_their_targets(tmp_path, instruction):
    run = generate_keyframes(instruction, llm="builtin", out_dir=tmp_path, image_size=SIZE)
    assert run.stop_reason == "done" and run.report["command_errors"] == 0
    km = KinematicModel()
    heights = [km.joint_positions_agent(k.pose)[0, 1] for k in run.keyframes]
    if "sit" in instruction:
        assert heights[-1] < 0.7
    if "lie" in instruction:
        assert heights[-1] < 0.2
    if "jump" in instruction:
        assert max(heights) > 1.05  # standing: 0.945


@pytest.mark.parametrize("side", ["left", "right"])
def test_an_arm_swung_far_back_bends_its_elbow_forward(side):
    """A far-back arm under a leaning torso (the run's push-off) keeps its elbow bent as asked,
    not bent backwards into its range limit (straight)."""
    s = side[0]
    pose = PostureBuilder().build(P("left", spine=8, **{f"sh_{s}": -36, f"elb_{s}": 80}),
                                  Pose.standing(), 0.0)
    km = KinematicModel()
    pos = km.joint_positions(pose)
    upper = pos[SKELETON.index[f"{side}_elbow"]] - pos[SKELETON.index[f"{side}_shoulder"]]
    fore = pos[SKELETON.index[f"{side}_wrist"]] - pos[SKELETON.index[f"{side}_elbow"]]
    bend = np.degrees(np.arccos(upper @ fore / np.linalg.norm(upper) / np.linalg.norm(fore)))
    assert 60 < bend < 110  # as asked (the rest pose bends it a little more), not straight
    assert fore[0] > 0  # the forearm points forward (+X, MuJoCo frame)


def test_a_flight_keyframe_is_placed_where_a_thrown_body_would_be():
    """Take-off and landing at the same height 0.4 s apart: 0.2 s after the take-off a thrown
    body is g (0.2 s)² / 2 = 0.196 m higher and half-way along."""
    start = Pose.standing()
    builder = PostureBuilder()
    flight = P(None, advance=0.1, lift=0.02, flight=True, knee_l=30, knee_r=30)
    land = P(None, advance=0.9)
    postures = [flight, land]
    poses = [builder.build(flight, start, 0.0)]
    poses.append(builder.build(land, poses[0], 0.0))
    poses[1].root_pos[2] = start.root_pos[2]
    ballistic_flights(postures, [0.2, 0.2], poses, start)
    up = 0.5 * GRAVITY * 0.2 * 0.2
    np.testing.assert_allclose(poses[0].root_pos, (start.root_pos + poses[1].root_pos) / 2
                               + [0.0, 0.0, up], atol=1e-12)
    assert abs(up - 0.1962) < 1e-9


@pytest.mark.parametrize("instruction", ["run", "run, happy", "jump"])
def test_a_flight_keeps_the_horizontal_velocity_of_its_take_off(instruction):
    """No force acts along the ground in the air: from the take-off keyframe to the landing
    the centre of mass moves on at the velocity it left with (the run's slowing steps used to
    halve their speed at take-off)."""
    _, _, steps, poses = BuiltinPlanner().plan(instruction)
    com = np.array([KinematicModel().center_of_mass(p)[:2] for p in poses])
    flights = 0
    for k in range(2, len(steps) - 1):
        if steps[k].posture.flight and not steps[k - 1].posture.flight:
            off = (com[k - 1] - com[k - 2]) / steps[k - 1].interval_s
            land = next(m for m in range(k, len(steps)) if not steps[m].posture.flight)
            span = sum(s.interval_s for s in steps[k:land + 1])
            np.testing.assert_allclose((com[land] - com[k - 1]) / span, off, atol=1e-6)
            flights += 1
    assert flights >= (8 if instruction.startswith("run") else 1)


def test_a_flight_the_clip_ends_in_is_left_as_built():
    start = Pose.standing()
    pose = PostureBuilder().build(P(None, lift=0.1, flight=True), start, 0.0)
    before = pose.root_pos.copy()
    ballistic_flights([P(None, lift=0.1, flight=True)], [0.2], [pose], start)
    np.testing.assert_array_equal(pose.root_pos, before)


@pytest.mark.parametrize("style", ["old", "heavy", "depressed"])
def test_a_slow_runner_spends_the_extra_time_on_the_ground_not_in_the_air(style):
    """A slow style stretches the stance intervals, not the flights: at 1.5 times the neutral
    0.2 s flight, a thrown pelvis would rise twice as high."""
    _, _, neutral = plan_steps("run")
    _, _, slow = plan_steps(f"run, {style}")
    for k, (n, s) in enumerate(zip(neutral, slow, strict=True)):
        in_flight = n.posture.flight or (k > 0 and neutral[k - 1].posture.flight)
        if in_flight:
            assert s.interval_s == n.interval_s
        else:
            assert s.interval_s > n.interval_s
