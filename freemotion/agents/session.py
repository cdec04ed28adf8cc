"""The keyframe stage of FreeMotion: designer and animator in turn until "Done" or the limit.

:func:`generate_keyframes` is what the end-to-end pipeline calls. It writes every output file
(see :mod:`freemotion.agents.store`) and saves a checkpoint after each finished step (the
designer's answer for a keyframe, each body part, each keyframe), so ``resume=True`` continues
an interrupted run without asking the model again for anything finished: poses, the designer's
conversation and the counters come back from ``state.json``, and answers given after the last
checkpoint are taken from the transcript for identical requests.
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from freemotion.agents import store as files
from freemotion.agents.animator import DEFAULT_COMMANDS_PER_PART, PROGRESS_STAGE, SubAnimator
from freemotion.agents.caller import ModelCaller, RunStats
from freemotion.agents.coordinates import format_joint_coordinates
from freemotion.agents.designer import INITIAL_DESCRIPTION, KeyframeDesigner, Turn
from freemotion.agents.director import (
    MAX_MOTION_S,
    Director,
    Segment,
    SegmentRecord,
    single_pass,
    wants_director,
)
from freemotion.agents.prompts import (
    ANIMATOR_PROMPT,
    DESIGNER_PROMPT,
    DIRECTOR_PROMPT,
    PromptTemplate,
    copy_prompts,
    load_prompt,
)
from freemotion.agents.spec import DesignDone, KeyframeSpec
from freemotion.agents.store import RunStore
from freemotion.body.kinematics import KinematicModel
from freemotion.body.mjcf import ModelParts
from freemotion.body.pose import Pose
from freemotion.body.skeleton import BODY_PART_ORDER
from freemotion.commands import Poser
from freemotion.errors import InputError
from freemotion.llm import (
    ChatModel,
    GenerationParams,
    ReplayModel,
    create_model,
    resolve_config,
    with_identity,
)
from freemotion.llm.prices import CostEstimate, price_for
from freemotion.progress import Progress, ProgressEvent, ProgressKind, ignore
from freemotion.render.identity import picture_identity
from freemotion.render.renderer import encode_png_fast

#: The paper's upper limit on designed keyframes is not given; 40 covers the builtin run from
#: standing to standing (38: it speeds up over three steps, brakes over three, four keyframes
#: a step), a real model's long motions, and stops one that never says Done.
DEFAULT_MAX_KEYFRAMES = 40
DEFAULT_IMAGE_SIZE = 512
#: Pictures the designer's conversation carries (the latest ones); the paper keeps them all.
DEFAULT_DESIGNER_IMAGES = 2
#: Shadow map of the pictures (texels): as large as the default picture side. Its size matters
#: little for the time, shadows themselves do: 0 (none) renders ~2x faster but hides how far
#: a foot is above the ground (bench/results/2026-12-23-agents.md).
DEFAULT_SHADOW_SIZE = 512
#: zlib level of the pictures (1: fast; the files are ~20 % larger than at 3).
PNG_COMPRESS_LEVEL = 1
ABLATIONS = ("no-body-part-descriptions", "no-visual-feedback")
#: What the animator is told after a command: ``grounded`` adds where the body meets the ground
#: and the scene (under it, off it, balance); ``plain`` is the feedback of runs recorded
#: before, which a run.json without the setting had.
FEEDBACK_STYLES = ("grounded", "plain")
DEFAULT_FEEDBACK = "grounded"
#: How the animator's answers are read: ``tolerant`` (spellings, units, fences, several
#: support points per limb) or ``strict``, the parser of runs recorded before.
PARSERS = ("tolerant", "strict")
DEFAULT_PARSER = "tolerant"
#: How the pose commands' IK measures a step (:class:`~freemotion.body.ik.PositionIK`):
#: ``range_scaled`` in each hinge's share of its range (a knee flexes rather than twist) or
#: ``plain`` radians, the IK of runs recorded before.
IK_MODES = ("range_scaled", "plain")
DEFAULT_IK = "range_scaled"
#: Settings a run.json recorded before they existed had, as they were then.
_LEGACY_SETTINGS: dict[str, Any] = {"feedback": "plain", "parser": "strict", "director": False,
                                     "designer_images": 0, "shadow_size": 1024, "ik": "plain"}
#: Settings that decide the prompts' wording and how answers are read: an in-order replay uses
#: today's.
_PROMPT_SETTINGS = ("feedback", "parser", "designer_prompt", "animator_prompt")
KEYFRAMES_FORMAT = "freemotion.keyframes/1"
STATE_FORMAT = "freemotion.keyframe_state/1"
REPORT_FORMAT = "freemotion.keyframe_report/1"


class SessionError(InputError):
    """Bad settings, or a run folder that cannot be resumed."""


@dataclass(frozen=True)
class KeyframeSettings:
    """Everything that decides a run's requests (recorded in ``run.json``)."""

    instruction: str
    max_keyframes: int = DEFAULT_MAX_KEYFRAMES
    commands_per_part: int = DEFAULT_COMMANDS_PER_PART
    seed: int | None = 0
    temperature: float | None = None
    max_tokens: int = 4096
    ablation: str | None = None
    task: str | None = None
    image_size: int = DEFAULT_IMAGE_SIZE
    #: The director: True always, False never (the paper's single pass), None (auto) when the
    #: instruction puts parts in order (:func:`~freemotion.agents.director.wants_director`).
    director: bool | None = None
    #: Latest pictures the designer's conversation carries (0: all, as in the paper).
    designer_images: int = DEFAULT_DESIGNER_IMAGES
    designer_prompt: str = DESIGNER_PROMPT
    animator_prompt: str = ANIMATOR_PROMPT
    director_prompt: str = DIRECTOR_PROMPT
    #: Shadow map side of the pictures (texels; 0: no shadows).
    shadow_size: int = DEFAULT_SHADOW_SIZE
    feedback: str = DEFAULT_FEEDBACK
    parser: str = DEFAULT_PARSER
    ik: str = DEFAULT_IK

    def __post_init__(self) -> None:
        if not self.instruction or not self.instruction.strip():
            raise SessionError("the instruction is empty; say what the humanoid should do")
        if self.max_keyframes < 1:
            raise SessionError(f"max_keyframes must be at least 1; got {self.max_keyframes}")
        if self.commands_per_part < 1:
            raise SessionError(f"commands_per_part must be at least 1; got "
                               f"{self.commands_per_part}")
        if self.ablation is not None and self.ablation not in ABLATIONS:
            raise SessionError(f"unknown ablation {self.ablation!r}; allowed: "
                               f"{', '.join(ABLATIONS)}")
        if not 16 <= self.image_size <= 2048:
            raise SessionError(f"image_size must be 16..2048 pixels; got {self.image_size}")
        if self.feedback not in FEEDBACK_STYLES:
            raise SessionError(f"unknown feedback {self.feedback!r}; allowed: "
                               f"{', '.join(FEEDBACK_STYLES)}")
        if self.parser not in PARSERS:
            raise SessionError(f"unknown parser {self.parser!r}; allowed: {', '.join(PARSERS)}")
        if self.ik not in IK_MODES:
            raise SessionError(f"unknown ik {self.ik!r}; allowed: {', '.join(IK_MODES)}")
        if not 0 <= self.shadow_size <= 4096:
            raise SessionError(f"shadow_size must be 0 (no shadows) to 4096 texels; got "
                               f"{self.shadow_size}")
        if self.designer_images < 0:
            raise SessionError(f"designer_images must be 0 (every picture) or more; got "
                               f"{self.designer_images}")

    @property
    def uses_director(self) -> bool:
        """Whether the director plans this run (see :attr:`director`)."""
        return wants_director(self.instruction) if self.director is None else self.director

    @property
    def body_parts(self) -> bool:
        return self.ablation != "no-body-part-descriptions"

    @property
    def visual_feedback(self) -> bool:
        return self.ablation != "no-visual-feedback"

    def params(self) -> GenerationParams:
        return GenerationParams(temperature=self.temperature, seed=self.seed,
                                max_tokens=self.max_tokens)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> KeyframeSettings:
        """Settings as recorded; a record without ``feedback`` or ``parser`` predates them
        (:data:`_LEGACY_SETTINGS`)."""
        names = {f.name for f in fields(cls)}
        return cls(**{**_LEGACY_SETTINGS, **{k: v for k, v in d.items() if k in names}})


