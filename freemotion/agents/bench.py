"""``freemotion bench agents``: the builtin planner over its catalogue.

Per motion: keyframes, model calls per keyframe, commands per body part and the wall time per
keyframe spent outside the model (rendering, IK, parsing, file writes). The builtin model
answers in microseconds, so that time is almost all of the run. ``seconds_per_keyframe`` is
the median over motions.
"""

from __future__ import annotations

import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

from freemotion.agents.builtin.catalog import MOTIONS
from freemotion.agents.session import generate_keyframes


def bench_agents(motions: list[str] | None = None, *, image_size: int = 512,
                 commands_per_part: int = 5) -> dict[str, Any]:
    """Run the builtin planner on each catalogue motion (or ``motions``) and time it."""
    names = motions or [m.name for m in MOTIONS]
    rows = {}
    with tempfile.TemporaryDirectory() as tmp:
        for i, name in enumerate(names):
            start = time.perf_counter()
            run = generate_keyframes(name, llm="builtin", out_dir=Path(tmp) / f"m{i:02d}",
                                     image_size=image_size, commands_per_part=commands_per_part)
            wall = time.perf_counter() - start
            r = run.report
            n = max(r["keyframes"], 1)
            rows[name] = {
                "keyframes": r["keyframes"], "stop_reason": r["stop_reason"],
                "model_calls_per_keyframe": r["model_calls"] / n,
                "commands_per_part_per_keyframe": r["commands_per_part_per_keyframe"],
                "command_errors": r["command_errors"],
                "seconds_per_keyframe": (wall - r["model_wait_s"]) / n,
                "render_s_per_keyframe": r["render_s"] / n,
                "wall_s": wall,
            }
    per_kf = [row["seconds_per_keyframe"] for row in rows.values()]
    return {"benchmark": "agents", "model": "builtin", "image_size": image_size,
            "commands_per_part": commands_per_part,
            "seconds_per_keyframe": statistics.median(per_kf),
            "seconds_per_keyframe_max": max(per_kf), "target_seconds_per_keyframe": 1.0,
            "motions": rows}
