import numpy as np
import torch

from freemotion.physics.sim import Simulation
from freemotion.tracking.learned.features import (
    HM_DIM,
    OBS_DIM,
    delta_local,
    flat_obs,
    integrate,
    observe,
    pack_state,
    quat_exp,
    quat_mul,
    quat_to_mat,
    state_height_maps,
)


def _state(sim: Simulation) -> torch.Tensor:
    return torch.as_tensor(pack_state(sim.state()))


def _yawed(s: torch.Tensor, yaw: float, shift=(1.0, -2.0, 0.0)) -> torch.Tensor:
    c, si = np.cos(yaw), np.sin(yaw)
    rz = torch.tensor([[c, -si, 0], [si, c, 0], [0, 0, 1]], dtype=torch.float32)
    q = torch.tensor([np.cos(yaw / 2), 0, 0, np.sin(yaw / 2)], dtype=torch.float32)
    out = s.clone()
    out[:, 0:3] = s[:, 0:3] @ rz.T + torch.tensor(shift)
    out[:, 3:7] = quat_mul(q.expand(24, 4), s[:, 3:7])
    out[:, 7:10] = s[:, 7:10] @ rz.T
    out[:, 10:13] = s[:, 10:13] @ rz.T
    return out


def test_observation_shape_and_heading_invariance():
    sim = Simulation()
    sim.reset()
    for _ in range(3):
        sim.step()
    s = _state(sim)
    hm = torch.full((HM_DIM,), -0.9)
    o = flat_obs(observe(s, hm))
    assert o.shape == (OBS_DIM,)
    o2 = flat_obs(observe(_yawed(s, 1.1), hm))
    assert torch.allclose(o, o2, atol=1e-4)


def test_quaternion_helpers_agree_with_rotation_matrices():
    v = torch.tensor([[0.3, -0.2, 0.5], [1e-7, 0.0, 0.0]])
    q = quat_exp(v)
    assert torch.allclose(q.norm(dim=-1), torch.ones(2), atol=1e-6)
    r = quat_to_mat(quat_mul(q[:1], q[:1]))
    r2 = quat_to_mat(q[:1]) @ quat_to_mat(q[:1])
    assert torch.allclose(r, r2, atol=1e-5)


def test_integrating_the_true_delta_gives_the_next_velocities():
    sim = Simulation()
    sim.reset()
    s0 = _state(sim)
    sim.step()
    s1 = _state(sim)
    pred = integrate(s0[None], delta_local(s0[None], s1[None]), 1 / 20)[0]
    assert torch.allclose(pred[:, 7:13], s1[:, 7:13], atol=1e-4)
    # Positions follow by semi-implicit Euler: within a few cm of the simulated ones.
    assert float((pred[:, :3] - s1[:, :3]).norm(dim=-1).max()) < 0.05


def test_height_map_of_flat_ground_is_minus_pelvis_height():
    from freemotion.physics.scene import Scene

    sim = Simulation()
    sim.reset()
    s = pack_state(sim.state())[None]
    hm = state_height_maps(Scene.flat(), s)
    assert hm.shape == (1, HM_DIM)
    assert np.allclose(hm, -s[0, 0, 2], atol=1e-5)


def test_action_bases_of_the_three_modes(tasks):
    from freemotion.tracking.learned.data import Task

    t = tasks[0]
    assert np.all(t.action_base("absolute") == 0.0)
    assert np.array_equal(t.action_base("residual"), t.ref_angles)
    ff = t.action_base("feedforward") - t.ref_angles
    assert ff.shape == t.ref_angles.shape and np.isfinite(ff).all()
    # Standing still needs torque against gravity: the stance legs' offsets are not zero.
    assert np.abs(ff).max() > 1e-3 and np.abs(ff).max() <= 0.5 + 1e-6
    again = Task.from_spec(t.spec())
    assert np.array_equal(again.action_base("feedforward"), t.action_base("feedforward"))