@dataclass
class KeyframeRecord:
    """One keyframe: ``index`` (0 = the initial standing pose), the spec that led to it (None
    for keyframe 0), its pose, the interval from the previous keyframe and the time (s)."""

    index: int
    pose: Pose
    interval_s: float
    time_s: float
    description: str
    spec: KeyframeSpec | None = None
    #: The director's sub-motion it belongs to (1-based; 0 for the initial pose).
    segment: int = 0

    def to_dict(self) -> dict[str, Any]:
        return {"index": self.index, "time_s": self.time_s, "interval_s": self.interval_s,
                "description": self.description, "segment": self.segment,
                "spec": self.spec.to_dict() if self.spec else None,
                "pose": self.pose.to_dict(), "pose_exact": _exact(self.pose)}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> KeyframeRecord:
        pose = _from_exact(d["pose_exact"]) if "pose_exact" in d else Pose.from_dict(d["pose"])
        return cls(int(d["index"]), pose, float(d["interval_s"]), float(d["time_s"]),
                   d.get("description", ""),
                   KeyframeSpec.from_dict(d["spec"]) if d.get("spec") else None,
                   int(d.get("segment", 1 if int(d["index"]) else 0)))


@dataclass
class KeyframeRun:
    """The result of the keyframe stage (also readable back with :meth:`load`)."""

    directory: Path
    settings: KeyframeSettings
    model: str
    keyframes: list[KeyframeRecord]
    stop_reason: str
    report: dict[str, Any] = field(default_factory=dict)
    notice: str | None = None
    #: The designed sub-motions in order (one for the paper's single pass).
    segments: list[SegmentRecord] = field(default_factory=list)

    @property
    def poses(self) -> list[Pose]:
        return [k.pose for k in self.keyframes]

    @property
    def times_s(self) -> np.ndarray:
        return np.array([k.time_s for k in self.keyframes])

    @classmethod
    def load(cls, directory: Path | str) -> KeyframeRun:
        store = RunStore(directory)
        if not store.exists(files.KEYFRAMES):
            raise SessionError(f"{directory} holds no {files.KEYFRAMES}")
        data = store.read(files.KEYFRAMES)
        report = store.read(files.REPORT) if store.exists(files.REPORT) else {}
        if report.get("format") != REPORT_FORMAT:  # the pipeline's report.json embeds ours
            report = report.get("agents", {})
        keyframes = [KeyframeRecord.from_dict(k) for k in data["keyframes"]]
        segments = [SegmentRecord.from_dict(g) for g in data.get("segments", [])]
        if not segments and len(keyframes) > 1:  # a run recorded before the director
            segments = [SegmentRecord(Segment(1, data["settings"]["instruction"]), 1,
                                      len(keyframes) - 1, 0.0, keyframes[-1].time_s,
                                      data.get("stop_reason", ""))]
        return cls(Path(directory),
                   KeyframeSettings.from_dict(data["settings"]),
                   data["model"], keyframes, data.get("stop_reason", ""), report,
                   segments=segments)


