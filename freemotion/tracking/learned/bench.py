"""Benchmark of the learned tracker: CMU and interpolated clips, flat ground and terrain.

:func:`bench_tracking` tracks every clip with ``controlvae`` (or any registered tracker) in each
scene and returns the success rate (tracked to the end, PHC's test, and within the posture bounds
of :mod:`freemotion.tracking.metrics`), global MPJPE (mm, over the frames tracked), the worst
pelvis/torso orientation and head offset errors, the mean foot-contact agreement, wall seconds per
simulated second, and the training wall time of the checkpoint; ``runs`` lists every
(clip, scene) run and ``by_scene`` / ``by_source`` the same numbers per group.

Clips: the CMU BVH files in ``cmu_dir`` (imported at 20 fps by the motion package) and the
physics package's interpolated keyframe clips
(:data:`freemotion.tracking.synthetic.SYNTHETIC_CLIPS`).
Scenes: flat, and with ``terrain`` also rough terrain and stepping stones (default parameters);
a CMU clip recorded in a world (a chair: :func:`freemotion.tracking.bench.clip_scene`) runs in
that world only.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from freemotion.physics.scene import Scene

BENCH_SCENES = ("flat", "terrain", "stepping_stones")


def bench_clips(cmu_dir: str | Path | None = None, max_clips: int | None = None) -> list:
    """(source, clip) pairs: CMU clips from ``cmu_dir`` (if it exists) and the synthetic ones."""
    from freemotion.motion.io import load_clip
    from freemotion.tracking.synthetic import SYNTHETIC_CLIPS

    out = []
    if cmu_dir is not None and Path(cmu_dir).is_dir():
        files = sorted(Path(cmu_dir).glob("*.bvh"))[:max_clips]
        out += [("cmu", load_clip(f)) for f in files]
    for name, make in SYNTHETIC_CLIPS.items():
        c = make()
        c.meta["name"] = name
        out.append(("interpolated", c))
    return out


def _summary(runs: list[dict]) -> dict:
    from freemotion.tracking.bench import posture_summary

    posture = {k: v for k, v in posture_summary(runs).items() if k != "bounds"}
    if not runs:
        return {"success_rate": 0.0, "mpjpe_mm": None, **posture, "runs": 0}
    return {"success_rate": float(np.mean([r["success"] for r in runs])),
            "mpjpe_mm": float(np.mean([r["mpjpe_mm"] for r in runs])),
            **posture, "runs": len(runs)}


def bench_tracking(tracker: str = "controlvae", *, policy: str | Path | None = None,
                   cmu_dir: str | Path | None = None, terrain: bool = True,
                   max_clips: int | None = None) -> dict:
    """See the module docstring (``cmu_dir`` default: :func:`freemotion.paths.cmu_dir`).
    Top-level keys: ``success_rate``, ``mpjpe_mm``, ``max_pelvis_error_deg``,
    ``max_torso_error_deg``, ``max_head_offset_error_m``, ``max_root_height_error_m``,
    ``contact_agreement``, ``bounds``, ``wall_s_per_motion_s``, ``train_wall_s``,
    ``tracker``, ``checkpoint``, ``by_scene``, ``by_source``, ``runs``."""
    from freemotion.paths import cmu_dir as shared_cmu_dir
    from freemotion.tracking.bench import POSTURE_KEYS, clip_scene, posture_summary
    from freemotion.tracking.metrics import measure_tracking
    from freemotion.tracking.registry import make_tracker

    opts = {"policy": policy} if tracker == "controlvae" else {}
    trk = make_tracker(tracker, **opts)
    scenes = [Scene.parse(s) for s in (BENCH_SCENES if terrain else BENCH_SCENES[:1])]
    runs = []
    wall = motion = 0.0
    cmu = cmu_dir if cmu_dir is not None else shared_cmu_dir()
    for source, clip in bench_clips(cmu, max_clips):
        # A clip recorded in a world (a chair) runs in that world only.
        own = clip_scene(clip.meta.get("name", ""), cmu) if source == "cmu" else None
        for sc in [own] if own is not None else scenes:
            res = trk.track(clip, sc)
            m = measure_tracking(clip, res.clip).to_dict()
            wall += res.wall_s
            motion += res.motion_s
            runs.append({"clip": clip.meta.get("name", ""), "source": source, "scene": sc.type,
                         "success": bool(res.success and m["success"]),
                         "mpjpe_mm": round(m["mpjpe_mm"], 1),
                         "failed_frame": res.failed_frame, "frames": clip.num_frames,
                         **{k: m[k] for k in POSTURE_KEYS},
                         "reason": res.reason,
                         "wall_s_per_motion_s": round(res.wall_s_per_motion_s, 3)})
    counters = getattr(trk, "counters", {})
    out = {
        "tracker": tracker,
        "checkpoint": str(getattr(trk, "path", "")),
        **{k: v for k, v in _summary(runs).items() if k != "runs"},
        "wall_s_per_motion_s": wall / max(motion, 1e-9),
        "bounds": posture_summary(runs)["bounds"],
        "train_wall_s": float(counters.get("train_wall_s", 0.0)),
        "train_env_steps": int(counters.get("env_steps", 0)),
        "by_scene": {t: _summary([r for r in runs if r["scene"] == t])
                     for t in dict.fromkeys(r["scene"] for r in runs)},
        "by_source": {src: _summary([r for r in runs if r["source"] == src])
                      for src in sorted({r["source"] for r in runs})},
        "runs": runs,
    }
    return out
