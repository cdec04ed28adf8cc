"""A task's cases: one instruction each, with its scene, task text and what to measure.

A :class:`Case` is everything one run of :func:`freemotion.generate` needs plus the data its
evaluation needs (``meta``). The four tasks build their lists in :mod:`.synthesis`,
:mod:`.hsi` and :mod:`.stepping`; :mod:`.runner` runs any list.
"""

from __future__ import annotations

import re
from dataclasses import asdict, dataclass, field
from typing import Any

from freemotion.errors import InputError

TASKS = ("synthesis", "style", "hsi", "stepping-stones")


class TaskError(InputError):
    """A bad task setting (unknown case, task or option); the message lists what is allowed."""


@dataclass(frozen=True)
class Case:
    """One run of a task.

    ``name`` is the case's folder (unique within the task); ``group`` and ``label`` place it in
    the table (e.g. ``"humanact12"`` / ``"Walk"``); ``task`` is the designer's task text
    (``generate(task=…)``); ``scene`` a :meth:`Scene.to_dict` mapping (None: flat ground);
    ``meta`` what the evaluation needs (contact pair, stones, setting)."""

    name: str
    instruction: str
    group: str
    label: str
    task: str | None = None
    scene: dict[str, Any] | None = None
    seed: int | None = None
    max_keyframes: int | None = None
    meta: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Case:
        return cls(**data)


def slug(text: str) -> str:
    """A folder-safe lower-case name: ``"Lift_dumbbell"`` → ``"lift_dumbbell"``."""
    return re.sub(r"[^a-z0-9]+", "_", text.lower()).strip("_")


def select(cases: list[Case], names: str | None) -> list[Case]:
    """The cases named in a comma-separated list (by name, label or group; case-insensitive),
    in the task's order; None or empty → all.

    Raises:
        TaskError: a name matches no case (the message lists a few valid ones).
    """
    if not names:
        return cases
    wanted = [n.strip().lower() for n in names.split(",") if n.strip()]
    out: list[Case] = []
    for w in wanted:
        hit = [c for c in cases if w in (c.name.lower(), c.label.lower(), slug(c.label),
                                         c.group.lower())]
        if not hit:
            sample = ", ".join(c.name for c in cases[:8])
            raise TaskError(f"no case named {w!r}; cases are named like: {sample} … "
                            "(a name, a label or a group)")
        out += [c for c in hit if c not in out]
    order = {c.name: i for i, c in enumerate(cases)}
    return sorted(out, key=lambda c: order[c.name])
