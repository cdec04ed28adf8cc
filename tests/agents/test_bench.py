"""``freemotion bench agents`` on one catalogue motion with small pictures: its JSON keys, finite
numbers, and the run it measured."""

from __future__ import annotations

import statistics

from tests.support.bench import assert_finite, bench_json


def test_bench_agents_measures_the_builtin_planner_on_a_motion():
    data = bench_json("agents", "--image-size", "32", "--motion", "a person waves", "--json")
    assert (data["benchmark"], data["model"], data["image_size"]) == ("agents", "builtin", 32)
    assert data["commands_per_part"] == 5 and data["target_seconds_per_keyframe"] == 1.0
    (name, row), = data["motions"].items()
    assert name == "a person waves"
    assert set(row) == {"keyframes", "stop_reason", "model_calls_per_keyframe",
                        "commands_per_part_per_keyframe", "command_errors", "seconds_per_keyframe",
                        "render_s_per_keyframe", "wall_s"}
    # The builtin wave: five keyframes, the designer's "Done", every command accepted, and only
    # the right arm moved.
    assert row["keyframes"] == 5 and row["stop_reason"] == "done" and row["command_errors"] == 0
    assert row["model_calls_per_keyframe"] > 1.0  # the designer, and the animator per part
    moved = {p for p, n in row["commands_per_part_per_keyframe"].items() if n > 0}
    assert moved == {"right_arm"}
    assert data["seconds_per_keyframe"] == statistics.median([row["seconds_per_keyframe"]])
    assert data["seconds_per_keyframe_max"] == row["seconds_per_keyframe"]
    assert_finite(data)
