"""The ``freemotion`` command line.

Each package that offers commands has a ``cli.py`` with ``register(app)``; this module only
assembles them, so the command modules stay next to the code they drive.

Errors: a :class:`~freemotion.errors.FreeMotionError` that leaves any command becomes
``error: <message>`` on one line of stderr and the exit code of the error (2 usage or bad input,
1 a failed run); every other exception keeps its traceback, since it is a bug.
"""

from __future__ import annotations

import importlib
import inspect
import re
import sys
from collections.abc import Sequence
from typing import Any

import typer
from typer import _click as click
from typer.core import TyperArgument, TyperGroup, TyperOption

from freemotion.errors import FreeMotionError, RunError


def error_line(e: BaseException) -> str:
    """``e``'s message on one line (line breaks folded into spaces; the class name if empty)."""
    return " ".join(line.strip() for line in str(e).splitlines() if line.strip()) \
        or type(e).__name__


def print_error(e: FreeMotionError) -> None:
    """Write ``error: <message>`` on one line of stderr (rich markup in the message escaped)."""
    from rich.console import Console
    from rich.markup import escape

    # soft_wrap: rich would otherwise break a long message at the console width.
    Console(stderr=True, soft_wrap=True, highlight=False).print(
        f"[red]error:[/red] {escape(error_line(e))}")


#: Type names shown in ``--help`` for the value types (the classic click names, upper case).
_TYPE_NAMES = {"int": "INTEGER", "float": "FLOAT", "str": "TEXT", "path": "PATH"}
#: A choice list longer than this (characters) is shown as the option's name and listed in its
#: help instead: rich would break it mid-word in the narrow type column.
_MAX_CHOICES_CHARS = 16


def _type_name(param: TyperOption | TyperArgument, ctx: click.Context) -> str:
    """``INTEGER``, ``PATH``, ``[ours|mixamo]`` … for a parameter's value."""
    label = param.display_type(ctx).strip("<>")
    if param.type_descriptor.is_choice:
        return f"[{label}]"
    many = label.startswith("list[")
    label = label.removeprefix("list[").removesuffix("]").removesuffix(" range")  # range: apart
    return _TYPE_NAMES.get(label, label.upper()) + ("..." if many else "")


def tidy_help(command: click.Command, ctx: click.Context | None = None) -> None:
    """One look for every ``--help`` of the tree under ``command``: flags show no value type
    (this typer prints ``<bool>``), every value an UPPERCASE name (arguments their own name,
    ``{CLIP}``; options their type or an explicit metavar), long choice lists in the help text.
    Defaults are typer's ``[default: …]`` (described ones via ``show_default="…"``, shown in
    parentheses). Docstring paragraphs are rewrapped to the terminal."""
    ctx = ctx or click.Context(command)
    if command.help:  # a docstring's line breaks are not the terminal's: rewrap paragraphs
        command.help = re.sub(r"(?<!\n)\n(?!\n)", " ", inspect.cleandoc(command.help))
    help_option = command.get_help_option(ctx)  # made once and kept by the command
    for p in [*command.params, *([help_option] if help_option is not None else [])]:
        if isinstance(p, TyperOption) and (p.is_flag or p.count):
            p.metavar = ""
        elif isinstance(p, TyperArgument):
            p.metavar = (p.metavar or p.name or "").upper()
            name = _type_name(p, ctx)
            setattr(p, "display_type_rich", lambda ctx, name=name: name)  # noqa: B010
        elif isinstance(p, TyperOption):
            if p.metavar:
                p.metavar = p.metavar.upper()
                continue
            name = _type_name(p, ctx)
            if len(name) > _MAX_CHOICES_CHARS:
                choices = name.strip("[]").split("|")
                listed = f"One of: {', '.join(choices)}."
                if listed not in (p.help or ""):  # tidy twice, list once
                    p.help = f"{(p.help or '').rstrip()} {listed}"
                longs = [o for o in p.opts if o.startswith("--")]
                name = (longs[0][2:] if longs else p.name or "").upper()
            p.metavar = name
    for sub in getattr(command, "commands", {}).values():
        tidy_help(sub, click.Context(sub, parent=ctx))


