"""The builtin planner's lying down on a generated bed, measured with MuJoCo's collision
geometry: its keyframes rest on the bed (the thighs on the mattress when seated on its edge and
with the legs stretched on it, the pelvis on the mattress and the head on the pillow when lying),
the contact clean-up keeps them there (no float over the bed), and the lying pose rests on the
bed in the real simulation."""

from __future__ import annotations

import mujoco
import numpy as np

from freemotion.agents.builtin import BuiltinPlanner
from freemotion.agents.builtin.taskplan import SCOOT_KEEP, SCOOT_M
from freemotion.body.pose import Pose
from freemotion.body.skeleton import SKELETON
from freemotion.motion.contacts import clean_contacts
from freemotion.motion.interpolate import interpolate_keyframes
from freemotion.physics.scene import Scene
from freemotion.physics.sim import Simulation
from freemotion.tasks.hsi import hsi_cases
from freemotion.tasks.metrics import contact_metrics
from freemotion.tracking.pd import PDTracker
from tests.support.clips import held_last_frame

HOLD_S = 2.0
#: How far (m) a body part may sink into the bed (soft contact), and how far a part that
#: rests on it may be above it.
IN_M, OVER_M = 0.005, 0.025
RESTING = {"pelvis on the edge of the bed": ("left_hip", "right_hip"),
           "stretches the legs onto the mattress": ("left_hip", "right_hip", "left_ankle"),
           "puts both hands on the mattress": ("left_hip", "right_hip", "left_fingers",
                                               "right_fingers"),
           "moves the lifted pelvis": ("left_fingers", "right_fingers"),
           "lies back": ("pelvis", "head"),
           "rests lying": ("pelvis", "head")}


def bed_distances(sim: Simulation, pose: Pose) -> dict[str, float]:
    """Per body (skeleton name): the signed distance (m) of its geometry from the bed's."""
    m, d = sim.model, sim.data
    sim.set_pose(pose)
    mujoco.mj_fwdPosition(m, d)
    bed = [g for g in range(m.ngeom) if (m.geom(g).name or "").startswith("scene_bed")]
    names = {int(sim.layout.body_ids[i]): n for i, n in enumerate(SKELETON.names)}
    out: dict[str, float] = {}
    fromto = np.zeros(6)
    for g in sim.body_geoms:
        name = names[int(m.geom_bodyid[g])]
        dist = min(mujoco.mj_geomDistance(m, d, g, b, 0.5, fromto) for b in bed)
        out[name] = min(out.get(name, np.inf), dist)
    return out


def test_the_planned_lie_rests_on_the_bed_and_stays_there_in_the_simulation():
    case = hsi_cases("lie", 1)[0]
    scene = Scene.from_dict(case.scene)
    sim = Simulation(scene)
    _, _, steps, poses = BuiltinPlanner()._plan(case.instruction, 0, 1.0, case.task)
    clip = interpolate_keyframes([Pose.standing(), *poses], [s.interval_s for s in steps])
    clean, _ = clean_contacts(clip, scene.surface_under)
    frames = clip.meta["keyframe_frames"]
    for text, parts in RESTING.items():
        k = next(i for i, s in enumerate(steps) if text in s.general) + 1
        for pose in (poses[k - 1], clean.pose(frames[k])):  # planned, then cleaned up
            dist = bed_distances(sim, pose)
            assert min(dist.values()) >= -IN_M, (text, dist)
            for part in parts:
                assert dist[part] <= OVER_M, (text, part, dist[part])
    m = contact_metrics(clean, "head", case.meta["target"])
    # the head's centre over the pillow point, its back on the pillow (the head's joint put
    # over the point left its skin 3.7 cm from it)
    assert m["success"] and m["contact_error_m"] < 0.025, m

    # Before lying back the body has scooted, seated, to near the bed's middle line (the head
    # target's line along the bed), in scoots of at most SCOOT_M, seated between them.
    mattress = next(g for g in range(sim.model.ngeom)
                    if (sim.model.geom(g).name or "").endswith("_mattress"))
    across = sim.data.geom_xmat[mattress].reshape(3, 3)[:, 1]  # the box's width axis
    target = np.array(case.meta["target"])
    pelvis = SKELETON.index["pelvis"]
    seated = [k for k, s in enumerate(steps)
              if "stretches the legs" in s.general or "sits down again" in s.general]
    off = [float((clean.joint_positions()[frames[k + 1], pelvis] - target) @ across)
           for k in seated]
    assert len(off) >= 3 and abs(off[0]) > 0.3, off  # this bed needs scoots
    assert abs(off[-1]) <= SCOOT_KEEP + 0.01, off
    assert np.all(np.abs(np.diff(np.abs(off))) <= SCOOT_M + 1e-3), off

    last = clean.num_frames - 1
    hold = held_last_frame(clean, HOLD_S)
    lying = PDTracker(stop_on_failure=False).track(hold, scene)
    assert lying.success, lying.reason
    settled = lying.clip.root_pos[int(0.25 * clean.fps):, 2]
    assert np.abs(settled - clean.root_pos[last, 2]).max() < 0.02
    m = contact_metrics(lying.clip, "head", case.meta["target"])
    assert m["contact_error_m"] < 0.05, m  # the goal for the tracked lie: 0.06