def _exact(pose: Pose) -> dict[str, list]:
    """The pose's raw numbers (radians, exact float round trip) for checkpoints."""
    return {"root_pos": pose.root_pos.tolist(), "root_quat": pose.root_quat.tolist(),
            "angles_rad": pose.angles.tolist()}


def _from_exact(d: dict[str, list]) -> Pose:
    pose = Pose(np.array(d["root_pos"]), np.array([1.0, 0.0, 0.0, 0.0]), np.array(d["angles_rad"]))
    pose.root_quat = np.array(d["root_quat"], dtype=float)  # keep the stored bits
    return pose


class _Observer:
    """Coordinates and pictures of the current pose, rendered once per (pose, camera)."""

    def __init__(self, poser: Poser, store: RunStore, size: int, parts: ModelParts | None,
                 shadow_size: int = DEFAULT_SHADOW_SIZE):
        from freemotion.render import pool
        from freemotion.render.camera import CameraState, orbit

        self.poser = poser
        self.store = store
        self.renderer = pool.borrow(size, size, parts, shadow_size=shadow_size)
        self.parts = parts
        self.shadow_size = shadow_size
        self._orbit = lambda yaw: orbit(CameraState(), yaw)
        self._last: tuple[bytes, bytes] | None = None
        self.render_s = 0.0
        self.renders = 0
        self.keyframe = 0

    def coordinates(self) -> str:
        return format_joint_coordinates(self.poser.joint_positions_agent())

    def picture(self) -> bytes:
        """The PNG of the current pose, carrying its identity (what decides the picture), so
        fingerprints do not depend on how this machine's OpenGL draws it."""
        pose = self.poser.pose
        key = (pose.root_pos.tobytes() + pose.root_quat.tobytes() + pose.angles.tobytes()
               + np.float64(self.poser.camera_yaw_deg).tobytes())
        if self._last is not None and self._last[0] == key:
            return self._last[1]
        start = time.perf_counter()
        camera = self._orbit(self.poser.camera_yaw_deg)
        png = with_identity(
            encode_png_fast(self.renderer.render(pose, camera), PNG_COMPRESS_LEVEL),
            picture_identity(pose, camera, width=self.renderer.width,
                             height=self.renderer.height, parts=self.parts,
                             shadow_size=self.shadow_size))
        self.render_s += time.perf_counter() - start
        self.renders += 1
        self._last = (key, png)
        return png

    def __call__(self, part: str, turn: int) -> tuple[str, bytes, str]:
        png = self.picture()
        path = self.store.save_image(f"kf{self.keyframe:02d}_{part}_{max(turn, 0):02d}", png)
        return self.coordinates(), png, path

    def close(self) -> None:
        from freemotion.render import pool

        pool.give_back(self.renderer)


