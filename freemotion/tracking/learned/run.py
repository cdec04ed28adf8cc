"""One training run of the learned tracker (what ``freemotion train-tracker`` does).

:func:`train_tracker` loads the clips (files or folders of ``.npz``/``.bvh``), builds one task
per clip and scene, builds the :class:`~freemotion.tracking.learned.train.Trainer` (resuming
from the checkpoint when asked and it exists), attaches the training method (``controlvae``: the
trainer's own model-based iteration; ``distill``: DAgger distillation of the sampling tracker,
:mod:`~freemotion.tracking.learned.distill`; ``ppo``: model-free PPO,
:mod:`~freemotion.tracking.learned.ppo`, each resuming its own state beside the checkpoint),
trains (:func:`~freemotion.tracking.learned.train.train`) and, when asked, exports a small copy
with its manifest. A :class:`TrainObserver` is told what happens (progress displays).
"""

from __future__ import annotations

from collections.abc import Callable
from contextlib import AbstractContextManager, nullcontext
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from freemotion.tracking.learned.config import ConfigError

if TYPE_CHECKING:  # the training modules need PyTorch: imported when a run starts
    from freemotion.motion.clip import Clip
    from freemotion.physics.scene import Scene
    from freemotion.tracking.learned.data import Task
    from freemotion.tracking.learned.train import IterationLog, Trainer

#: The training methods, in the order ``--method`` lists them.
METHODS = ("controlvae", "distill", "ppo")


@dataclass(frozen=True)
class TrainRunOptions:
    """A training run. ``clips``: clip files or folders of them; ``out``: the checkpoint to write
    (and resume); ``scenes``: scene files or type names, every clip is trained in each;
    ``minutes``: wall-clock minutes of this run; ``max_iters``: stop at this many iterations in
    total; ``workers``: rollout processes (0: in process); ``config``/``action``: the named
    configuration and action mode (:func:`~freemotion.tracking.learned.config.get_config`);
    ``checkpoint_minutes``: checkpoint period (minutes); ``eval_every``: full-clip evaluation
    every N iterations (0: only at the end); ``keep_buffer``: save the replay buffer beside the
    checkpoint; ``export``: also write a copy without optimiser states and its manifest, from the
    best-evaluated checkpoint (``export_best``) or the last; ``method``: one of :data:`METHODS`;
    ``threads``: torch threads (0: torch's default); ``command``: the command line, recorded in
    the manifest."""

    clips: tuple[Path, ...]
    out: Path
    scenes: tuple[str, ...] = ("flat",)
    minutes: float = 10.0
    max_iters: int | None = None
    device: str = "cpu"
    workers: int = 0
    resume: bool = False
    config: str = "cpu"
    action: str = "absolute"
    checkpoint_minutes: float = 3.0
    eval_every: int = 10
    keep_buffer: bool = True
    export: Path | None = None
    export_best: bool = True
    method: str = "controlvae"
    seed: int = 0
    threads: int = 0
    command: tuple[str, ...] = ()


@dataclass(frozen=True)
class TrainSummary:
    """The end of a run: the checkpoint, its counters (``train_wall_s`` in seconds over all
    runs of it), the last evaluation (success rate 0..1, MPJPE in mm; None when not evaluated)
    and, when exported, the source checkpoint and the export."""

    checkpoint: Path
    iteration: int
    env_steps: int
    train_wall_s: float
    eval_success: float | None
    eval_mpjpe_mm: float | None
    exported_from: Path | None = None
    export: Path | None = None

    def to_dict(self) -> dict[str, Any]:
        """The JSON summary ``freemotion train-tracker`` prints (export keys only when
        exported)."""
        out: dict[str, Any] = {"checkpoint": str(self.checkpoint), "iteration": self.iteration,
                               "env_steps": self.env_steps,
                               "train_wall_s": round(self.train_wall_s, 1),
                               "eval_success": self.eval_success,
                               "eval_mpjpe_mm": self.eval_mpjpe_mm}
        if self.export is not None:
            out["exported_from"] = str(self.exported_from)
            out["export"] = str(self.export)
        return out


class TrainObserver:
    """What a run tells its caller; this base class ignores everything (library callers)."""

    def preparing(self, tasks: int) -> AbstractContextManager[Any]:
        """Held while the ``tasks`` clip × scene tasks are built (reference states, height
        maps)."""
        return nullcontext()

    def message(self, text: str) -> None:
        """A line for the user (what was resumed)."""

    def start(self, iteration: int) -> None:
        """Training starts at ``iteration`` (0, or where a resumed run left off)."""

    def iteration(self, log: IterationLog, row: dict[str, Any]) -> None:
        """An iteration ended: its log and its history row (with ``eval_*`` when evaluated)."""


@dataclass(frozen=True)
class _Method:
    """A training method attached to a trainer: its iteration (None: the trainer's own), what
    it saves beside each checkpoint, and what it must release."""

    step: Callable[[], IterationLog] | None = None
    on_save: Callable[[Path], None] | None = None
    close: Callable[[], None] = lambda: None


