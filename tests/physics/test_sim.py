"""The simulated character: standing, state from clips, state extraction, divergence."""

import mujoco
import numpy as np
import pytest

from freemotion.body.kinematics import KinematicModel
from freemotion.body.pose import Pose
from freemotion.physics.character import rest_overlap_pairs, substeps
from freemotion.physics.sim import BodyState, Simulation, SimulationDiverged
from freemotion.tracking.synthetic import stepping_in_place


def test_stands_five_seconds_under_pd():
    sim = Simulation()
    sim.reset(Pose.standing())
    z0 = sim.data.qpos[2]
    heights = []
    for _ in range(100):  # 5 s at 20 Hz
        sim.step()
        heights.append(sim.data.qpos[2])
    assert max(abs(h - z0) for h in heights) < 0.03
    assert np.linalg.norm(sim.data.qpos[:2]) < 0.05


def test_no_self_penetration_at_rest_and_overlaps_excluded():
    pairs = rest_overlap_pairs()
    assert ("left_shoulder", "upper_chest") in pairs
    sim = Simulation()
    sim.reset(Pose.standing())
    m, d = sim.model, sim.data
    self_contacts = [c for c in d.contact[:d.ncon]
                     if m.geom_bodyid[c.geom1] > 0 and m.geom_bodyid[c.geom2] > 0]
    assert self_contacts == []


def test_set_from_clip_reproduces_pose_and_velocity():
    clip = stepping_in_place()
    sim = Simulation()
    km = KinematicModel()
    for frame in (0, 17, clip.num_frames - 1):
        sim.set_from_clip(clip, frame)
        np.testing.assert_allclose(sim.joint_positions(), km.joint_positions(clip.pose(frame)),
                                   atol=1e-6)
    # qvel by finite differences: integrating it over one frame reaches the next pose.
    sim.set_from_clip(clip, 17)
    q = sim.data.qpos.copy()
    mujoco.mj_integratePos(sim.model, q, sim.data.qvel, 1.0 / clip.fps)
    np.testing.assert_allclose(q, sim.qpos_of(clip.pose(18)), atol=1e-9)


def test_body_state_frames():
    sim = Simulation()
    pose = Pose.standing()
    pose.root_quat = np.array([np.cos(0.4), 0.0, 0.0, np.sin(0.4)])  # yaw 0.8 rad
    pose.root_pos = np.array([1.0, 2.0, pose.root_pos[2]])
    qvel = np.zeros(sim.model.nv)
    qvel[0] = 0.5  # world +x
    sim.set_pose(pose, qvel)
    st = sim.state()
    assert isinstance(st, BodyState) and st.pos.shape == (24, 3) and st.quat.shape == (24, 4)
    np.testing.assert_allclose(st.lin_vel[0], [0.5, 0, 0], atol=1e-9)
    local = st.in_root_frame(heading_only=True)
    np.testing.assert_allclose(local.pos[0], 0.0, atol=1e-12)
    np.testing.assert_allclose(local.quat[0], [1, 0, 0, 0], atol=1e-9)  # pure yaw root
    np.testing.assert_allclose(local.lin_vel[0], [0.5 * np.cos(0.8), -0.5 * np.sin(0.8), 0],
                               atol=1e-9)
    # Heading-frame positions do not depend on where and which way the character stands.
    ref = Simulation()
    ref.set_pose(Pose.standing())
    np.testing.assert_allclose(local.pos, ref.state().in_root_frame().pos, atol=1e-9)


def test_nan_injection_is_detected():
    sim = Simulation()
    sim.reset()
    sim.data.qvel[10] = np.nan
    with pytest.raises(SimulationDiverged, match="non-finite") as e:
        sim.step()
    assert e.value.frame == 0
    sim.reset()
    with pytest.raises(SimulationDiverged, match="targets"):
        sim.step(np.full((23, 3), np.nan))
    sim.reset()
    sim.data.qvel[0] = 1e4
    with pytest.raises(SimulationDiverged) as e:
        sim.step()
    assert e.value.frame == 0 and e.value.time > 0


def test_control_period_must_divide():
    assert substeps(1 / 120, 20) == 6
    with pytest.raises(ValueError, match="multiple"):
        substeps(1 / 100, 30)


def test_standing_feet_do_not_spin_under_a_twisting_torque():
    """A 50 N m yaw torque on the pelvis for 1.5 s: the feet's torsional friction holds them
    (a point contact has none: without it the feet turned about 150° and slid 0.2 m)."""
    from scipy.spatial.transform import Rotation

    sim = Simulation()
    sim.reset(Pose.standing())
    m, d = sim.model, sim.data
    for _ in range(10):  # settle for 0.5 s
        sim.step()
    feet = [m.body(n).id for n in ("left_ankle", "right_ankle")]
    yaw0 = Rotation.from_matrix(d.xmat[feet].reshape(-1, 3, 3)).as_euler("zyx")[:, 0]
    pos0 = d.xpos[feet].copy()
    d.xfrc_applied[m.body("pelvis").id, 5] = 50.0
    for _ in range(30):
        sim.step()
    yaw = Rotation.from_matrix(d.xmat[feet].reshape(-1, 3, 3)).as_euler("zyx")[:, 0]
    assert np.degrees(np.abs(yaw - yaw0)).max() < 6.0
    assert np.linalg.norm(d.xpos[feet] - pos0, axis=1).max() < 0.01
    assert d.qpos[2] > 0.85  # still standing
