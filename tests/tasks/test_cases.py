"""The cases of the four tasks, the task texts, and the builtin planner's use of them."""

from __future__ import annotations

import numpy as np
import pytest

from freemotion.agents.builtin import BuiltinPlanner, CatalogueError, recognise
from freemotion.agents.builtin.taskplan import parse_hint
from freemotion.body.frames import agent_to_mj, mj_to_agent
from freemotion.body.kinematics import KinematicModel
from freemotion.body.pose import Pose
from freemotion.body.skeleton import SKELETON
from freemotion.motion.clip import Clip
from freemotion.motion.contacts import airborne_keyframes, clean_contacts
from freemotion.motion.interpolate import interpolate_keyframes
from freemotion.physics.scene import Scene
from freemotion.tasks.cases import TaskError, select
from freemotion.tasks.hsi import (
    BUILTIN_TRIALS,
    HSI_TASKS,
    PAPER_TRIALS,
    POOL_SIZE,
    hsi_cases,
    object_pool,
)
from freemotion.tasks.metrics import SUCCESS_DISTANCE_M, contact_metrics, stepping_metrics
from freemotion.tasks.stepping import SETTINGS, distances, stepping_case
from freemotion.tasks.suite import task_cases
from freemotion.tasks.synthesis import style_cases, synthesis_cases

PLANNER = BuiltinPlanner()


def test_synthesis_and_style_have_the_papers_cases():
    syn = synthesis_cases()
    assert [c.label for c in syn if c.group == "humanact12"][:3] == ["Warm up", "Walk", "Run"]
    assert sum(c.group == "humanact12" for c in syn) == 12
    sports = [c for c in syn if c.group == "olympic"]
    assert len(sports) == 22 and all(c.instruction.startswith("A person") for c in sports)
    sty = style_cases()
    assert len(sty) == 24 and {c.group for c in sty} == {"Jump", "Walk", "Stand"}
    for c in sty:  # the builtin recognises every style prompt with the intended style
        motion, style = recognise(c.instruction)
        assert style.name == c.label and motion.name == c.group.lower()


def test_sports_outside_the_catalogue_are_refused_and_synonyms_are_explicit():
    by = {c.label: c for c in synthesis_cases()}
    for sport in ("Skateboarding", "Ballet", "Fencing", "Lay up", "Tennis"):
        with pytest.raises(CatalogueError):
            recognise(by[sport].instruction)
    assert recognise(by["Javelin throw"].instruction)[0].name == "throw"
    assert recognise(by["Long jump"].instruction)[0].name == "jump"
    assert recognise(by["Football"].instruction)[0].name == "kick"


def test_select_by_name_label_or_group():
    cases = synthesis_cases()
    assert [c.name for c in select(cases, "walk,Boxing")] == ["walk", "boxing", "olympic_boxing"]
    assert len(select(cases, "olympic")) == 22
    with pytest.raises(TaskError, match="no case named"):
        select(cases, "moonwalk")


@pytest.mark.parametrize("task", list(HSI_TASKS))
def test_hsi_pools_hold_distinct_objects_and_trials_vary(task):
    pool = object_pool(task)
    assert len(pool) == POOL_SIZE >= 20
    keys = {(g[-1].kind, tuple(sorted(g[-1].dims.items()))) for g in pool}
    assert len(keys) == POOL_SIZE
    assert {g[-1].kind for g in pool} <= set(HSI_TASKS[task].kinds)
    cases = hsi_cases(task, 40)
    assert len(cases) == PAPER_TRIALS
    starts = {c.meta["start_distance_m"] for c in cases}
    assert len(starts) >= 38 and min(starts) > 0.5
    c = cases[3]
    scene = Scene.from_dict(c.scene)
    target = scene.targets[c.meta["target_name"]]
    assert np.allclose(target, c.meta["target"])
    hint = parse_hint(c.task)  # the designer is told the pair in the agent frame
    assert hint.joint == HSI_TASKS[task].joint
    assert np.allclose(hint.point, mj_to_agent(target), atol=1e-3)
    assert hint.approach is not None


def _plan_clip(case) -> tuple[Clip, list[Pose]]:
    _, _, _, poses = PLANNER._plan(case.instruction, 0, 1.0, case.task)
    return Clip.from_poses([Pose.standing()] + poses, fps=20.0), poses


@pytest.mark.parametrize("task", list(HSI_TASKS))
def test_builtin_plans_the_contact_from_the_task_text(task):
    """The planned end pose touches the target with the joint's body (within 5 cm of its
    skin) and has the joint's centre within the paper's 20 cm."""
    for case in hsi_cases(task, 3):
        clip, poses = _plan_clip(case)
        m = contact_metrics(clip, HSI_TASKS[task].joint, case.meta["target"])
        assert m["contact_error_m"] <= 0.05 and m["joint_distance_m"] < SUCCESS_DISTANCE_M, m
        assert len(poses) <= case.max_keyframes


