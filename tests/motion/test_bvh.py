import subprocess
import sys
import textwrap

import numpy as np
import pytest

from freemotion.body.frames import mj_to_agent
from freemotion.body.pose import HINGE_HI, HINGE_LO, Pose
from freemotion.motion.bvh import BvhError, parse_bvh, read_bvh
from freemotion.motion.export_bvh import export_bvh, joint_names, local_rotations_agent
from freemotion.motion.interpolate import interpolate_keyframes
from freemotion.motion.retarget import RetargetError, detect_map, retarget
from tests.support.clips import random_keyframe_clip

GOOD = """HIERARCHY
ROOT Hips
{
\tOFFSET 0 0 0
\tCHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
\tJOINT Spine
\t{
\t\tOFFSET 0 1 0
\t\tCHANNELS 3 Zrotation Xrotation Yrotation
\t\tEnd Site
\t\t{
\t\t\tOFFSET 0 1 0
\t\t}
\t}
}
MOTION
Frames: 2
Frame Time: 0.05
0 1 0 0 0 0 90 0 0
1 1 0 0 0 0 0 90 0
"""


def _line_of(text, needle):
    return next(i for i, line in enumerate(text.splitlines(), 1) if needle in line)


def test_parse_mixed_line_endings_and_channel_order():
    lines = GOOD.split("\n")
    text = "\r\n".join(lines[:5]) + "\n" + "\r".join(lines[5:8]) + "\r\n" + "\n".join(lines[8:])
    b = parse_bvh(text)
    assert b.names == ["Hips", "Spine"] and b.num_frames == 2 and b.num_channels == 9
    assert b.joints[1].rotation_order == "ZXY" and b.fps == pytest.approx(20)
    pos, _ = b.forward_kinematics()
    # frame 0: Spine's Zrotation 90 turns its child up (0,1,0) to (-1,0,0)... the joint itself
    # sits 1 above the root
    np.testing.assert_allclose(pos[0, 1], [0, 2, 0], atol=1e-12)
    np.testing.assert_allclose(pos[1, 0], [1, 1, 0], atol=1e-12)


@pytest.mark.parametrize("mutate,needle,msg", [
    (lambda t: t.rsplit("\n", 2)[0] + "\n", "Frame Time", "truncated"),
    (lambda t: t.replace("1 1 0 0 0 0 0 90 0", "1 1 0 0 0 0 0 90"), "1 1 0 0 0 0 0 90",
     "9 numbers"),
    (lambda t: t.replace("0 1 0 0 0 0 90 0 0", "0 1 0 0 abc 0 90 0 0"), "abc", "not a number"),
    (lambda t: t.replace("Zrotation Xrotation", "Zrotation Wrotation"), "Wrotation",
     "unknown channel"),
    (lambda t: t.replace("CHANNELS 3 Zrotation", "CHANNELS 4 Zrotation"), "CHANNELS 4",
     "4 channels"),
    (lambda t: t.replace("\t}\n}\nMOTION", "\t}\nMOTION"), "MOTION", "unbalanced"),
    (lambda t: t.replace("}\nMOTION", "}\n}\nMOTION"), "MOTION", "unbalanced"),
    (lambda t: t.replace("OFFSET 0 1 0\n\t\tCHANNELS", "OFFSET 0 1\n\t\tCHANNELS"), "OFFSET 0 1\n",
     "3 numbers"),
    (lambda t: t + "0 0 0 0 0 0 0 0 0\n", None, "more motion lines"),
])
def test_broken_files_raise_with_line(tmp_path, mutate, needle, msg):
    text = mutate(GOOD)
    path = tmp_path / "broken.bvh"
    path.write_text(text)
    with pytest.raises(BvhError, match=msg) as e:
        read_bvh(path)
    assert e.value.line is not None and f"line {e.value.line}" in str(e.value)
    assert str(path) in str(e.value)
    if needle is not None and needle != "Frame Time" and msg != "unbalanced":
        assert e.value.line == _line_of(text, needle.split("\n")[0])
    if msg == "truncated":
        assert e.value.line >= _line_of(text, "Frame Time")


