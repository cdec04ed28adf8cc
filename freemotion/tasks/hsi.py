"""Human-scene interaction trials: sit, lie down, reach (paper, "Human-Scene Interaction").

Each task has a pool of :data:`POOL_SIZE` distinct procedural objects drawn from
:func:`freemotion.physics.objects.random_objects` (chairs, stools and sofas to sit on; beds to
lie on; boxes, cylinders and spheres standing on tables to reach). Trial ``i`` takes object
``i mod POOL_SIZE``, turns it by a random yaw and puts it at a random bearing and distance from
the character (who always starts at the origin facing +X): the paper's "random distance …
with a random orientation".

The contact pair (paper, supplementary): target joint and target point —

======== ============== ==========================================================
task     joint          target point
======== ============== ==========================================================
sit      pelvis         ``<object>/seat``: the centre of the seat's top surface
lie      head           ``<bed>/pillow``: the top of the pillow, the point of the bed's
                        surface where a head rests (the mattress centre would leave the
                        legs hanging off the foot end)
reach    right_fingers  ``<object>/object``: the centre of the small object's top
======== ============== ==========================================================

It is told to the designer in the task text (``generate(task=…)``), in the agent frame the
designer sees (:func:`freemotion.body.frames.mj_to_agent`), with the side to approach from
(the seat's front; the bed's side nearer to the start and its foot end; the table edge nearest
to the object) — what a model would read off the pictures.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from freemotion.body.frames import mj_to_agent
from freemotion.physics.objects import ObjectSpec, random_objects
from freemotion.tasks.cases import Case

#: Distinct objects per task.
POOL_SIZE = 20
#: Trials per task: the paper's, and the default with the builtin planner (see docs/tasks.md).
PAPER_TRIALS = 40
BUILTIN_TRIALS = 10  # the 30 trials take about 1 h 20 min on 2 cores (bench/results, 2026-12-25)
#: Free space between the object's footprint and the start (m), drawn uniformly.
START_GAP_M = (0.6, 2.0)
#: Keyframes allowed per trial (walking there takes many).
MAX_KEYFRAMES = 80  # a walk around a sofa to its front takes up to 53; a lie with scoots 70


@dataclass(frozen=True)
class HsiTask:
    key: str
    label: str
    joint: str
    kinds: tuple[str, ...]
    target: str
    instruction: str  # with {noun}


HSI_TASKS: dict[str, HsiTask] = {
    "sit": HsiTask("sit", "Sit", "pelvis", ("chair", "stool", "sofa"), "seat",
                   "A person sits on the {noun}"),
    "lie": HsiTask("lie", "Lie Down", "head", ("bed",), "pillow",
                   "A person lies down on the {noun}"),
    "reach": HsiTask("reach", "Reach", "right_fingers", ("box", "cylinder", "sphere"), "object",
                     "A person reaches for the {noun} with the right hand"),
}
_NOUN = {"chair": "chair", "stool": "stool", "sofa": "sofa", "bed": "bed", "box": "box",
         "cylinder": "cylinder", "sphere": "ball"}


def _fmt(v: np.ndarray) -> str:
    return "[" + ", ".join(f"{float(x):.3f}" for x in v) + "]"


def object_pool(task: str, seed: int = 0, size: int = POOL_SIZE) -> list[list[ObjectSpec]]:
    """``size`` distinct objects for ``task``; each entry is the object (last) with what it
    stands on (a reachable object's table first)."""
    kinds = HSI_TASKS[task].kinds
    specs = random_objects(seed, 12 * size)
    out: list[list[ObjectSpec]] = []
    for i, s in enumerate(specs):
        if s.kind in kinds:
            out.append([specs[i - 1], s] if s.kind in ("box", "cylinder", "sphere") else [s])
        if len(out) == size:
            return out
    raise ValueError(f"only {len(out)} objects of kinds {kinds} in the pool")


def _footprint_radius(spec: ObjectSpec) -> float:
    d = spec.resolved_dims()
    if spec.kind == "stool":
        return d["radius"]
    if spec.kind == "bed":
        return float(np.hypot(d["length"], d["width"]) / 2)
    if spec.kind in ("chair", "sofa", "table"):
        return float(np.hypot(d["depth"], d["width"]) / 2)
    return 0.2


def _placed(group: list[ObjectSpec], xy: np.ndarray, yaw: float) -> list[ObjectSpec]:
    """The group moved so that its first object sits at ``xy`` turned to ``yaw`` (the others
    keep their place relative to it)."""
    base = group[0]
    out = []
    for s in group:
        off = np.array(s.xy) - np.array(base.xy)
        c, si = np.cos(yaw - base.yaw), np.sin(yaw - base.yaw)
        rel = np.array([c * off[0] - si * off[1], si * off[0] + c * off[1]])
        p = xy + rel
        out.append(ObjectSpec(s.kind, s.name, (float(p[0]), float(p[1])),
                              float(s.yaw - base.yaw + yaw), dict(s.dims)))
    return out


def _world_dir(yaw: float, local: tuple[float, float]) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([c * local[0] - s * local[1], s * local[0] + c * local[1], 0.0])


def task_text(task: str, group: list[ObjectSpec], target: np.ndarray) -> str:
    """The designer's task text of a trial (agent frame; see the module docstring)."""
    t = HSI_TASKS[task]
    obj = group[-1]
    noun = _NOUN[obj.kind]
    p = _fmt(mj_to_agent(target))
    head = (f"Contact pair: the joint {t.joint} must touch the point {p} at the end of the "
            "motion; the motion ends in that contact. ")
    d = obj.resolved_dims()
    if task == "sit":
        if obj.kind == "stool":
            front = -np.array([*obj.xy, 0.0])
            front /= np.linalg.norm(front)
            edge = d["radius"]
        else:
            front = _world_dir(obj.yaw, (1.0, 0.0))
            # the seat's front face lies half its depth ahead of the object's centre
            edge = d["depth"] / 2 - float((target[:2] - np.array(obj.xy)) @ front[:2])
        wide = 2 * d["radius"] if obj.kind == "stool" else d["width"]
        return (head + f"The point is the centre of the top of the {noun}'s seat, "
                f"{d['seat_height']:.2f} m high; the seat is {wide:.2f} m wide and its front "
                f"edge is {edge:.2f} m in front of the point. Approach from the direction "
                f"{_fmt(mj_to_agent(front))} (the seat's front) and sit facing that direction.")
    if task == "lie":
        feet = _world_dir(obj.yaw, (1.0, 0.0))
        side = _world_dir(obj.yaw, (0.0, 1.0))
        if side[:2] @ (np.zeros(2) - np.array(obj.xy)) < 0:
            side = -side
        return (head + f"The point is the top of the pillow at the head end of the bed. The "
                f"bed is {d['width']:.2f} m wide and {d['length']:.2f} m long, its mattress top "
                f"at y = {d['height']:.3f}; lie on the back along the bed with the feet toward "
                f"the direction {_fmt(mj_to_agent(feet))}. Approach from the direction "
                f"{_fmt(mj_to_agent(side))} (the bed's side nearer to the humanoid).")
    table = group[0]
    td = table.resolved_dims()
    off = np.array(obj.xy) - np.array(table.xy)
    c, s = np.cos(table.yaw), np.sin(table.yaw)
    ox, oy = c * off[0] + s * off[1], -s * off[0] + c * off[1]
    hx, hy = td["depth"] / 2, td["width"] / 2
    edges = {(1.0, 0.0): hx - ox, (-1.0, 0.0): hx + ox, (0.0, 1.0): hy - oy, (0.0, -1.0): hy + oy}
    normal = min(edges, key=lambda d: edges[d])
    approach = _world_dir(table.yaw, normal)
    along = td["width"] if normal[0] else td["depth"]
    across = td["depth"] if normal[0] else td["width"]
    centre = np.array([table.xy[0], table.xy[1], td["height"]])
    return (head + f"The point is the centre of the top of the {noun} standing on a table "
            f"{td['height']:.2f} m high, {edges[normal]:.2f} m in from the table's edge. The "
            f"table top measures {along:.2f} m along that edge by {across:.2f} m across, "
            f"centred at {_fmt(mj_to_agent(centre))}. Approach from the direction "
            f"{_fmt(mj_to_agent(approach))} (that edge) and reach with the right hand.")


def hsi_cases(task: str, trials: int, *, seed: int = 0) -> list[Case]:
    """``trials`` trials of ``task`` (``sit``, ``lie`` or ``reach``), named ``sit_000`` …"""
    from freemotion.physics.scene import Scene

    t = HSI_TASKS[task]
    pool = object_pool(task, seed)
    out = []
    for i in range(trials):
        rng = np.random.default_rng([seed, i, list(HSI_TASKS).index(task)])
        group = pool[i % len(pool)]
        r = _footprint_radius(group[0]) + float(rng.uniform(*START_GAP_M))
        bearing = float(rng.uniform(-np.pi, np.pi))
        yaw = float(rng.uniform(-np.pi, np.pi))
        placed = _placed(group, r * np.array([np.cos(bearing), np.sin(bearing)]), yaw)
        scene = Scene("objects", {"objects": [
            {"kind": s.kind, "name": s.name, "xy": list(s.xy), "yaw_deg": float(np.degrees(s.yaw)),
             "dims": dict(s.dims)} for s in placed]})
        name = f"{placed[-1].name}/{t.target}"
        target = scene.targets[name]
        out.append(Case(
            f"{task}_{i:03d}", t.instruction.format(noun=_NOUN[placed[-1].kind]), task, t.label,
            task=task_text(task, placed, target), scene=scene.to_dict(), seed=i,
            max_keyframes=MAX_KEYFRAMES,
            meta={"task": task, "joint": t.joint, "target_name": name,
                  "target": [float(v) for v in target], "object_kind": placed[-1].kind,
                  "start_distance_m": round(r, 3), "bearing_deg": round(np.degrees(bearing), 1)}))
    return out
