"""The Python door: ``freemotion.generate(text, ...) -> Result`` and ``freemotion.load(DIR)``.

``generate`` runs the whole pipeline of the paper and writes, into one run folder:

============================  ==============================================================
``keyframes.json``            per keyframe: the designer's spec, the final pose, the interval
``transcript.jsonl``          every model request and response (see docs/agents.md)
``images/``                   the pictures the agents looked at
``prompts/``                  the exact prompt templates used
``motion_kinematic.npz``      the interpolated keyframes (20 fps, :class:`~freemotion.motion.clip.Clip`)
``motion.npz``                the clip to use: the tracked one when tracking succeeded, else the
                              kinematic one (``report.json`` says which, and why)
``motion_tracked.npz``        the simulated clip as tracked (up to the failure, if it failed)
``tracking.json``             tracking metrics (success, MPJPE, failure frame and reason)
``motion.bvh``                BVH of ``motion.npz`` (Y-up, metres)
``motion_humanml3d.npy``      (T, 22, 3) joints, Y-up, 20 fps
``motion_smpl.npz``           SMPL-style parameters (AMASS layout)
``preview.mp4``               a rendered preview of ``motion.npz`` (GIF where ffmpeg is missing)
``viewer.html``               one offline file: 3D view, kinematic vs tracked, keyframes
``report.json``               stage timings, model calls and tokens, tracking and plausibility
============================  ==============================================================

Every stage saves its output before the next starts; ``resume=True`` skips finished stages (and
the agents skip finished model requests).
"""

from __future__ import annotations

import json
import shutil
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

from freemotion.motion.clip import Clip

#: The run folder's files, named once.
KINEMATIC = "motion_kinematic.npz"
MOTION = "motion.npz"
TRACKED = "motion_tracked.npz"
TRACKING = "tracking.json"
REPORT = "report.json"
OUTPUTS = {
    "bvh": "motion.bvh",
    "humanml3d": "motion_humanml3d.npy",
    "smpl": "motion_smpl.npz",
    "preview": "preview.mp4",
    "viewer": "viewer.html",
}


class PipelineError(RuntimeError):
    """A stage of the pipeline that cannot run (bad tracker name, unreadable run folder)."""


@dataclass
class Result:
    """A finished (or loaded) run: its folder, keyframes, clips, report and output paths."""

    directory: Path
    instruction: str
    kinematic: Clip
    tracked: Clip | None
    report: dict[str, Any]
    paths: dict[str, Path] = field(default_factory=dict)

    @property
    def motion(self) -> Clip:
        """The clip to use (``motion.npz``): the tracked one when tracking succeeded."""
        ok = self.tracked is not None and bool(self.report.get("tracking", {}).get("success"))
        return self.tracked if ok else self.kinematic


def _stage(report: dict, name: str, say: Callable[[str, str], None]):
    class _Timer:
        def __enter__(self):
            say(name, "")
            self.t0 = time.perf_counter()
            return self

        def __exit__(self, *exc):
            report.setdefault("stages", {})[name] = {"seconds": time.perf_counter() - self.t0}
            return False

    return _Timer()


def _keyframe_infos(run, parts, size: int = 256):
    """Keyframe markers for the viewer: time, texts and a picture of each keyframe's pose."""
    from freemotion.render import CameraState, Renderer
    from freemotion.viewer import KeyframeInfo

    infos = []
    with Renderer(size, size, parts=parts) as renderer:
        for k in run.keyframes:
            details = k.spec.to_dict() if k.spec is not None else {}
            details = {key: str(v) for key, v in details.items() if v not in (None, "")}
            infos.append(KeyframeInfo(k.time_s, k.description, details,
                                      renderer.render_png(k.pose, CameraState())))
    return infos


