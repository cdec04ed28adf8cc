"""``freemotion bench commands`` on a few targets: its JSON keys, finite numbers, reached
targets."""

from __future__ import annotations

import pytest

from freemotion.commands import catalog
from tests.support.bench import assert_finite, bench_json

TIMES = ("median_ms", "p95_ms", "max_ms")
RESIDUALS = ("median_residual_mm", "max_residual_mm", "reached_fraction")


def test_bench_commands_times_every_command_and_reaches_its_targets():
    data = bench_json("commands", "--samples", "3", "--seed", "1", "--json")
    assert (data["samples_per_command"], data["seed"]) == (3, 1)
    assert list(data["commands"]) == list(catalog.NAMES)
    for kind, row in data["commands"].items():
        # The commands that move a body point report how close they came; the others (the
        # pelvis without support, a roll, the camera) only their time.
        measured = kind not in ("pelvis_without_support", "joint_roll", "camera_rotation")
        assert set(row) == set(TIMES) | (set(RESIDUALS) if measured else set()), kind
        assert row["median_ms"] <= row["p95_ms"] <= row["max_ms"], kind
        if measured:
            # The targets are reachable by construction: every one is reached, to under 1 mm.
            assert row["reached_fraction"] == 1.0, kind
            assert row["median_residual_mm"] <= row["max_residual_mm"] < 1.0, kind
    assert data["max_residual_mm"] == pytest.approx(
        max(r["max_residual_mm"] for r in data["commands"].values() if "max_residual_mm" in r))
    for key in ("median_ms", "p95_ms", "median_residual_mm", "parse_median_ms"):
        assert key in data, key
    assert assert_finite(data) == 6 * 3 + 3 * 3 + 2 + 5
