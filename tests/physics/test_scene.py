"""Scenes: files, geometry, stepping stones, objects, height maps."""

import json

import mujoco
import numpy as np
import pytest

from freemotion.body.pose import Pose
from freemotion.physics.heightmap import HeightMap, heading_of_quat, ray_heights
from freemotion.physics.objects import random_objects
from freemotion.physics.scene import Scene, SceneError
from freemotion.physics.sim import Simulation


@pytest.mark.parametrize("suffix", [".json", ".yaml"])
def test_scene_round_trip(tmp_path, suffix):
    sc = Scene("stepping_stones", {"n_stones": 5, "yaw_deg": [-20, 20]}, seed=7)
    back = Scene.load(sc.save(tmp_path / f"s{suffix}"))
    assert back.to_dict() == sc.to_dict()
    np.testing.assert_allclose(back.targets["stone4"], sc.targets["stone4"])


@pytest.mark.parametrize("text,match", [
    ("type: lava\n", "unknown scene type 'lava'"),
    ("type: terrain\nparams: {kind: cliffs}\n", "unknown terrain kind 'cliffs'"),
    ("type: flat\nparams: {heigth: 2}\n", "unknown params \\['heigth'\\]"),
    ("type: flat\nseed: abc\n", "seed must be an integer"),
    ("params: {}\n", "missing 'type'"),
    ("type: [flat\n", "malformed scene file at line"),
    ("type: terrain\nparams: {kind: slope, angle_deg: 80}\n", "angle_deg"),
    ("type: objects\nparams: {objects: [{kind: throne, xy: [1, 1]}]}\n", "unknown object kind"),
])
def test_bad_scene_files_give_clear_errors(tmp_path, text, match):
    p = tmp_path / "bad.yaml"
    p.write_text(text)
    with pytest.raises(SceneError, match=match):
        Scene.load(p)


def test_missing_scene_file():
    with pytest.raises(SceneError, match="cannot read scene file"):
        Scene.load("/nonexistent/scene.json")


def test_stepping_stones_follow_d_pitch_yaw():
    steps = [[0.7, 10.0, 0.0], [0.6, -5.0, 20.0], [0.8, 0.0, -30.0], [0.65, 15.0, 10.0]]
    sc = Scene("stepping_stones", {"steps": steps})
    c = [sc.targets[f"stone{i}"] for i in range(len(steps) + 1)]
    # Check every step after the first (the first is offset by the start platform).
    heading = np.radians(steps[0][2])
    for i in range(1, len(steps)):
        d, th, ph = steps[i]
        heading += np.radians(ph)
        delta = c[i + 1] - c[i]
        assert np.linalg.norm(delta) == pytest.approx(d, abs=1e-9)
        assert np.degrees(np.arcsin(delta[2] / d)) == pytest.approx(th, abs=1e-6)
        assert np.arctan2(delta[1], delta[0]) == pytest.approx(heading, abs=1e-9)
    assert sc.geometry.floor_z is None  # no ground between stones


def test_falling_off_a_stone_is_detected():
    sc = Scene("stepping_stones", {"steps": [[0.7, 0, 0]] * 3})
    sim = Simulation(sc)
    sim.reset(Pose.standing())
    assert not sc.fell_off(sim.state())
    pose = Pose.standing()
    pose.root_pos = np.array([0.0, 1.5, pose.root_pos[2]])  # beside the stones, over the pit
    sim.reset(pose)
    for _ in range(20):
        sim.step()
        if sc.fell_off(sim.state()):
            break
    assert sc.fell_off(sim.state())


