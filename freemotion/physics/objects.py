"""Furniture and small objects for human-scene interaction, built from static primitives.

Each object is an :class:`ObjectSpec` (kind, name, floor position, yaw, dimensions in metres);
:func:`object_primitives` turns it into boxes/cylinders/spheres and contact targets:

=========  ====================================================  ============================
kind       dims (defaults)                                       targets
=========  ====================================================  ============================
chair      seat_height .45, width .45, depth .45, back_height .4  ``seat``, ``back``
stool      seat_height .5, radius .18                            ``seat``
sofa       seat_height .42, width 1.8, depth .85, back_height .4  ``seat``, ``back``
bed        height .5, width 1.4, length 2.0                      ``mattress``, ``pillow``
table      height .75, width 1.2, depth .7                       ``top``
box        size .15 (edge), on a table top or the floor          ``object``
cylinder   radius .04, height .2                                 ``object``
sphere     radius .08                                            ``object``
=========  ====================================================  ============================

Targets are world points (m): ``seat`` the centre of the seat's top surface, ``mattress`` the
centre of the mattress top, ``object`` the centre of a small object's top surface (a point on its
surface a hand reaches for). The object's local frame: +x its front (a chair's sitter faces +x),
so a seat is approached from +x.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from freemotion.physics.geometry import Primitive

OBJECT_KINDS = ("chair", "stool", "sofa", "bed", "table", "box", "cylinder", "sphere")
SMALL_KINDS = ("box", "cylinder", "sphere")
_WOOD = (0.55, 0.38, 0.22, 1.0)
_FABRIC = (0.35, 0.45, 0.60, 1.0)
_SHEET = (0.90, 0.90, 0.85, 1.0)
_SMALL = (0.85, 0.25, 0.20, 1.0)
_LEG = 0.025  # half width of furniture legs (m)

_DEFAULTS: dict[str, dict[str, float]] = {
    "chair": {"seat_height": 0.45, "width": 0.45, "depth": 0.45, "back_height": 0.40},
    "stool": {"seat_height": 0.50, "radius": 0.18},
    "sofa": {"seat_height": 0.42, "width": 1.8, "depth": 0.85, "back_height": 0.40},
    "bed": {"height": 0.50, "width": 1.4, "length": 2.0},
    "table": {"height": 0.75, "width": 1.2, "depth": 0.7},
    "box": {"size": 0.15, "base": 0.0},
    "cylinder": {"radius": 0.04, "height": 0.20, "base": 0.0},
    "sphere": {"radius": 0.08, "base": 0.0},
}


@dataclass(frozen=True)
class ObjectSpec:
    """One object: ``kind``, unique ``name``, floor position ``xy`` (m), ``yaw`` (rad) and
    ``dims`` overriding the kind's defaults. Small objects sit at height ``dims['base']``."""

    kind: str
    name: str
    xy: tuple[float, float]
    yaw: float = 0.0
    dims: dict[str, float] = field(default_factory=dict)

    def resolved_dims(self) -> dict[str, float]:
        unknown = set(self.dims) - set(_DEFAULTS[self.kind])
        if unknown:
            raise KeyError(f"{self.kind} {self.name!r}: unknown dims {sorted(unknown)}; allowed: "
                           f"{sorted(_DEFAULTS[self.kind])}")
        return {**_DEFAULTS[self.kind], **{k: float(v) for k, v in self.dims.items()}}


def _local(spec: ObjectSpec, p: tuple[float, float, float]) -> tuple[float, float, float]:
    c, s = np.cos(spec.yaw), np.sin(spec.yaw)
    return (spec.xy[0] + c * p[0] - s * p[1], spec.xy[1] + s * p[0] + c * p[1], p[2])


def _box(spec: ObjectSpec, part: str, centre: tuple[float, float, float],
         half: tuple[float, float, float], rgba: tuple[float, float, float, float]) -> Primitive:
    return Primitive(f"{spec.name}_{part}", "box", _local(spec, centre), half, spec.yaw, rgba)