def test_empty_and_not_bvh(tmp_path):
    for text, msg in [("", "end of file"), ("hello\n", "HIERARCHY")]:
        p = tmp_path / "x.bvh"
        p.write_text(text)
        with pytest.raises(BvhError, match=msg):
            read_bvh(p)
    with pytest.raises(BvhError, match="cannot read"):
        read_bvh(tmp_path / "missing.bvh")


def test_unknown_skeleton_lists_joints():
    text = GOOD.replace("Hips", "Bone1").replace("Spine", "Bone2")
    with pytest.raises(RetargetError, match="Joints found: Bone1, Bone2") as e:
        detect_map(parse_bvh(text))
    assert "mixamo: missing" in str(e.value)


def _walkish_clip():
    return random_keyframe_clip(7, (0.3, 0.05))


@pytest.mark.parametrize("names", ["ours", "mixamo"])
def test_round_trip_through_our_reader(tmp_path, names):
    clip = _walkish_clip()
    path = export_bvh(clip, tmp_path / "c.bvh", names)
    text = path.read_text()
    assert "CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation" in text
    assert text.count("End Site") == 5 and "Frame Time: 0.05000000" in text
    assert ("LeftUpLeg" in text) == (names == "mixamo")
    back = retarget(read_bvh(path), keep_global=True, fps=None)
    assert back.meta["name_map"] == ("freemotion" if names == "ours" else "mixamo")
    assert back.meta["scale_m_per_unit"] == pytest.approx(1.0)
    a, b = local_rotations_agent(clip), local_rotations_agent(back)
    rel = np.einsum("tjki,tjkl->tjil", a, b)
    err = np.arccos(np.clip((np.trace(rel, axis1=2, axis2=3) - 1) / 2, -1, 1))
    assert err.max() < 1e-4
    np.testing.assert_allclose(back.root_pos, clip.root_pos, atol=1e-5)
    np.testing.assert_allclose(back.angles, clip.angles, atol=1e-4)


