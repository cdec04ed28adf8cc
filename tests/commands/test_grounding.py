"""Grounded feedback: what the real MuJoCo model says about the ground, the scene and balance
after a command."""

import re

import numpy as np
import pytest

from freemotion.body import SKELETON
from freemotion.body.mjcf import ModelParts
from freemotion.body.pose import Pose
from freemotion.commands import (
    EndEffectorMovement,
    PelvisWithoutSupport,
    PelvisWithSupport,
    Poser,
)
from freemotion.commands.grounding import GROUND, Grounder, support_margin

FEET = ("left_ankle", "left_toes", "right_ankle", "right_toes")


@pytest.fixture(scope="module")
def grounder() -> Grounder:
    return Grounder()


def test_standing_touches_with_both_feet_and_is_balanced(grounder):
    report = grounder.report(Pose.standing())
    assert report.penetrations == []
    assert set(report.touching) == set(FEET)
    assert report.balance is not None and report.balance.inside
    assert 0.02 < report.balance.margin_m < 0.2
    assert "centre of mass is over the support area" in report.to_text()


def test_a_pelvis_drop_without_support_says_what_went_under_the_ground():
    poser = Poser()
    report = poser.execute(PelvisWithoutSupport((0, 0, 0), (0, -0.1, 0)))
    assert report.ground is not None
    sunk = {p.point: p.depth_m for p in report.ground.penetrations}
    # the feet, and the lower ends of the shins, which reach down to the ankles
    assert set(FEET) <= set(sunk) <= {*FEET, "left_knee", "right_knee"}
    assert all(p.into == GROUND for p in report.ground.penetrations)
    # the soles were at the ground, the body went 0.1 m down
    assert sunk["left_ankle"] == pytest.approx(0.1, abs=0.005)
    text = report.to_text()
    assert "These body parts are under the ground: " in text
    assert "left_ankle (0.10" in text
    # the feedback of recorded runs is unchanged
    assert "under the ground" not in report.to_text(grounded=False)
    assert report.to_text(grounded=False).startswith("Pelvis rotation/movement without support")


def test_a_jump_says_the_feet_left_the_ground():
    poser = Poser()
    report = poser.execute(PelvisWithoutSupport((0, 0, 0), (0, 0.2, 0)))
    left = {o.point: o.height_m for o in report.ground.off_ground}
    assert set(left) == set(FEET)
    assert all(h == pytest.approx(0.2, abs=0.01) for h in left.values())
    assert report.ground.touching == []
    assert "These points left the ground" in report.to_text()
    assert "No body part touches the ground." in report.to_text()


def test_a_support_point_in_the_air_is_reported():
    poser = Poser()
    poser.execute(EndEffectorMovement("left_toes", (0, 0.15, 0.1)))
    report = poser.execute(PelvisWithSupport((0, 0, 0), (0, -0.05, 0),
                                             ("left_toes", "right_toes")))
    off = [o for o in report.ground.off_ground if o.was_support]
    assert [o.point for o in off] == ["left_toes"]
    assert "support points are off the ground, so they support nothing: left_toes" in \
        report.to_text()


def test_standing_on_one_leg_says_where_the_centre_of_mass_is_and_how_to_fix_it():
    poser = Poser()
    # the foot lifted (toes 10 cm forward and up can also be a heel-down dorsiflexion)
    report = poser.execute(EndEffectorMovement("left_toes", (0, 0.2, 0.2)))
    balance = report.ground.balance
    assert balance is not None and not balance.inside
    assert set(balance.support) == {"right_ankle", "right_toes"}
    assert "would fall" in report.to_text()
    # moving the pelvis (feet kept) by the suggested shift brings it over the support
    fixed = poser.execute(PelvisWithSupport((0, 0, 0), balance.shift, ("right_ankle",
                                                                       "right_toes")))
    assert fixed.ground.balance is not None
    assert fixed.ground.balance.margin_m > balance.margin_m
    assert fixed.ground.balance.margin_m > -0.01


def test_a_hand_inside_a_scene_object_is_named():
    poser = Poser()
    fingers = poser.km.joint_positions(poser.pose)[SKELETON.index["left_fingers"]]
    box = ModelParts(worldbody_xml=f'<geom name="table" type="box" size="0.1 0.1 0.1" '
                                   f'pos="{fingers[0]} {fingers[1]} {fingers[2]}"/>')
    report = Grounder(box).report(Pose.standing())
    inside = {(p.point, p.into) for p in report.penetrations}
    assert ("left_fingers", "table") in inside
    assert re.search(r"These body parts are inside table: [^:]*left_fingers \(0\.1\d\d m deep\)",
                     report.to_text())


def test_a_grounded_poser_and_a_plain_one_pose_alike():
    a, b = Poser(), Poser(grounding=False)
    for poser in (a, b):
        report = poser.execute(PelvisWithSupport((0, 10, 0), (0, -0.1, 0.05), FEET))
    np.testing.assert_array_equal(a.pose.angles, b.pose.angles)
    assert report.ground is None


def test_support_margin():
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5]])
    margin, shift = support_margin(square, np.array([0.5, 0.25]))
    assert margin == pytest.approx(0.25)
    np.testing.assert_array_equal(shift, [0, 0])
    margin, shift = support_margin(square, np.array([1.5, 0.5]))
    assert margin == pytest.approx(-0.5)
    np.testing.assert_allclose(shift, [-0.5, 0])
    # two points (a line) have no inside
    margin, shift = support_margin(np.array([[0, 0], [1, 0]]), np.array([0.5, 0.0]))
    assert margin == pytest.approx(0.0) and not margin > 0
