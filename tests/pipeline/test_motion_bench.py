"""The catalogue rows of ``freemotion bench motion``: the builtin planner's neutral walk and run
move at mocap pace, the run as smoothly as the CMU clips with its flight phases, and the clean-up
removes the skating (of the styled walks too) and the ground penetration."""

from __future__ import annotations

import numpy as np
import pytest

from freemotion.agents.builtin import STYLES, BuiltinPlanner
from freemotion.body.frames import GRAVITY
from freemotion.body.pose import Pose
from freemotion.errors import InputError
from freemotion.motion.contacts import AIRBORNE_CLEARANCE_M
from freemotion.motion.interpolate import interpolate_keyframes
from freemotion.motion.metrics import foot_strikes, lowest_points
from freemotion.pipeline.motion_bench import (
    bench_catalogue,
    catalogue_instructions,
    fill,
    motion_row,
)


@pytest.fixture(scope="module")
def rows():
    return bench_catalogue(styles=False, only=("walk", "run", "jump"))


def test_the_neutral_walk_moves_like_the_cmu_walks(rows):
    after = rows["walk"]["after"]
    assert 1.2 <= after["speed_m_s"] <= 1.5
    assert 95 <= after["cadence_steps_min"] <= 135  # people walk at about 100–130 steps/min
    assert 0.02 <= after["pelvis_bob_m"] <= 0.07
    # its pelvis slows and speeds up within a cycle about as the CMU walk's (0.09), not twice
    # as much (0.18 with the passing's stance thigh upright), nor at a dead-even speed
    assert 0.04 <= after["pelvis_surge"] <= 0.12
    # the wrists' fore-aft swing of the CMU walks here: 0.50-0.57 m
    assert 0.50 <= after["arm_swing_m"] <= 0.57 and after["arm_leg_correlation"] < -0.8
    assert abs(after["torso_lean_deg"]) < 10
    assert after["skating_ratio"] <= 0.02 and after["penetration_mm"] <= 2.0
    before = rows["walk"]["before"]
    assert before["penetration_mm"] > after["penetration_mm"]


def test_the_neutral_run_is_a_run(rows):
    after = rows["run"]["after"]
    # it starts and stops at rest: its running speed and cadence are those of its full steps
    # (the mean cadence from the first to the last strike counts the longer braking stance)
    clip = fill("run", "smooth", True)
    steps_s = np.diff(foot_strikes(clip)) / clip.fps
    assert 150 <= 60.0 / float(np.median(steps_s)) <= 200
    assert 140 <= after["cadence_steps_min"] <= 200
    assert after["speed_m_s"] < after["cruise_speed_m_s"]
    assert after["penetration_mm"] <= 2.0 and after["arm_leg_correlation"] < -0.8
    assert rows["jump"]["after"]["float_mm"] > 10  # the flight is kept


def test_the_neutral_run_does_not_skate_and_pumps_its_arms_as_the_cmu_run(rows):
    after = rows["run"]["after"]
    assert after["skating_ratio"] <= 0.02
    assert 0.25 <= after["arm_swing_m"] <= 0.6  # the CMU run 0.38, the walks 0.50-0.57


def test_the_neutral_run_goes_at_running_speed(rows):
    assert rows["run"]["after"]["cruise_speed_m_s"] >= 2.5  # CMU 02_03: 2.51


def test_the_neutral_run_is_as_smooth_as_the_cmu_run(rows):
    # the CMU walks and run here read 108-237; with its apexes below the push-offs the run
    # read 301, the pelvis braking in mid-air
    assert rows["run"]["after"]["jitter"] <= 237


def test_the_run_flies_as_a_thrown_body_from_push_off_to_landing():
    """In every flight the pelvis falls at g and keeps its horizontal speed: the apex
    keyframes lie on the arc, so the interpolation's ballistic root needs no correction."""
    _, _, steps, poses = BuiltinPlanner().plan("run")
    clip = interpolate_keyframes([Pose.standing(), *poses], [s.interval_s for s in steps])
    frames = np.asarray(clip.meta["keyframe_frames"])
    apexes = [k for k, s in enumerate(steps) if s.posture.flight]
    assert len(apexes) >= 8
    for k in apexes:  # keyframe k is frames[k + 1]; take-off and landing one on either side
        z = clip.root_pos[frames[k]:frames[k + 2] + 1]
        accel = np.diff(z, n=2, axis=0) * clip.fps ** 2
        np.testing.assert_allclose(accel, [[0.0, 0.0, -GRAVITY]] * len(accel), atol=1e-6)


def test_the_run_brakes_over_its_last_stance_as_a_runner_can():
    # a runner brakes on a foot planted ahead of the body, at a few m/s²; the run's last
    # landing put the foot 7.5 cm ahead at 1.6 m/s and braked at 7.2 m/s² over 0.15 s (more
    # than 10 within 0.1 s), where the tracked run lost its bounds
    clip = fill("run", "smooth", True)
    speed = np.linalg.norm(np.diff(clip.root_pos[:, :2], axis=0), axis=1) * clip.fps
    k = int(round(0.15 * clip.fps))
    assert ((speed[k:] - speed[:-k]) / (k / clip.fps)).min() >= -5.0


def test_the_run_keeps_its_flight_phases():
    clip = fill("run", "smooth", True)
    airborne = lowest_points(clip) > AIRBORNE_CLEARANCE_M
    flights = np.flatnonzero(np.diff(airborne.astype(int)) == 1)
    assert len(flights) >= 4  # one per stride: both feet off the ground


@pytest.mark.parametrize("style", [s.name for s in STYLES])
def test_a_styled_walk_does_not_skate(style):
    row = motion_row(fill(f"walk, {style}", "smooth", True))
    assert row["skating_ratio"] <= 0.02 and row["penetration_mm"] <= 2.0


def test_every_style_has_a_walk_and_a_run_row_and_unknown_rows_are_refused():
    names = catalogue_instructions(styles=True)
    assert len(names) == 18 + 2 * 8 and names["walk (old)"] == "walk, old"
    with pytest.raises(InputError, match="no catalogue row swim"):
        bench_catalogue(styles=False, only=("swim",))


@pytest.mark.parametrize("motion", ["throw", "kick", "boxing"])
def test_a_sports_motion_steps_with_a_lifted_foot_not_a_slide(motion):
    # a foot that steps swings through the air: the toe does not glide along the ground
    row = motion_row(fill(motion, "smooth", True))
    assert row["skating_ratio"] <= 0.03 and row["penetration_mm"] <= 2.0
