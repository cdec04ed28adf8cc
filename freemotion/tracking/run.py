"""One tracking run written to a folder (what ``freemotion track`` does).

:func:`track_to_folder` reads the reference (a clip file or ``synthetic:NAME``), builds the
scene and the tracker, tracks, and writes ``motion.npz``, ``motion.bvh``, ``tracking.mp4``
(reference left, simulation right; ``.gif`` where no MP4 encoder is found) and
``metrics.json`` (:meth:`TrackReport.to_dict`).
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from freemotion.tracking.base import Tracker

if TYPE_CHECKING:
    from freemotion.motion.clip import Clip
    from freemotion.physics.scene import Scene

#: ``progress(stage, done, total)``: a stage of the run (a line for the user), what is done of
#: it and out of how much (None while unknown).
StageProgress = Callable[[str, int, int | None], None]


@dataclass(frozen=True)
class TrackOptions:
    """How to track: the tracker (a name of :mod:`freemotion.tracking.registry` or ``auto``),
    the sampling tracker's options (None: its defaults), the learned tracker's checkpoint, and
    the video."""

    tracker: str = "auto"
    #: Sampling tracker: samples per CEM iteration (twice that in hard windows).
    samples: int | None = None
    #: Sampling tracker: planning horizon (s).
    horizon: float | None = None
    #: Sampling tracker: knot noise (rad).
    noise: float | None = None
    #: Sampling tracker: CEM iterations.
    iterations: int | None = None
    #: Sampling tracker: random seed.
    seed: int | None = None
    #: controlvae tracker: checkpoint (None: the shipped one).
    policy: Path | None = None
    #: Write the side-by-side video.
    video: bool = True
    #: Video: pixels per side of each half.
    video_size: int = 384

    def tracker_options(self, resolved: str) -> dict[str, Any]:
        """The options given for the tracker ``resolved`` (others' options are ignored)."""
        if resolved == "controlvae":
            return {"policy": self.policy} if self.policy is not None else {}
        if resolved != "sampling":
            return {}
        given = dict(samples=self.samples, horizon=self.horizon, noise=self.noise,
                     iterations=self.iterations, seed=self.seed)
        return {k: v for k, v in given.items() if v is not None}

    def make_tracker(self) -> Tracker:
        """The tracker to run; raises :class:`~freemotion.tracking.base.TrackerError`."""
        from freemotion.tracking.registry import make_tracker, resolve_tracker

        name = resolve_tracker(self.tracker)
        return make_tracker(name, **self.tracker_options(name))


@dataclass(frozen=True)
class TrackReport:
    """How a run went: what ``metrics.json`` holds (:meth:`to_dict`) and where it was written.

    ``metrics`` is :func:`freemotion.tracking.metrics.clip_metrics` of the reference and the
    tracked clip; ``success`` is the tracker's verdict and those metrics' together; ``wall_s``,
    ``cpu_s`` and ``motion_s`` are the run's wall seconds, CPU seconds (all the process's
    threads) and simulated seconds of motion; ``scene`` the
    scene as a dict; ``video`` the video's file name (None when not written)."""

    out: Path
    metrics: dict[str, Any]
    success: bool
    tracker: str
    reason: str
    wall_s: float
    motion_s: float
    wall_s_per_motion_s: float
    cpu_s: float
    cpu_s_per_motion_s: float
    scene: dict[str, Any]
    video: str | None
    #: Remarks for the user about the run (none are made so far; the key stays in the file).
    notes: tuple[str, ...] = ()

    @property
    def mpjpe_mm(self) -> float:
        """Global mean per-joint position error (mm)."""
        return float(self.metrics["mpjpe_mm"])

    @property
    def mpjpe_local_mm(self) -> float:
        """Root-relative mean per-joint position error (mm)."""
        return float(self.metrics["mpjpe_local_mm"])

    def to_dict(self) -> dict[str, Any]:
        """The ``metrics.json`` object: the metrics, then the run's fields (``success``
        replaces the metrics' own in place)."""
        out = dict(self.metrics)
        out.update(success=self.success, tracker=self.tracker, reason=self.reason,
                   wall_s=self.wall_s, motion_s=self.motion_s,
                   wall_s_per_motion_s=self.wall_s_per_motion_s, cpu_s=self.cpu_s,
                   cpu_s_per_motion_s=self.cpu_s_per_motion_s, scene=self.scene,
                   video=self.video, notes=list(self.notes))
        return out


def track_to_folder(clip: str | Path, out: str | Path, *, scene: str | None = None,
                    options: TrackOptions = TrackOptions(),
                    progress: StageProgress | None = None) -> TrackReport:
    """Track ``clip`` (a ``.npz``/``.bvh`` file or ``synthetic:NAME``) in ``scene`` (a scene
    file, a type name, None for flat ground) and write the run into the folder ``out``.

    Bad input raises before anything is written: :class:`~freemotion.errors.InputError` (the
    clip), :class:`~freemotion.physics.scene.SceneError` (the scene),
    :class:`~freemotion.tracking.base.TrackerError` (the tracker or its options)."""
    from freemotion.motion.export_bvh import export_bvh
    from freemotion.physics.scene import Scene
    from freemotion.tracking.metrics import clip_metrics
    from freemotion.tracking.synthetic import clip_from_spec

    report = progress or (lambda stage, done, total: None)
    ref = clip_from_spec(clip)
    sc = Scene.parse(scene)
    trk = options.make_tracker()
    stage = f"tracking {ref.duration:.1f} s ({options.tracker})"
    report(stage, 0, None)
    res = trk.track(ref, sc, progress=lambda done, total: report(stage, done, total))
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    res.clip.save(out / "motion.npz")
    export_bvh(res.clip, out / "motion.bvh")
    video = None
    if options.video:
        video = _write_video(ref, res.clip, out / "tracking.mp4", sc, options.video_size,
                             report).name
    metrics = clip_metrics(ref, res.clip)
    run = TrackReport(out=out, metrics=metrics, success=bool(res.success and metrics["success"]),
                      tracker=options.tracker, reason=res.reason, wall_s=res.wall_s,
                      motion_s=res.motion_s, wall_s_per_motion_s=res.wall_s_per_motion_s,
                      cpu_s=res.cpu_s, cpu_s_per_motion_s=res.cpu_s_per_motion_s,
                      scene=sc.to_dict(), video=video)
    (out / "metrics.json").write_text(json.dumps(run.to_dict(), indent=2))
    return run


def _write_video(ref: Clip, tracked: Clip, path: Path, scene: Scene, size: int,
                 report: StageProgress) -> Path:
    """The side-by-side video (reference left), ``size`` pixels per side of each half."""
    from freemotion.motion.side_by_side import export_side_by_side

    stage, total = f"rendering {path.name}", ref.num_frames
    done = 0

    def frame() -> None:
        nonlocal done
        done += 1
        report(stage, done, total)

    report(stage, 0, total)
    return export_side_by_side(ref, tracked, path, parts=scene.parts(), width=size,
                               height=size, on_frame=frame)


__all__ = ["StageProgress", "TrackOptions", "TrackReport", "track_to_folder"]