def _legs(spec: ObjectSpec, hx: float, hy: float, top: float) -> list[Primitive]:
    """Four legs of height ``top`` (m) under a top of half sizes ``hx``, ``hy`` (m)."""
    out = []
    for k, (sx, sy) in enumerate(((1, 1), (1, -1), (-1, 1), (-1, -1))):
        out.append(_box(spec, f"leg{k}", (sx * (hx - _LEG), sy * (hy - _LEG), top / 2),
                        (_LEG, _LEG, top / 2), _WOOD))
    return out


def object_primitives(spec: ObjectSpec) -> tuple[list[Primitive], dict[str, np.ndarray]]:
    """Primitives and named targets (``"<name>/<target>"``) of one object."""
    if spec.kind not in OBJECT_KINDS:
        raise KeyError(f"unknown object kind {spec.kind!r}; kinds are: {', '.join(OBJECT_KINDS)}")
    d = spec.resolved_dims()
    prims: list[Primitive] = []
    t: dict[str, tuple[float, float, float]] = {}
    k = spec.kind
    if k in ("chair", "sofa"):
        hx, hy, h = d["depth"] / 2, d["width"] / 2, d["seat_height"]
        seat_t = 0.04 if k == "chair" else 0.15
        back_t = 0.04 if k == "chair" else 0.15
        rgba = _WOOD if k == "chair" else _FABRIC
        if k == "chair":
            prims += _legs(spec, hx, hy, h - seat_t)
        else:
            prims.append(_box(spec, "base", (0, 0, (h - seat_t) / 2), (hx, hy, (h - seat_t) / 2),
                              rgba))
        prims.append(_box(spec, "seat", (0, 0, h - seat_t / 2), (hx, hy, seat_t / 2), rgba))
        bh = d["back_height"]
        prims.append(_box(spec, "back", (-hx + back_t / 2, 0, h + bh / 2),
                          (back_t / 2, hy, bh / 2), rgba))
        t["seat"] = (back_t / 2, 0.0, h)
        t["back"] = (-hx + back_t, 0.0, h + bh / 2)
    elif k == "stool":
        r, h = d["radius"], d["seat_height"]
        prims.append(Primitive(f"{spec.name}_seat", "cylinder", _local(spec, (0, 0, h - 0.02)),
                               (r, 0.02), spec.yaw, _WOOD))
        prims.append(Primitive(f"{spec.name}_post", "cylinder",
                               _local(spec, (0, 0, (h - 0.04) / 2)), (0.03, (h - 0.04) / 2),
                               spec.yaw, _WOOD))
        t["seat"] = (0.0, 0.0, h)
    elif k == "bed":
        hx, hy, h = d["length"] / 2, d["width"] / 2, d["height"]
        frame_h = h - 0.2
        prims.append(_box(spec, "frame", (0, 0, frame_h / 2), (hx, hy, frame_h / 2), _WOOD))
        prims.append(_box(spec, "mattress", (0, 0, frame_h + 0.1), (hx, hy, 0.1), _SHEET))
        prims.append(_box(spec, "pillow", (-hx + 0.2, 0, h + 0.05), (0.15, hy * 0.6, 0.05),
                          _SHEET))
        t["mattress"] = (0.0, 0.0, h)
        t["pillow"] = (-hx + 0.2, 0.0, h + 0.1)
    elif k == "table":
        hx, hy, h = d["depth"] / 2, d["width"] / 2, d["height"]
        prims += _legs(spec, hx, hy, h - 0.04)
        prims.append(_box(spec, "top", (0, 0, h - 0.02), (hx, hy, 0.02), _WOOD))
        t["top"] = (0.0, 0.0, h)
    elif k == "box":
        a, b = d["size"] / 2, d["base"]
        prims.append(_box(spec, "body", (0, 0, b + a), (a, a, a), _SMALL))
        t["object"] = (0.0, 0.0, b + 2 * a)
    elif k == "cylinder":
        r, hh, b = d["radius"], d["height"] / 2, d["base"]
        prims.append(Primitive(f"{spec.name}_body", "cylinder", _local(spec, (0, 0, b + hh)),
                               (r, hh), spec.yaw, _SMALL))
        t["object"] = (0.0, 0.0, b + 2 * hh)
    else:  # sphere
        r, b = d["radius"], d["base"]
        prims.append(Primitive(f"{spec.name}_body", "sphere", _local(spec, (0, 0, b + r)), (r,),
                               spec.yaw, _SMALL))
        t["object"] = (0.0, 0.0, b + 2 * r)
    targets = {f"{spec.name}/{n}": np.array(_local(spec, p)) for n, p in t.items()}
    return prims, targets