def _resolve_model(llm: ChatModel | str | None, no_cache: bool) -> tuple[ChatModel, str | None]:
    import freemotion.agents.builtin  # noqa: F401  (registers the builtin backend)

    if isinstance(llm, ChatModel):
        return llm, None
    config, source = resolve_config(llm, cli_no_cache=no_cache)
    notice = None
    if source == "default":
        notice = ("No model configured (--llm, $FREEMOTION_LLM or the config file): using the "
                  "offline builtin planner, a procedural baseline for a fixed catalogue of "
                  "motions.")
    return create_model(config.spec, config=config), notice


def _replayed_settings(model: ChatModel) -> dict[str, Any]:
    """The settings of the run a ``replay:DIR`` model answers from (to ask the same requests);
    a replay in order (prompts changed) keeps today's prompt settings (:data:`_PROMPT_SETTINGS`)."""
    if not isinstance(model, ReplayModel):
        return {}
    path = model.directory / files.RUN
    if not path.exists():
        return {}
    settings = dict(json.loads(path.read_text(encoding="utf-8")).get("settings", {}))
    settings = {**_LEGACY_SETTINGS, **settings}  # recorded before these settings existed
    if model.order == "sequential":
        for name in _PROMPT_SETTINGS:
            settings.pop(name, None)
    return settings


