"""Benchmarks of the physics package; each returns one JSON-ready dict.

* :func:`bench_sim`: simulated seconds per wall second, single thread, PD to a clip (standing,
  stepping in place) on flat ground and on a rough height field. ``realtime_factor`` is the
  worst case.
* :func:`bench_tracking`: a tracker over reference clips (the CMU clips once the BVH importer is
  available, and the synthetic keyframe clips): per-clip success, MPJPE, wall seconds per second
  of motion; totals over all clips.
"""

from __future__ import annotations

import os
import time
from pathlib import Path
from typing import Callable

import mujoco
import numpy as np

from freemotion.motion.clip import Clip
from freemotion.physics.reference import Reference
from freemotion.physics.scene import Scene
from freemotion.physics.synthetic import SYNTHETIC_CLIPS

CMU_DIR = Path(os.environ.get("FREEMOTION_CMU_DIR", Path(__file__).resolve().parents[2] / ".." /
                              "shared" / "mocap" / "cmu"))
#: CMU clips the tracking benchmark uses (walk, run, jump, and two others).
CMU_CLIPS = ("02_02", "02_03", "02_04", "143_18", "143_23")


def bench_sim(seconds: float = 5.0) -> dict:
    """Real-time factor of the bare simulation (no sampling): PD targets from a clip, one thread."""
    scenes = {"flat": Scene.flat(), "terrain": Scene("terrain", {"kind": "rough"}, seed=0)}
    motions = {"standing": SYNTHETIC_CLIPS["standing"](seconds),
               "stepping": SYNTHETIC_CLIPS["stepping_in_place"](max(1, int(seconds // 2.4)))}
    cases = []
    for sname, scene in scenes.items():
        for mname, clip in motions.items():
            ref = Reference(clip, scene)
            sim = ref.sim
            m, d = sim.model, sim.data
            q0, v0 = ref.start_state()
            mujoco.mj_resetData(m, d)
            d.qpos[:], d.qvel[:] = q0, v0
            mujoco.mj_forward(m, d)
            t0 = time.perf_counter()
            for w in range(ref.n_windows):
                sim.actuators.targets_to_ctrl(ref.window_targets(w, 1)[0], d.ctrl)
                mujoco.mj_step(m, d, nstep=ref.n_sub)
            wall = time.perf_counter() - t0
            simulated = ref.n_windows * ref.n_sub * ref.dt
            cases.append({"scene": sname, "motion": mname, "simulated_s": simulated,
                          "wall_s": wall, "realtime_factor": simulated / wall,
                          "steps_per_s": ref.n_windows * ref.n_sub / wall,
                          "final_pelvis_z": float(d.qpos[sim.layout.root_qpos + 2])})
    return {"benchmark": "sim", "timestep_s": float(ref.dt), "threads": 1,
            "realtime_factor": min(c["realtime_factor"] for c in cases), "cases": cases}


def load_cmu(name: str, max_seconds: float | None = None) -> Clip | None:
    """A CMU clip retargeted to the skeleton (``freemotion.motion.bvh.read_bvh`` then
    ``freemotion.motion.retarget.retarget``), or None while that importer is missing."""
    try:
        from freemotion.motion.bvh import read_bvh
        from freemotion.motion.retarget import retarget
    except ImportError:
        return None
    path = CMU_DIR / f"{name}.bvh"
    if not path.exists():
        return None
    clip = retarget(read_bvh(path))
    clip.meta.setdefault("name", name)
    if max_seconds is not None:
        clip = clip.slice(0, int(max_seconds * clip.fps) + 1)
    return clip


def reference_clips(names: list[str] | None = None,
                    max_seconds: float | None = None) -> tuple[dict[str, Clip], list[str]]:
    """Clips by name (CMU names and synthetic names); the second value lists what was skipped."""
    wanted = names or [*CMU_CLIPS, *SYNTHETIC_CLIPS]
    out: dict[str, Clip] = {}
    skipped: list[str] = []
    for n in wanted:
        if n in SYNTHETIC_CLIPS:
            clip = SYNTHETIC_CLIPS[n]()
            if max_seconds is not None:
                clip = clip.slice(0, int(max_seconds * clip.fps) + 1)
            out[f"synthetic:{n}"] = clip
        else:
            clip = load_cmu(n, max_seconds)
            if clip is None:
                skipped.append(f"{n} (CMU import needs freemotion.motion.bvh, not available yet)")
            else:
                out[f"cmu:{n}"] = clip
    return out, skipped


def bench_tracking(tracker_name: str = "sampling", clips: list[str] | None = None,
                   max_seconds: float | None = None, progress: Callable[[str], None] | None = None,
                   **tracker_options) -> dict:
    """Track every clip in a flat scene; per-clip and overall success, MPJPE, speed."""
    from freemotion.physics.metrics import tracking_metrics
    from freemotion.physics.tracker import make_tracker

    tracker = make_tracker(tracker_name, **tracker_options)
    refs, skipped = reference_clips(clips, max_seconds)
    rows = []
    for name, clip in refs.items():
        if progress:
            progress(name)
        res = tracker.track(clip, Scene.flat())
        m = tracking_metrics(clip, res.clip)
        rows.append({"clip": name, "success": bool(res.success and m["success"]),
                     "mpjpe_mm": m["mpjpe_mm"], "mpjpe_local_mm": m["mpjpe_local_mm"],
                     "accel_error": m["accel_error"], "failed_frame": m["failed_frame"],
                     "reason": res.reason, "motion_s": res.motion_s,
                     "reference_s": clip.duration, "wall_s": res.wall_s,
                     "wall_s_per_motion_s": res.wall_s_per_motion_s})
    total_motion = sum(r["motion_s"] for r in rows)
    frames = [r["mpjpe_mm"] for r in rows]
    return {
        "benchmark": "tracking", "tracker": tracker_name, "threads": os.cpu_count(),
        "success_rate": float(np.mean([r["success"] for r in rows])) if rows else 0.0,
        "mpjpe_mm": float(np.mean(frames)) if frames else None,
        "wall_s_per_motion_s": (sum(r["wall_s"] for r in rows) / total_motion
                                if total_motion else None),
        "clips": rows, "skipped": skipped,
    }
