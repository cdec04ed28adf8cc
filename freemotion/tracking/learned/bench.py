"""Benchmark of the learned tracker: CMU and interpolated clips, flat ground and terrain.

:func:`bench_tracking` tracks every clip with ``controlvae`` (or any registered tracker) in each
scene and returns the success rate (tracked to the end, PHC's test, and within the posture bounds
of :mod:`freemotion.tracking.metrics`), global MPJPE (mm, over the frames tracked), the worst
pelvis/torso orientation and head offset errors, the mean foot-contact agreement, wall and CPU
seconds per simulated second, and the training wall time of the checkpoint; ``runs`` lists every
(clip, scene) run (:func:`freemotion.tracking.bench.measure_run`'s row) and ``by_scene`` /
``by_source`` the same numbers per group. With a results file the benchmark resumes.

Clips: the CMU BVH files in ``cmu_dir`` (imported at 20 fps by the motion package) and the
physics package's interpolated keyframe clips
(:data:`freemotion.tracking.synthetic.SYNTHETIC_CLIPS`).
Scenes: flat, and with ``terrain`` also rough terrain and stepping stones (default parameters);
a CMU clip recorded in a world (a chair: :func:`freemotion.tracking.bench.clip_scene`) runs in
that world only.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from pathlib import Path

import numpy as np

from freemotion.physics.scene import Scene

BENCH_SCENES = ("flat", "terrain", "stepping_stones")


def bench_clips(cmu_dir: str | Path | None = None, max_clips: int | None = None,
                names: list[str] | None = None) -> list:
    """(source, clip) pairs: CMU clips from ``cmu_dir`` (if it exists) and the synthetic ones;
    with ``names``, only those (CMU stems, synthetic names; an unknown name is an error)."""
    from freemotion.errors import InputError
    from freemotion.motion.io import load_clip
    from freemotion.tracking.synthetic import SYNTHETIC_CLIPS

    files = []
    if cmu_dir is not None and Path(cmu_dir).is_dir():
        files = sorted(Path(cmu_dir).glob("*.bvh"))[:max_clips]
    if names is not None:
        known = [f.stem for f in files] + list(SYNTHETIC_CLIPS)
        unknown = sorted(set(names) - set(known))
        if unknown:
            raise InputError(f"no bench clip named {', '.join(unknown)}; the clips are "
                             f"{', '.join(known)}")
    out = [("cmu", load_clip(f)) for f in files if names is None or f.stem in names]
    for name, make in SYNTHETIC_CLIPS.items():
        if names is None or name in names:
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


def _read_results(path: Path, config: dict) -> list[dict]:
    """The runs already in ``path`` (JSON lines), all of them of ``config``. A last line cut
    short by a kill is removed from the file; a line of another tracker or options is an
    error."""
    from freemotion.errors import InputError

    if not path.exists():
        return []
    rows = []
    lines = path.read_text(encoding="utf-8").splitlines()
    for i, line in enumerate(lines):
        try:
            row = json.loads(line)
        except json.JSONDecodeError:
            if i == len(lines) - 1:  # killed while writing it: that run is done again, and
                path.write_text("".join(f"{x}\n" for x in lines[:i]), encoding="utf-8")
                break  # the line cut short goes, so the next run's line starts a line
            raise InputError(f"{path}: line {i + 1} is not JSON; give a fresh --results "
                             "file or the one this benchmark wrote") from None
        if {k: row.get(k) for k in config} != config:
            raise InputError(f"{path} holds runs of {row.get('tracker')} with options "
                             f"{row.get('options')}, not {config['tracker']} with "
                             f"{config['options']}; give another --results file")
        rows.append(row)
    return rows


def bench_tracking(tracker: str = "controlvae", *, policy: str | Path | None = None,
                   cmu_dir: str | Path | None = None, terrain: bool = True,
                   max_clips: int | None = None, clips: list[str] | None = None,
                   tracker_options: dict | None = None,
                   results: str | Path | None = None,
                   progress: Callable[[int, int, str], None] | None = None) -> dict:
    """See the module docstring (``cmu_dir`` default: :func:`freemotion.paths.cmu_dir`).

    ``clips`` keeps only the clips of these names (CMU stems, synthetic names); an unknown name
    is an error. ``tracker_options`` go to the registry (e.g. ``{"seed": 1}`` for the sampling
    tracker). With ``results`` (a JSON-lines file) each run is appended as it finishes and the runs
    already there are not run again, so a killed benchmark resumes. ``progress(done, total,
    run)`` is called before each run. Top-level keys: ``success_rate``, ``mpjpe_mm``,
    ``max_pelvis_error_deg``, ``max_torso_error_deg``, ``max_head_offset_error_m``,
    ``max_root_height_error_m``, ``contact_agreement``, ``bounds``, ``wall_s_per_motion_s``,
    ``cpu_s_per_motion_s``, ``train_wall_s``, ``tracker``, ``options``, ``checkpoint``,
    ``by_scene``, ``by_source``, ``runs``."""
    from freemotion.paths import cmu_dir as shared_cmu_dir
    from freemotion.tracking.bench import clip_scene, measure_run, posture_summary
    from freemotion.tracking.registry import make_tracker

    options = dict(tracker_options or {})
    opts = {"policy": policy, **options} if tracker == "controlvae" else options
    trk = make_tracker(tracker, **opts)
    scenes = [Scene.parse(s) for s in (BENCH_SCENES if terrain else BENCH_SCENES[:1])]
    cmu = cmu_dir if cmu_dir is not None else shared_cmu_dir()
    plan = []
    for source, clip in bench_clips(cmu, max_clips, clips):
        # A clip recorded in a world (a chair) runs in that world only.
        own = clip_scene(clip.meta.get("name", ""), cmu) if source == "cmu" else None
        plan += [(source, clip, sc) for sc in ([own] if own is not None else scenes)]
    config = {"tracker": tracker, "options": options}
    path = Path(results) if results is not None else None
    done = {(r["clip"], r["scene"]): r for r in (_read_results(path, config) if path else [])}
    runs = []
    for i, (source, clip, sc) in enumerate(plan):
        key = (clip.meta.get("name", ""), sc.type)
        if key in done:
            runs.append(done[key])
            continue
        if progress:
            progress(i, len(plan), f"{key[0]} on {key[1]}")
        row = {"clip": key[0], "source": source, **measure_run(trk, clip, sc), **config}
        runs.append(row)
        if path is not None:
            with path.open("a", encoding="utf-8") as f:
                f.write(json.dumps(row) + "\n")
                f.flush()
                os.fsync(f.fileno())
    if progress:
        progress(len(plan), len(plan), "")
    motion = sum(r["motion_s"] for r in runs)
    counters = getattr(trk, "counters", {})
    out = {
        "tracker": tracker,
        "options": options,
        "checkpoint": str(getattr(trk, "path", "")),
        **{k: v for k, v in _summary(runs).items() if k != "runs"},
        "wall_s_per_motion_s": sum(r["wall_s"] for r in runs) / max(motion, 1e-9),
        "cpu_s_per_motion_s": (sum(r["cpu_s_per_motion_s"] * r["motion_s"] for r in runs)
                               / max(motion, 1e-9)),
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
