"""One whole run: the stages of :mod:`freemotion.pipeline.stages` composed over a run folder.

:func:`generate` is ``freemotion.generate`` (the files it writes: :mod:`freemotion.api`);
:func:`load` reads a finished run folder back as a :class:`Result`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from freemotion.motion.clip import Clip
from freemotion.pipeline import stages
from freemotion.pipeline.report import RunReport
from freemotion.pipeline.run_folder import KINEMATIC, TRACKED, TRACKING, PipelineError, RunFolder
from freemotion.progress import Progress, ignore

__all__ = ["generate", "load", "Result"]


@dataclass
class Result:
    """A finished (or loaded) run: its folder, keyframes, clips, report and output paths."""

    directory: Path
    instruction: str
    kinematic: Clip
    tracked: Clip | None
    report: RunReport
    paths: dict[str, Path] = field(default_factory=dict)

    @property
    def motion(self) -> Clip:
        """The clip to use (``motion.npz``): the tracked one when tracking succeeded."""
        t = self.report.tracking
        ok = self.tracked is not None and t is not None and bool(t.success)
        return self.tracked if ok and self.tracked is not None else self.kinematic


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
    director: bool | None = None,
    image_size: int | None = None,
    designer_images: int | None = None,
    fps: float = 20.0,
    interpolation: str = "smooth",
    contact_cleanup: bool = True,
    no_cache: bool = False,
    preview: bool = True,
    policy: str | Path | None = None,
    tracker_options: dict[str, Any] | None = None,
    progress: Progress | None = None,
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
        director: plan the instruction's sub-motions first and design them one after another
            (True), never (False: the paper's single pass), or None: when the instruction puts
            several parts in order ("…, then …"). Up to 60 s of motion.
        image_size: side (px) of the pictures the agents see (default 512).
        designer_images: the latest pictures the designer's conversation keeps (default 2;
            0: every picture, as in the paper).
        interpolation: how keyframes are filled in, ``smooth`` (velocity-smooth, ballistic in
            flight) or ``linear`` (the paper's; :mod:`freemotion.motion.interpolate`).
        contact_cleanup: plant feet and hands and keep the body above the ground before
            tracking (:mod:`freemotion.motion.contacts`); recorded in ``report.json``, and a
            resumed run whose setting differs redoes the interpolation.
        tracker_options: keyword options of the tracker, over the registry's defaults
            (:data:`freemotion.tracking.registry.TRACKERS`).
        progress: told a :class:`~freemotion.progress.ProgressEvent` at each step (each stage,
            the agents' keyframes, body parts and commands, the tracker's control windows).
    Returns:
        the :class:`Result`; everything is also on disk in ``out``.
    """
    from freemotion.motion.interpolate import Interpolation, InterpolationError
    from freemotion.physics.scene import Scene
    from freemotion.tracking.registry import check_tracker_options, resolve_tracker

    # The request is checked before the folder is touched.
    tracker_name = resolve_tracker(tracker)  # a TrackerError (an InputError) when unknown
    if interpolation not in {m.value for m in Interpolation}:
        raise InterpolationError(f"unknown interpolation {interpolation!r}; use one of "
                                 f"{', '.join(m.value for m in Interpolation)}")
    filling = stages.MotionFilling(interpolation, bool(contact_cleanup))
    check_tracker_options(tracker_name, tracker_options)
    scene_obj = Scene.parse(scene)
    fresh = out is None or not Path(out).exists()  # this run makes the folder
    folder = RunFolder.open(out, resume=resume)
    try:
        with folder.locked():  # one run at a time in a folder
            parts = scene_obj.parts()
            spec = llm if isinstance(llm, str) else None  # a ChatModel object: not checked
            previous = folder.check_resume(text, scene_obj.to_dict(), spec) if resume else None
            report = RunReport(text, scene_obj.to_dict(), tracker_name,
                               stages=dict(previous.stages) if previous is not None else {})
            ctx = stages.StageContext(folder, report, previous, resume, progress or ignore)
            options = dict(tracker_options or {})
            if tracker_name == "controlvae" and policy:
                options["policy"] = policy

            request = stages.KeyframeRequest(
                text, llm=llm, max_keyframes=max_keyframes, commands_per_part=commands_per_part,
                seed=seed, temperature=temperature, ablation=ablation, task=task,
                no_cache=no_cache, director=director, image_size=image_size,
                designer_images=designer_images)
            run = stages.keyframes(ctx, request, parts)
            kinematic = stages.interpolate(ctx, run, fps, filling, scene_obj)
            tracked = stages.track(ctx, kinematic, scene_obj, tracker_name, options)
            paths = stages.export(ctx, kinematic, tracked)
            paths.update(stages.view(ctx, run, kinematic, tracked, parts, preview=preview))
            report.outputs = {k: p.name for k, p in paths.items()}
            paths["report"] = folder.write_report(report)
            return Result(folder.path, text, kinematic, tracked, report, paths)
    except BaseException:
        # A request refused before anything was written (an empty instruction, an unknown
        # model, a missing key) leaves no empty run folder behind.
        if fresh:
            folder.remove_if_empty()
        raise


def load(directory: str | Path) -> Result:
    """Read a run folder written by :func:`generate` back."""
    folder = RunFolder(Path(directory))
    if not folder.exists(KINEMATIC):
        raise PipelineError(f"{folder.path} is not a finished FreeMotion run (no {KINEMATIC}); "
                            "resume it with generate(..., resume=True)")
    kinematic = Clip.load(folder / KINEMATIC)
    report = folder.read_report() or RunReport(str(kinematic.meta.get("instruction", "")))
    tracked = None
    if folder.exists(TRACKING) and folder.exists(TRACKED):
        tracked = Clip.load(folder / TRACKED)
    paths = {k: folder / v for k, v in report.outputs.items()}
    return Result(folder.path, report.instruction, kinematic, tracked, report, paths)
