"""The stages of a run, one function each, over a run folder: :func:`keyframes`,
:func:`interpolate`, :func:`track`, :func:`export` and :func:`view`.

Each stage saves its outputs and ``report.json`` before the next starts. With
``StageContext.resume`` a stage whose outputs are finished is not redone: it reads them back
(see :mod:`freemotion.pipeline.run_folder`). What each one checks:

==============  ===========================================================================
keyframes       ``keyframes.json`` ended ("Done" or the limit); an interrupted one is
                continued by the agents, which skip the model requests already answered
interpolation   ``motion_kinematic.npz`` not older than ``keyframes.json``, same frame rate,
                same interpolation method and contact clean-up (``report.motion_filling``)
tracking        ``motion_tracked.npz`` and ``tracking.json`` not older than the kinematic clip,
                made by the same tracker (and in the same scene, when the last report says)
exports         ``motion.npz``, BVH, HumanML3D and SMPL not older than the clips, the same
                motion source, tracker and scene as the last report, which holds the metrics
preview         the video not older than ``motion.npz``
viewer          ``viewer.html`` not older than the clips and keyframes, same tracker and scene
==============  ===========================================================================

A stage that is skipped keeps the time it took when it ran (``report.stages``).
"""

from __future__ import annotations

import json
import shutil
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from freemotion.atomic import atomic_path, write_text
from freemotion.motion.clip import Clip
from freemotion.pipeline.report import (
    NO_TRACKER,
    MotionFilling,
    MotionSource,
    PlausibilityReport,
    RunReport,
    TrackingReport,
)
from freemotion.pipeline.run_folder import (
    KEYFRAMES,
    KINEMATIC,
    MOTION,
    OUTPUTS,
    STATE,
    TRACKED,
    TRACKING,
    PipelineError,
    RunFolder,
)
from freemotion.progress import Progress, ProgressEvent, ProgressKind, ignore

if TYPE_CHECKING:  # pragma: no cover
    from freemotion.agents.director import SegmentRecord
    from freemotion.agents.session import KeyframeRun
    from freemotion.body.mjcf import ModelParts
    from freemotion.physics.scene import Scene
    from freemotion.viewer import KeyframeInfo, SegmentMark

#: Side of the preview video and of the viewer's keyframe pictures (px).
PREVIEW_PX = 384
KEYFRAME_PICTURE_PX = 256
#: The export stage's files (names in ``OUTPUTS``), written in every run.
EXPORTS = ("bvh", "glb", "humanml3d", "smpl", "smpl_yup")


@dataclass
class StageContext:
    """What every stage of one run shares: the folder, the report being written, the report
    found there when resuming (None otherwise or when there was none), whether finished stages
    are read back instead of redone, and the progress callback."""

    folder: RunFolder
    report: RunReport
    previous: RunReport | None = None
    resume: bool = False
    progress: Progress = ignore

    def same_settings(self) -> bool:
        """True when the last report ran the same tracker in the same scene as this one."""
        p = self.previous
        return p is not None and p.tracker == self.report.tracker and p.scene == self.report.scene


@dataclass(frozen=True)
class KeyframeRequest:
    """The keyframe stage's settings (see :func:`freemotion.agents.generate_keyframes`)."""

    instruction: str
    llm: Any = None
    max_keyframes: int | None = None
    commands_per_part: int | None = None
    seed: int | None = None
    temperature: float | None = None
    ablation: str | None = None
    task: str | None = None
    no_cache: bool = False
    #: Side of the agents' pictures in px (None: the agents' default, 512).
    image_size: int | None = None
    #: The director: True, False (the paper's single pass) or None (when the instruction puts
    #: several parts in order).
    director: bool | None = None
    #: Latest pictures the designer's conversation keeps (None: the agents' default, 2).
    designer_images: int | None = None


class _Stage:
    """Handed to a stage's body: ``skip()`` says its outputs were read back, not made."""

    def __init__(self) -> None:
        self.skipped = False

    def skip(self) -> None:
        self.skipped = True