def generate(
    text: str,
    *,
    llm: Any = None,
    scene: Any = None,
    out: str | Path | None = None,
    tracker: str = "auto",
    resume: bool = False,
    max_keyframes: int | None = None,
    commands_per_part: int | None = None,
    seed: int | None = None,
    temperature: float | None = None,
    ablation: str | None = None,
    task: str | None = None,
    fps: float = 20.0,
    no_cache: bool = False,
    preview: bool = True,
    policy: str | Path | None = None,
    tracker_options: dict[str, Any] | None = None,
    progress: Callable[[str, str], None] | None = None,
) -> Result:
    """Instruction → keyframes (MLLM agents) → 20 fps clip → physics tracking → exports.

    Args:
        text: the instruction, e.g. ``"a person walks forward"``.
        llm: a model spec (``openai:gpt-4o``, ``anthropic:…``, ``ollama:…``, ``replay:DIR``,
            ``human``, ``builtin``), a :class:`~freemotion.llm.ChatModel`, or None for the
            configured model (the builtin planner when none is configured).
        scene: a :class:`~freemotion.physics.scene.Scene`, a scene file, a scene type name, or
            None for flat ground.
        out: the run folder (default ``runs/<timestamp>``).
        tracker: a name of :func:`freemotion.tracking.registry.tracker_names`: ``auto`` (the
            recommended tracker), ``sampling``, ``pd``, ``controlvae`` (the learned tracker, with
            ``policy`` or the shipped checkpoint) or ``none``.
        resume: continue an interrupted run in ``out``.
        tracker_options: keyword options of the tracker, over the registry's defaults
            (:data:`freemotion.tracking.registry.TRACKERS`).
        progress: called as ``progress(stage, line)`` while running.
    Returns:
        the :class:`Result`; everything is also on disk in ``out``.
    """
    from freemotion.agents.session import KeyframeRun, generate_keyframes
    from freemotion.motion.interpolate import interpolate_keyframes
    from freemotion.physics.scene import Scene

    say = progress or (lambda stage, line: None)
    folder = Path(out) if out is not None else Path("runs") / time.strftime("%Y%m%d-%H%M%S")
    if folder.exists() and any(folder.iterdir()) and not resume:
        raise PipelineError(f"{folder} already holds files; pass resume=True (--resume) to "
                            "continue that run, or choose another folder")
    folder.mkdir(parents=True, exist_ok=True)
    from freemotion.tracking.registry import TrackerError, resolve_tracker

    try:
        tracker_name = resolve_tracker(tracker)
    except TrackerError as e:
        raise PipelineError(str(e)) from None
    scene_obj = Scene.parse(scene)
    parts = scene_obj.parts()
    report: dict[str, Any] = {"instruction": text, "scene": scene_obj.to_dict(),
                              "tracker": tracker_name}
    if resume and (folder / REPORT).exists():
        report.update({k: v for k, v in json.loads((folder / REPORT).read_text()).items()
                       if k == "stages"})

    # 1. keyframes (the agents save every step; a finished run is read back)
    with _stage(report, "keyframes", say):
        done = (folder / "keyframes.json").exists() and (folder / "state.json").exists() and \
            json.loads((folder / "keyframes.json").read_text()).get("stop_reason") not in (
                None, "", "running")  # "running": a checkpoint of an interrupted stage
        if resume and done:
            run = KeyframeRun.load(folder)
        else:
            has_state = (folder / "state.json").exists()
            run = generate_keyframes(
                text, llm=llm, out_dir=folder, max_keyframes=max_keyframes,
                commands_per_part=commands_per_part, seed=seed, temperature=temperature,
                ablation=ablation, task=task, resume=resume and has_state, no_cache=no_cache,
                scene=parts, progress=lambda line: say("keyframes", line))
        if run.notice:
            report["notice"] = run.notice
        report["model"] = run.model
        report["agents"] = run.report

    # 2. interpolation
    with _stage(report, "interpolation", say):
        times = run.times_s
        intervals = [float(b - a) for a, b in zip(times[:-1], times[1:])]
        if len(run.keyframes) < 2:
            raise PipelineError("the designer produced no keyframe after the start pose; "
                                "nothing to interpolate (see transcript.jsonl)")
        kinematic = interpolate_keyframes(run.poses, intervals, fps=fps,
                                          meta={"instruction": text, "source": "keyframes"})
        kinematic.save(folder / KINEMATIC)

    # 3. physics tracking
    tracked: Clip | None = None
    with _stage(report, "tracking", say):
        if tracker_name == "none":
            report["tracking"] = {"tracker": "none"}
        elif resume and (folder / TRACKED).exists() and (folder / TRACKING).exists():
            tracked = Clip.load(folder / TRACKED)
            report["tracking"] = json.loads((folder / TRACKING).read_text())
        else:
            from freemotion.tracking.metrics import tracking_metrics
            from freemotion.tracking.registry import make_tracker

            options = dict(tracker_options or {})
            if tracker_name == "controlvae" and policy:
                options["policy"] = policy
            result = make_tracker(tracker_name, **options).track(kinematic, scene_obj)
            tracked = result.clip
            metrics = tracking_metrics(kinematic, tracked)
            metrics.update(tracker=tracker_name, reason=result.reason,
                           failed_frame=result.failed_frame,
                           wall_s_per_motion_s=result.wall_s_per_motion_s)
            tracked.meta.update(instruction=text, source=f"tracked:{tracker_name}")
            tracked.save(folder / TRACKED)
            (folder / TRACKING).write_text(json.dumps(metrics, indent=2, default=float))
            report["tracking"] = metrics

    # 4. exports: of the tracked clip when tracking succeeded; a failed (shortened) simulation
    # is kept beside it, but the exports keep the full kinematic motion and say so.
    ok = tracked is not None and bool(report["tracking"].get("success"))
    motion = tracked if ok else kinematic
    if tracker_name == "none":
        report["motion_source"] = "kinematic (no tracking requested)"
    elif ok:
        report["motion_source"] = "tracked"
    else:
        t = report["tracking"]
        report["motion_source"] = (f"kinematic (tracking failed at frame {t.get('failed_frame')}: "
                                   f"{t.get('reason', '')})")
    shutil.copyfile(folder / (TRACKED if ok else KINEMATIC), folder / MOTION)
    paths = {"kinematic": folder / KINEMATIC, "motion": folder / MOTION}
    if tracked is not None:
        paths["tracked"] = folder / TRACKED
    with _stage(report, "exports", say):
        from freemotion.motion.export_bvh import export_bvh
        from freemotion.motion.export_humanml3d import export_humanml3d
        from freemotion.motion.export_smpl import export_smpl
        from freemotion.motion.metrics import plausibility

        paths["bvh"] = export_bvh(motion, folder / OUTPUTS["bvh"])
        paths["humanml3d"] = export_humanml3d(motion, folder / OUTPUTS["humanml3d"])
        paths["smpl"] = export_smpl(motion, folder / OUTPUTS["smpl"])
        report["plausibility"] = {"kinematic": plausibility(kinematic)}
        if tracked is not None:
            report["plausibility"]["tracked"] = plausibility(tracked)
    if preview:
        with _stage(report, "preview", say):
            from freemotion.motion.video import export_video
            from freemotion.render import Renderer

            paths["preview"] = export_video(
                motion, folder / OUTPUTS["preview"], width=384, height=384, progress=False,
                renderer=lambda w, h: Renderer(w, h, parts=parts))
    with _stage(report, "viewer", say):
        from freemotion.viewer import write_viewer

        clips = {"kinematic": kinematic}
        if tracked is not None:
            clips["tracked"] = tracked
        paths["viewer"] = write_viewer(folder / OUTPUTS["viewer"], clips=clips, parts=parts,
                                       keyframes=_keyframe_infos(run, parts), title=text)
    report["outputs"] = {k: p.name for k, p in paths.items()}
    (folder / REPORT).write_text(json.dumps(report, indent=2, default=float))
    paths["report"] = folder / REPORT
    return Result(folder, text, kinematic, tracked, report, paths)


def load(directory: str | Path) -> Result:
    """Read a run folder written by :func:`generate` back."""
    folder = Path(directory)
    if not (folder / KINEMATIC).exists():
        raise PipelineError(f"{folder} is not a finished FreeMotion run (no {KINEMATIC}); "
                            "resume it with generate(..., resume=True)")
    report = json.loads((folder / REPORT).read_text()) if (folder / REPORT).exists() else {}
    kinematic = Clip.load(folder / KINEMATIC)
    tracked = None
    if (folder / TRACKING).exists() and (folder / TRACKED).exists():
        tracked = Clip.load(folder / TRACKED)
    paths = {k: folder / v for k, v in report.get("outputs", {}).items()}
    return Result(folder, report.get("instruction", kinematic.meta.get("instruction", "")),
                  kinematic, tracked, report, paths)