def test_objects_generator_makes_twenty_distinct_objects_with_targets():
    specs = random_objects(seed=3, n=20)
    assert len(specs) == 20
    assert len({(s.kind, tuple(sorted(s.dims.items()))) for s in specs}) == 20
    assert {"chair", "stool", "sofa", "bed", "table"} <= {s.kind for s in specs}
    sc = Scene("objects", {"n_objects": 20}, seed=3)
    seats = [k for k in sc.targets if k.endswith("/seat")]
    assert seats and any(k.endswith("/mattress") for k in sc.targets)
    assert any(k.endswith("/object") for k in sc.targets)
    # A seat target lies on the seat's top surface.
    for k in seats:
        p = sc.targets[k]
        assert sc.height(p[None, :2])[0] == pytest.approx(p[2], abs=1e-9)
    # The compiled model holds every object, and each seat, mattress and object target lies on
    # its own geom's top surface as MuJoCo placed it (the objects module's documentation).
    sim = Simulation(sc)
    sim.reset()
    m, d = sim.model, sim.data
    world = {m.geom(i).name for i in range(m.ngeom) if m.geom_bodyid[i] == 0}
    for i, spec in enumerate(specs):
        assert any(g.startswith(f"scene_{spec.kind}{i}_") for g in world), (i, spec.kind)
    half_height = {mujoco.mjtGeom.mjGEOM_BOX: 2, mujoco.mjtGeom.mjGEOM_CYLINDER: 1,
                   mujoco.mjtGeom.mjGEOM_SPHERE: 0}
    checked = 0
    for k, p in sc.targets.items():
        if k.split("/")[1] not in ("seat", "mattress", "object"):
            continue
        obj, what = k.split("/")
        name = f"scene_{obj}_{'body' if what == 'object' else what}"
        g = m.geom(name).id
        assert d.geom_xmat[g].reshape(3, 3)[2, 2] == pytest.approx(1.0), name  # upright
        top = d.geom_xpos[g, 2] + m.geom_size[g, half_height[int(m.geom_type[g])]]
        assert p[2] == pytest.approx(top, abs=1e-6), name
        inside = m.geom_size[g, :2].min() if half_height[int(m.geom_type[g])] == 2 \
            else m.geom_size[g, 0]
        assert np.linalg.norm(p[:2] - d.geom_xpos[g, :2]) < inside, name
        checked += 1
    assert checked >= 10


@pytest.mark.parametrize("scene,ground", [
    (Scene.flat(), "scene_floor"),
    (Scene("terrain", {"kind": "rough"}, seed=1), "scene_terrain"),
    (Scene("stepping_stones", seed=2), "scene_stone0"),
    (Scene("objects", {"n_objects": 6}, seed=4), "scene_floor"),
], ids=["flat", "terrain", "stepping_stones", "objects"])
def test_every_scene_holds_the_standing_humanoid(scene, ground):
    """The humanoid stands one second under PD in each scene: only its feet touch the scene,
    all on its ground (floor, height field, first stone), and the pelvis does not sink."""
    assert "<light" in scene.parts().worldbody_xml
    sim = Simulation(scene)
    sim.reset()
    z0 = sim.data.qpos[2]
    heights = []
    for _ in range(20):
        sim.step()
        heights.append(sim.data.qpos[2])
    assert max(abs(h - z0) for h in heights) < 0.01
    m, d = sim.model, sim.data
    touching = [(c.geom1, c.geom2) if m.geom_bodyid[c.geom1] == 0 else (c.geom2, c.geom1)
                for c in d.contact[:d.ncon]
                if (m.geom_bodyid[c.geom1] == 0) != (m.geom_bodyid[c.geom2] == 0)]
    assert {m.geom(w).name for w, _ in touching} == {ground}
    assert {m.body(m.geom_bodyid[b]).name for _, b in touching} == {
        "left_ankle", "right_ankle", "left_toes", "right_toes"}
    assert not scene.fell_off(sim.state())


def _heightmap_case(scene):
    sim = Simulation(scene)
    sim.reset()
    hm = HeightMap()
    state = sim.state()
    vals = hm.sample_state(scene, state)
    pts = hm.world_points(state.pos[0], heading_of_quat(state.quat[0]))
    return sim, hm, vals, pts, state


def test_heightmap_step_to_1mm():
    h, w = 0.12, 0.5
    sc = Scene("terrain", {"kind": "steps", "height": h, "width": w, "flat_start": 0.3})
    pose = Pose.standing()
    sim = Simulation(sc)
    sim.reset(pose)
    hm = HeightMap()
    vals = hm.sample(sc, np.array([0.3, 0.0, 1.0]), 0.0)  # grid x from -0.2 to 0.8
    pts = hm.world_points(np.array([0.3, 0.0, 1.0]), 0.0)
    xs = pts[:, 0]
    truth = h * np.clip(np.floor((xs - 0.3) / w) + 1, 0, 6) - 1.0
    # Away from the edges (MuJoCo ramps a step over one 0.1 m grid cell).
    away = np.abs(((xs - 0.3) / w) - np.round((xs - 0.3) / w)) * w > 0.1 + 1e-9
    assert away.sum() > 40
    np.testing.assert_allclose(vals[away], truth[away], atol=1e-3)
    # And the analytic lookup agrees with MuJoCo ray casts everywhere.
    np.testing.assert_allclose(ray_heights(sim.model, sim.data, pts) - 1.0, vals, atol=1e-3)