@contextmanager
def _stage(ctx: StageContext, name: str) -> Iterator[_Stage]:
    """Time the stage ``name`` into the report, then save ``report.json``."""
    ctx.progress(ProgressEvent(name, ProgressKind.STAGE))
    stage = _Stage()
    t0 = time.perf_counter()
    yield stage
    if not (stage.skipped and name in ctx.report.stages):
        ctx.report.stages[name] = time.perf_counter() - t0
    ctx.folder.write_report(ctx.report)


def keyframes(ctx: StageContext, request: KeyframeRequest,
              parts: ModelParts | None = None) -> KeyframeRun:
    """Instruction → keyframes with the MLLM agents (designer and animator), rendering the
    scene ``parts`` around the humanoid. Fills ``model``, ``agents`` and ``notice``."""
    from freemotion.agents.session import KeyframeRun, generate_keyframes

    with _stage(ctx, "keyframes") as stage:
        if ctx.resume and ctx.folder.keyframes_done():
            run = KeyframeRun.load(ctx.folder.path)
            stage.skip()
        else:
            run = generate_keyframes(
                request.instruction, llm=request.llm, out_dir=ctx.folder.path,
                max_keyframes=request.max_keyframes, commands_per_part=request.commands_per_part,
                seed=request.seed, temperature=request.temperature, ablation=request.ablation,
                task=request.task, image_size=request.image_size, director=request.director,
                designer_images=request.designer_images,
                resume=ctx.resume and ctx.folder.exists(STATE), no_cache=request.no_cache,
                scene=parts, progress=ctx.progress)
        if run.notice:
            ctx.report.notice = run.notice
        ctx.report.model = run.model
        ctx.report.agents = run.report
        ctx.report.segments = list(run.segments)
    return run


def interpolate(ctx: StageContext, run: KeyframeRun, fps: float = 20.0,
                filling: MotionFilling | None = None, scene: Scene | None = None) -> Clip:
    """Keyframes → the kinematic clip at ``fps`` (``motion_kinematic.npz``): interpolated as
    ``filling`` says (default: smooth, with the contact clean-up over the ``scene``'s surfaces,
    flat ground when None). Fills ``motion_filling``."""
    from freemotion.motion.contacts import airborne_keyframes, clean_contacts
    from freemotion.motion.interpolate import interpolate_keyframes

    filling = filling or MotionFilling()
    folder = ctx.folder
    previous = ctx.previous.motion_filling if ctx.previous is not None else None
    ctx.report.motion_filling = filling
    surface = scene.surface_under if scene is not None else None
    with _stage(ctx, "interpolation") as stage:
        if len(run.keyframes) < 2:
            raise PipelineError("the designer produced no keyframe after the start pose; "
                                "nothing to interpolate (see transcript.jsonl)")
        # A run from before the setting was recorded was made the paper's way, without clean-up.
        same = (previous or MotionFilling("linear", False)) == filling
        if ctx.resume and same and folder.up_to_date([KINEMATIC], [KEYFRAMES]):
            saved = Clip.load(folder / KINEMATIC)
            if abs(saved.fps - fps) < 1e-9:
                stage.skip()
                return saved
        times = run.times_s
        intervals = [float(b - a) for a, b in zip(times[:-1], times[1:], strict=True)]
        kinematic = interpolate_keyframes(run.poses, intervals, fps=fps,
                                          meta={"instruction": ctx.report.instruction,
                                                "source": "keyframes"},
                                          method=filling.interpolation,
                                          airborne=airborne_keyframes(run.poses, surface))
        if filling.contact_cleanup:
            kinematic, _ = clean_contacts(kinematic, surface)
        kinematic.save(folder / KINEMATIC)
    return kinematic


