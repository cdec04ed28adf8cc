"""Trackers and metrics on short synthetic clips (few samples; the long runs are the bench)."""

import json
import os

import numpy as np
import pytest
from typer.testing import CliRunner

from freemotion.cli import app
from freemotion.physics.scene import Scene
from freemotion.tracking.metrics import FAIL_DISTANCE, tracking_metrics
from freemotion.tracking.pd import PDTracker
from freemotion.tracking.registry import TrackerError, make_tracker
from freemotion.tracking.sampling import SamplingTracker
from freemotion.tracking.synthetic import stepping_in_place


@pytest.fixture(scope="module")
def clip():
    return stepping_in_place()


@pytest.fixture(scope="module")
def runs(clip):
    pd = PDTracker(stop_on_failure=False).track(clip, Scene.flat())
    sampled = SamplingTracker(samples=16, seed=1).track(clip, Scene.flat())
    return pd, sampled


def test_plain_pd_falls_on_stepping(clip, runs):
    pd, _ = runs
    m = tracking_metrics(clip, pd.clip)
    assert not m["success"] and m["max_error_m"] > FAIL_DISTANCE
    assert pd.clip.root_pos[-1, 2] < 0.6  # fallen (standing: 0.94; on its knees: about 0.5)


def test_sampling_tracker_keeps_stepping_upright_and_beats_pd(clip, runs):
    pd, sampled = runs
    assert sampled.success, sampled.reason
    assert sampled.clip.num_frames == clip.num_frames
    m = tracking_metrics(clip, sampled.clip)
    m_pd = tracking_metrics(clip, pd.clip)
    assert m["success"]
    assert np.all(sampled.clip.root_pos[:, 2] > 0.85)  # never crouched or fell
    assert m["mpjpe_mm"] < 0.5 * m_pd["mpjpe_mm"]
    assert m["mpjpe_mm"] < 60.0


def test_metrics_on_identical_and_shifted_clips(clip):
    m = tracking_metrics(clip, clip)
    assert m["success"] and m["mpjpe_mm"] == pytest.approx(0.0, abs=1e-9)
    shifted = clip.slice(0)
    shifted.root_pos = shifted.root_pos + np.array([0.1, 0.0, 0.0])
    m = tracking_metrics(clip, type(clip)(clip.fps, shifted.root_pos, clip.root_quat,
                                          clip.angles))
    assert m["mpjpe_mm"] == pytest.approx(100.0, abs=1e-6)
    assert m["mpjpe_local_mm"] == pytest.approx(0.0, abs=1e-6)
    assert m["accel_error"] == pytest.approx(0.0, abs=1e-6)
    short = clip.slice(0, 10)
    assert not tracking_metrics(clip, short)["success"]


def test_registry():
    assert make_tracker("pd").name == "pd"
    with pytest.raises(TrackerError, match="unknown tracker 'nope'"):
        make_tracker("nope")


#: Pixels per side of each half of the tracking video: the figure's colours show at this size.
VIDEO_PX = 64


def _track_cli(src, out, *args):
    res = CliRunner().invoke(app, ["track", str(src), "--video-size", str(VIDEO_PX), "--scene",
                                   "flat", "--out", str(out), "--json", *args])
    assert res.exit_code == 0, res.output
    return json.loads((out / "metrics.json").read_text())


def _assert_metrics_describe_the_files(metrics, ref, out, *, video: bool):
    """metrics.json holds clip_metrics of the reference and of the motion.npz written beside
    it (recomputed here from the files), the BVH holds that motion's frames, and the video
    (when asked for) a frame per reference frame."""
    from freemotion.motion.bvh import read_bvh
    from freemotion.motion.clip import Clip
    from freemotion.tracking.metrics import clip_metrics
    from tests.support.frames import figure_pixels, read_frames

    tracked = Clip.load(out / "motion.npz")
    again = clip_metrics(ref, tracked)
    for key in ("success", "mpjpe_mm", "mpjpe_local_mm", "accel_error", "penetration_mm",
                "float_mm", "skating_mm", "skating_ratio", "jitter", "failed_frame", "frames"):
        assert metrics[key] == pytest.approx(again[key]), key
    assert metrics["frames"] == tracked.num_frames
    assert read_bvh(out / "motion.bvh").num_frames == tracked.num_frames
    if not video:
        assert metrics["video"] is None and not list(out.glob("tracking.*"))
        return tracked
    # MP4, or GIF where no MP4 encoder is found: the same checks either way. A frame per
    # reference frame, the reference (left) beside the simulation (right), the humanoid in both.
    assert metrics["video"] in ("tracking.mp4", "tracking.gif")
    frames = read_frames(out / metrics["video"])
    assert len(frames) == ref.num_frames and frames.shape[1] == VIDEO_PX
    assert frames.shape[2] >= 2 * VIDEO_PX
    for half in (frames[:, :, :VIDEO_PX], frames[:, :, -VIDEO_PX:]):
        assert figure_pixels(half).min() >= 8, figure_pixels(half)
    return tracked