def test_independent_reader_bvhio(tmp_path):
    bvhio = pytest.importorskip("bvhio")
    clip = _walkish_clip()
    path = export_bvh(clip, tmp_path / "c.bvh", "mixamo")
    container = bvhio.readAsBvh(str(path))
    assert container.FrameCount == clip.num_frames
    assert container.FrameTime == pytest.approx(1 / clip.fps)
    layout = container.Root.layout()
    assert len(layout) == 24
    assert sum(len(j[0].Channels) for j in layout) == 6 + 23 * 3
    root = bvhio.readAsHierarchy(str(path))
    ours = mj_to_agent(clip.joint_positions())
    names = joint_names("mixamo")
    for f in (0, clip.num_frames // 2, clip.num_frames - 1):
        root.loadPose(f)
        world = {j[0].Name: np.array(j[0].PositionWorld) for j in root.layout()}
        for i, n in enumerate(names):
            np.testing.assert_allclose(world[n], ours[f, i], atol=1e-5)


_BLENDER_SCRIPT = textwrap.dedent("""
    import sys, bpy
    bpy.ops.wm.read_factory_settings(use_empty=True)
    # As the README says: tick "Update Scene FPS" and "Update Scene Duration".
    bpy.ops.import_anim.bvh(filepath=sys.argv[-1], update_scene_fps=True,
                            update_scene_duration=True)
    arm = [o for o in bpy.data.objects if o.type == 'ARMATURE'][0]
    r = arm.animation_data.action.frame_range
    s = bpy.context.scene
    print('RESULT', len(arm.data.bones), int(r[0]), int(r[1]), s.render.fps / s.render.fps_base,
          s.frame_start, s.frame_end)
""")


def _bpy_importable() -> bool:
    return subprocess.run([sys.executable, "-c", "import bpy"], capture_output=True,
                          timeout=120).returncode == 0


@pytest.mark.blender
def test_blender_imports_export(tmp_path):
    if not _bpy_importable():
        pytest.skip("bpy (Blender as a Python module) cannot be imported")
    clip = _walkish_clip()
    # longer than Blender's default 250-frame scene, so "Update Scene Duration" must act
    clip = interpolate_keyframes([clip.pose(0), clip.pose(clip.num_frames - 1)], [14.0])
    assert clip.num_frames > 250
    path = export_bvh(clip, tmp_path / "c.bvh")
    script = tmp_path / "imp.py"
    script.write_text(_BLENDER_SCRIPT)
    out = subprocess.run([sys.executable, str(script), str(path)], capture_output=True,
                         text=True, timeout=300)
    line = next(ln for ln in out.stdout.splitlines() if ln.startswith("RESULT"))
    _, bones, first, last, fps, start, end = line.split()
    assert int(bones) == 24
    assert (int(first), int(last)) == (1, clip.num_frames)
    # The scene plays the clip at its own rate (not Blender's default 24 fps) over the whole clip;
    # "Update Scene Duration" lengthens a shorter scene but never shortens one (README).
    assert float(fps) == pytest.approx(clip.fps, rel=1e-6)
    assert int(start) <= 1 and int(end) >= clip.num_frames


def test_z_up_file_imports_like_y_up(cmu_clips):
    from scipy.spatial.transform import Rotation

    from freemotion.body.frames import YUP_FROM_ZUP
    from freemotion.motion.export_bvh import clip_to_bvh

    clip = cmu_clips["02_02"]
    b = clip_to_bvh(clip)
    m = YUP_FROM_ZUP.T  # Y-up -> Z-up
    for j in b.joints:
        j.offset = m @ j.offset
        if j.end_site is not None:
            j.end_site = m @ j.end_site
    motion = b.motion.copy()
    motion[:, :3] = motion[:, :3] @ m.T
    for j in b.joints:
        cols = [j.channel_start + i for i, c in enumerate(j.channels) if c.endswith("rotation")]
        r = Rotation.from_euler("ZYX", motion[:, cols], degrees=True).as_matrix()
        motion[:, cols] = Rotation.from_matrix(m @ r @ m.T).as_euler("ZYX", degrees=True)
    zup = b.with_motion(motion)
    back = retarget(zup)  # auto-detects Z up
    assert back.meta["up"] == "z"
    np.testing.assert_allclose(back.angles, clip.angles, atol=1e-6)
    np.testing.assert_allclose(back.root_pos, clip.root_pos, atol=1e-3)


def _from_standing():
    """A clip that starts in the standing rest pose (as the builtin planner's do) and bends."""
    bent = Pose.standing()
    bent.angles = np.clip(np.full_like(bent.angles, 0.3), HINGE_LO, HINGE_HI)
    return interpolate_keyframes([Pose.standing(), bent], [1.0])


def test_our_export_of_a_clip_that_starts_standing_keeps_its_first_frame(tmp_path):
    from freemotion.motion.retarget import has_tpose_line

    clip = _from_standing()
    path = export_bvh(clip, tmp_path / "s.bvh")
    # Its first line is the rest pose, but the motion flows on from it: not a reference line.
    assert not has_tpose_line(read_bvh(path))
    back = retarget(read_bvh(path), keep_global=True, fps=None)
    assert back.num_frames == clip.num_frames and not back.meta["dropped_tpose_line"]
    np.testing.assert_allclose(back.angles, clip.angles, atol=1e-4)


@pytest.mark.parametrize("first_frame, dropped", [("auto", 0), ("drop", 1), ("keep", 0)])
def test_import_first_frame_option(tmp_path, first_frame, dropped):
    from typer.testing import CliRunner

    from freemotion.cli import app
    from freemotion.motion.clip import Clip

    clip = _from_standing()
    path = export_bvh(clip, tmp_path / "s.bvh")
    out = tmp_path / f"{first_frame}.npz"
    result = CliRunner().invoke(app, ["import", str(path), "--out", str(out), "--fps", "20",
                                      "--first-frame", first_frame])
    assert result.exit_code == 0, result.output
    assert Clip.load(out).num_frames == clip.num_frames - dropped
