"""Parse commands from the paper's text format or from JSON, and validate them for a body part.

Text, as in the paper's prompts (numbers are per body part, see :mod:`.catalog`)::

    command2, selected end effector right_toes, movement [0, 0.1, 0.1]
    command1, rotation [0, 0, 0], movement [0, -0.2, 0], support points [left_toes, right_toes]
    command3, selected joint right_knee, roll_degree 15

JSON: ``{"command": "end_effector_movement", "effector": "right_toes", "movement": [0, 0.1, 0.1]}``
(``command`` is a kind name from :data:`~.types.CommandKind` or ``"commandN"``).

Everything that is wrong raises :class:`~.errors.CommandError` with a message for the MLLM.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Iterable
from typing import Any, TypeGuard

from freemotion.body.skeleton import SKELETON
from freemotion.commands import catalog
from freemotion.commands.catalog import PartCommand
from freemotion.commands.errors import CommandError
from freemotion.commands.types import (
    CameraRotation,
    Command,
    CommandKind,
    EndEffectorMovement,
    JointMovement,
    JointRoll,
    PelvisWithoutSupport,
    PelvisWithSupport,
)

_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|[-+]?(?:nan|inf(?:inity)?)"
_COMMAND_RE = re.compile(r"command\s*(\d+)", re.IGNORECASE)
_JOINT_RE = re.compile(r"\b(" + "|".join(sorted(SKELETON.names, key=len, reverse=True)) + r")\b")


def _allowed_text(part: str) -> str:
    return " ".join(f"{c.format}." for c in catalog.part_commands(part))


def _vector(text: str, label: str, command: PartCommand) -> tuple[float, float, float]:
    m = re.search(label + r"\s*[:=]?\s*\{?\s*(?:\[[^\]]*\]\s*:\s*)?\[([^\]]*)\]", text,
                  re.IGNORECASE)
    if m is None:
        raise CommandError(f"command{command.number} ({command.name}) needs '{label} [a, b, c]' "
                           f"with three numbers; the format is: {command.format}")
    return _three_numbers(m.group(1), label)


def _three_numbers(body: str | list, label: str) -> tuple[float, float, float]:
    if isinstance(body, str):
        parts = [p for p in re.split(r"[,\s;]+", body.strip()) if p]
    else:
        parts = list(body)
    if len(parts) != 3:
        raise CommandError(f"{label} needs exactly three numbers [x, y, z], got {len(parts)}: "
                           f"{parts!r}")
    out = []
    for p in parts:
        try:
            v = float(p)
        except (TypeError, ValueError):
            raise CommandError(f"{label} has a value that is not a number: {p!r}") from None
        if not math.isfinite(v):
            raise CommandError(f"{label} has a value that is not finite: {p!r}")
        out.append(v)
    return (out[0], out[1], out[2])


def _degrees(text: str, command: PartCommand) -> float:
    m = re.search(r"(?:roll_degree|rotate_degree|degrees?)\s*[:=]?\s*\{?\s*(?:α|alpha)?\s*:?\s*("
                  + _NUMBER + r")", text, re.IGNORECASE)
    if m is None:
        raise CommandError(f"command{command.number} ({command.name}) needs a number of degrees; "
                           f"the format is: {command.format}")
    return _finite(m.group(1), "degree")


def _finite(value: Any, label: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise CommandError(f"{label} is not a number: {value!r}") from None
    if not math.isfinite(v):
        raise CommandError(f"{label} is not finite: {value!r}")
    return v


def _selected_joint(text: str, command: PartCommand) -> str:
    m = re.search(r"selected\s+(?:joint|end\s*effector)\s*[:=]?\s*\{?\s*(?:CHOICE\s*:\s*)?"
                  r"([A-Za-z_]+)", text, re.IGNORECASE)
    name = m.group(1).lower() if m else None
    if name is None:
        found = _JOINT_RE.findall(text)
        name = found[0] if found else None
    if name is None:
        raise CommandError(f"command{command.number} ({command.name}) needs a joint; choose one "
                           f"of: {', '.join(command.choices)}")
    return name


def _support(text: str) -> tuple[str, ...]:
    m = re.search(r"support\s*points?\s*[:=]?(.*)$", text, re.IGNORECASE | re.DOTALL)
    if m is None:
        return ()
    return tuple(dict.fromkeys(_JOINT_RE.findall(m.group(1))))


def _check_choice(name: str, command: PartCommand, part: str) -> str:
    if name not in command.choices:
        where = ("not a joint of the humanoid" if name not in SKELETON.index
                 else f"not available to command{command.number} ({command.name}) for the {part}")
        raise CommandError(f"{name!r} is {where}; choose one of: {', '.join(command.choices)}")
    return name


def _check_movement(v: tuple[float, float, float], label: str = "movement") -> None:
    norm = math.sqrt(sum(x * x for x in v))
    if norm > catalog.MAX_MOVEMENT_M:
        raise CommandError(f"{label} {list(v)} is {norm:.2f} m long; at most "
                           f"{catalog.MAX_MOVEMENT_M} m is allowed in one command")


def _check_angle(v: float, limit: float, label: str) -> None:
    if abs(v) > limit:
        raise CommandError(f"{label} {v:g} degrees is too large; use at most {limit:g} degrees")


def build(kind: CommandKind, fields: dict[str, Any], part: str,
          number: int | None = None) -> Command:
    """Build and validate a command of ``kind`` for ``part`` from already-extracted fields."""
    command = catalog.find(part, kind)
    if command is None:
        allowed = ", ".join(f"command{c.number} ({c.name})" for c in catalog.part_commands(part))
        raise CommandError(f"{catalog.NAMES.get(kind, kind)} is not available for the {part}; "
                           f"available: {allowed}")
    if kind in ("joint_movement", "end_effector_movement"):
        joint = _check_choice(str(fields["joint"]), command, part)
        mv = _three_numbers(fields["movement"], "movement") if not isinstance(
            fields["movement"], tuple) else fields["movement"]
        _check_movement(mv)
        return (JointMovement(joint, mv) if kind == "joint_movement"
                else EndEffectorMovement(joint, mv))
    if kind in ("pelvis_with_support", "pelvis_without_support"):
        rot = fields.get("rotation", (0.0, 0.0, 0.0))
        mv = fields.get("movement", (0.0, 0.0, 0.0))
        rot = rot if isinstance(rot, tuple) else _three_numbers(rot, "rotation")
        mv = mv if isinstance(mv, tuple) else _three_numbers(mv, "movement")
        for r in rot:
            _check_angle(r, catalog.MAX_ROTATION_DEG, "rotation")
        _check_movement(mv)
        if kind == "pelvis_without_support":
            return PelvisWithoutSupport(rot, mv)
        support = tuple(fields.get("support") or ())
        if not support:
            raise CommandError(
                f"command{command.number} ({command.name}) needs at least one support point; "
                f"choose from: {', '.join(command.choices)} (or use the command without support "
                "points)")
        for s in support:
            _check_choice(str(s), command, part)
        sides = [catalog.SUPPORT_CHAIN_ROOT[s] for s in support]
        if len(set(sides)) != len(sides):
            raise CommandError("support points must be on different limbs (one per leg or arm); "
                               f"got {list(support)}")
        return PelvisWithSupport(rot, mv, support)
    if kind == "joint_roll":
        joint = _check_choice(str(fields["joint"]), command, part)
        deg = _finite(fields["degrees"], "roll_degree")
        _check_angle(deg, catalog.MAX_ROTATION_DEG, "roll_degree")
        return JointRoll(joint, deg)
    deg = _finite(fields["degrees"], "rotate_degree")
    _check_angle(deg, catalog.MAX_CAMERA_DEG, "rotate_degree")
    return CameraRotation(deg)


def parse_command(text: str, part: str) -> Command:
    """Parse one command written in the paper's text format (or JSON) for ``part``."""
    if not isinstance(text, str) or not text.strip():
        raise CommandError(f"empty command; the commands for the {part} are: {_allowed_text(part)}")
    stripped = text.strip()
    if stripped.startswith("{"):
        try:
            data = json.loads(stripped)
        except json.JSONDecodeError as e:
            raise CommandError(f"the command looks like JSON but is malformed: {e.msg}") from None
        return parse_json(data, part)
    m = _COMMAND_RE.search(stripped)
    commands = catalog.part_commands(part)
    if m is None:
        raise CommandError(f"no 'commandN' found; the commands for the {part} are: "
                           f"{_allowed_text(part)}")
    number = int(m.group(1))
    if not 1 <= number <= len(commands):
        raise CommandError(f"command{number} does not exist for the {part}; use one of: "
                           f"{_allowed_text(part)}")
    command = commands[number - 1]
    rest = stripped[m.end():]
    kind = command.kind
    fields: dict[str, Any]
    if kind in ("joint_movement", "end_effector_movement"):
        fields = {"joint": _selected_joint(rest, command),
                  "movement": _vector(rest, "movement", command)}
    elif kind in ("pelvis_with_support", "pelvis_without_support"):
        has_rot = re.search(r"rotation", rest, re.IGNORECASE)
        has_mv = re.search(r"movement", rest, re.IGNORECASE)
        if not has_rot and not has_mv:
            raise CommandError(f"command{number} ({command.name}) needs a rotation and/or a "
                               f"movement; the format is: {command.format}")
        fields = {"rotation": _vector(rest, "rotation", command) if has_rot else (0.0, 0.0, 0.0),
                  "movement": _vector(rest, "movement", command) if has_mv else (0.0, 0.0, 0.0),
                  "support": _support(rest)}
        unknown = [w for w in re.findall(r"\b[a-z]+_[a-z_]+\b", _support_text(rest))
                   if w not in SKELETON.index]
        if unknown:
            raise CommandError(f"unknown support point {unknown[0]!r}; choose from: "
                               f"{', '.join(command.choices)}")
    elif kind == "joint_roll":
        fields = {"joint": _selected_joint(rest, command), "degrees": _degrees(rest, command)}
    else:
        fields = {"degrees": _degrees(rest, command)}
    return build(kind, fields, part, number)