def test_track_cli_writes_all_outputs(tmp_path, clip):
    from freemotion.tracking.synthetic import standing

    src = tmp_path / "short.npz"
    ref = standing().slice(0, 8)
    ref.save(src)
    metrics = _track_cli(src, tmp_path / "run", "--tracker", "sampling", "--samples", "4")
    tracked = _assert_metrics_describe_the_files(metrics, ref, tmp_path / "run", video=True)
    # Standing still, the sampling tracker follows to the end, within a few centimetres.
    assert metrics["success"] and metrics["tracker"] == "sampling" and metrics["reason"] == ""
    assert tracked.num_frames == 8 and metrics["failed_frame"] is None
    assert metrics["mpjpe_mm"] < 30.0
    # Plain PD falls when stepping (test_plain_pd_falls_on_stepping): the file says so, where,
    # and holds the motion up to the fall.
    src = tmp_path / "stepping.npz"
    clip.save(src)
    metrics = _track_cli(src, tmp_path / "pd", "--tracker", "pd", "--no-video")
    tracked = _assert_metrics_describe_the_files(metrics, clip, tmp_path / "pd", video=False)
    assert not metrics["success"] and "mean body error" in metrics["reason"]
    assert metrics["failed_frame"] is not None
    assert tracked.num_frames == metrics["failed_frame"] + 1 < clip.num_frames
    assert metrics["max_error_m"] > FAIL_DISTANCE


def test_side_by_side_frames_show_both_clips():
    from freemotion.motion.side_by_side import GAP_PX, side_by_side_frames
    from freemotion.tracking.synthetic import squat

    ref = squat()
    frames = list(side_by_side_frames(ref, ref.slice(0, 1), width=48, height=40, max_frames=30))
    assert len(frames) == 30 and frames[0].shape == (40, 2 * 48 + GAP_PX, 3)
    last = frames[-1].astype(int)
    # The reference squats, the one-frame "tracked" clip holds its first frame: halves differ.
    assert np.abs(last[:, :48] - last[:, -48:]).mean() > 1.0
    assert np.abs(frames[0][:, :48].astype(int) - frames[0][:, -48:]).mean() < 1.0


