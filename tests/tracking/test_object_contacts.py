"""The reference's contacts with scene objects (real MuJoCo geometry) and the sampling
tracker's cost on them: a seated pose on a generated chair touches the seat with the pelvis and
thighs, a standing pose on the floor touches no object, and the cost term counts only the bodies
that touch."""

from __future__ import annotations

import numpy as np

from freemotion.agents.builtin import BuiltinPlanner
from freemotion.body.pose import Pose
from freemotion.body.skeleton import SKELETON
from freemotion.motion.clip import Clip
from freemotion.motion.interpolate import interpolate_keyframes
from freemotion.physics.scene import Scene
from freemotion.tasks.hsi import hsi_cases
from freemotion.tracking.reference import Reference
from freemotion.tracking.sampling import CostWeights, SamplingConfig, _Planner

#: The weight the option was measured at (it is off by default).
OBJECTS = 3.0


def _seated() -> tuple[Clip, Scene]:
    case = next(c for c in hsi_cases("sit", 6) if c.meta["object_kind"] == "chair")
    _, _, steps, poses = BuiltinPlanner()._plan(case.instruction, 0, 1.0, case.task)
    clip = interpolate_keyframes([Pose.standing(), *poses], [s.interval_s for s in steps])
    return clip, Scene.from_dict(case.scene)


def test_the_seated_reference_touches_the_chair_with_the_pelvis_and_thighs_only_when_seated():
    clip, scene = _seated()
    ref = Reference(clip, scene)
    assert ref.object_contact.shape == (len(ref.qpos), len(SKELETON.names))
    seated = ref.object_contact[-1]
    touching = {SKELETON.names[i] for i in np.flatnonzero(seated)}
    assert {"pelvis", "left_hip", "right_hip"} <= touching
    assert not touching & {"head", "left_ankle", "right_ankle"}
    assert not ref.object_contact[0].any()  # standing, far from the chair
    assert not Reference(clip).object_contact.any()  # no chair: no object to touch


def test_the_object_cost_weighs_the_touching_bodies_only():
    clip, scene = _seated()
    ref = Reference(clip, scene)
    step0 = len(ref.qpos) - 1 - 12
    planner = _Planner(ref, SamplingConfig(weights=CostWeights(objects=OBJECTS)))
    plain = _Planner(ref, SamplingConfig(weights=CostWeights(objects=0.0)))
    sens = np.zeros((1, 12, ref.sim.model.nsensordata))  # the rollout's sensors
    m = ref.sim.model
    state = np.zeros((1, 12, 1 + m.nq + m.nv))  # time, qpos, qvel: what the cost reads
    steps = np.minimum(step0 + 1 + np.arange(12), len(ref.qpos) - 1)
    for k, s in enumerate(steps):  # the reference itself, the pelvis moved by 5 cm
        pos = ref.body_pos[s].copy()
        pos[0, 0] += 0.05
        sens[0, k, ref.sim.sensor_pos[:, None] + np.arange(3)] = pos
        state[0, k, 1:1 + m.nq] = ref.qpos[s]
    extra = planner._cost(state, sens, step0)[0] - plain._cost(state, sens, step0)[0]
    touching = ref.object_contact[steps]
    expected = OBJECTS * 0.05 / touching.sum(-1)  # the pelvis is one of the touching bodies
    np.testing.assert_allclose(extra, expected.mean(), rtol=1e-6)
    planner.close()
    plain.close()