def _support_text(text: str) -> str:
    m = re.search(r"support\s*points?\s*[:=]?(.*)$", text, re.IGNORECASE | re.DOTALL)
    return m.group(1) if m else ""


_JSON_KEYS = {"joint", "effector", "movement", "rotation", "support", "support_points",
              "degrees", "roll_degree", "rotate_degree", "command", "kind"}


def _is_kind(name: object) -> TypeGuard[CommandKind]:
    return isinstance(name, str) and name in catalog.NAMES


def parse_json(data: Any, part: str) -> Command:
    """Parse a command given as a JSON object (see module docstring)."""
    if not isinstance(data, dict):
        raise CommandError("a JSON command must be an object such as "
                           '{"command": "joint_roll", "joint": "left_knee", "degrees": 10}')
    raw = data.get("command", data.get("kind"))
    commands = catalog.part_commands(part)
    if isinstance(raw, str) and (m := re.fullmatch(r"command\s*(\d+)", raw.strip(), re.I)):
        n = int(m.group(1))
        if not 1 <= n <= len(commands):
            raise CommandError(f"command{n} does not exist for the {part}; use one of: "
                               f"{_allowed_text(part)}")
        kind = commands[n - 1].kind
    elif _is_kind(raw):
        kind = raw
    else:
        raise CommandError(f"unknown command {raw!r}; kinds are: {', '.join(catalog.NAMES)}")
    extra = set(data) - _JSON_KEYS
    if extra:
        raise CommandError(f"unknown keys {sorted(extra)} in the command; allowed: "
                           f"{sorted(_JSON_KEYS)}")
    fields: dict[str, Any] = {
        "joint": data.get("joint", data.get("effector")),
        "movement": data.get("movement", [0, 0, 0]),
        "rotation": data.get("rotation", [0, 0, 0]),
        "support": data.get("support", data.get("support_points", [])),
        "degrees": data.get("degrees", data.get("roll_degree", data.get("rotate_degree"))),
    }
    if (kind in ("joint_movement", "end_effector_movement", "joint_roll")
            and fields["joint"] is None):
        raise CommandError(f"{catalog.NAMES[kind]} needs a 'joint'")
    if kind in ("joint_roll", "camera_rotation") and fields["degrees"] is None:
        raise CommandError(f"{catalog.NAMES[kind]} needs 'degrees'")
    for key in ("movement", "rotation"):
        if not isinstance(fields[key], (list, tuple)):
            raise CommandError(f"{key} must be a list of three numbers")
    if isinstance(fields["support"], str):
        fields["support"] = [fields["support"]]
    return build(kind, fields, part)


def format_command(command: Command, part: str) -> str:
    """The paper's text form of ``command`` for ``part`` (inverse of :func:`parse_command`)."""
    c = catalog.find(part, command.kind)
    if c is None:
        raise CommandError(f"{catalog.NAMES[command.kind]} is not available for the {part}")

    def v(x: Iterable[float]) -> str:
        return "[" + ", ".join(f"{a:g}" for a in x) + "]"

    if isinstance(command, JointMovement):
        return f"command{c.number}, selected joint {command.joint}, movement {v(command.movement)}"
    if isinstance(command, EndEffectorMovement):
        return (f"command{c.number}, selected end effector {command.effector}, "
                f"movement {v(command.movement)}")
    if isinstance(command, PelvisWithSupport):
        return (f"command{c.number}, rotation {v(command.rotation)}, movement "
                f"{v(command.movement)}, support points [{', '.join(command.support)}]")
    if isinstance(command, PelvisWithoutSupport):
        return f"command{c.number}, rotation {v(command.rotation)}, movement {v(command.movement)}"
    if isinstance(command, JointRoll):
        return f"command{c.number}, selected joint {command.joint}, roll_degree {command.degrees:g}"
    return f"command{c.number}, rotate_degree {command.degrees:g}"