def test_feedforward_offsets_hold_a_standing_pose_better_than_plain_pd():
    from freemotion.tracking.feedforward import feedforward_at_steps, reference_torques
    from freemotion.tracking.reference import Reference, run_tracking
    from freemotion.tracking.synthetic import squat

    clip = squat()
    ref = Reference(clip, Scene.flat())
    tau, _, contacts = reference_torques(ref.sim, clip)
    assert contacts.all()  # both feet stay down in a squat
    assert np.all(np.isfinite(tau)) and np.abs(tau).max() > 10.0  # the legs carry the body
    off = feedforward_at_steps(ref)
    errs = []
    for scale in (0.0, 1.0):
        res = run_tracking(ref, lambda sim, w, scale=scale: ref.window_targets(w, 1)[0]
                           + scale * off[w * ref.n_sub + ref.n_sub // 2], stop_on_failure=False)
        errs.append(tracking_metrics(clip, res.clip)["mpjpe_mm"])
    assert errs[1] < errs[0]


def test_rewinding_restores_the_exact_state_and_redoes_the_windows(clip):
    """Backtracking (run_tracking's ``rewind``) restores the full physics state: a policy that
    depends on the state only replays the same trajectory after a rewind."""
    from freemotion.tracking.reference import Reference, run_tracking

    def policy(sim, w):
        return ref.window_targets(w, 1)[0] + 0.01 * np.tanh(sim.data.qvel[6:75]).reshape(23, 3)

    asked: list[int] = []

    def rewind(sim, w, err):
        asked.append(w)
        return 2 if w == 5 and asked.count(5) == 1 else None

    ref = Reference(clip.slice(0, 12), Scene.flat())
    plain = run_tracking(ref, policy, stop_on_failure=False)
    back = run_tracking(ref, policy, stop_on_failure=False, rewind=rewind)
    assert back.info["rewinds"] == 1 and asked.count(5) == 2 and asked.count(3) == 2
    assert np.array_equal(plain.clip.root_pos, back.clip.root_pos)
    assert np.array_equal(plain.clip.angles, back.clip.angles)


def test_sampling_tracker_rewinds_after_a_stumble_and_counts_them(clip):
    # A rewind threshold below any real error makes every grounded window ask for one: the
    # budget bounds them, and the result still covers the whole clip.
    res = SamplingTracker(samples=8, iterations=1, horizon=0.2, rewind_error=0.0, rewinds=3,
                          rewind_s=0.1, seed=0).track(clip.slice(0, 10), Scene.flat())
    assert res.info["rewinds"] == 3
    assert res.clip.num_frames == 10


def test_jump_windows_plan_over_the_long_horizon(clip):
    from freemotion.tracking.reference import Reference
    from freemotion.tracking.sampling import SamplingConfig, _Planner

    ref = Reference(clip.slice(0, 40), Scene.flat())
    planner = _Planner(ref, SamplingConfig(samples=4, iterations=1, threads=1, horizon=0.25,
                                           jump_horizon=0.5))
    assert planner.jump is not None and not planner.jump.any()  # stepping never leaves the ground
    assert planner.windows_at(0) == planner.n_win == 5
    # A (pretend) jump's flight from 0.6 s to 0.8 s: windows (0.05 s each) plan long from the
    # first whose 0.5 s look-ahead reaches it (0.15 s) to the last starting < 0.5 s after it.
    planner.jump = np.zeros(len(ref.qpos), bool)
    planner.jump[round(0.6 / ref.dt):round(0.8 / ref.dt)] = True
    long = [w for w in range(ref.n_windows) if planner.windows_at(w) == planner.n_win_jump]
    assert planner.n_win_jump == 10 and long == list(range(3, 26))
    targets = planner.plan(ref.sim, 20)
    assert targets.shape == (23, 3) and np.isfinite(targets).all()
    assert planner.residual.shape == (10, 23, 3)


def test_rollout_threads_follow_the_cpus_a_task_was_given(monkeypatch):
    from freemotion.tracking.sampling import default_threads

    monkeypatch.setenv("OMP_NUM_THREADS", "1")  # what Ray sets for a 1-CPU task
    assert default_threads() == 1
    monkeypatch.setenv("OMP_NUM_THREADS", "not a number")
    assert default_threads() == len(os.sched_getaffinity(0))


def test_refinement_sample_count_is_checked():
    with pytest.raises(TrackerError, match="refine_samples None or >= 3"):
        make_tracker("sampling", refine_samples=2)
    tracker = make_tracker("sampling")
    assert isinstance(tracker, SamplingTracker) and tracker.config.refine_samples == 24


def test_torso_cost_sees_the_whole_orientation_of_the_upper_chest():
    """The torso term is the angle the torso bound measures: a pitch reads as its angle, and so
    does a twist about the trunk's own axis, which the axis direction alone cannot see."""
    from scipy.spatial.transform import Rotation

    from freemotion.body.kinematics import KinematicModel
    from freemotion.body.pose import Pose
    from freemotion.body.skeleton import SKELETON
    from freemotion.tracking.sampling import TORSO_FRAME, frame_angle

    pos = KinematicModel().joint_positions(Pose.standing())
    joints = tuple(SKELETON.index[n] for n in TORSO_FRAME)
    chest = pos[joints[0]]
    axis = pos[joints[1]] - chest
    for rot, deg in ((Rotation.from_euler("y", 30, degrees=True), 30.0),
                     (Rotation.from_rotvec(np.radians(20) * axis / np.linalg.norm(axis)), 20.0)):
        moved = chest + rot.apply(pos - chest)
        assert np.degrees(frame_angle(moved, pos, joints)) == pytest.approx(deg, abs=1e-6)
    assert frame_angle(pos + 0.3, pos, joints) == pytest.approx(0.0, abs=1e-6)  # no position


def test_an_adaptive_boost_keeps_a_good_plain_draw_and_otherwise_searches_as_before(clip):
    # boost_error 0: every window is boosted: 16 samples (twice the plain 8), then one more
    # CEM iteration of 8 (refine_samples 4, scaled as the first draw is)
    part = clip.slice(0, 8)
    opts = {"samples": 8, "refine_samples": 4, "iterations": 1, "boost_iterations": 1,
            "boost_error": 0.0, "horizon": 0.2, "threads": 1, "seed": 0}
    always = make_tracker("sampling", **opts).track(part, Scene.flat())
    # a test no plan passes: the whole boost runs in every window, as without the test
    never = make_tracker("sampling", accept_boosts=True, accept_error=1e-9, **opts).track(
        part, Scene.flat())
    assert never.info["windows_accepted_early"] == 0
    assert np.array_equal(never.clip.root_pos, always.clip.root_pos)
    assert np.array_equal(never.clip.angles, always.clip.angles)
    assert never.info["rollout_steps"] == always.info["rollout_steps"]
    # a test every plan passes: each window keeps its plain draw of 8, a third of 16 + 8
    kept = make_tracker("sampling", accept_boosts=True, accept_error=10.0, accept_rot_deg=180.0,
                        **opts).track(
        part, Scene.flat())
    assert kept.info["windows_accepted_early"] > 0
    assert 3 * kept.info["rollout_steps"] == always.info["rollout_steps"]
    assert not np.array_equal(kept.clip.angles, always.clip.angles)


def test_early_acceptance_in_plain_windows_rolls_out_the_first_plans_alone(clip):
    part = clip.slice(0, 6)
    opts = {"samples": 8, "iterations": 1, "boost_iterations": 0, "boost_samples": 0,
            "horizon": 0.2, "threads": 1, "seed": 0}
    plain = make_tracker("sampling", **opts).track(part, Scene.flat())
    strict = make_tracker("sampling", accept_error=1e-9, accept_samples=4, **opts).track(
        part, Scene.flat())
    assert strict.info["windows_accepted_early"] == 0
    assert np.array_equal(strict.clip.angles, plain.clip.angles)
    easy = make_tracker("sampling", accept_error=10.0, accept_rot_deg=180.0, accept_samples=4,
                        **opts).track(part, Scene.flat())
    assert 2 * easy.info["rollout_steps"] == plain.info["rollout_steps"]
    with pytest.raises(TrackerError, match="accept_samples 0 or >= 3"):
        make_tracker("sampling", accept_samples=2)


def test_bound_term_reads_one_at_each_posture_bound_and_nothing_well_inside():
    from freemotion.tracking.metrics import POSTURE_BOUNDS
    from freemotion.tracking.sampling import bound_excess

    at = np.radians(POSTURE_BOUNDS.orientation_deg)
    head = POSTURE_BOUNDS.head_offset_m
    angle = np.array([0.0, 0.69 * at, at, 0.85 * at, 0.0, 0.0, at])
    offset = np.array([0.0, 0.0, 0.0, 0.0, head, 1.3 * head, head])
    got = bound_excess(angle, offset, 0.7)
    # 0.85 of the bound is half-way from 0.7 to 1: a quarter; 1.3 is twice past the bound: 4
    assert got == pytest.approx([0.0, 0.0, 1.0, 0.25, 1.0, 4.0, 2.0])


def test_bound_term_adds_its_weight_times_each_plans_worst_step(clip):
    """The term is added once per plan, on the plan's worst step, beside the mean terms."""
    import mujoco

    from freemotion.tracking.reference import Reference
    from freemotion.tracking.sampling import CostWeights, SamplingConfig, _Planner

    ref = Reference(clip.slice(0, 12), Scene.flat())
    planner = _Planner(ref, SamplingConfig(threads=1, samples=4))
    weighted = _Planner(ref, SamplingConfig(threads=1, samples=4,
                                            weights=CostWeights(bounds=2.0, bounds_from=0.0)))
    sim = ref.sim
    q0, v0 = ref.start_state()
    sim.data.qpos[:], sim.data.qvel[:] = q0, v0
    mujoco.mj_forward(sim.model, sim.data)
    for p in (planner, weighted):
        mujoco.mj_getState(sim.model, sim.data, p._state, p.spec)
    # a plan that tilts the trunk: every plan's worst step is off the reference
    rng = np.random.default_rng(0)
    res = 0.3 * rng.standard_normal((4, planner.n_win, 23, 3))
    base = planner.nominal_targets(0, planner.n_win)[None]
    plain, _ = planner._rollout_cost(base, res, 0)
    more, _ = weighted._rollout_cost(base, res, 0)
    assert np.all(more > plain)
