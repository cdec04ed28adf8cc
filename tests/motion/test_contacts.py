"""The contact clean-up on real keyframe clips (the builtin planner's walk and jump, real
MuJoCo kinematics): planted feet stay put and flat, nothing is under the ground or a given
surface, flight stays flight."""

from __future__ import annotations

import numpy as np
import pytest

from freemotion.body.kinematics import lowest_geom_point
from freemotion.body.pose import Pose
from freemotion.body.skeleton import SKELETON
from freemotion.motion.clip import Clip, shared_kinematics
from freemotion.motion.contacts import (
    AIRBORNE_CLEARANCE_M,
    CLEAR_TOL_M,
    PLANT_CLEARANCE_M,
    PLANT_SLIDE_M,
    clean_contacts,
    descent,
    detect_contacts,
    plant_errors,
)
from freemotion.motion.interpolate import interpolate_keyframes
from freemotion.motion.metrics import lowest_points, plausibility


def _planned(instruction: str) -> Clip:
    from freemotion.agents.builtin.planner import BuiltinPlanner

    _, _, steps, poses = BuiltinPlanner().plan(instruction)
    return interpolate_keyframes([Pose.standing(), *poses], [s.interval_s for s in steps])


@pytest.fixture(scope="module")
def walk() -> tuple[Clip, Clip]:
    clip = _planned("a person walks forward")
    return clip, clean_contacts(clip)[0]


@pytest.fixture(scope="module")
def jump() -> tuple[Clip, Clip]:
    clip = _planned("a person jumps")
    return clip, clean_contacts(clip)[0]


def test_planted_feet_stay_within_5_mm_and_flat(walk):
    raw, clean = walk
    _, report = clean_contacts(raw)
    feet = [s for s in report.spans if s.effector.endswith("ankle")]
    assert {s.effector for s in feet} == {"left_ankle", "right_ankle"} and len(feet) >= 8
    km = shared_kinematics()
    for span in feet:
        assert plant_errors(clean, span).max() < 0.005, span
        mid = (span.start + span.end) // 2
        up = km.body_rotations(clean.pose(mid))[SKELETON.index[span.effector]][:, 2]
        assert up[2] > np.cos(np.radians(1.0))  # the sole is level mid-contact
    # before the clean-up the same contacts slide (the interpolation drifts between keyframes)
    assert max(plant_errors(raw, s).max() for s in feet) > 0.02
    assert plausibility(clean)["skating_ratio"] <= 0.02


def test_a_swinging_foot_passes_its_keyframes_and_comes_down_onto_its_spot(walk):
    """Every keyframe that has a foot in the air away from its contacts' spots keeps it where
    the keyframe put it; after the last such keyframe the foot comes down onto its next contact
    from above, not low along the ground."""
    raw, clean = walk
    _, report = clean_contacts(raw)
    before, after = raw.joint_positions(), clean.joint_positions()
    keys = [int(k) for k in raw.meta["keyframe_frames"]]
    km = shared_kinematics()
    checked = 0
    for joint in ("left_ankle", "right_ankle"):
        j = SKELETON.index[joint]
        bodies = [km.layout.body_ids[SKELETON.index[b]] for b in (joint, joint[:-5] + "toes")]
        geoms = np.flatnonzero(np.isin(km.model.geom_bodyid, bodies))
        spots = np.array([sp.point[:2] for sp in report.spans if sp.effector == joint])
        for k in keys:
            km.set_pose(raw.pose(k))
            off = np.linalg.norm(spots - before[k, j, :2], axis=1).min() > PLANT_SLIDE_M
            if off and lowest_geom_point(km.model, km.data, geoms) > PLANT_CLEARANCE_M:
                assert np.linalg.norm(after[k, j, :2] - before[k, j, :2]) < 0.005, (joint, k)
                checked += 1
        for span in (s for s in report.spans if s.effector == joint and s.start > 0):
            spot = np.array(span.point)
            last = max(k for k in keys if k < span.start
                       and np.linalg.norm(before[k, j, :2] - spot[:2]) > PLANT_SLIDE_M)
            height = after[last + 1:span.start, j, 2] - spot[2]
            left = np.linalg.norm(after[last + 1:span.start, j, :2] - spot[:2], axis=1)
            reach = np.linalg.norm(before[last, j, :2] - spot[:2])
            floor = (before[last, j, 2] - spot[2]) * np.array([descent(x / reach) for x in left])
            assert np.all(height >= floor - 0.002), span
            assert np.all(np.diff(left) <= 1e-6), span  # towards the spot all the way
    assert checked >= 6  # the walk's passing keyframes (the old clean-up moved them 15 cm)


