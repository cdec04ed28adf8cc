"""The builtin planner's scene clips stay out of the objects they use, measured with MuJoCo's
collision geometry on the cleaned clip that the tracker is given: sitting down onto a high
bed's edge the thighs pass over the edge (they cut 5-6 cm through it, and the tracked body
caught on it), and reaching over a table the body stands clear of it (the thighs were 17 cm
inside the table top), walks up to it without its hands or thighs cutting into its top (3–7
cm over the last steps), and ends standing on the floor with the fingertip on the object (the
fingers' joint put on it pushed the fingers into the object, and the clean-up lifted the body
3–5 cm off the floor to clear them)."""

from __future__ import annotations

import mujoco
import numpy as np

from freemotion.agents.builtin import BuiltinPlanner
from freemotion.body.kinematics import KinematicModel, colliding_geoms, geom_lowest_z
from freemotion.body.pose import Pose
from freemotion.body.skeleton import SKELETON
from freemotion.motion.clip import Clip
from freemotion.motion.contacts import clean_contacts
from freemotion.motion.interpolate import interpolate_keyframes
from freemotion.physics.scene import Scene
from freemotion.physics.sim import Simulation
from freemotion.tasks.hsi import hsi_cases
from freemotion.tasks.metrics import contact_metrics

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


def test_walking_up_to_a_table_and_reaching_nothing_cuts_into_it():
    for case in hsi_cases("reach", 3):
        clip, _ = _planned(case)
        sim = Simulation(Scene.from_dict(case.scene))
        depth = max(_deepest(sim, clip.pose(f), set(SKELETON.names))
                    for f in range(clip.num_frames))
        assert depth <= 2 * DEPTH_M, (case.name, depth)


def test_the_reach_ends_standing_on_the_floor_with_the_fingertip_on_the_object():
    km = KinematicModel()
    feet = [km.layout.body_ids[SKELETON.index[j]]
            for j in ("left_ankle", "right_ankle", "left_toes", "right_toes")]
    geoms = colliding_geoms(km.model)
    soles = geoms[np.isin(km.model.geom_bodyid[geoms], feet)]
    for case in hsi_cases("reach", 3):
        clip, _ = _planned(case)
        km.set_pose(clip.pose(clip.num_frames - 1))
        assert float(geom_lowest_z(km.model, km.data, soles).min()) <= 0.003, case.name
        m = contact_metrics(clip, "right_fingers", case.meta["target"], km)
        assert m["contact_error_m"] <= 0.002, (case.name, m)
