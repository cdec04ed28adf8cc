"""The sampling tracker on real motion: a window of a CMU clip (imported and retargeted as every
door does) tracked in the real simulation with the registry's defaults, measured by the same
metrics as ``metrics.json``. The full clips are the benchmark's (``freemotion bench tracking``)."""

from __future__ import annotations

import numpy as np
import pytest

from freemotion.physics.scene import Scene
from freemotion.tracking.bench import load_cmu
from freemotion.tracking.metrics import POSTURE_BOUNDS, measure_tracking
from freemotion.tracking.registry import make_tracker

#: CMU 02_02 (walk): its first 2 s, 41 frames at 20 fps (measured: 32 mm, pelvis 9.9°,
#: torso 11.3°, head 0.037 m; bench/results/2026-12-20-tracking-posture.md has the full clip).
WALK, WALK_S = "02_02", 2.0


@pytest.mark.shared("cmu")
def test_a_cmu_walk_is_tracked_to_the_end_upright_and_within_the_bounds():
    clip = load_cmu(WALK, WALK_S)
    assert clip is not None and clip.num_frames == int(WALK_S * clip.fps) + 1
    res = make_tracker("sampling").track(clip, Scene.flat())
    assert res.success, res.reason
    m = measure_tracking(clip, res.clip)
    assert m.tracked_to_end and res.clip.num_frames == clip.num_frames
    assert m.within_bounds, m.failure
    assert m.max_pelvis_error_deg <= POSTURE_BOUNDS.orientation_deg
    assert m.max_torso_error_deg <= POSTURE_BOUNDS.orientation_deg
    assert m.max_head_offset_error_m <= POSTURE_BOUNDS.head_offset_m
    assert m.mpjpe_mm < 50.0
    # It walks: the pelvis covers the reference's ground, not a step in place.
    ref_dist = np.linalg.norm(clip.root_pos[-1, :2] - clip.root_pos[0, :2])
    sim_dist = np.linalg.norm(res.clip.root_pos[-1, :2] - res.clip.root_pos[0, :2])
    assert ref_dist > 1.0 and abs(sim_dist - ref_dist) < 0.15
