"""``freemotion generate`` (the keyframe stage for now) and ``freemotion bench agents``.

Thin: parsing options and printing; the work is :func:`~freemotion.agents.session.run_keyframes`.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

import typer

if TYPE_CHECKING:  # pragma: no cover
    from rich.console import Console

    from freemotion.agents.session import KeyframeRun
    from freemotion.progress import Progress, ProgressEvent


def _summary(run: KeyframeRun) -> dict[str, Any]:
    """The JSON line of one run: folder, model, designed keyframes (the start pose not
    counted), why it stopped, duration (s), model calls, seed."""
    return {"out": str(run.directory), "model": run.model, "keyframes": len(run.keyframes) - 1,
            "stop_reason": run.stop_reason, "duration_s": float(run.times_s[-1]),
            "model_calls": run.report.get("model_calls"), "seed": run.settings.seed}


def register(app: typer.Typer, *, bench_app: typer.Typer, eval_app: typer.Typer) -> None:
    @app.command("keyframes")
    def generate(
        text: str = typer.Argument("", help="The instruction, e.g. \"a person walks forward\"."),
        out: Path | None = typer.Option(None, "--out", metavar="DIR",
                                        help="Output folder of the run."),
        llm: str | None = typer.Option(None, "--llm", metavar="SPEC",
                                       show_default="configured, else builtin",
                                       help="Model spec: openai:MODEL, anthropic:MODEL, "
                                       "ollama:MODEL, replay:DIR, human, builtin."),
        max_keyframes: int | None = typer.Option(None, "--max-keyframes", show_default="40",
                                                 help="Most keyframes to design per sub-motion."),
        commands_per_part: int | None = typer.Option(None, "--commands-per-part",
                                                     show_default="5", help="Most commands "
                                                     "per body part and keyframe."),
        samples: int = typer.Option(1, "--samples", help="Independent runs (DIR/sample_00 …) "
                                    "with seeds SEED, SEED+1 …"),
        seed: int | None = typer.Option(None, "--seed", show_default="0",
                                        help="Sampling seed of the model."),
        temperature: float | None = typer.Option(None, "--temperature",
                                                 show_default="the model's",
                                                 help="Sampling temperature of the model."),
        tracker: str = typer.Option("none", "--tracker", help="Physics tracking after the "
                                    "keyframes (only 'none' so far)."),
        resume: Path | None = typer.Option(None, "--resume", metavar="DIR", help="Continue "
                                           "the interrupted run in this folder."),
        cache: bool = typer.Option(True, "--cache/--no-cache",
                                   help="Read and write the model answer cache."),
        ablation: str | None = typer.Option(None, "--ablation", help="no-body-part-"
                                               "descriptions or no-visual-feedback."),
        image_size: int | None = typer.Option(None, "--image-size", show_default="512",
                                              help="Picture side in pixels."),
        director: bool | None = typer.Option(None, "--director/--no-director",
                                             help="Plan sub-motions first / never (the "
                                             "paper's single pass); default: when TEXT puts "
                                             "parts in order (\"…, then …\")."),
        designer_images: int | None = typer.Option(None, "--designer-images", show_default="2",
                                                   help="Latest pictures the designer sees "
                                                   "(0: all, as in the paper)."),
        as_json: bool = typer.Option(False, "--json", help="Print one JSON object."),
    ) -> None:
        """Design and animate the keyframes of TEXT with the MLLM agents."""
        from rich.console import Console

        from freemotion.agents.session import SessionError, run_keyframes
        from freemotion.llm import LLMError

        err = Console(stderr=True, soft_wrap=True)
        if tracker != "none":
            raise typer.BadParameter("only --tracker none is available in this stage",
                                     param_hint="--tracker")
        directory = resume or out
        if directory is None:
            raise typer.BadParameter("give --out DIR (or --resume DIR)", param_hint="--out")
        if resume is None and not text.strip():
            raise typer.BadParameter("give the instruction TEXT", param_hint="TEXT")
        try:
            runs = run_keyframes(
                text, out_dir=directory, samples=samples, seed=seed, resume=resume is not None,
                llm=llm, max_keyframes=max_keyframes, commands_per_part=commands_per_part,
                temperature=temperature, ablation=ablation, image_size=image_size,
                director=director, designer_images=designer_images, no_cache=not cache,
                progress=None if as_json else _progress_lines(err))
        except (SessionError, LLMError, ValueError, RuntimeError) as e:
            from rich.markup import escape

            from freemotion.errors import FreeMotionError, InputError

            err.print(f"[red]error:[/] {escape(' '.join(str(e).split()))}", soft_wrap=True)
            # Resume helps a run that failed on its way, not a request that was wrong.
            if not isinstance(e, InputError) and (Path(directory) / "state.json").exists():
                err.print(f"The finished steps are saved: continue with --resume "
                          f"{escape(str(directory))}", soft_wrap=True)
            raise typer.Exit(e.exit_code if isinstance(e, FreeMotionError) else 1) from None
        if runs[0].notice:
            err.print(runs[0].notice)
        summary = [_summary(r) for r in runs]
        if as_json:
            typer.echo(json.dumps(summary[0] if len(summary) == 1 else {"samples": summary}))
            return
        for s in summary:
            typer.echo(f"{s['out']}: {s['keyframes']} keyframes over {s['duration_s']:.2f} s "
                       f"({s['stop_reason']}, {s['model_calls']} model calls, {s['model']})")

    @bench_app.command("agents")
    def bench_agents_cmd(
        image_size: int = typer.Option(512, "--image-size", help="Picture side in pixels."),
        motion: list[str] | None = typer.Option(None, "--motion", help="Only these motions."),
        director: bool = typer.Option(True, "--director/--no-director",
                                      help="Also run the long instruction through the director."),
        shadow_size: int | None = typer.Option(None, "--shadow-size", show_default="512",
                                               help="Shadow map of the pictures in texels "
                                               "(0: none)."),
        as_json: bool = typer.Option(False, "--json", help="Print one JSON object."),
    ) -> None:
        """Builtin planner over its catalogue (and one long instruction through the director):
        keyframes, calls, commands, pictures, s per keyframe outside the model."""
        from freemotion.agents.bench import bench_agents

        result = bench_agents(motion or None, image_size=image_size, director=director,
                              shadow_size=shadow_size)
        if as_json:
            typer.echo(json.dumps(result))
            return
        rows = dict(result["motions"])
        if result["director"]:
            rows[f"director ({result['director']['segments']} segments)"] = result["director"]
        for name, row in rows.items():
            typer.echo(f"{name:24s} {row['keyframes']:2d} kf  "
                       f"{row['calls_per_keyframe']:5.1f} calls/kf  "
                       f"{row['renders_per_keyframe']:4.1f} pictures/kf  "
                       f"{row['render_ms'] or 0:6.1f} ms/picture  "
                       f"{row['seconds_per_keyframe']:.2f} s/kf")
        typer.echo(f"median {result['seconds_per_keyframe']:.2f} s per keyframe outside the "
                   f"model (target {result['target_seconds_per_keyframe']})")


def _progress_lines(console: Console) -> Progress:
    """A dim line per keyframe and body part (the commands' events are left to the pipeline's
    live display); the text is escaped, so brackets in it are not taken for markup."""
    from rich.markup import escape

    from freemotion.progress import ProgressKind

    def say(event: ProgressEvent) -> None:
        if event.kind in (ProgressKind.DESIGNER, ProgressKind.PART):
            console.print(f"[dim]{escape(str(event))}[/]")
    return say
