"""The tasks' metrics on constructed clips with known answers."""

from __future__ import annotations

import numpy as np
import pytest

from freemotion.body.kinematics import KinematicModel, point_geom_distance
from freemotion.body.pose import Pose
from freemotion.body.skeleton import SKELETON
from freemotion.motion.clip import Clip
from freemotion.physics.scene import Scene
from freemotion.tasks.metrics import contact_metrics, stepping_metrics, stone_rectangles
from freemotion.tasks.stepping import summarize_setting
from freemotion.tasks.tables import hsi_summary

KM = KinematicModel()
LA, LT = SKELETON.index["left_ankle"], SKELETON.index["left_toes"]


def _clip(poses: list[Pose]) -> Clip:
    return Clip.from_poses(poses, fps=20.0)


def _foot_at(xy: np.ndarray, top: float) -> Pose:
    """Standing, moved so the left foot's centre is over ``xy`` and the soles on ``top``."""
    p = Pose.standing()
    j = KM.joint_positions(p)
    centre = (j[LA] + j[LT]) / 2
    p.root_pos[:2] += np.asarray(xy) - centre[:2]
    p.root_pos[2] += top
    return p


def test_pelvis_exactly_on_the_seat_succeeds_with_zero_error():
    p = Pose.standing()
    seat = KM.joint_positions(p)[0]
    m = contact_metrics(_clip([Pose.standing(), p]), "pelvis", seat)
    assert m["success"] and abs(m["joint_distance_m"]) < 1e-9
    assert m["contact_error_m"] == 0.0  # the joint's centre lies inside its body


def test_contact_is_measured_at_the_end_and_beyond_20_cm_fails():
    p = Pose.standing()
    target = KM.joint_positions(p)[0] + np.array([0.0, 0.25, 0.0])
    m = contact_metrics(_clip([p, p]), "pelvis", target)
    assert not m["success"] and np.isclose(m["joint_distance_m"], 0.25)
    near = KM.joint_positions(p)[0] + np.array([0.19, 0.0, 0.0])
    assert contact_metrics(_clip([p]), "pelvis", near)["success"]


def test_contact_error_is_the_distance_to_the_body_surface():
    """A point 5 cm below the lowest point of the standing pelvis' capsule reads 0.05 m of
    contact error, and the joint's centre distance is that plus the capsule's depth."""
    p = Pose.standing()
    KM.set_pose(p)
    g = next(i for i in range(KM.model.ngeom)
             if KM.model.geom_bodyid[i] == KM.layout.body_ids[0])
    centre, mat = KM.data.geom_xpos[g].copy(), KM.data.geom_xmat[g].reshape(3, 3)
    radius, half = KM.model.geom_size[g][:2]
    axis = mat[:, 2] * np.sign(mat[2, 2])  # the capsule's axis, pointing up
    lowest = centre - half * axis - np.array([0.0, 0.0, radius])  # where the skin is lowest
    target = lowest - np.array([0.0, 0.0, 0.05])
    m = contact_metrics(_clip([Pose.standing(), p]), "pelvis", target)
    assert np.isclose(m["contact_error_m"], 0.05, atol=1e-6)
    pelvis = KM.joint_positions(p)[0]
    assert np.isclose(m["joint_distance_m"], float(np.linalg.norm(pelvis - target)))
    assert m["joint_distance_m"] > 0.18  # the centre is deep inside: 5 cm from the skin


@pytest.mark.parametrize(("kind", "size", "point", "expected"), [
    ("SPHERE", (0.1, 0, 0), (0.3, 0, 0), 0.2),
    ("CAPSULE", (0.1, 0.5, 0), (0.0, 0.0, 0.8), 0.2),  # beyond the cap along z
    ("CAPSULE", (0.1, 0.5, 0), (0.0, 0.4, 0.3), 0.3),  # beside the cylinder part
    ("BOX", (0.1, 0.2, 0.3), (0.4, 0.6, 0.0), 0.5),  # 3-4-5 off one edge
    ("BOX", (0.1, 0.2, 0.3), (0.05, 0.0, 0.0), -0.05),  # inside: to the nearest face
    ("CYLINDER", (0.2, 0.5, 0), (0.0, 0.5, 0.0), 0.3),
    ("CYLINDER", (0.2, 0.5, 0), (0.5, 0.0, 0.9), 0.5),  # off the rim: 3-4-5
])
def test_point_geom_distance_known_answers(kind, size, point, expected):
    """The geom turned 90° about +Z and moved: the answer is the same in its own frame."""
    import mujoco

    turn = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    pos = np.array([1.0, -2.0, 0.5])
    world = pos + turn @ np.asarray(point, dtype=float)
    d = point_geom_distance(world, int(getattr(mujoco.mjtGeom, f"mjGEOM_{kind}")),
                            np.asarray(size, dtype=float), pos, turn)
    assert np.isclose(d, expected, atol=1e-9)