def test_heightmap_slope_to_1mm_heading_aligned():
    angle = 12.0
    sc = Scene("terrain", {"kind": "slope", "angle_deg": angle, "flat_start": 0.0})
    hm = HeightMap(rows=11, cols=7, spacing=0.1)
    pelvis = np.array([2.0, 0.5, 1.4])
    for heading in (0.0, 0.7):
        vals = hm.sample(sc, pelvis, heading)
        g = hm.local_grid()
        xs = pelvis[0] + np.cos(heading) * g[:, 0] - np.sin(heading) * g[:, 1]
        truth = np.tan(np.radians(angle)) * xs - pelvis[2]
        assert vals.shape == (77,)
        np.testing.assert_allclose(vals, truth, atol=1e-3)
    sim = Simulation(sc)
    sim.reset()
    pts = hm.world_points(pelvis, 0.7)
    np.testing.assert_allclose(ray_heights(sim.model, sim.data, pts), sc.height(pts), atol=1e-3)


def test_scene_cli_file_is_loadable(tmp_path):
    from typer.testing import CliRunner

    from freemotion.cli import app

    p = tmp_path / "t.json"
    r = CliRunner().invoke(app, ["scene", "terrain", "--out", str(p), "--seed", "5",
                                 "--params", '{"kind": "rough", "amplitude": 0.03}'])
    assert r.exit_code == 0, r.output
    assert json.loads(p.read_text())["format"] == "freemotion.scene/1"
    loaded = Scene.parse(str(p))
    assert loaded.params["amplitude"] == 0.03 and loaded.seed == 5
    # The same terrain as built in code: the height field is a function of (params, seed).
    same = Scene("terrain", {"kind": "rough", "amplitude": 0.03}, seed=5)
    xy = np.random.default_rng(0).uniform(-2.0, 2.0, (50, 2))
    np.testing.assert_array_equal(loaded.height(xy), same.height(xy))
    assert np.ptp(loaded.height(xy)) > 0.01  # rough, not flat
    assert Scene.parse("flat").type == "flat"
    y = tmp_path / "stones.yaml"
    r = CliRunner().invoke(app, ["scene", "stepping_stones", "--out", str(y)])
    assert r.exit_code == 0, r.output
    assert Scene.load(y).to_dict() == Scene("stepping_stones").to_dict()
    for args, match in ([["lava"], "unknown scene type 'lava'"],
                        [["flat", "--params", "{nope"], "Expecting property name"]):
        r = CliRunner().invoke(app, ["scene", *args, "--out", str(tmp_path / "bad.json")])
        assert r.exit_code == 2 and match in r.output, r.output
        assert not (tmp_path / "bad.json").exists()


@pytest.mark.parametrize("kind, params, message", [
    ("terrain", {"amplitude": float("nan")}, r"params\.amplitude must be a finite number"),
    ("stepping_stones", {"d": [0.6, float("inf")]}, r"params\.d\[1\] must be a finite number"),
    ("stepping_stones", {"n_stones": -3}, "n_stones must be a whole number >= 1, got -3"),
    ("objects", {"n_objects": 2.5}, "n_objects must be a whole number >= 1"),
    # YAML (and so a scene file) reads NaN as the text 'NaN'
    ("terrain", {"amplitude": "NaN"}, r"params\.amplitude must be a number, got 'NaN'"),
    ("stepping_stones", {"d": "0.6"}, r"params\.d must be a list of numbers"),
    ("flat", {"floor_z": True}, r"params\.floor_z must be a number"),
])
def test_non_finite_numbers_and_bad_counts_are_refused_when_the_scene_is_made(kind, params,
                                                                               message):
    with pytest.raises(SceneError, match=message):
        Scene(kind, params)


def test_the_surface_under_a_point_skips_a_table_top_above_it():
    """A point on or in a table's top rests on the top; one under the top (a hand beside the
    table at the height of its legs) is over the floor, though the top covers it seen from
    above (what :meth:`Scene.height` answers)."""
    scene = Scene.from_dict({"format": "freemotion.scene/1", "type": "objects", "params": {
        "objects": [{"kind": "table", "name": "t", "xy": [1.0, 0.0], "yaw_deg": 30.0,
                     "dims": {"height": 0.8, "width": 0.6, "depth": 0.4}}]}})
    xy = np.array([[1.0, 0.0]] * 3)
    points = np.column_stack([xy, [0.9, 0.78, 0.7]])  # above, in (4 cm thick), under the top
    np.testing.assert_allclose(scene.surface_under(points), [0.8, 0.8, 0.0], atol=1e-9)
    np.testing.assert_allclose(scene.height(xy), 0.8, atol=1e-9)