def train_tracker(opts: TrainRunOptions, observer: TrainObserver | None = None) -> TrainSummary:
    """Run ``opts`` (see the module docstring) and return its summary.

    Raises :class:`~freemotion.tracking.learned.config.ConfigError` (configuration, action
    mode, method), :class:`~freemotion.physics.scene.SceneError`,
    :class:`~freemotion.tracking.learned.data.TrackingDataError` (no such clip or folder),
    :class:`~freemotion.motion.io.ClipReadError` (an unreadable clip),
    :class:`~freemotion.tracking.learned.train.TrainingError` (device, no tasks) and
    :class:`~freemotion.tracking.learned.checkpoint.TrackingCheckpointError` (a checkpoint or
    method state that cannot be resumed)."""
    import torch

    from freemotion.motion.io import load_clip
    from freemotion.physics.scene import Scene
    from freemotion.tracking.learned.config import get_config
    from freemotion.tracking.learned.data import find_clips
    from freemotion.tracking.learned.train import RunOptions, Trainer, train

    observer = observer or TrainObserver()
    if opts.method not in METHODS:
        raise ConfigError(f"unknown method {opts.method!r}; methods are: {', '.join(METHODS)}")
    if opts.threads:
        torch.set_num_threads(opts.threads)
    model_cfg, train_cfg = get_config(opts.config, opts.action)
    scenes = [Scene.parse(s) for s in opts.scenes]
    loaded = [(p, load_clip(p)) for p in find_clips(list(opts.clips))]
    trainer = Trainer(_tasks(loaded, scenes, train_cfg.policy_rollout + 1, observer),
                      model_cfg, train_cfg, device=opts.device,
                      # PPO keeps its own rollout workers; the trainer then evaluates in process.
                      workers=0 if opts.method == "ppo" else opts.workers,
                      seed=opts.seed, config_name=opts.config)
    resume = opts.resume and opts.out.exists()
    if resume:
        trainer.load(opts.out, buffer=opts.keep_buffer)
        observer.message(f"resumed {opts.out} at iteration {trainer.counters.iteration} "
                         f"({trainer.counters.env_steps} transitions, "
                         f"{len(trainer.buffer)} in the buffer)")
    method = _attach(opts, trainer, resume, observer)
    try:
        observer.start(trainer.counters.iteration)
        ev = train(trainer, opts.out, RunOptions(
            minutes=opts.minutes, max_iters=opts.max_iters,
            checkpoint_minutes=opts.checkpoint_minutes, eval_every=opts.eval_every,
            keep_buffer=opts.keep_buffer), on_iteration=observer.iteration, step=method.step,
            on_save=method.on_save)
    finally:
        method.close()
    summary = TrainSummary(opts.out, trainer.counters.iteration, trainer.counters.env_steps,
                           trainer.counters.train_wall_s, ev.get("eval_success"),
                           ev.get("eval_mpjpe_mm"))
    if opts.export is None:
        return summary
    return _export(opts, opts.export, summary, loaded, scenes)


def _tasks(loaded: list[tuple[Path, Clip]], scenes: list[Scene], min_frames: int,
           observer: TrainObserver) -> list[Task]:
    """One :class:`~freemotion.tracking.learned.data.Task` per (clip, scene), named
    ``<file stem>@<scene type>``."""
    from freemotion.tracking.learned.data import Task

    with observer.preparing(len(loaded) * len(scenes)):
        return [Task.build(c, sc, min_frames=min_frames, name=f"{p.stem}@{sc.type}")
                for p, c in loaded for sc in scenes]


def _attach(opts: TrainRunOptions, trainer: Trainer, resume: bool,
            observer: TrainObserver) -> _Method:
    """The method ``opts.method`` on ``trainer``, its own state resumed beside the checkpoint
    when ``resume``."""
    if opts.method == "distill":
        from freemotion.tracking.learned.distill import Distiller

        distiller = Distiller(trainer)
        if resume:
            observer.message(f"resumed {distiller.load(opts.out)} expert-labelled states")
        return _Method(distiller.iteration, distiller.save)
    if opts.method == "ppo":
        from freemotion.tracking.learned.ppo import PPO, PPO_CONFIGS

        ppo = PPO(trainer, PPO_CONFIGS[opts.config], workers=opts.workers)
        try:
            if resume and ppo.load(opts.out):
                observer.message("resumed the PPO value network and action std")
        except BaseException:
            ppo.close()
            raise
        return _Method(ppo.iteration, ppo.save, ppo.close)
    return _Method()


def _export(opts: TrainRunOptions, export: Path, summary: TrainSummary,
            loaded: list[tuple[Path, Clip]], scenes: list[Scene]) -> TrainSummary:
    """Write ``export`` (and its manifest) from the best checkpoint or the last one."""
    from dataclasses import replace

    from freemotion.tracking.learned.manifest import export_checkpoint
    from freemotion.tracking.learned.train import best_path

    best = best_path(opts.out)
    src = best if opts.export_best and best.is_file() else opts.out
    export_checkpoint(src, export, command=list(opts.command), clips=loaded, scenes=scenes)
    return replace(summary, exported_from=src, export=export)


__all__ = ["METHODS", "TrainObserver", "TrainRunOptions", "TrainSummary", "train_tracker"]
