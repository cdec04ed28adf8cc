"""The builtin planner's scene clips stay out of the objects they use, measured with MuJoCo's
collision geometry on the cleaned clip that the tracker is given: sitting down onto a high
bed's edge the thighs pass over the edge (they cut 5-6 cm through it, and the tracked body
caught on it), and reaching over a table the body stands clear of it (the thighs were 17 cm
inside the table top)."""

from __future__ import annotations

import mujoco
import numpy as np

from freemotion.agents.builtin import BuiltinPlanner
from freemotion.body.pose import Pose
from freemotion.body.skeleton import SKELETON
from freemotion.motion.clip import Clip
from freemotion.motion.contacts import clean_contacts
from freemotion.motion.interpolate import interpolate_keyframes
from freemotion.physics.scene import Scene
from freemotion.physics.sim import Simulation
from freemotion.tasks.hsi import hsi_cases

#: How deep (m) a body part may be inside an object: soft contact and the clean-up's tolerance.
DEPTH_M = 0.01


def _deepest(sim: Simulation, pose: Pose, parts: set[str]) -> float:
    """How deep (m, 0 when clear) the geometry of the bodies ``parts`` (skeleton names) is
    inside the scene's objects (not the floor) at ``pose``."""
    m, d = sim.model, sim.data
    sim.set_pose(pose)
    mujoco.mj_fwdPosition(m, d)
    objects = [g for g in range(m.ngeom)
               if (m.geom(g).name or "").startswith("scene_") and "floor" not in m.geom(g).name]
    names = {int(sim.layout.body_ids[i]): n for i, n in enumerate(SKELETON.names)}
    fromto = np.zeros(6)
    return max(0.0, *(-mujoco.mj_geomDistance(m, d, g, b, 0.5, fromto) for b in objects
                      for g in sim.body_geoms if names[int(m.geom_bodyid[g])] in parts))


def _planned(case) -> tuple[Clip, list[str]]:
    """The case's cleaned kinematic clip (as the pipeline makes it) and its keyframes' texts."""
    scene = Scene.from_dict(case.scene)
    _, _, steps, poses = BuiltinPlanner()._plan(case.instruction, 0, 1.0, case.task)
    clip = interpolate_keyframes([Pose.standing(), *poses], [s.interval_s for s in steps])
    clean, _ = clean_contacts(clip, scene.surface_under)
    return clean, [s.general for s in steps]


def test_sitting_down_on_a_high_bed_the_thighs_pass_over_its_edge():
    case = max(hsi_cases("lie", 4), key=lambda c: float(c.scene["params"]["objects"][0]
                                                        ["dims"]["height"]))
    clip, texts = _planned(case)
    sim = Simulation(Scene.from_dict(case.scene))
    frames = clip.meta["keyframe_frames"]
    crouch = next(k for k, t in enumerate(texts) if "lowers the pelvis back" in t) + 1
    seated = next(k for k, t in enumerate(texts) if "pelvis on the edge of the bed" in t) + 1
    legs = {"pelvis", "left_hip", "right_hip"}
    depth = max(_deepest(sim, clip.pose(f), legs)
                for f in range(frames[crouch - 1], frames[seated] + 1))
    assert depth <= DEPTH_M, (case.name, depth)


def test_reaching_over_a_table_the_body_stands_clear_of_it():
    arm = {"right_shoulder", "right_elbow", "right_wrist", "right_fingers"}
    body = set(SKELETON.names) - arm
    for case in hsi_cases("reach", 3):
        clip, texts = _planned(case)
        sim = Simulation(Scene.from_dict(case.scene))
        touch = next(k for k, t in enumerate(texts) if "fingers touch the target" in t) + 1
        start = clip.meta["keyframe_frames"][touch]
        depth = max(_deepest(sim, clip.pose(f), body) for f in range(start, clip.num_frames))
        assert depth <= DEPTH_M, (case.name, depth)