def _stones() -> Scene:
    return Scene("stepping_stones", {"steps": [[0.8, 0.0, 0.0], [0.8, 20.0, 0.0]]})


def test_every_stone_stepped_on_is_a_success():
    scene = _stones()
    rects = stone_rectangles(scene)
    poses = [_foot_at(xy, top) for xy, _, _, top in rects]
    m = stepping_metrics(_clip(poses), scene)
    assert m["reached"] == [True, True] and not m["fell"] and m["success"]


def test_a_foot_25_cm_off_a_stone_does_not_reach_it():
    scene = _stones()
    rects = stone_rectangles(scene)
    (xy1, _, _, top1), (xy2, yaw2, half2, top2) = rects[1], rects[2]
    off = xy2 + (half2[0] + 0.25) * np.array([np.cos(yaw2), np.sin(yaw2)])
    poses = [_foot_at(rects[0][0], 0.0), _foot_at(xy1, top1), _foot_at(off, top2)]
    m = stepping_metrics(_clip(poses), scene)
    assert m["reached"] == [True, False] and not m["success"]
    high = [_foot_at(rects[0][0], 0.0), _foot_at(xy1, top1 + 0.3), _foot_at(xy2, top2)]
    assert stepping_metrics(_clip(high), scene)["reached"] == [False, True]  # foot in the air


def test_falling_into_the_pit_fails():
    scene = _stones()
    rects = stone_rectangles(scene)
    poses = [_foot_at(xy, top) for xy, _, _, top in rects] + [_foot_at(rects[2][0], -2.0)]
    m = stepping_metrics(_clip(poses), scene)
    assert m["reached"] == [True, True] and m["fell"] and not m["success"]


def _row(d: float, ok: bool, status: str = "done", kin: bool = True) -> dict:
    return {"status": status, "meta": {"d": d},
            "evaluation": {"success": ok, "kinematic": {"success": kin}}}


def test_stepping_summary_is_the_largest_d_in_all_and_in_any_run():
    rows = [_row(0.4, True), _row(0.4, True), _row(0.6, True), _row(0.6, False),
            _row(0.8, False, kin=True), _row(0.8, True, "failed")]
    s = summarize_setting(rows)
    assert s["max_d_all"] == 0.4 and s["max_d_any"] == 0.6
    assert s["kinematic"] == {"max_d_all": 0.6, "max_d_any": 0.8}
    assert s["per_d"]["0.60"] == {"runs": 2, "successes": 1, "kinematic_successes": 2}
    assert summarize_setting([_row(0.4, False, kin=False)]) == {
        "max_d_all": None, "max_d_any": None,
        "kinematic": {"max_d_all": None, "max_d_any": None},
        "per_d": {"0.40": {"runs": 1, "successes": 0, "kinematic_successes": 0}}}


def test_hsi_summary_counts_failed_runs_as_failures():
    def row(group, err, ok=None, status="done"):
        r = {"group": group, "status": status}
        if status == "done":
            e = {"clip": "kinematic", "contact_error_m": err, "success": err <= 0.2}
            r["evaluation"] = {**e, "kinematic": dict(e)}
        return r

    s = hsi_summary([row("sit", 0.1), row("sit", 0.3), row("sit", 0, status="failed"),
                     row("reach", 0.0)])
    assert np.isclose(s["sit"]["success_rate"], 1 / 3)
    assert np.isclose(s["sit"]["contact_error_m"], 0.2)
    assert s["reach"]["success_rate"] == 1.0
    assert np.isclose(s["overall"]["success_rate"], 2 / 4)
    assert "lie" not in s