def generate_keyframes(text: str, *, llm: ChatModel | str | None = None, out_dir: Path | str,
                       max_keyframes: int | None = None, commands_per_part: int | None = None,
                       seed: int | None = None, temperature: float | None = None,
                       ablation: str | None = None, task: str | None = None,
                       image_size: int | None = None, director: bool | None = None,
                       designer_images: int | None = None, shadow_size: int | None = None,
                       resume: bool = False,
                       no_cache: bool = False, scene: ModelParts | None = None,
                       progress: Progress | None = None,
                       feedback: str | None = None, parser: str | None = None) -> KeyframeRun:
    """Design and animate the keyframes of ``text``; write them to ``out_dir``.

    Args:
        text: the instruction ("a person walks forward").
        llm: a chat model, a model spec (``openai:gpt-4o``, ``replay:DIR`` …) or None (the
            configured one, else the builtin planner with a notice in ``run.notice``).
        out_dir: the run folder (created).
        max_keyframes: most keyframes to design per sub-motion (default
            :data:`DEFAULT_MAX_KEYFRAMES`).
        commands_per_part: most commands per body part and keyframe (default 5).
        seed, temperature: sampling (recorded; default seed 0, the provider's temperature).
        ablation: ``"no-body-part-descriptions"`` or ``"no-visual-feedback"``.
        task: extra requirement for the designer (e.g. a human-scene contact pair).
        image_size: side of the pictures in pixels (default 512).
        director: plan sub-motions first (True), never (False: the paper's single pass), or
            None: when the instruction puts several parts in order ("…, then …").
        designer_images: latest pictures the designer's conversation carries (default 2; 0:
            every picture, as in the paper).
        shadow_size: shadow map of the pictures in texels (default 512; 0: no shadows).
        resume: continue the interrupted run in ``out_dir`` (its settings are used).
        no_cache: neither read nor write the answer cache.
        scene: scene objects to render around the humanoid.
        progress: told a :class:`~freemotion.progress.ProgressEvent` at each step (the designer
            asked and answered, each body part, each command).
        feedback: ``"grounded"`` (default) or ``"plain"`` (:data:`FEEDBACK_STYLES`).
        parser: ``"tolerant"`` (default) or ``"strict"`` (:data:`PARSERS`).

    Unset settings of a ``replay:DIR`` run default to the replayed run's, so it asks the very
    same requests. Raises :class:`SessionError`, :class:`AgentError` or an ``LLMError``; the
    state saved until then allows ``resume=True``.
    """
    model, notice = _resolve_model(llm, no_cache)
    store = RunStore(out_dir)
    say = progress or ignore
    state: dict[str, Any] | None = None
    if resume:
        if not store.exists(files.STATE):
            raise SessionError(f"{out_dir} has no {files.STATE} to resume from")
        try:
            state = store.read(files.STATE)
            settings = KeyframeSettings.from_dict(state["settings"])
        except (ValueError, KeyError, TypeError) as e:
            raise SessionError(f"cannot resume: {store.dir / files.STATE} is damaged ({e}); "
                               "the run cannot continue from it; start a new run in another "
                               "folder") from None
    else:
        if store.exists(files.STATE):
            raise SessionError(f"{out_dir} already holds a run; resume it (--resume) or choose "
                               "another folder")
        given = {"max_keyframes": max_keyframes, "commands_per_part": commands_per_part,
                 "seed": seed, "temperature": temperature, "ablation": ablation, "task": task,
                 "image_size": image_size, "feedback": feedback, "parser": parser,
                 "director": director, "designer_images": designer_images,
                 "shadow_size": shadow_size}
        inherited = _replayed_settings(model)
        values = {"feedback": DEFAULT_FEEDBACK, "parser": DEFAULT_PARSER, "director": None,
                  "ik": DEFAULT_IK,
                  "designer_images": DEFAULT_DESIGNER_IMAGES,
                  "shadow_size": DEFAULT_SHADOW_SIZE,
                  **{k: v for k, v in inherited.items() if k != "instruction"}}
        values.update({k: v for k, v in given.items() if v is not None})
        settings = KeyframeSettings.from_dict({**values, "instruction": text})
    if state is None and model.name == "builtin":
        # The offline planner knows a fixed catalogue: an instruction outside it is refused
        # before any file is written (a usage error; resuming could not help).
        from freemotion.agents.builtin import recognise

        recognise(settings.instruction)
    return _Session(settings, model, store, state, scene, say, notice).run()


def generate_samples(text: str, samples: int, *, out_dir: Path | str, seed: int | None = None,
                     **kwargs: Any) -> list[KeyframeRun]:
    """``samples`` independent runs of one instruction (paper, "Motion Diversity") in
    ``out_dir/sample_00`` …, with seeds ``seed``, ``seed + 1`` …"""
    if samples < 1:
        raise SessionError(f"samples must be at least 1; got {samples}")
    base = 0 if seed is None else seed
    return [generate_keyframes(text, out_dir=Path(out_dir) / f"sample_{i:02d}", seed=base + i,
                               **kwargs) for i in range(samples)]


def run_keyframes(text: str, *, out_dir: Path | str, samples: int = 1, seed: int | None = None,
                  resume: bool = False, **kwargs: Any) -> list[KeyframeRun]:
    """What ``freemotion keyframes`` runs: with ``resume``, the interrupted run in ``out_dir``
    continued (its own settings; ``samples`` and ``seed`` unused); else ``samples`` runs in
    ``out_dir/sample_NN`` (:func:`generate_samples`) when more than one, or one run in
    ``out_dir``. ``kwargs`` go to :func:`generate_keyframes`."""
    if resume:
        return [generate_keyframes(text, out_dir=out_dir, resume=True, **kwargs)]
    if samples > 1:
        return generate_samples(text, samples, out_dir=out_dir, seed=seed, **kwargs)
    return [generate_keyframes(text, out_dir=out_dir, seed=seed, **kwargs)]