def track(ctx: StageContext, kinematic: Clip, scene: Scene, tracker: str,
          options: dict[str, Any] | None = None) -> Clip | None:
    """The kinematic clip → the simulated clip (``motion_tracked.npz``, ``tracking.json``),
    tracked in ``scene`` by the registry's tracker ``tracker`` (a resolved name, ``none`` for
    no tracking) built with ``options``. Fills ``tracking``. Returns the tracked clip (up to
    its failure, if it failed) or None without tracking."""
    folder = ctx.folder
    with _stage(ctx, "tracking") as stage:
        if tracker == NO_TRACKER:
            ctx.report.tracking = TrackingReport.none()
            return None
        if ctx.resume and folder.up_to_date([TRACKED, TRACKING], [KINEMATIC]) and (
                ctx.previous is None or ctx.previous.scene == ctx.report.scene):
            saved = TrackingReport.from_dict(json.loads((folder / TRACKING).read_text()))
            if saved.tracker == tracker:
                ctx.report.tracking = saved
                stage.skip()
                return Clip.load(folder / TRACKED)
        from freemotion.tracking.metrics import tracking_metrics
        from freemotion.tracking.registry import make_tracker

        def windows(done: int, total: int) -> None:
            ctx.progress(ProgressEvent("tracking", ProgressKind.WINDOWS, done=done, total=total))

        result = make_tracker(tracker, **(options or {})).track(kinematic, scene,
                                                                progress=windows)
        tracked = result.clip
        metrics = tracking_metrics(kinematic, tracked)
        # The run fails where the tracker gave up or, tracked to the end, where the posture
        # first left its bounds; the reason is the tracker's or the metrics' own.
        failed = next((f for f in (result.failed_frame, metrics["failed_frame"],
                                   metrics["posture_failed_frame"]) if f is not None), None)
        metrics.update(success=bool(result.success and metrics["success"]), tracker=tracker,
                       reason=result.reason or metrics["failure"],
                       failed_frame=None if result.success and metrics["success"] else failed,
                       wall_s_per_motion_s=result.wall_s_per_motion_s,
                       cpu_s_per_motion_s=result.cpu_s_per_motion_s)
        tracked.meta.update(instruction=ctx.report.instruction, source=f"tracked:{tracker}")
        tracked.save(folder / TRACKED)
        write_text(folder / TRACKING, json.dumps(metrics, indent=2, default=float))
        ctx.report.tracking = TrackingReport.from_dict(metrics)
    return tracked


def export(ctx: StageContext, kinematic: Clip, tracked: Clip | None) -> dict[str, Path]:
    """The motion (``motion.npz``) and its exports (BVH, glTF, HumanML3D joints, AMASS SMPL-H,
    SMPL Y-up) and the
    plausibility metrics of both clips. The motion is the tracked clip when tracking
    succeeded; a failed (shortened) simulation is kept beside it, but the exports keep the full
    kinematic motion and ``motion_source`` says so. Returns output name → path."""
    folder = ctx.folder
    report = ctx.report
    source = MotionSource.of(report.tracking)
    if tracked is None and source is MotionSource.TRACKED:
        raise PipelineError("tracking succeeded but no tracked clip was given to export")
    report.motion_source = source
    motion = tracked if tracked is not None and source is MotionSource.TRACKED else kinematic
    paths = {"kinematic": folder / KINEMATIC, "motion": folder / MOTION}
    if tracked is not None:
        paths["tracked"] = folder / TRACKED
    files = {name: folder / OUTPUTS[name] for name in EXPORTS}
    with _stage(ctx, "exports") as stage:
        prev = ctx.previous
        inputs = [KINEMATIC] + ([TRACKED] if tracked is not None else [])
        if ctx.resume and ctx.same_settings() and prev is not None and \
                prev.plausibility is not None and \
                prev.motion_source_text == report.motion_source_text and \
                folder.up_to_date([MOTION, *(p.name for p in files.values())], inputs):
            report.plausibility = prev.plausibility
            stage.skip()
            return {**paths, **files}
        from freemotion.motion.export_bvh import export_bvh
        from freemotion.motion.export_gltf import export_gltf
        from freemotion.motion.export_humanml3d import export_humanml3d
        from freemotion.motion.export_smpl import export_amass, export_smpl_yup
        from freemotion.motion.metrics import plausibility

        with atomic_path(folder / MOTION) as tmp:
            shutil.copyfile(folder / (TRACKED if source is MotionSource.TRACKED else KINEMATIC),
                            tmp)
        # From the file as written: the same values in memory can round differently in their
        # last bit (array layout), and a resumed run must export the same bytes.
        motion = Clip.load(folder / MOTION)
        paths["bvh"] = export_bvh(motion, files["bvh"])
        paths["glb"] = export_gltf(motion, files["glb"])
        paths["humanml3d"] = export_humanml3d(motion, files["humanml3d"])
        paths["smpl"] = export_amass(motion, files["smpl"])
        paths["smpl_yup"] = export_smpl_yup(motion, files["smpl_yup"])
        report.plausibility = PlausibilityReport(
            plausibility(kinematic), plausibility(tracked) if tracked is not None else None)
    return paths


