"""`Scene`: an environment as data (type, parameters, seed), its files, and its geometry.

A scene file is JSON or YAML::

    format: freemotion.scene/1
    type: stepping_stones          # flat | terrain | stepping_stones | objects
    seed: 3
    params: {n_stones: 10, d: [0.6, 0.8], pitch_deg: [-10, 10], yaw_deg: [-15, 15]}

Parameters per type (metres, degrees; anything left out takes the default shown):

* ``flat``: ``floor_z`` 0.
* ``terrain``: ``kind`` rough | slope | steps; ``size`` [20, 10] (length along +X, width),
  ``x0`` -4 (where the field starts),
  ``resolution`` 0.1, ``flat_start`` 1.0; rough: ``amplitude`` 0.05, ``wavelength`` 0.5;
  slope: ``angle_deg`` 10, ``run`` 6; steps: ``height`` 0.1, ``width`` 0.4, ``count`` 6.
* ``stepping_stones``: either ``steps`` (a list of ``[d, pitch_deg, yaw_deg]``) or random ones:
  ``n_stones`` 10, ``d`` [0.6, 0.8], ``pitch_deg`` [-10, 10], ``yaw_deg`` [-15, 15];
  ``stone_size`` [0.5, 0.75], ``start_size`` [1.2, 1.0], ``fall_margin`` 0.1.
* ``objects``: either ``objects`` (a list of ``{kind, name, xy, yaw_deg, dims}``, see
  :mod:`freemotion.physics.objects`) or ``n_objects`` 20 random ones from the seed.

The character always starts at the origin facing +X with the ground (or start stone) at z = 0.
"""

from __future__ import annotations

import copy
import json
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from freemotion.body.mjcf import ModelParts
from freemotion.errors import InputError
from freemotion.physics.geometry import SCENE_PREFIX, SceneGeometry

if TYPE_CHECKING:
    from freemotion.physics.sim import BodyState

SCENE_FORMAT = "freemotion.scene/1"
SCENE_TYPES = ("flat", "terrain", "stepping_stones", "objects")
TERRAIN_KINDS = ("rough", "slope", "steps")

_DEFAULTS: dict[str, dict[str, Any]] = {
    "flat": {"floor_z": 0.0},
    "terrain": {"kind": "rough", "size": [20.0, 10.0], "x0": -4.0, "resolution": 0.1,
                "flat_start": 1.0},
    "stepping_stones": {"n_stones": 10, "d": [0.6, 0.8], "pitch_deg": [-10.0, 10.0],
                        "yaw_deg": [-15.0, 15.0], "stone_size": [0.5, 0.75],
                        "start_size": [1.2, 1.0], "fall_margin": 0.1},
    "objects": {"n_objects": 20},
}
_TERRAIN_PARAMS = {
    "rough": {"amplitude": 0.05, "wavelength": 0.5},
    "slope": {"angle_deg": 10.0, "run": 6.0},
    "steps": {"height": 0.1, "width": 0.4, "count": 6},
}
_OPTIONAL = {"stepping_stones": {"steps"}, "objects": {"objects"}}


class SceneError(InputError):
    """A scene that cannot be built or read; the message names the bad field and what is allowed."""


#: Parameters that count things (stones, objects, terrain steps).
_COUNTS = {"n_stones", "n_objects", "count"}


def _check_finite(value: Any, where: str) -> None:
    """Raise :class:`SceneError` for a NaN or infinite number anywhere in ``value`` (nested
    mappings and lists), naming where it is."""
    if isinstance(value, dict):
        for k, v in value.items():
            _check_finite(v, f"{where}.{k}")
    elif isinstance(value, (list, tuple)):
        for i, v in enumerate(value):
            _check_finite(v, f"{where}[{i}]")
    elif isinstance(value, (float, np.floating)) and not np.isfinite(value):
        raise SceneError(f"{where} must be a finite number, got {value!r}")


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool)


def _check_like(value: Any, default: Any, where: str) -> None:
    """Raise :class:`SceneError` when ``value`` is not the kind of value ``default`` is (a
    number, or a list of numbers): a quoted or misspelled number (YAML reads ``NaN`` as the
    text 'NaN') would otherwise reach the scene's geometry."""
    if _is_number(default) and not _is_number(value):
        raise SceneError(f"{where} must be a number, got {value!r}")
    if isinstance(default, list) and not (isinstance(value, (list, tuple))
                                          and all(_is_number(v) for v in value)):
        raise SceneError(f"{where} must be a list of numbers like {default}, got {value!r}")


