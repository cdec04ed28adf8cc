"""The tasks' metrics on constructed clips with known answers."""

from __future__ import annotations

import numpy as np

from freemotion.body.kinematics import KinematicModel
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
    assert m["success"] and abs(m["contact_error_m"]) < 1e-9


def test_contact_is_measured_at_the_end_and_beyond_20_cm_fails():
    p = Pose.standing()
    target = KM.joint_positions(p)[0] + np.array([0.0, 0.25, 0.0])
    m = contact_metrics(_clip([p, p]), "pelvis", target)
    assert not m["success"] and np.isclose(m["contact_error_m"], 0.25)
    near = KM.joint_positions(p)[0] + np.array([0.19, 0.0, 0.0])
    assert contact_metrics(_clip([p]), "pelvis", near)["success"]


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


def _row(d: float, ok: bool, status: str = "done") -> dict:
    return {"status": status, "meta": {"d": d}, "evaluation": {"success": ok}}


def test_stepping_summary_is_the_largest_d_in_all_and_in_any_run():
    rows = [_row(0.4, True), _row(0.4, True), _row(0.6, True), _row(0.6, False),
            _row(0.8, False), _row(0.8, True, "failed")]
    s = summarize_setting(rows)
    assert s["d_all"] == 0.4 and s["d_any"] == 0.6
    assert s["per_d"]["0.60"] == {"runs": 2, "successes": 1}
    assert summarize_setting([_row(0.4, False)]) == {"d_all": None, "d_any": None,
                                                     "per_d": {"0.40": {"runs": 1,
                                                                        "successes": 0}}}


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