def view(ctx: StageContext, run: KeyframeRun, kinematic: Clip, tracked: Clip | None,
         parts: ModelParts | None = None, *, preview: bool = True) -> dict[str, Path]:
    """A preview video of the motion (``preview.mp4``; GIF where ffmpeg is missing) when
    ``preview``, and the offline viewer (``viewer.html``: kinematic and tracked clips, the
    keyframes with their pictures) in the scene ``parts``. Returns output name → path."""
    folder = ctx.folder
    paths: dict[str, Path] = {}
    if preview:
        with _stage(ctx, "preview") as stage:
            name = folder.preview_file()
            if ctx.resume and name is not None and folder.up_to_date([name], [MOTION]):
                paths["preview"] = folder / name
                stage.skip()
            else:
                from freemotion.motion.video import export_video
                from freemotion.render import Renderer

                motion = tracked if ctx.report.tracked and tracked is not None else kinematic
                paths["preview"] = export_video(
                    motion, folder / OUTPUTS["preview"], width=PREVIEW_PX, height=PREVIEW_PX,
                    progress=False, renderer=lambda w, h: Renderer(w, h, parts=parts))
    with _stage(ctx, "viewer") as stage:
        viewer = folder / OUTPUTS["viewer"]
        inputs = [KINEMATIC, KEYFRAMES] + ([TRACKED] if tracked is not None else [])
        if ctx.resume and ctx.same_settings() and folder.up_to_date([viewer.name], inputs):
            stage.skip()
            paths["viewer"] = viewer
        else:
            from freemotion.viewer import write_viewer

            clips = {"kinematic": kinematic}
            if tracked is not None:
                clips["tracked"] = tracked
            paths["viewer"] = write_viewer(viewer, clips=clips, parts=parts,
                                           keyframes=keyframe_infos(run, parts),
                                           segments=segment_marks(ctx.report.segments),
                                           title=ctx.report.instruction)
    return paths


def keyframe_infos(run: KeyframeRun, parts: ModelParts | None,
                   size: int = KEYFRAME_PICTURE_PX) -> list[KeyframeInfo]:
    """Keyframe markers for the viewer: time, texts and a picture of each keyframe's pose."""
    from freemotion.render import CameraState, Renderer
    from freemotion.viewer import KeyframeInfo

    infos = []
    with Renderer(size, size, parts=parts) as renderer:
        for k in run.keyframes:
            details = k.spec.readable_details() if k.spec is not None else {}
            infos.append(KeyframeInfo(k.time_s, k.description, details,
                                      renderer.render_png(k.pose, CameraState()), index=k.index))
    return infos


def segment_marks(segments: list[SegmentRecord]) -> list[SegmentMark]:
    """The viewer's marks of the director's sub-motions (none for a single pass)."""
    from freemotion.viewer import SegmentMark

    if len(segments) < 2:
        return []
    return [SegmentMark(g.segment.index, g.segment.instruction, g.start_s, g.end_s)
            for g in segments]