def test_planted_legs_bend_at_the_knee_without_varus_or_twist(walk, jump):
    """The planner's knees only flex; the plants move the hips and the knees' flexion and
    leave the knees' small hinges (±5° varus, ±20° twist) almost where they were, even where a
    plant is out of the leg's reach (it was at both limits in most of the walk's frames)."""
    rows = [SKELETON.index[f"{s}_knee"] - 1 for s in ("left", "right")]
    for raw, clean in (walk, jump):
        assert np.abs(raw.angles[:, rows, 1:]).max() == 0.0
        varus, twist = (np.degrees(np.abs(clean.angles[:, rows, k])) for k in (1, 2))
        assert varus.max() < 3.0 and twist.max() < 5.0


def test_no_body_point_under_the_ground_after_the_clean_up(walk, jump):
    for raw, clean in (walk, jump):
        assert lowest_points(raw).min() < -0.003  # the interpolation dips: a real repair
        assert lowest_points(clean).min() >= -CLEAR_TOL_M


def test_a_jump_keeps_its_flight(jump):
    raw, clean = jump
    h_raw, h_clean = lowest_points(raw), lowest_points(clean)
    flight = h_raw > AIRBORNE_CLEARANCE_M
    assert flight.sum() >= 3
    assert np.all(h_clean[flight] > AIRBORNE_CLEARANCE_M)
    np.testing.assert_allclose(h_clean[flight], h_raw[flight], atol=0.01)
    for mask in detect_contacts(raw).values():
        assert not np.any(mask & flight)


def test_a_raised_surface_is_cleared_by_bending_the_legs():
    stand = interpolate_keyframes([Pose.standing(), Pose.standing()], [0.5])
    step = 0.04  # the ground under the body is 4 cm higher than the clip thinks

    def surface(points: np.ndarray) -> np.ndarray:
        return np.full(len(points), step)

    clean, report = clean_contacts(stand, surface)
    assert report.residual_penetration_m <= CLEAR_TOL_M
    assert lowest_points(clean).min() >= step - CLEAR_TOL_M
    knees = [SKELETON.index[n] - 1 for n in ("left_knee", "right_knee")]
    assert np.abs(clean.angles[:, knees]).max() > np.abs(stand.angles[:, knees]).max()


def test_a_hand_resting_on_a_surface_is_planted_and_kept():
    """A hand on a table (a surface just under the standing pose's right hand) is a planted
    contact like a foot's, without a sole to turn about; it stays where it rests."""
    stand = interpolate_keyframes([Pose.standing(), Pose.standing()], [0.5])
    km = shared_kinematics()
    hand = km.joint_positions(stand.pose(0))[SKELETON.index["right_fingers"]]
    bodies = [km.layout.body_ids[SKELETON.index[j]] for j in ("right_wrist", "right_fingers")]
    lowest = lowest_geom_point(km.model, km.data,
                               np.flatnonzero(np.isin(km.model.geom_bodyid, bodies)))

    def surface(points: np.ndarray) -> np.ndarray:
        near = np.linalg.norm(points[:, :2] - hand[:2], axis=1) < 0.15
        return np.where(near, lowest - 0.002, 0.0)

    assert detect_contacts(stand, surface)["right_wrist"].all()
    clean, _ = clean_contacts(stand, surface)
    wrist = clean.joint_positions()[:, SKELETON.index["right_wrist"]]
    assert np.linalg.norm(wrist - wrist[0], axis=1).max() <= 0.005