class _Session:
    def __init__(self, settings: KeyframeSettings, model: ChatModel, store: RunStore,
                 state: dict[str, Any] | None, scene: ModelParts | None,
                 say: Progress, notice: str | None):
        self.settings = settings
        self.model = model
        self.store = store
        self.say = say
        self.notice = notice
        # Each record's dict, built once: a record is not changed after it is appended, and
        # the checkpoint after every body part would otherwise rebuild them all.
        self._record_dicts: dict[int, tuple[KeyframeRecord, dict[str, Any]]] = {}
        self.km = KinematicModel()
        pool: list[dict[str, Any]] = []
        self.plan: list[Segment] | None = None
        self.director_ran = False
        self.segment = 0  # index into plan of the sub-motion being designed
        self.segment_start = 0  # index into keyframes of the pose it starts from
        self.segments: list[SegmentRecord] = []
        if state is not None:
            pool = store.truncate_transcript(int(state["transcript_lines"]))
            self.stats = RunStats.from_dict(state["stats"])
            self.keyframes = [KeyframeRecord.from_dict(k) for k in state["keyframes"]]
            self.current = state.get("current")
            self.designer_turns = [Turn(**t) for t in state["designer_turns"]]
            self.elapsed = float(state.get("wall_time_s", 0.0))
            self.render_s = float(state.get("render_s", 0.0))
            self.renders = int(state.get("renders", 0))
            self.stop_reason = state.get("stop_reason")
            if state.get("plan") is not None:
                self.plan = [Segment.from_dict(g) for g in state["plan"]]
            elif not settings.uses_director:  # a checkpoint from before the director
                self.plan = single_pass(settings.instruction)
            self.director_ran = bool(state.get("director_ran", False))
            self.segment = int(state.get("segment", 0))
            self.segment_start = int(state.get("segment_start", 0))
            self.segments = [SegmentRecord.from_dict(g) for g in state.get("segments", [])]
        else:
            self.stats = RunStats()
            self.keyframes = [KeyframeRecord(0, Pose.standing(), 0.0, 0.0, INITIAL_DESCRIPTION)]
            self.current = None
            self.designer_turns = []
            self.elapsed = 0.0
            self.render_s = 0.0
            self.renders = 0
            self.stop_reason = None
            store.write(files.RUN, {"settings": settings.to_dict(), "model": model.name})
            names = [settings.designer_prompt, settings.animator_prompt]
            if settings.uses_director:
                names.append(settings.director_prompt)
            copy_prompts(names, store.dir / files.PROMPTS)
        self.caller = ModelCaller(model, settings.params(), store, self.stats, pool)
        self.price = price_for(model.name)
        self.scene = scene
        self._t0 = time.perf_counter()

    # --- checkpoints ---------------------------------------------------------------------
    def _wall(self) -> float:
        return self.elapsed + time.perf_counter() - self._t0

    def _save(self, observer: _Observer | None = None, *, outputs: bool = True) -> None:
        """Checkpoint; ``outputs`` also rewrites keyframes.json and report.json."""
        render_s = self.render_s + (observer.render_s if observer else 0.0)
        renders = self.renders + (observer.renders if observer else 0)
        self.store.write(files.STATE, {
            "format": STATE_FORMAT, "settings": self.settings.to_dict(), "model": self.model.name,
            "keyframes": self._keyframe_dicts(), "current": self.current,
            "designer_turns": [t.to_dict() for t in self.designer_turns],
            "plan": [g.to_dict() for g in self.plan] if self.plan is not None else None,
            "director_ran": self.director_ran, "segment": self.segment,
            "segment_start": self.segment_start,
            "segments": [g.to_dict() for g in self.segments],
            "stats": self.stats.to_dict(), "transcript_lines": self.store.transcript_lines,
            "wall_time_s": self._wall(), "render_s": render_s, "renders": renders,
            "stop_reason": self.stop_reason}, compact=True)
        if outputs:
            self._write_keyframes()
            self._write_report(render_s, renders)

    def _write_keyframes(self) -> None:
        # Indented (readable) once the run has ended; compact while it runs, where it is
        # rewritten after every keyframe and the indenting encoder is ten times slower.
        self.store.write(files.KEYFRAMES, {
            "format": KEYFRAMES_FORMAT, "instruction": self.settings.instruction,
            "model": self.model.name, "settings": self.settings.to_dict(),
            "stop_reason": self.stop_reason or "running",
            "plan": [g.to_dict() for g in self.plan or []],
            "segments": [g.to_dict() for g in self.segments],
            "keyframes": self._keyframe_dicts()}, compact=self.stop_reason is None)

    def _keyframe_dicts(self) -> list[dict[str, Any]]:
        out = []
        for k in self.keyframes:
            hit = self._record_dicts.get(id(k))
            if hit is None:  # the cache holds the record, so its id is never reused
                hit = self._record_dicts[id(k)] = (k, k.to_dict())
            out.append(hit[1])
        return out

    def _write_report(self, render_s: float, renders: int) -> dict[str, Any]:
        s = self.stats
        designed = len(self.keyframes) - 1
        wall = self._wall()
        outside = max(wall - s.model_wait_s, 0.0)
        report = {
            "format": REPORT_FORMAT, "instruction": self.settings.instruction,
            "model": self.model.name, "keyframes": designed,
            "stop_reason": self.stop_reason or "running", **s.to_dict(),
            "calls_per_keyframe_mean": (s.model_calls / designed) if designed else None,
            "commands_per_part_per_keyframe": {p: n / designed for p, n in
                                               s.commands_per_part.items()} if designed else {},
            "wall_time_s": wall, "render_s": render_s, "renders": renders,
            "render_ms": 1000.0 * render_s / renders if renders else None,
            "time_outside_model_s": outside,
            "seconds_per_keyframe_outside_model": outside / designed if designed else None,
            "cost_estimate": self._cost(),
            "director": self.director_ran, "designer_images": self.settings.designer_images,
            "segments": [g.to_dict() for g in self.segments],
        }
        self.store.write(files.REPORT, report)
        return report

    def _cost(self) -> dict[str, Any] | None:
        """The estimated cost of the tokens so far (None: the model has no known price)."""
        if self.price is None:
            return None
        s = self.stats
        usd = (s.input_tokens * self.price.input_per_mtok
               + s.output_tokens * self.price.output_per_mtok) / 1e6
        return CostEstimate(round(usd, 6), s.input_tokens, s.output_tokens,
                            self.price).to_dict()

    # --- the director ----------------------------------------------------------------------
    def _make_plan(self) -> list[Segment]:
        s = self.settings
        if not s.uses_director:
            return single_pass(s.instruction)
        self.say(ProgressEvent(PROGRESS_STAGE, ProgressKind.DIRECTOR))
        director = Director(load_prompt(s.director_prompt), s.instruction)
        plan = director.plan(self.caller)
        self.director_ran = True
        self.say(ProgressEvent(PROGRESS_STAGE, ProgressKind.DIRECTOR, total=len(plan)))
        return plan

    def _designer(self, template: PromptTemplate, segment: Segment) -> KeyframeDesigner:
        s = self.settings
        plan = self.plan or [segment]
        designer = KeyframeDesigner(template, segment.instruction,
                                    max_keyframes=s.max_keyframes, body_parts=s.body_parts,
                                    task=s.task, images=s.designer_images or None)
        if len(plan) > 1:  # one segment is the paper's single pass: its prompt unchanged
            following = plan[segment.index].instruction if segment.index < len(plan) else None
            designer.segment = designer.segment_text(
                segment.index, len(plan), s.instruction, segment.duration_s or 0.0,
                segment.transition, following)
        designer.turns = self.designer_turns
        return designer

    def _finish_segment(self, reason: str) -> None:
        assert self.plan is not None
        start = self.keyframes[self.segment_start]
        self.segments.append(SegmentRecord(
            self.plan[self.segment], self.segment_start + 1, len(self.keyframes) - 1,
            start.time_s, self.keyframes[-1].time_s, reason))
        self.segment += 1
        self.segment_start = len(self.keyframes) - 1
        self.designer_turns = []
        self.current = None

    # --- the loop --------------------------------------------------------------------------
    def run(self) -> KeyframeRun:
        s = self.settings
        if self.plan is None:
            self.plan = self._make_plan()
            self._save()
        designer_template = load_prompt(s.designer_prompt)
        animator_template = load_prompt(s.animator_prompt)
        grounded = s.feedback == "grounded"
        poser = Poser(self.keyframes[-1].pose, self.km, scene=self.scene, grounding=grounded,
                      range_scaled_ik=s.ik == "range_scaled")
        observer = _Observer(poser, self.store, s.image_size, self.scene, s.shadow_size)
        try:
            while self.stop_reason is None and self.segment < len(self.plan):
                designer = self._designer(designer_template, self.plan[self.segment])
                reason = self._design_segment(designer, poser, observer, animator_template)
                self._finish_segment(reason)
                if reason == "max_duration":
                    self.stop_reason = reason
                self._save(observer)
            if self.stop_reason is None:
                reasons = [g.stop_reason for g in self.segments]
                self.stop_reason = next((r for r in reasons if r != "done"), "done")
        except BaseException as e:
            if not isinstance(e, (KeyboardInterrupt, SystemExit)):
                self.stats.errors.append(f"{type(e).__name__}: {e}")
            raise
        finally:
            self.render_s += observer.render_s
            self.renders += observer.renders
            observer.close()
            self._write_report(self.render_s, self.renders)
        self._save()
        report = self._write_report(self.render_s, self.renders)
        return KeyframeRun(self.store.dir, s, self.model.name, self.keyframes, self.stop_reason,
                           report, self.notice, list(self.segments))

    def _design_segment(self, designer: KeyframeDesigner, poser: Poser, observer: _Observer,
                        animator_template: PromptTemplate) -> str:
        """Design and animate the current sub-motion's keyframes; return why it stopped."""
        s = self.settings
        segment = self.segment + 1
        while True:
            k = len(self.keyframes)
            local = k - self.segment_start  # this sub-motion's keyframe number (1-based)
            if local > s.max_keyframes:
                return "max_keyframes"
            observer.keyframe = k
            if self.current is None:
                poser.pose = self.keyframes[-1].pose.copy()
                poser.camera_yaw_deg = 0.0
                self.say(ProgressEvent(PROGRESS_STAGE, ProgressKind.DESIGNER, keyframe=k))
                coords = observer.coordinates()
                png = observer.picture()
                path = self.store.save_image(f"kf{k:02d}_designer", png)
                prev = self.keyframes[-1]
                text = (designer.first_prompt(coords, prev.description) if local == 1 else
                        designer.next_prompt(local - 1, prev.description, coords))
                answer = designer.design(self.caller, k, text, path, self.store.load_image)
                if isinstance(answer, DesignDone):
                    return "done"
                if prev.time_s + answer.interval_s > MAX_MOTION_S + 1e-9:
                    return "max_duration"
                self.say(ProgressEvent(PROGRESS_STAGE, ProgressKind.DESIGNED, keyframe=k,
                                       text=answer.general))
                self.current = {"index": k, "spec": answer.to_dict(), "parts_done": [],
                                "pose_exact": _exact(poser.pose)}
                self._save(observer, outputs=False)
            spec = KeyframeSpec.from_dict(self.current["spec"])
            poser.pose = _from_exact(self.current["pose_exact"])
            for part in BODY_PART_ORDER:
                if part in self.current["parts_done"]:
                    continue
                self.say(ProgressEvent(PROGRESS_STAGE, ProgressKind.PART, keyframe=k,
                                       part=part))
                sub = SubAnimator(animator_template, part, spec,
                                  max_commands=s.commands_per_part,
                                  visual_feedback=s.visual_feedback, body_parts=s.body_parts,
                                  grounded=s.feedback == "grounded",
                                  tolerant=s.parser == "tolerant")
                sub.run(self.caller, poser, k, observer, progress=self.say)
                self.current["parts_done"].append(part)
                self.current["pose_exact"] = _exact(poser.pose)
                self._save(observer, outputs=False)
            prev = self.keyframes[-1]
            self.keyframes.append(KeyframeRecord(k, poser.pose.copy(), spec.interval_s,
                                                 prev.time_s + spec.interval_s, spec.general,
                                                 spec, segment))
            self.current = None
            self._save(observer)