class FreeMotionGroup(TyperGroup):
    """The top-level command group: the one place where a FreeMotionError from any command (its
    options included) becomes a one-line message and its exit code (see the module docstring),
    and where every command's ``--help`` gets one look (:func:`tidy_help`)."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        tidy_help(self)

    def main(self, args: Sequence[str] | None = None, prog_name: str | None = None,
             complete_var: str | None = None, standalone_mode: bool = True,
             windows_expand_args: bool = True, **extra: Any) -> Any:
        try:
            return super().main(args=args, prog_name=prog_name, complete_var=complete_var,
                                standalone_mode=standalone_mode,
                                windows_expand_args=windows_expand_args, **extra)
        except FreeMotionError as e:
            if not standalone_mode:  # the caller asked for the exceptions (as click does)
                raise
            print_error(e)
            sys.exit(e.exit_code)
        except OSError as e:  # a path the user gave cannot be read or written
            if not standalone_mode:
                raise
            where = f": {e.filename}" if e.filename else ""
            print_error(RunError(f"{e.strerror or e}{where}"))
            sys.exit(RunError.exit_code)


app = typer.Typer(cls=FreeMotionGroup, add_completion=False, no_args_is_help=True,
                  help="FreeMotion: text to physically plausible humanoid motion.")


def _print_version(value: bool) -> None:
    if value:
        from freemotion import __version__

        typer.echo(__version__)
        raise typer.Exit()


@app.callback()
def _main(
    version: bool = typer.Option(False, "--version", callback=_print_version, is_eager=True,
                                 help="Print the version and exit."),
) -> None:
    """FreeMotion: text to physically plausible humanoid motion."""
#: ``freemotion bench …``: benchmarks that print JSON (see bench/README.md).
bench_app = typer.Typer(no_args_is_help=True, help="Benchmarks (JSON on stdout).")
#: ``freemotion eval …``: metrics of clips.
eval_app = typer.Typer(no_args_is_help=True, help="Evaluate clips.")
app.add_typer(bench_app, name="bench")
app.add_typer(eval_app, name="eval")

_COMMAND_MODULES = (
    "freemotion.commands.cli",
    "freemotion.render.cli",
    "freemotion.motion.cli",
    "freemotion.physics.cli",
    "freemotion.tracking.cli",
    "freemotion.tracking.learned.cli",
    "freemotion.agents.cli",
    "freemotion.viewer.cli",
    "freemotion.tasks.cli",
    "freemotion.pipeline.cli",
    "freemotion.batch.cli",
)


@app.command()
def version() -> None:
    """Print the version."""
    from freemotion import __version__

    typer.echo(__version__)


@app.command()
def generate(
    text: str = typer.Argument(..., help='The instruction, e.g. "a person walks forward".'),
    llm: str = typer.Option(None, "--llm", metavar="SPEC", show_default="configured, else builtin",
                            help="Model spec: openai:MODEL, anthropic:MODEL, ollama:MODEL, "
                            "replay:DIR, human, builtin."),
    scene: str = typer.Option(None, "--scene", help="Scene file (JSON/YAML) or type name."),
    out: str = typer.Option(None, "--out", metavar="DIR", show_default="runs/<time>",
                            help="Run folder."),
    tracker: str = typer.Option("auto", "--tracker", help="auto, controlvae, sampling or none."),
    resume: str = typer.Option(None, "--resume", metavar="DIR",
                               help="Continue the interrupted run in DIR."),
    max_keyframes: int = typer.Option(None, "--max-keyframes", show_default="40",
                                      help="Most keyframes per sub-motion."),
    commands_per_part: int = typer.Option(None, "--commands-per-part", show_default="5",
                                          help="Most commands per body part and keyframe."),
    samples: int = typer.Option(1, "--samples", help="Independent runs DIR/sample_00 … with "
                                "seeds SEED, SEED+1 … (paper, Motion Diversity)."),
    seed: int = typer.Option(None, "--seed", show_default="0", help="Sampling seed of the "
                             "model (and of --samples: SEED, SEED+1 …)."),
    temperature: float = typer.Option(None, "--temperature", show_default="the model's",
                                      help="Sampling temperature of the model."),
    ablation: str = typer.Option(None, "--ablation",
                                 help="no-body-part-descriptions or no-visual-feedback."),
    director: bool = typer.Option(None, "--director/--no-director",
                                  help="Plan sub-motions first / never (the paper's single "
                                  "pass); default: when TEXT puts parts in order."),
    image_size: int = typer.Option(None, "--image-size", show_default="512",
                                   help="Side in pixels of the pictures the agents see."),
    designer_images: int = typer.Option(None, "--designer-images", show_default="2",
                                        help="Latest pictures the designer sees (0: all, as "
                                        "in the paper)."),
    policy: str = typer.Option(None, "--policy", help="Learned tracker checkpoint."),
    tracker_options: str = typer.Option(None, "--tracker-options",
                                        help='Tracker options as JSON, e.g. \'{"samples": 32}\'.'),
    interpolation: str = typer.Option("smooth", "--interpolation", metavar="[smooth|linear]",
                                      help="How keyframes are filled in: velocity-smooth, or "
                                           "the paper's linear/slerp (the ablation)."),
    contact_cleanup: bool = typer.Option(True, "--contact-cleanup/--no-contact-cleanup",
                                         help="Plant feet and hands and clear the ground "
                                              "before tracking."),
    cache: bool = typer.Option(True, "--cache/--no-cache",
                               help="Read and write the model answer cache."),
    preview: bool = typer.Option(True, "--preview/--no-preview",
                                 help="Render the MP4 preview."),
    quiet: bool = typer.Option(False, "--quiet", help="No progress display."),
    as_json: bool = typer.Option(False, "--json", help="Print report.json."),
) -> None:
    """Text → keyframes → interpolation → physics tracking → exports, viewer and report."""
    import json
    from pathlib import Path

    from rich.console import Console

    from freemotion.agents.session import DEFAULT_MAX_KEYFRAMES
    from freemotion.api import generate as run_pipeline
    from freemotion.pipeline.display import PipelineProgress, summary_lines

    console = Console(stderr=True, soft_wrap=True)
    folder = resume or out
    if samples < 1:
        console.print("[red]error:[/red] --samples must be at least 1")
        raise typer.Exit(2)
    options = None
    if tracker_options:
        try:
            options = json.loads(tracker_options)
        except ValueError as e:
            options = e
        if not isinstance(options, dict):
            from freemotion.errors import InputError

            raise InputError(f"--tracker-options must be a JSON object, e.g. "
                             f"'{{\"samples\": 32}}'; got {tracker_options!r}")
    if samples > 1:
        base = Path(folder) if folder else Path("runs") / "samples"
        for i in range(samples):
            sub = base / f"sample_{i:02d}"
            argv = [text, "--out", str(sub), "--tracker", tracker, "--seed",
                    str((seed or 0) + i), "--quiet"]
            if resume:
                argv = [text, "--resume", str(sub), "--tracker", tracker, "--quiet"]
            for flag, v in (("--llm", llm), ("--scene", scene), ("--max-keyframes", max_keyframes),
                            ("--commands-per-part", commands_per_part),
                            ("--temperature", temperature), ("--ablation", ablation),
                            ("--policy", policy), ("--tracker-options", tracker_options),
                            ("--interpolation", interpolation), ("--image-size", image_size),
                            ("--designer-images", designer_images)):
                if v is not None:
                    argv += [flag, str(v)]
            if director is not None:
                argv.append("--director" if director else "--no-director")
            argv += ["--no-cache"] * (not cache) + ["--no-preview"] * (not preview)
            argv += ["--no-contact-cleanup"] * (not contact_cleanup)
            console.print(f"sample {i + 1} of {samples}: {sub}")
            generate_cmd = typer.main.get_command(app)
            generate_cmd.main(["generate", *argv], standalone_mode=False)
        return
    try:
        with PipelineProgress(console, enabled=not (quiet or as_json),
                              max_keyframes=max_keyframes or DEFAULT_MAX_KEYFRAMES) as display:
            result = run_pipeline(
                text, llm=llm, scene=scene, out=folder, tracker=tracker, resume=bool(resume),
                max_keyframes=max_keyframes, commands_per_part=commands_per_part, seed=seed,
                temperature=temperature, ablation=ablation, director=director,
                image_size=image_size, designer_images=designer_images, no_cache=not cache,
                interpolation=interpolation, contact_cleanup=contact_cleanup,
                preview=preview, policy=policy,
                tracker_options=options,
                progress=display.update)
    except Exception as e:  # every error type of the pipeline carries a message for the user
        from rich.markup import escape

        from freemotion.errors import FreeMotionError, InputError, user_error
        from freemotion.pipeline.run_folder import FolderInUse, RunFolder

        message = user_error(e)
        if message is None:
            raise
        # one line, however long (rich would break it at the console width)
        console.print(f"[red]error:[/red] {escape(error_line(e))}",
                      soft_wrap=True)
        # Resume helps a run that failed on its way, not a request that was wrong.
        if (folder and not isinstance(e, (InputError, FolderInUse))
                and RunFolder(Path(folder)).has_run()):
            console.print(f"What was finished is saved; continue with --resume {escape(folder)}",
                          soft_wrap=True)
        raise typer.Exit(e.exit_code if isinstance(e, FreeMotionError) else 1) from None
    if as_json:
        typer.echo(json.dumps(result.report.to_dict(), indent=2, default=float))
        return
    for line in summary_lines(result):
        console.print(line)


def _register_all() -> None:
    for name in _COMMAND_MODULES:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as e:
            if e.name == name:  # that package has no commands (yet)
                continue
            raise
        module.register(app, bench_app=bench_app, eval_app=eval_app)


_register_all()
