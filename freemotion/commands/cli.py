"""``freemotion pose`` and ``freemotion bench commands``."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import typer

from freemotion.body.skeleton import BODY_PART_ORDER

_HELP_LINE = ("Each command is 'PART: TEXT' in the paper's format, e.g. "
              "'right_leg: command2, selected end effector right_toes, movement [0, 0.1, 0.1]'; "
              f"parts: {', '.join(BODY_PART_ORDER)}.")


@dataclass(frozen=True)
class PartCommandText:
    part: str
    text: str


def read_command_lines(lines: list[str]) -> list[PartCommandText]:
    """``PART: TEXT`` lines (blank lines and ``#`` comments skipped), or a JSON list of
    ``{"part": ..., "command": ...}`` objects given as one string."""
    from freemotion.commands.errors import CommandError

    joined = "\n".join(lines).strip()
    if joined.startswith("["):
        try:
            items = json.loads(joined)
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


def run_pose_session(items: list[PartCommandText], out: Path, start, *, labels: bool = False,
                     size: int = 512, log=print) -> tuple[list[dict], "object"]:
    """Apply ``items`` to ``start`` (a Pose); write ``step_NN.png``/``step_NN.json`` and
    ``pose.json`` into ``out``. A bad command is reported and skipped; nothing is lost."""
    from freemotion.commands.errors import CommandError
    from freemotion.commands.execute import Poser
    from freemotion.commands.parse import parse_command
    from freemotion.render import CameraState, Renderer, orbit

    out.mkdir(parents=True, exist_ok=True)
    poser = Poser(start)
    reports: list[dict] = []
    with Renderer(size, size) as renderer:
        def picture(step: int) -> Path:
            cam = orbit(CameraState(), poser.camera_yaw_deg)
            path = out / f"step_{step:02d}.png"
            path.write_bytes(renderer.render_png(poser.pose, cam, labels=labels))
            return path

        picture(0)
        for step, item in enumerate(items, 1):
            entry: dict = {"step": step, "part": item.part, "command": item.text}
            try:
                report = poser.execute(parse_command(item.text, item.part))
                entry.update(ok=True, report=report.to_dict(), feedback=report.to_text())
                log(f"{step} {item.part}: {report.to_text()}")
            except CommandError as e:
                entry.update(ok=False, error=str(e))
                log(f"{step} {item.part}: error: {e}")
            entry["image"] = picture(step).name
            (out / f"step_{step:02d}.json").write_text(json.dumps(entry, indent=2))
            reports.append(entry)
    poser.pose.to_json(out / "pose.json")
    return reports, poser.pose


def register(app: typer.Typer, *, bench_app: typer.Typer, eval_app: typer.Typer) -> None:
    @app.command("pose")
    def pose_command(
        out: Path = typer.Option(..., "--out", help="Folder for pose.json, PNGs and reports."),
        commands: Path = typer.Option(None, "--commands", help="File of commands. " + _HELP_LINE),
        command: list[str] = typer.Option(None, "--command", help="One command. " + _HELP_LINE),
        pose: Path = typer.Option(None, "--pose", help="Start pose JSON (default: standing)."),
        labels: bool = typer.Option(False, "--labels", help="Draw joint names in the pictures."),
        size: int = typer.Option(512, "--size", help="Picture width and height (pixels)."),
        as_json: bool = typer.Option(False, "--json", help="Print the reports as JSON."),
    ) -> None:
        """Apply pose commands to the humanoid; write the pose, a PNG and a report per step."""
        from rich.console import Console

        from freemotion.body.pose import Pose, PoseError
        from freemotion.commands.errors import CommandError
        console = Console(stderr=True)
        try:
            lines = commands.read_text().splitlines() if commands else []
            items = read_command_lines(lines + list(command or []))
            start = Pose.from_json(pose) if pose else Pose.standing()
        except (OSError, CommandError, PoseError) as e:
            console.print(f"[red]error:[/red] {e}")
            raise typer.Exit(2)
        reports, final = run_pose_session(items, out, start, labels=labels, size=size,
                                          log=console.print)
        failures = sum(not r["ok"] for r in reports)
        if as_json:
            typer.echo(json.dumps({"out": str(out), "steps": reports}, indent=2))
        else:
            console.print(f"Wrote {out / 'pose.json'} and {len(items) + 1} pictures in {out}")
        if failures:
            raise typer.Exit(1)

    @bench_app.command("commands")
    def bench_commands(
        samples: int = typer.Option(200, help="Random reachable targets per command type."),
        seed: int = typer.Option(0),
        as_json: bool = typer.Option(False, "--json", help="One line of JSON (default: indented)."),
    ) -> None:
        """Latency (median, p95 ms) and residual (mm) of each pose command."""
        from freemotion.commands.bench import run

        result = run(samples=samples, seed=seed)
        typer.echo(json.dumps(result, indent=None if as_json else 2))