@dataclass
class Scene:
    """An environment: ``type`` (one of :data:`SCENE_TYPES`), ``params`` and ``seed``."""

    type: str = "flat"
    params: dict[str, Any] = field(default_factory=dict)
    seed: int = 0

    def __post_init__(self) -> None:
        if self.type not in SCENE_TYPES:
            raise SceneError(f"unknown scene type {self.type!r}; "
                             f"types are: {', '.join(SCENE_TYPES)}")
        if not isinstance(self.params, dict):
            raise SceneError("scene params must be a mapping of name: value")
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)):
            raise SceneError(f"scene seed must be an integer, got {self.seed!r}")
        self.seed = int(self.seed)
        allowed = set(_DEFAULTS[self.type]) | _OPTIONAL.get(self.type, set())
        if self.type == "terrain":
            kind = self.params.get("kind", "rough")
            if kind not in TERRAIN_KINDS:
                raise SceneError(f"unknown terrain kind {kind!r}; "
                                 f"kinds are: {', '.join(TERRAIN_KINDS)}")
            allowed |= set(_TERRAIN_PARAMS[kind])
        unknown = sorted(set(self.params) - allowed)
        if unknown:
            raise SceneError(f"{self.type} scene: unknown params {unknown}; "
                             f"allowed: {sorted(allowed)}")
        defaults = dict(_DEFAULTS[self.type])
        if self.type == "terrain":
            defaults.update(_TERRAIN_PARAMS[self.params.get("kind", "rough")])
        for name in set(self.params) & set(defaults):
            _check_like(self.params[name], defaults[name], f"{self.type} scene params.{name}")
        _check_finite(self.params, f"{self.type} scene params")
        for name in _COUNTS & set(self.params):
            n = self.params[name]
            if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
                raise SceneError(f"{self.type} scene: {name} must be a whole number >= 1, "
                                 f"got {n!r}")
        # Build now so that a bad value fails here, with the scene's name for it.
        _ = self.geometry

    # --- construction -------------------------------------------------------------------
    @classmethod
    def flat(cls) -> Scene:
        return cls("flat")

    def resolved_params(self) -> dict[str, Any]:
        p = copy.deepcopy(_DEFAULTS[self.type])
        if self.type == "terrain":
            p.update(_TERRAIN_PARAMS[self.params.get("kind", "rough")])
        p.update(copy.deepcopy(self.params))
        return p

    # --- files --------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        return {"format": SCENE_FORMAT, "type": self.type, "seed": self.seed,
                "params": copy.deepcopy(self.params)}

    @classmethod
    def from_dict(cls, data: Any, *, source: str = "scene") -> Scene:
        if not isinstance(data, dict):
            raise SceneError(f"{source}: a scene must be a mapping with keys type, params, seed")
        fmt = data.get("format", SCENE_FORMAT)
        if fmt != SCENE_FORMAT:
            raise SceneError(f"{source}: unsupported scene format {fmt!r}; "
                             f"expected {SCENE_FORMAT!r}")
        extra = sorted(set(data) - {"format", "type", "params", "seed"})
        if extra:
            raise SceneError(f"{source}: unknown keys {extra}; allowed: format, type, params, seed")
        if "type" not in data:
            raise SceneError(f"{source}: missing 'type' (one of {', '.join(SCENE_TYPES)})")
        try:
            return cls(data["type"], data.get("params") or {}, data.get("seed", 0))
        except SceneError as e:
            raise SceneError(f"{source}: {e}") from None

    def save(self, path: str | Path) -> Path:
        """Write the scene as YAML (``.yaml``/``.yml``) or JSON (anything else)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        if path.suffix.lower() in (".yaml", ".yml"):
            import yaml

            path.write_text(yaml.safe_dump(self.to_dict(), sort_keys=False))
        else:
            path.write_text(json.dumps(self.to_dict(), indent=2))
        return path

    @classmethod
    def load(cls, path: str | Path) -> Scene:
        """Read a JSON or YAML scene file (YAML is a superset of JSON, so both parse)."""
        import yaml

        path = Path(path)
        try:
            text = path.read_text()
        except OSError as e:
            raise SceneError(f"cannot read scene file {path}: {e.strerror}") from None
        try:
            data = yaml.safe_load(text)
        except yaml.YAMLError as e:
            mark = getattr(e, "problem_mark", None)
            where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
            raise SceneError(f"{path}: malformed scene file{where}: "
                             f"{getattr(e, 'problem', e)}") from None
        return cls.from_dict(data, source=str(path))

    @classmethod
    def parse(cls, spec: str | Path | Scene | None) -> Scene:
        """A scene from a file path, a bare type name (``flat``, …) or a Scene (None → flat)."""
        if spec is None:
            return cls.flat()
        if isinstance(spec, Scene):
            return spec
        if str(spec) in SCENE_TYPES and not Path(str(spec)).exists():
            return cls(str(spec))
        return cls.load(spec)

    # --- geometry -----------------------------------------------------------------------
    @cached_property
    def geometry(self) -> SceneGeometry:
        try:
            return _build(self.type, self.resolved_params(), self.seed)
        except SceneError:
            raise
        except (KeyError, TypeError, ValueError) as e:
            msg = e.args[0] if e.args else repr(e)
            raise SceneError(f"{self.type} scene: bad params: {msg}") from None

    def parts(self) -> ModelParts:
        """MJCF fragments (assets, floor/terrain/objects, light) for renderer and simulation."""
        return self.geometry.parts()

    @property
    def targets(self) -> dict[str, np.ndarray]:
        """Named contact target points (world, m): ``stone3``, ``chair0/seat`` …"""
        return self.geometry.targets

    @property
    def object_geoms(self) -> tuple[str, ...]:
        """MuJoCo names of the geoms of the scene's objects (those with a contact target
        ``<object>/<part>``: a chair, a bed, a box on a table and its table), not of the ground
        the body walks on (floor, terrain, stepping stones)."""
        objects = tuple({f"{k.split('/')[0]}_" for k in self.targets if "/" in k})
        return tuple(f"{SCENE_PREFIX}{p.name}" for p in self.geometry.primitives
                     if p.name.startswith(objects))

    def height(self, xy: np.ndarray) -> np.ndarray:
        """(N,) ground height under each (x, y) (m); see :meth:`SceneGeometry.height`."""
        return self.geometry.height(xy)

    def surface_under(self, points: np.ndarray) -> np.ndarray:
        """(N,) height (m) of the highest solid surface at or under each world point (N, 3):
        what a body part there stands or rests on, or is in (the contact clean-up's
        :data:`~freemotion.motion.contacts.Surface`)."""
        points = np.atleast_2d(np.asarray(points, dtype=float))
        return self.geometry.height(points[:, :2], points[:, 2])

    def fell_off(self, state: BodyState | np.ndarray) -> bool:
        """Whether the character has left the scene's support: any body below the kill plane, or
        (stepping stones) the pelvis below the top of the stone nearest to it by more than
        ``fall_margin``. ``state`` is a world :class:`~freemotion.physics.sim.BodyState` or a
        (24, 3) array of body positions."""
        pos = np.asarray(getattr(state, "pos", state), dtype=float)
        if float(pos[:, 2].min()) < self.geometry.kill_z:
            return True
        if self.type == "stepping_stones":
            tops = np.array([c for k, c in self.targets.items() if k.startswith("stone")])
            near = tops[np.argmin(np.linalg.norm(tops[:, :2] - pos[0, :2], axis=1))]
            return bool(pos[0, 2] < near[2] - float(self.resolved_params()["fall_margin"]))
        return False


def _range(p: dict, key: str) -> tuple[float, float]:
    v = p[key]
    if isinstance(v, (int, float)):
        return float(v), float(v)
    if not (isinstance(v, (list, tuple)) and len(v) == 2 and v[0] <= v[1]):
        raise SceneError(f"stepping_stones param {key!r} must be a number or [lo, hi], got {v!r}")
    return float(v[0]), float(v[1])


def _pair(v: Any, what: str) -> tuple[float, float]:
    """``v`` as two floats, or a :class:`SceneError` naming ``what``
    (e.g. "[length, width] in m")."""
    try:
        a, b = (float(x) for x in v)
    except (TypeError, ValueError):
        raise SceneError(f"{what}, got {v!r}") from None
    return a, b


def _build(kind: str, p: dict[str, Any], seed: int) -> SceneGeometry:
    if kind == "flat":
        return SceneGeometry(floor_z=float(p["floor_z"]), kill_z=float(p["floor_z"]) - 1.0)
    if kind == "terrain":
        from freemotion.physics import terrain

        try:
            length, width = (float(v) for v in p["size"])
        except (TypeError, ValueError):
            raise SceneError(f"terrain size must be [length, width] in metres, "
                             f"got {p['size']!r}") from None
        grid = terrain.TerrainGrid(x0=float(p["x0"]), length=length, width=width,
                                   resolution=float(p["resolution"]))
        if (grid.resolution <= 0 or grid.length <= 2 * grid.resolution
                or grid.width <= 2 * grid.resolution):
            raise SceneError("terrain needs resolution > 0 and length, width > 2 * resolution")
        if (grid.length / grid.resolution + 1) * (grid.width / grid.resolution + 1) > 2e6:
            raise SceneError("terrain grid over 2 million points; raise resolution or shrink it")
        t = p["kind"]
        extra = {k: p[k] for k in _TERRAIN_PARAMS[t]}
        if t == "rough":
            extra["seed"] = seed
            extra = {k: (float(v) if k != "seed" else v) for k, v in extra.items()}
        elif t == "steps":
            extra = {"height": float(extra["height"]), "width": float(extra["width"]),
                     "count": int(extra["count"])}
            if extra["width"] <= 0:
                raise SceneError("terrain steps need width > 0")
        else:
            extra = {k: float(v) for k, v in extra.items()}
            if not -60.0 <= extra["angle_deg"] <= 60.0:
                raise SceneError("terrain slope angle_deg must lie in [-60, 60]")
        return terrain.terrain_geometry(t, grid, flat_start=float(p["flat_start"]), **extra)
    if kind == "stepping_stones":
        from freemotion.physics import stones

        if "steps" in p:
            try:
                steps = [(float(d), float(np.radians(th)), float(np.radians(ph)))
                         for d, th, ph in p["steps"]]
            except (TypeError, ValueError):
                raise SceneError("stepping_stones 'steps' must be a list of [d, pitch_deg, "
                                 "yaw_deg]") from None
        else:
            rng = np.random.default_rng(seed)
            steps = stones.random_steps(rng, int(p["n_stones"]), _range(p, "d"),
                                        _range(p, "pitch_deg"), _range(p, "yaw_deg"))
        if any(d <= 0 for d, _, _ in steps):
            raise SceneError("stepping_stones distances d must be > 0")
        size = _pair(p["stone_size"], "stepping_stones stone_size must be [length, width] in m")
        start = _pair(p["start_size"], "stepping_stones start_size must be [length, width] in m")
        offset = (start[0] - size[0]) / 2
        return stones.stones_geometry(stones.layout(steps, first_offset=offset),
                                      stone_size=size, start_size=start)
    # objects
    from freemotion.physics import objects as obj

    if "objects" in p:
        specs = []
        for i, o in enumerate(p["objects"]):
            if not isinstance(o, dict) or "kind" not in o or "xy" not in o:
                raise SceneError(f"objects[{i}] must be a mapping with at least kind and xy")
            specs.append(obj.ObjectSpec(o["kind"], o.get("name", f"{o['kind']}{i}"),
                                        _pair(o["xy"], f"objects[{i}] xy must be [x, y] in m"),
                                        float(np.radians(o.get("yaw_deg", 0.0))),
                                        dict(o.get("dims", {}))))
    else:
        specs = obj.random_objects(seed, int(p["n_objects"]))
    names = [s.name for s in specs]
    if len(set(names)) != len(names):
        raise SceneError("object names must be unique")
    prims: list = []
    targets: dict[str, np.ndarray] = {}
    for s in specs:
        ps, ts = obj.object_primitives(s)
        prims += ps
        targets.update(ts)
    return SceneGeometry(primitives=tuple(prims), floor_z=0.0, kill_z=-1.0, targets=targets)
