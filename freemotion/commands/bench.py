"""``freemotion bench commands``: latency and accuracy of the six pose commands.

Targets are reachable by construction: for the movement commands a random configuration of the
command's own chain gives the target position, each hinge a body bends by uniform inside the
middle 60 % of its range and the small-range ones (a knee's varus and twist:
:func:`~freemotion.body.ik.small_range`) at 0; pelvis moves are small random
translations/rotations of a bent-knee stance with both feet as support points. Latency is the
wall time of :meth:`Poser.execute` on a parsed command.
"""

from __future__ import annotations

import time
from collections.abc import Iterator

import numpy as np

from freemotion.body.frames import mj_to_agent
from freemotion.body.ik import hinges_of, small_range
from freemotion.body.pose import HINGE_HI, HINGE_LO, Pose
from freemotion.body.skeleton import SKELETON
from freemotion.commands import catalog
from freemotion.commands.execute import Poser
from freemotion.commands.parse import format_command, parse_command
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


def _random_chain_pose(rng: np.random.Generator, base: Pose, chain: tuple[str, ...]) -> Pose:
    pose = base.copy()
    hinges = hinges_of(chain)
    for (r, c), small in zip(hinges, small_range(hinges), strict=True):
        if small:
            continue
        lo, hi = HINGE_LO[r, c], HINGE_HI[r, c]
        mid, half = (lo + hi) / 2, (hi - lo) / 2 * 0.6
        pose.angles[r, c] = rng.uniform(mid - half, mid + half)
    return pose


def _stance() -> Pose:
    pose = Pose.standing()
    for side in ("left", "right"):
        pose.set_joint(f"{side}_hip", {"y": np.radians(-20)})
        pose.set_joint(f"{side}_knee", {"y": np.radians(40)})
        pose.set_joint(f"{side}_ankle", {"y": np.radians(-20)})
    return pose


def _cases(kind: CommandKind, n: int, rng: np.random.Generator,
           poser: Poser) -> Iterator[tuple[Pose, str, Command]]:
    """Yield (start pose, body part, command) triples."""
    base = Pose.standing()
    limbs = {"left_leg": "left", "right_leg": "right", "left_arm": "left", "right_arm": "right"}
    for _ in range(n):
        if kind in ("joint_movement", "end_effector_movement"):
            part = str(rng.choice(list(limbs) + (["torso", "head"] if kind == "joint_movement"
                                                  else [])))
            pc = catalog.find(part, kind)
            assert pc is not None
            joint = str(rng.choice(pc.choices))
            parent = SKELETON.joint(joint).parent
            assert parent is not None  # the catalog offers no pelvis here
            chain = ((parent,) if kind == "joint_movement" else
                     SKELETON.chain(catalog.EFFECTOR_CHAIN_ROOT[joint], joint)[:-1])
            target = _random_chain_pose(rng, base, chain)
            i = SKELETON.index[joint]
            delta = mj_to_agent(poser.km.joint_positions(target)[i]
                                - poser.km.joint_positions(base)[i])
            cls = JointMovement if kind == "joint_movement" else EndEffectorMovement
            yield base, part, cls(joint, tuple(delta))
        elif kind in ("pelvis_with_support", "pelvis_without_support"):
            mv = rng.uniform(-0.08, 0.08, 3) * np.array([1.0, 1.0, 1.0])
            rot = rng.uniform(-10, 10, 3)
            if kind == "pelvis_with_support":
                yield _stance(), "pelvis", PelvisWithSupport(tuple(rot), tuple(mv),
                                                             ("left_toes", "right_toes"))
            else:
                yield base, "pelvis", PelvisWithoutSupport(tuple(rot), tuple(mv))
        elif kind == "joint_roll":
            part = str(rng.choice(["left_leg", "right_leg", "torso", "head", "left_arm",
                                   "right_arm"]))
            pc = catalog.find(part, "joint_roll")
            assert pc is not None
            yield base, part, JointRoll(str(rng.choice(pc.choices)), float(rng.uniform(-30, 30)))
        else:
            yield base, "pelvis", CameraRotation(float(rng.uniform(-180, 180)))


def run(samples: int = 200, seed: int = 0) -> dict:
    """Benchmark every command type; returns the JSON-ready result."""
    rng = np.random.default_rng(seed)
    poser = Poser()
    result: dict = {"samples_per_command": samples, "seed": seed, "commands": {}}
    all_ms: list[float] = []
    all_res: list[float] = []
    parse_ms: list[float] = []
    for kind in catalog.NAMES:
        times, residuals, reached = [], [], 0
        for start, part, command in _cases(kind, samples, rng, poser):
            text = format_command(command, part)
            t0 = time.perf_counter()
            parsed: Command = parse_command(text, part)
            parse_ms.append((time.perf_counter() - t0) * 1e3)
            poser.pose = start.copy()
            t0 = time.perf_counter()
            report = poser.execute(parsed)
            times.append((time.perf_counter() - t0) * 1e3)
            if report.requested and kind != "pelvis_without_support":
                residuals.append(report.residual_m * 1e3)
                reached += report.reachable
        entry = {"median_ms": float(np.median(times)), "p95_ms": float(np.percentile(times, 95)),
                 "max_ms": float(np.max(times))}
        if residuals:
            entry.update(median_residual_mm=float(np.median(residuals)),
                         max_residual_mm=float(np.max(residuals)),
                         reached_fraction=reached / len(residuals))
            all_res += residuals
        result["commands"][kind] = entry
        all_ms += times
    result.update(median_ms=float(np.median(all_ms)), p95_ms=float(np.percentile(all_ms, 95)),
                  median_residual_mm=float(np.median(all_res)),
                  max_residual_mm=float(np.max(all_res)),
                  parse_median_ms=float(np.median(parse_ms)))
    return result