def test_a_hand_under_a_table_top_is_left_where_it_is():
    """A standing body's right hand hangs 2 cm under the top of a table beside it: the hand is
    not in the top, so nothing moves. Asked of the top's height alone (as seen from above) the
    hand reads 4 cm inside it, and the clean-up lifted the whole body."""
    from freemotion.physics.scene import Scene

    stand = interpolate_keyframes([Pose.standing(), Pose.standing()], [0.5])
    km = shared_kinematics()
    km.set_pose(stand.pose(0))
    bodies = [km.layout.body_ids[SKELETON.index[j]] for j in ("right_wrist", "right_fingers")]
    low = lowest_geom_point(km.model, km.data,
                            np.flatnonzero(np.isin(km.model.geom_bodyid, bodies)))
    hand = km.joint_positions()[SKELETON.index["right_fingers"]]
    # a 0.4 m square top 4 cm thick whose inner edge is 5 cm inside the hand, the legs at
    # its corners 0.15 m or more from the hand
    table = {"kind": "table", "name": "t", "xy": [float(hand[0]), float(hand[1]) - 0.15],
             "yaw_deg": 0.0, "dims": {"height": float(low) + 0.06, "width": 0.4, "depth": 0.4}}
    scene = Scene.from_dict({"format": "freemotion.scene/1", "type": "objects",
                             "params": {"objects": [table]}})
    clean, report = clean_contacts(stand, scene.surface_under)
    assert report.lifted_frames == 0
    np.testing.assert_allclose(clean.root_pos, stand.root_pos, atol=1e-9)
    np.testing.assert_allclose(clean.angles, stand.angles, atol=1e-9)
    _, seen_from_above = clean_contacts(stand, lambda p: scene.height(p[:, :2]))
    assert seen_from_above.lifted_frames > 0


def test_a_lying_body_keeps_its_toes_up_feet_and_its_height():
    """A body lying on its back rests on its heels, toes up: such a foot is not planted (a
    planted foot is turned flat, which would turn it into the ground and lift the body)."""
    km = shared_kinematics()
    lying = Pose.standing()
    # pitched 88° backward about the body's left (+Y): lying along -X, face up
    lying.root_quat = np.array([np.cos(np.radians(-44.0)), 0.0, np.sin(np.radians(-44.0)), 0.0])
    lying.root_pos[2] -= km.lowest_point(lying)
    clip = interpolate_keyframes([lying, lying], [0.5])
    planted = detect_contacts(clip)
    assert not planted["left_ankle"].any() and not planted["right_ankle"].any()
    clean, report = clean_contacts(clip)
    np.testing.assert_allclose(clean.root_pos, clip.root_pos, atol=1e-3)
    ankle = SKELETON.index["left_ankle"]
    np.testing.assert_allclose(km.body_rotations(clean.pose(5))[ankle],
                               km.body_rotations(clip.pose(5))[ankle], atol=1e-3)
    assert report.residual_penetration_m <= CLEAR_TOL_M


@pytest.mark.parametrize("task", ["sit", "lie"])
def test_a_seated_pelvis_does_not_slide_or_bob_on_its_seat(task):
    """On a generated chair (a bed) the planner's sitting (lying) body is seated: while its
    pelvis and thighs rest on the seat the pelvis moves only as its seated keyframes say (the
    interpolation slid it 2-6 cm over the seat and bobbed it 1-6 cm)."""
    from freemotion.agents.builtin import BuiltinPlanner
    from freemotion.physics.scene import Scene
    from freemotion.tasks.hsi import hsi_cases

    case = hsi_cases(task, 3)[2]
    scene = Scene.from_dict(case.scene)
    _, _, steps, poses = BuiltinPlanner()._plan(case.instruction, 0, 1.0, case.task)
    raw = interpolate_keyframes([Pose.standing(), *poses], [s.interval_s for s in steps])
    clean, report = clean_contacts(raw, scene.surface_under)
    assert report.seated and report.to_dict()["seated"]
    keys = np.asarray(raw.meta["keyframe_frames"])
    for span in report.seated:
        inside = keys[(keys >= span.start) & (keys <= span.end)]
        root = clean.root_pos[span.start:span.end + 1]
        said = clean.root_pos[inside]
        path = np.linalg.norm(np.diff(root[:, :2], axis=0), axis=1).sum()
        assert path <= np.linalg.norm(np.diff(said[:, :2], axis=0), axis=1).sum() + 0.005, span
        assert said[:, 2].min() - 0.002 <= root[:, 2].min(), span
        assert root[:, 2].max() <= said[:, 2].max() + 0.002, span

