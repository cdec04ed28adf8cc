"""Run ``freemotion bench …`` in this process and check what it prints."""

from __future__ import annotations

import json
import math
from collections.abc import Iterator
from typing import Any

from typer.testing import CliRunner


def bench_json(*args: str) -> dict[str, Any]:
    """``freemotion bench ARGS``: exit code 0, and its stdout is one JSON object."""
    from freemotion.cli import app

    result = CliRunner().invoke(app, ["bench", *args])
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    assert isinstance(data, dict)
    return data


def numbers(value: Any, path: str = "") -> Iterator[tuple[str, float]]:
    """Every number in a JSON value, with its path (``a.b.0``); booleans are not numbers."""
    if isinstance(value, dict):
        for k, v in value.items():
            yield from numbers(v, f"{path}.{k}" if path else str(k))
    elif isinstance(value, list):
        for i, v in enumerate(value):
            yield from numbers(v, f"{path}.{i}")
    elif isinstance(value, (int, float)) and not isinstance(value, bool):
        yield path, float(value)


def assert_finite(value: Any) -> int:
    """Every number in ``value`` is finite (JSON's NaN and Infinity are not); returns how many
    there are."""
    found = list(numbers(value))
    bad = [(p, v) for p, v in found if not math.isfinite(v)]
    assert not bad, bad
    return len(found)