def random_objects(seed: int, n: int = 20, *, spacing: float = 3.0) -> list[ObjectSpec]:
    """``n`` distinct objects drawn from a seed: furniture of random kind and size laid out on a
    grid ``spacing`` m apart (the origin cell stays free for the character), and on each table a
    small object (box, cylinder or sphere) of random size placed on its top.

    Small objects count towards ``n``; sizes are drawn so that no two objects are equal."""
    rng = np.random.default_rng(seed)
    out: list[ObjectSpec] = []
    furniture = ("chair", "stool", "sofa", "bed", "table")
    cols = int(np.ceil(np.sqrt(n + 1)))
    cell = 1
    while len(out) < n:
        gx, gy = cell % cols, cell // cols
        cell += 1
        kind = furniture[len(out) % len(furniture)] if len(out) < len(furniture) else \
            str(rng.choice(furniture))
        name = f"{kind}{len(out)}"
        xy = (gx * spacing, (gy - cols / 2) * spacing)
        yaw = float(rng.uniform(-np.pi, np.pi))
        dims: dict[str, float]
        if kind == "chair":
            dims = {"seat_height": rng.uniform(0.38, 0.55), "width": rng.uniform(0.4, 0.55),
                    "depth": rng.uniform(0.4, 0.55), "back_height": rng.uniform(0.3, 0.55)}
        elif kind == "stool":
            dims = {"seat_height": rng.uniform(0.3, 0.75), "radius": rng.uniform(0.14, 0.22)}
        elif kind == "sofa":
            dims = {"seat_height": rng.uniform(0.36, 0.48), "width": rng.uniform(1.4, 2.2),
                    "depth": rng.uniform(0.75, 0.95), "back_height": rng.uniform(0.3, 0.5)}
        elif kind == "bed":
            dims = {"height": rng.uniform(0.4, 0.65), "width": rng.uniform(0.9, 1.8),
                    "length": rng.uniform(1.9, 2.2)}
        else:
            dims = {"height": rng.uniform(0.65, 0.95), "width": rng.uniform(0.8, 1.6),
                    "depth": rng.uniform(0.6, 0.9)}
        dims = {k: round(float(v), 3) for k, v in dims.items()}
        out.append(ObjectSpec(kind, name, xy, yaw, dims))
        if kind == "table" and len(out) < n:
            small = str(rng.choice(SMALL_KINDS))
            sd: dict[str, float]
            if small == "box":
                sd = {"size": rng.uniform(0.06, 0.2)}
            elif small == "cylinder":
                sd = {"radius": rng.uniform(0.03, 0.07), "height": rng.uniform(0.1, 0.3)}
            else:
                sd = {"radius": rng.uniform(0.04, 0.1)}
            sd = {k: round(float(v), 3) for k, v in sd.items()}
            sd["base"] = dims["height"]
            off = (float(rng.uniform(-0.2, 0.2)), float(rng.uniform(-0.3, 0.3)))
            c, s = np.cos(yaw), np.sin(yaw)
            sxy = (xy[0] + c * off[0] - s * off[1], xy[1] + s * off[0] + c * off[1])
            out.append(ObjectSpec(small, f"{small}{len(out)}", sxy, yaw, sd))
    return out
