"""A pose session (what ``freemotion pose`` does): pose commands read from lines or a file,
applied in order to a start pose, with a rendered picture and a report per step.

Command lines are ``PART: TEXT`` in the paper's format (blank lines and ``#`` comments skipped),
or one JSON list of ``{"part": ..., "command": ...}`` objects. A bad command is reported in its
step and skipped: the pose stays as it was and nothing already written is lost.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from freemotion.body.pose import Pose
from freemotion.body.skeleton import BODY_PART_ORDER
from freemotion.commands.errors import CommandError
from freemotion.commands.execute import CommandReport


@dataclass(frozen=True)
class PartCommandText:
    """One command as written: the body part and the command's text."""

    part: str
    text: str


def read_command_lines(lines: Sequence[str]) -> list[PartCommandText]:
    """``PART: TEXT`` lines (blank lines and ``#`` comments skipped), or a JSON list of
    ``{"part": ..., "command": ...}`` objects given as one string. Raises
    :class:`~freemotion.commands.errors.CommandError` naming the bad line or item."""
    joined = "\n".join(lines).strip()
    if joined.startswith("["):
        return _read_json(joined)
    out = []
    for n, line in enumerate(lines, 1):
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        part, sep, text = line.partition(":")
        if not sep or part.strip() not in BODY_PART_ORDER:
            raise CommandError(f"line {n}: expected 'PART: COMMAND' with PART one of "
                               f"{', '.join(BODY_PART_ORDER)}; got {line!r}")
        out.append(PartCommandText(part.strip(), text.strip()))
    return out


def _read_json(text: str) -> list[PartCommandText]:
    try:
        items = json.loads(text)
    except json.JSONDecodeError as e:
        raise CommandError(f"commands file is malformed JSON at line {e.lineno}: {e.msg}") from None
    out = []
    for k, item in enumerate(items):
        if not isinstance(item, dict) or "part" not in item or "command" not in item:
            raise CommandError(f"item {k} must be an object with 'part' and 'command'")
        cmd = item["command"]
        out.append(PartCommandText(str(item["part"]),
                                   cmd if isinstance(cmd, str) else json.dumps(cmd)))
    return out


def read_commands(file: str | Path | None = None,
                  lines: Sequence[str] = ()) -> list[PartCommandText]:
    """The commands of ``file`` (if given) followed by ``lines``
    (:func:`read_command_lines`). Raises ``OSError`` for an unreadable file and
    :class:`~freemotion.commands.errors.CommandError` for a malformed command line."""
    from_file: list[str] = []
    if file:
        try:
            from_file = Path(file).read_text(encoding="utf-8").splitlines()
        except UnicodeDecodeError as e:
            raise CommandError(f"{file} is not UTF-8 text (byte {e.start}: {e.reason}); a "
                               "commands file holds one command per line") from None
    return read_command_lines([*from_file, *lines])


@dataclass(frozen=True)
class PoseStep:
    """One applied command: its number (1-based), part and text, whether it was applied, its
    report (when applied) or the error (when not), and the picture after it (a file name)."""

    step: int
    part: str
    command: str
    ok: bool
    image: str
    report: CommandReport | None = None
    error: str | None = None

    def to_dict(self) -> dict[str, Any]:
        """The ``step_NN.json`` object."""
        out: dict[str, Any] = {"step": self.step, "part": self.part, "command": self.command,
                               "ok": self.ok}
        if self.report is not None:
            out.update(report=self.report.to_dict(), feedback=self.report.to_text())
        else:
            out["error"] = self.error
        out["image"] = self.image
        return out


@dataclass(frozen=True)
class PoseSession:
    """A finished session: the folder, every step and the final pose."""

    out: Path
    steps: list[PoseStep]
    pose: Pose

    @property
    def failures(self) -> int:
        """Commands that could not be applied."""
        return sum(not s.ok for s in self.steps)


#: The most commands one pose session applies: each writes a picture, and step files are
#: numbered with two digits.
MAX_POSE_COMMANDS = 99


def run_pose_session(items: Sequence[PartCommandText], out: str | Path, start: Pose, *,
                     labels: bool = False, size: int = 512,
                     log: Callable[[str], Any] | None = None) -> PoseSession:
    """Apply ``items`` (at most :data:`MAX_POSE_COMMANDS`, else a
    :class:`~freemotion.commands.errors.CommandError` before anything is written) to ``start``;
    write ``step_00.png`` (the start), ``step_NN.png`` and ``step_NN.json``
    (:meth:`PoseStep.to_dict`) per command into ``out``, and ``pose.json`` after every step (an
    interrupted session keeps the pose it reached). Pictures are ``size`` × ``size`` pixels
    from the orbit camera (turned by the camera-rotation command), with joint names when
    ``labels``. ``log`` gets one line per step.
    A bad command is reported and skipped; nothing is lost."""
    from freemotion.commands.execute import Poser
    from freemotion.commands.parse import parse_command
    from freemotion.render import CameraState, Renderer, orbit

    if len(items) > MAX_POSE_COMMANDS:
        raise CommandError(f"{len(items)} commands; a pose session takes at most "
                           f"{MAX_POSE_COMMANDS} (one picture each): split them into several "
                           "sessions, each starting from the last pose.json (--pose)")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    say = log or (lambda line: None)
    poser = Poser(start)
    steps: list[PoseStep] = []
    with Renderer(size, size) as renderer:
        def picture(step: int) -> str:
            cam = orbit(CameraState(), poser.camera_yaw_deg)
            path = out / f"step_{step:02d}.png"
            path.write_bytes(renderer.render_png(poser.pose, cam, labels=labels))
            return path.name

        picture(0)
        for n, item in enumerate(items, 1):
            try:
                report = poser.execute(parse_command(item.text, item.part))
            except CommandError as e:
                say(f"{n} {item.part}: error: {e}")
                step = PoseStep(n, item.part, item.text, False, picture(n), error=str(e))
            else:
                say(f"{n} {item.part}: {report.to_text()}")
                step = PoseStep(n, item.part, item.text, True, picture(n), report=report)
            (out / f"step_{n:02d}.json").write_text(json.dumps(step.to_dict(), indent=2))
            poser.pose.to_json(out / "pose.json")
            steps.append(step)
    poser.pose.to_json(out / "pose.json")
    return PoseSession(out, steps, poser.pose)


__all__ = ["MAX_POSE_COMMANDS", "PartCommandText", "PoseSession", "PoseStep",
           "read_command_lines", "read_commands", "run_pose_session"]
