"""The builtin planner's seated pose on a generated chair, in the real simulation: it rests
there (the pelvis on the seat, not 10 cm above or sunk into it), and falls without the chair."""

from __future__ import annotations

import numpy as np

from freemotion.agents.builtin import BuiltinPlanner
from freemotion.body.pose import Pose
from freemotion.motion.contacts import clean_contacts
from freemotion.motion.interpolate import interpolate_keyframes
from freemotion.physics.scene import Scene
from freemotion.tasks.hsi import hsi_cases
from freemotion.tasks.metrics import contact_metrics
from freemotion.tracking.pd import PDTracker
from tests.support.clips import held_last_frame

HOLD_S = 2.0


def test_the_planned_seated_pose_rests_on_a_generated_chair_for_2_s():
    case = next(c for c in hsi_cases("sit", 6) if c.meta["object_kind"] == "chair")
    scene = Scene.from_dict(case.scene)
    _, _, steps, poses = BuiltinPlanner()._plan(case.instruction, 0, 1.0, case.task)
    clip = interpolate_keyframes([Pose.standing(), *poses], [s.interval_s for s in steps])
    clip, _ = clean_contacts(clip, scene.surface_under)
    last = clip.num_frames - 1
    hold = held_last_frame(clip, HOLD_S)
    seated = PDTracker(stop_on_failure=False).track(hold, scene)
    assert seated.success, seated.reason
    z = float(clip.root_pos[last, 2])
    assert np.abs(seated.clip.root_pos[:, 2] - z).max() < 0.05
    m = contact_metrics(seated.clip, "pelvis", case.meta["target"])
    assert m["success"] and m["contact_error_m"] < 0.03, m
    floor = PDTracker(stop_on_failure=False).track(hold, Scene.flat())
    assert floor.clip.root_pos[-1, 2] < z - 0.15  # without the chair it drops to the floor


def test_feet_that_cannot_reach_the_floor_hang_clear_of_the_plant_clearance():
    """On a seat higher than the lower leg is long the feet hang, higher than the contact
    clean-up's plant clearance: a foot hanging lower was taken for one on the floor and pulled
    down, the thighs into the seat."""
    from freemotion.agents.builtin.taskplan import (
        ANKLE_Y,
        SEATED_FOOT_HANG,
        SIT_FEET_AHEAD,
        _seated_ankle,
    )
    from freemotion.motion.contacts import PLANT_CLEARANCE_M

    assert SEATED_FOOT_HANG > PLANT_CLEARANCE_M
    front = np.array([0.0, 0.0, 1.0])
    standing = np.array([0.0, ANKLE_Y, SIT_FEET_AHEAD])
    low = _seated_ankle(standing, np.array([0.0, 0.40, 0.0]), front)
    assert low[1] == ANKLE_Y  # a chair's height: the feet stay on the floor
    for height in (0.44, 0.46, 0.60):
        high = _seated_ankle(standing, np.array([0.0, height, 0.0]), front)
        assert high[1] >= ANKLE_Y + SEATED_FOOT_HANG - 1e-9, height