def test_stepping_cases_follow_the_settings_and_the_builtin_steps_on_every_stone():
    assert [s.key for s in SETTINGS][:2] == ["flat_phi0", "flat_phi20"]
    assert distances("0.4:1.0:0.2") == [0.4, 0.6, 0.8, 1.0]
    assert distances("0.5,0.45") == [0.45, 0.5]
    single = next(s for s in SETTINGS if s.key == "single_theta50")
    steps = single.steps(0.6)
    assert [th for _, th, _ in steps] == [0, 0, 50, 0, 0]
    # At 0.4 m a step down of -50° (or the first of the -30° spiral, off the platform) lands
    # on a stone whose near part lies under the higher one: the foot must land beyond it.
    for key, d in (("flat_phi20", 0.6), ("continuous_theta-50", 0.6), ("spiral_theta30", 0.6),
                   ("single_theta-50", 0.4), ("spiral_theta-30", 0.4)):
        s = next(x for x in SETTINGS if x.key == key)
        case = stepping_case(s, d, 0)
        scene = Scene.from_dict(case.scene)
        hint = parse_hint(case.task)
        tops = [scene.targets[f"stone{i}"] for i in range(1, len(hint.stones) + 1)]
        assert np.allclose(agent_to_mj(np.array(hint.stones)), tops, atol=1e-3)
        assert hint.platform == (1.2, 1.0)
        clip, _ = _plan_clip(case)
        m = stepping_metrics(clip, scene)
        assert m["success"], (key, m)
        # the clip the pipeline makes of it: no foot inside a stone's block
        _, _, steps, poses = PLANNER._plan(case.instruction, 0, 1.0, case.task)
        keyframes = [Pose.standing(), *poses]
        filled = clean_contacts(interpolate_keyframes(
            keyframes, [st.interval_s for st in steps],
            airborne=airborne_keyframes(keyframes, scene.surface_under)), scene.surface_under)[0]
        assert stepping_metrics(filled, scene)["success"], key
        # the first step onto a stone is no longer than the others: the feet first step up to
        # the platform's edge (from its centre stone 1 is d + 0.35 m away)
        ix = SKELETON.index
        for pose in poses:
            j = KinematicModel().joint_positions(pose)
            if max(j[ix["left_ankle"], 2], j[ix["right_ankle"], 2]) - min(
                    j[ix["left_ankle"], 2], j[ix["right_ankle"], 2]) < 0.02:
                apart = np.linalg.norm(j[ix["left_ankle"], :2] - j[ix["right_ankle"], :2])
                assert apart < d + 0.15, (key, apart)
        if not key.startswith(("single_theta-", "continuous_theta-", "spiral_theta-")):
            continue
        # steps down: no foot inside a stone's block (a foot rising onto a higher stone still
        # cuts its riser's edge in the kinematic clip, bench/results/2026-12-24-foot-torsion.md)
        feet = [ix[n] for n in ("left_ankle", "right_ankle", "left_toes", "right_toes")]
        joints = filled.joint_positions()[:, feet].reshape(-1, 3)
        for p in scene.geometry.primitives:
            if p.kind == "box" and p.name.startswith("stone"):
                inside = (np.isfinite(p.height(joints[:, :2]))
                          & (np.abs(joints[:, 2] - p.pos[2]) < p.size[2]))
                assert not inside.any(), (key, p.name)


def test_default_sizes_depend_on_the_model():
    assert len(task_cases("hsi", builtin=True)) == 3 * BUILTIN_TRIALS == 30
    assert len(task_cases("hsi", builtin=False)) == 3 * 40
    builtin = task_cases("stepping-stones", builtin=True)
    assert {c.meta["run"] for c in builtin} == {0, 1}
    paper = task_cases("stepping-stones", builtin=False)
    assert {c.meta["run"] for c in paper} == set(range(5))
    assert min(c.meta["d"] for c in paper) == 0.4 and max(c.meta["d"] for c in paper) == 1.5


def _inside_ground_parts(points: np.ndarray, scene: Scene) -> np.ndarray:
    """(n,) whether each world point lies in the footprint of a scene part that stands on the
    ground (bed frames, chair and table legs; a table top is above the feet)."""
    inside = np.zeros(len(points), dtype=bool)
    for p in scene.geometry.primitives:
        if p.kind != "box" or p.pos[2] - p.size[2] > 0.1:
            continue
        d = points[:, :2] - np.array(p.pos[:2])
        c, s = np.cos(p.yaw), np.sin(p.yaw)
        u, v = d[:, 0] * c + d[:, 1] * s, -d[:, 0] * s + d[:, 1] * c
        inside |= (np.abs(u) <= p.size[0]) & (np.abs(v) <= p.size[1])
    return inside


@pytest.mark.parametrize("task", list(HSI_TASKS))
def test_builtin_walks_around_the_object_not_through_it(task):
    """No foot on the floor steps into the footprint of what stands on the floor (the straight
    way from the start crossed beds and chairs, and the tracked body tripped on them)."""
    feet = [SKELETON.index[j] for j in ("left_ankle", "left_toes", "right_ankle", "right_toes")]
    for case in hsi_cases(task, 8):
        clip, _ = _plan_clip(case)
        scene = Scene.from_dict(case.scene)
        joints = clip.joint_positions()[:, feet].reshape(-1, 3)
        on_floor = joints[joints[:, 2] < 0.15]
        assert not _inside_ground_parts(on_floor, scene).any(), case.name


@pytest.mark.parametrize("start", [(0.0, 0.0, 0.0), (2.5, 0.0, 3.0), (-1.0, 0.0, 6.0)])
def test_the_way_to_an_object_goes_around_it(start):
    """A 2 m × 1 m object at z = 3 to be approached from its far side (+Z): every leg but the
    last two (in to the stand point) keeps the margin; the way ends at the stand point."""
    from freemotion.agents.builtin.taskplan import OBJECT_MARGIN, Footprint, route

    box = Footprint(np.array([0.0, 0.0, 3.0]), np.array([0.0, 0.0, 1.0]), (0.5, 1.0))
    stand = np.array([0.0, 0.0, 3.8])
    way = [np.array(start), *route(np.array(start), stand, np.array([0.0, 0.0, 1.0]), box)]
    assert np.allclose(way[-1], stand)
    for a, b in zip(way[:-2], way[1:-1], strict=True):
        assert not box.crosses(a, b, OBJECT_MARGIN * 0.8), (a, b)
    assert not box.crosses(way[-2], way[-1], 0.0)  # the last stretch stays off the object

