"""The live progress display of ``freemotion generate`` and the mapping of errors to messages."""

from __future__ import annotations

import re

from rich.console import Console
from rich.live import Live
from rich.table import Table


class PipelineProgress:
    """Stage, keyframe i of at most N, body part, command count, latest designer sentence.

    ``update(stage, line)`` is the pipeline's progress callback; the agents' lines are parsed
    for the keyframe, body part and command number they mention."""

    def __init__(self, console: Console, *, enabled: bool = True, max_keyframes: int = 16):
        self.console = console
        self.enabled = enabled
        self.max_keyframes = max_keyframes
        self.state = {"stage": "starting", "keyframe": "-", "part": "-", "commands": "-",
                      "designer": ""}
        self._live: Live | None = None

    def __enter__(self) -> "PipelineProgress":
        if self.enabled:
            self._live = Live(self._table(), console=self.console, refresh_per_second=8,
                              transient=True)
            self._live.__enter__()
        return self

    def __exit__(self, *exc) -> None:
        if self._live is not None:
            self._live.__exit__(*exc)

    def _table(self) -> Table:
        t = Table.grid(padding=(0, 1))
        t.add_column(style="bold cyan")
        t.add_column()
        t.add_row("stage", self.state["stage"])
        t.add_row("keyframe", f"{self.state['keyframe']} of at most {self.max_keyframes}")
        t.add_row("body part", self.state["part"])
        t.add_row("commands", self.state["commands"])
        t.add_row("designer", self.state["designer"][:110])
        return t

    def update(self, stage: str, line: str) -> None:
        self.state["stage"] = stage
        if m := re.search(r"keyframe\s+(\d+)", line, re.I):
            self.state["keyframe"] = m.group(1)
        if m := re.search(r"\b(pelvis|left_leg|right_leg|torso|head|left_arm|right_arm)\b", line):
            self.state["part"] = m.group(1)
        if m := re.search(r"command\s*#?\s*(\d+)", line, re.I):
            self.state["commands"] = m.group(1)
        if m := re.search(r"designer[^:]*:\s*(.+)", line, re.I):
            self.state["designer"] = m.group(1)
        if self._live is not None:
            self._live.update(self._table())


def user_error(e: BaseException) -> str | None:
    """The message to show for an expected error, or None for a bug (re-raised)."""
    from freemotion.errors import FreeMotionError

    expected: tuple[type[BaseException], ...] = (FreeMotionError, ValueError, RuntimeError,
                                                 OSError)
    return str(e) if isinstance(e, expected) else None
