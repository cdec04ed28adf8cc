"""The live display of ``freemotion generate`` (stage, keyframe, body part, command count,
designer sentence, tracker windows) and what it prints when a run ends.

It reads :class:`~freemotion.progress.ProgressEvent` fields, never their wording; ``rich`` is
imported only when a display is made.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from freemotion.agents.session import DEFAULT_MAX_KEYFRAMES
from freemotion.pipeline.report import MotionSource
from freemotion.progress import ProgressEvent, ProgressKind

if TYPE_CHECKING:  # pragma: no cover
    from rich.console import Console
    from rich.live import Live
    from rich.table import Table

    from freemotion.pipeline.run import Result


@dataclass
class DisplayState:
    """What the live display shows; :meth:`apply` folds one event in."""

    stage: str = "starting"
    keyframe: int | None = None
    part: str | None = None
    commands: int | None = None
    designer: str = ""
    windows: tuple[int, int] | None = None

    def apply(self, event: ProgressEvent) -> None:
        self.stage = event.stage
        if event.keyframe is not None and event.keyframe != self.keyframe:
            self.keyframe, self.part, self.commands = event.keyframe, None, None
        if event.kind is ProgressKind.DESIGNED:
            self.designer = event.text
        elif event.kind is ProgressKind.PART:
            self.part, self.commands = event.part, 0
        elif event.kind is ProgressKind.COMMAND:
            self.part, self.commands = event.part, event.command
        elif event.kind is ProgressKind.WINDOWS and event.done is not None and \
                event.total is not None:
            self.windows = (event.done, event.total)


class PipelineProgress:
    """Stage, keyframe i of at most N, body part, command count, latest designer sentence and
    the tracker's control windows; :meth:`update` is the pipeline's progress callback."""

    def __init__(self, console: Console, *, enabled: bool = True,
                 max_keyframes: int = DEFAULT_MAX_KEYFRAMES):
        self.console = console
        self.enabled = enabled
        self.max_keyframes = max_keyframes
        self.state = DisplayState()
        self._live: Live | None = None

    def __enter__(self) -> PipelineProgress:
        if self.enabled:
            from rich.live import Live

            self._live = Live(self._table(), console=self.console, refresh_per_second=8,
                              transient=True)
            self._live.__enter__()
        return self

    def __exit__(self, *exc: Any) -> None:
        if self._live is not None:
            self._live.__exit__(*exc)

    def _table(self) -> Table:
        from rich.table import Table

        s = self.state
        t = Table.grid(padding=(0, 1))
        t.add_column(style="bold cyan")
        t.add_column()
        t.add_row("stage", s.stage)
        t.add_row("keyframe", f"{s.keyframe if s.keyframe is not None else '-'} of at most "
                              f"{self.max_keyframes}")
        t.add_row("body part", s.part.replace("_", " ") if s.part else "-")
        t.add_row("commands", str(s.commands) if s.commands is not None else "-")
        t.add_row("designer", s.designer[:110])
        if s.windows is not None:
            t.add_row("tracking", f"window {s.windows[0]} of {s.windows[1]}")
        return t

    def update(self, event: ProgressEvent) -> None:
        self.state.apply(event)
        if self._live is not None:
            self._live.update(self._table())


def summary_lines(result: Result) -> list[str]:
    """What ``freemotion generate`` prints after a run (rich markup): the notice, the folder,
    the tracking outcome, a warning when the motion is the kinematic clip because tracking
    failed, and the viewer's address."""
    report = result.report
    lines = []
    if report.notice:
        lines.append(f"[yellow]note:[/yellow] {report.notice}")
    lines.append(f"[bold]Done:[/bold] {result.directory.resolve()}")
    tr = report.tracking
    if tr is not None and tr.ran:
        mpjpe = tr.mpjpe_mm if tr.mpjpe_mm is not None else float("nan")
        lines.append(f"tracking ({tr.tracker}): success={tr.success}, MPJPE {mpjpe:.0f} mm")
    if report.motion_source is MotionSource.TRACKING_FAILED:
        lines.append(f"[yellow]warning:[/yellow] motion.npz and the exports hold the "
                     f"{report.motion_source_text}; the simulated attempt is in "
                     "motion_tracked.npz and in the viewer.")
    if len(report.segments) > 1:
        from rich.markup import escape

        from freemotion.pipeline.report import segment_table

        lines.append(f"{len(report.segments)} sub-motions (director):")
        lines.extend(escape(line) for line in segment_table(report.segments))
    viewer = result.paths.get("viewer")
    if viewer:
        lines.append(f"Open the viewer: {viewer.resolve().as_uri()}")
    return lines
