"""Benchmarks of the simulation and of the trackers; each returns one JSON-ready dict.

* :func:`bench_sim`: simulated seconds per wall second, single thread, PD to a clip (standing,
  stepping in place) on flat ground and on a rough height field. ``realtime_factor`` is the
  worst case.
* :func:`bench_tracking`: a tracker over reference clips (CMU clips imported by
  ``freemotion.motion.bvh.read_bvh`` and retargeted by ``freemotion.motion.retarget.retarget``,
  and the synthetic keyframe clips): per-clip success (tracked to the end and within the posture
  bounds of :mod:`freemotion.tracking.metrics`), MPJPE, the posture errors (pelvis and torso
  orientation, head offset, root height, contact agreement), wall (and CPU) seconds per second
  of motion; totals over all clips, and the machine's load average (other jobs share the cores,
  so wall time depends on them; CPU time much less).
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from dataclasses import asdict
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from freemotion.motion.clip import Clip
from freemotion.paths import cmu_dir
from freemotion.physics.scene import Scene
from freemotion.tracking.base import Tracker
from freemotion.tracking.reference import Reference
from freemotion.tracking.synthetic import SYNTHETIC_CLIPS

CMU_DIR = cmu_dir()
#: CMU clips the tracking benchmark uses by default: walk, run, jump (any other file of CMU_DIR
#: can be named with ``clips``, e.g. 143_18 sit down, 143_23 punching).
CMU_CLIPS = ("02_02", "02_03", "02_04")
#: Scene files of the clips recorded in a world (a chair to sit on), one per clip:
#: ``<clip stem>.yaml``. A ``<stem>.scene.yaml`` beside a user's clip file takes precedence.
CLIP_SCENES_DIR = Path(__file__).with_name("bench_scenes")


def clip_scene(name: str, folder: str | Path | None = None) -> Scene | None:
    """The world the clip ``name`` (a file stem) was recorded in, when it needs one:
    ``<name>.scene.yaml`` in ``folder`` (beside the clip), else ``<name>.yaml`` in
    :data:`CLIP_SCENES_DIR`; None for open flat ground."""
    for path in ([Path(folder) / f"{name}.scene.yaml"] if folder is not None else []) + [
            CLIP_SCENES_DIR / f"{name}.yaml"]:
        if path.is_file():
            return Scene.load(path)
    return None


def bench_sim(seconds: float = 5.0) -> dict:
    """Real-time factor of the bare simulation (no sampling): PD targets from a clip, one thread."""
    scenes = {"flat": Scene.flat(), "terrain": Scene("terrain", {"kind": "rough"}, seed=0)}
    motions = {"standing": SYNTHETIC_CLIPS["standing"](seconds),
               "stepping": SYNTHETIC_CLIPS["stepping_in_place"](max(1, int(seconds // 2.4)))}
    cases: list[dict[str, Any]] = []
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
            "realtime_factor": min(float(c["realtime_factor"]) for c in cases), "cases": cases}


def load_cmu(name: str, max_seconds: float | None = None) -> Clip | None:
    """A CMU clip retargeted to the skeleton (:func:`freemotion.motion.io.load_clip`, 20 fps),
    cut to ``max_seconds``; None when ``CMU_DIR`` has no such file."""
    from freemotion.motion.io import load_clip

    path = CMU_DIR / f"{name}.bvh"
    if not path.exists():
        return None
    clip = load_clip(path)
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
        if n.removeprefix("synthetic:") in SYNTHETIC_CLIPS:
            n = n.removeprefix("synthetic:")
            clip = SYNTHETIC_CLIPS[n]()
            if max_seconds is not None:
                clip = clip.slice(0, int(max_seconds * clip.fps) + 1)
            out[f"synthetic:{n}"] = clip
        else:
            n = n.removeprefix("cmu:")
            cmu = load_cmu(n, max_seconds)
            if cmu is None:
                skipped.append(f"{n} (no {n}.bvh in {CMU_DIR.resolve()})")
            else:
                out[f"cmu:{n}"] = cmu
    return out, skipped


#: The posture keys of :class:`~freemotion.tracking.metrics.TrackingMetrics` a bench row
#: carries (docs/metrics.md).
POSTURE_KEYS = ("tracked_to_end", "within_bounds", "max_pelvis_error_deg", "mean_pelvis_error_deg",
                "max_torso_error_deg", "mean_torso_error_deg", "max_head_offset_error_m",
                "mean_head_offset_error_m", "final_head_offset_error_m",
                "max_root_height_error_m", "mean_root_height_error_m", "contact_agreement",
                "posture_failed_frame", "failure")


def posture_summary(rows: list[dict]) -> dict:
    """Over bench rows: the worst of each ``max_*`` posture key, the mean contact agreement (of
    the rows that have one; None when none has), and the bounds ``success`` used."""
    from freemotion.tracking.metrics import POSTURE_BOUNDS

    agree = [r["contact_agreement"] for r in rows if r.get("contact_agreement") is not None]
    worst = {k: (max(r[k] for r in rows) if rows else None)
             for k in ("max_pelvis_error_deg", "max_torso_error_deg", "max_head_offset_error_m",
                       "max_root_height_error_m")}
    return {**worst, "contact_agreement": float(np.mean(agree)) if agree else None,
            "bounds": asdict(POSTURE_BOUNDS)}


def measure_run(tracker: Tracker, clip: Clip, scene: Scene) -> dict:
    """Track ``clip`` in ``scene`` once: one benchmark row (JSON-ready). ``success`` is tracked
    to the end and within the posture bounds; MPJPE, the :data:`POSTURE_KEYS`, the tracker's
    reason, motion and reference seconds, wall seconds, and wall and CPU seconds (this process's
    threads) per second of motion (:class:`~freemotion.tracking.base.TrackResult`'s)."""
    from freemotion.tracking.metrics import measure_tracking

    res = tracker.track(clip, scene)
    m = measure_tracking(clip, res.clip).to_dict()
    return {"scene": scene.type, "success": bool(res.success and m["success"]),
            "mpjpe_mm": m["mpjpe_mm"], "mpjpe_local_mm": m["mpjpe_local_mm"],
            "accel_error": m["accel_error"], "failed_frame": m["failed_frame"],
            "frames": clip.num_frames, **{k: m[k] for k in POSTURE_KEYS},
            "reason": res.reason, "motion_s": res.motion_s, "reference_s": clip.duration,
            "wall_s": res.wall_s, "wall_s_per_motion_s": res.wall_s_per_motion_s,
            "cpu_s_per_motion_s": res.cpu_s_per_motion_s}


def bench_tracking(tracker_name: str = "sampling", clips: list[str] | None = None,
                   max_seconds: float | None = None, progress: Callable[[str], None] | None = None,
                   **tracker_options: Any) -> dict:
    """Track every clip on flat ground (a CMU clip with a :func:`clip_scene` in its own scene);
    per-clip and overall success (tracked to the end and
    within the posture bounds), MPJPE, posture errors, speed."""
    from freemotion.tracking.registry import make_tracker

    tracker = make_tracker(tracker_name, **tracker_options)
    refs, skipped = reference_clips(clips, max_seconds)
    rows = []
    load_start = os.getloadavg()[0]
    for name, clip in refs.items():
        if progress:
            progress(name)
        scene = (clip_scene(name.removeprefix("cmu:"), CMU_DIR) if name.startswith("cmu:")
                 else None) or Scene.flat()
        rows.append({"clip": name, **measure_run(tracker, clip, scene)})
    total_motion = sum(r["motion_s"] for r in rows)
    frames = [r["mpjpe_mm"] for r in rows]
    return {
        "benchmark": "tracking", "tracker": tracker_name, "threads": os.cpu_count(),
        "success_rate": float(np.mean([r["success"] for r in rows])) if rows else 0.0,
        "mpjpe_mm": float(np.mean(frames)) if frames else None,
        **posture_summary(rows),
        "wall_s_per_motion_s": (sum(r["wall_s"] for r in rows) / total_motion
                                if total_motion else None),
        "cpu_s_per_motion_s": (sum(r["cpu_s_per_motion_s"] * r["motion_s"] for r in rows)
                               / total_motion if total_motion else None),
        "load_avg_1min": {"start": load_start, "end": os.getloadavg()[0]},
        "max_seconds": max_seconds, "options": tracker_options,
        "clips": rows, "skipped": skipped,
    }
