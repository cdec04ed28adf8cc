"""The builtin planner's seated pose on a generated chair, in the real simulation: it rests
there (the pelvis on the seat, not 10 cm above or sunk into it), and falls without the chair."""

from __future__ import annotations

import numpy as np

from freemotion.agents.builtin import BuiltinPlanner
from freemotion.body.pose import Pose
from freemotion.motion.clip import Clip
from freemotion.motion.contacts import clean_contacts
from freemotion.motion.interpolate import interpolate_keyframes
from freemotion.physics.scene import Scene
from freemotion.tasks.hsi import hsi_cases
from freemotion.tasks.metrics import contact_metrics
from freemotion.tracking.pd import PDTracker

HOLD_S = 2.0


def test_the_planned_seated_pose_rests_on_a_generated_chair_for_2_s():
    case = next(c for c in hsi_cases("sit", 6) if c.meta["object_kind"] == "chair")
    scene = Scene.from_dict(case.scene)
    _, _, steps, poses = BuiltinPlanner()._plan(case.instruction, 0, 1.0, case.task)
    clip = interpolate_keyframes([Pose.standing(), *poses], [s.interval_s for s in steps])
    clip, _ = clean_contacts(clip, scene.height)
    last = clip.num_frames - 1
    n = int(HOLD_S * clip.fps) + 1
    hold = Clip(clip.fps, np.repeat(clip.root_pos[last:], n, axis=0),
                np.repeat(clip.root_quat[last:], n, axis=0),
                np.repeat(clip.angles[last:], n, axis=0))
    seated = PDTracker(stop_on_failure=False).track(hold, scene)
    assert seated.success, seated.reason
    z = float(clip.root_pos[last, 2])
    assert np.abs(seated.clip.root_pos[:, 2] - z).max() < 0.05
    m = contact_metrics(seated.clip, "pelvis", case.meta["target"])
    assert m["success"] and m["contact_error_m"] < 0.03, m
    floor = PDTracker(stop_on_failure=False).track(hold, Scene.flat())
    assert floor.clip.root_pos[-1, 2] < z - 0.15  # without the chair it drops to the floor
