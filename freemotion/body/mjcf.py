"""The MuJoCo model of the humanoid, generated from :data:`~freemotion.body.skeleton.SKELETON`.

Each joint becomes a body whose frame sits on the joint and is aligned with the world at the
rest (T-) pose; its rotation is three hinges about the body's x, y, z axes composed in the
joint's ``hinge_order``. The root is a free joint. Hinges are named ``<joint>_<axis>``; one site
per joint (``<joint>``) and per end site (``head_top``, ``left_toes_tip`` …) marks landmarks.

Scenes (ground, terrain, objects, lights) are not part of the humanoid: callers pass XML
fragments for ``<asset>`` and ``<worldbody>`` so the same generator serves the kinematic model,
the renderer and the simulation.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from freemotion.body.frames import agent_to_mj
from freemotion.body.skeleton import END_SITES, SKELETON, Joint, Segment, Skeleton

#: RGBA per side, so a viewer (or an MLLM) tells left from right. Avoids the arrows' red/green.
SIDE_RGBA = {
    "left": (0.20, 0.45, 0.95, 1.0),
    "right": (0.98, 0.78, 0.10, 1.0),
    "centre": (0.78, 0.78, 0.80, 1.0),
}
#: Colour of face markers (the nose), dark so the facing direction reads at a glance.
FACE_RGBA = (0.25, 0.25, 0.30, 1.0)
ROOT_JOINT = "root"


@dataclass(frozen=True)
class ModelParts:
    """MJCF fragments a scene adds around the humanoid: inside ``<asset>``, inside
    ``<worldbody>``, and top-level elements after them (``<contact>``, ``<visual>`` …)."""

    asset_xml: str = ""
    worldbody_xml: str = ""
    extra_xml: str = ""

    def __add__(self, other: ModelParts) -> ModelParts:
        return ModelParts(self.asset_xml + other.asset_xml,
                          self.worldbody_xml + other.worldbody_xml,
                          self.extra_xml + other.extra_xml)


@dataclass(frozen=True)
class RestLayout:
    """Rest positions in the MuJoCo frame with the sole plane at z = 0 and the pelvis above the
    origin. ``joints`` is (24, 3); ``landmarks`` maps every joint and end site to its position."""

    joints: np.ndarray
    landmarks: dict[str, np.ndarray]

    @property
    def pelvis_height(self) -> float:
        return float(self.joints[0, 2])


def rest_layout(skeleton: Skeleton = SKELETON) -> RestLayout:
    pelvis = skeleton.rest_agent[0]
    origin = np.array([pelvis[0], skeleton.ground_height_agent, pelvis[2]])
    joints = agent_to_mj(skeleton.rest_agent - origin)
    marks = {n: joints[i] for i, n in enumerate(skeleton.names)}
    for name, p in END_SITES.items():
        marks[name] = agent_to_mj(np.asarray(p) - origin)
    return RestLayout(joints=joints, landmarks=marks)


def _fmt(v: ArrayLike) -> str:
    return " ".join(f"{float(x):.6g}" for x in np.atleast_1d(v))


def _end(joint: Joint, seg: Segment) -> str:
    """The end landmark of a capsule or box segment (a sphere has none)."""
    if seg.end is None:
        raise ValueError(f"the {seg.kind} segment of {joint.name!r} needs an end landmark; "
                         "only a sphere may leave it out")
    return seg.end


def _segment_geom(parent: ET.Element, joint: Joint, seg: Segment, layout: RestLayout,
                  mass: float, index: int) -> None:
    origin = layout.landmarks[joint.name]
    a = layout.landmarks[seg.start] - origin + agent_to_mj(np.asarray(seg.offset))
    attrs = {
        "name": f"{joint.name}_geom{index}" if index else f"{joint.name}_geom",
        "mass": f"{mass:.6g}",
        "rgba": _fmt(SIDE_RGBA[joint.side]),
    }
    if seg.visual_only:
        attrs.update(contype="0", conaffinity="0", group="1", rgba=_fmt(FACE_RGBA))
    if seg.kind == "sphere":
        attrs.update(type="sphere", pos=_fmt(a), size=_fmt(seg.radius))
    elif seg.kind == "capsule":
        b = layout.landmarks[_end(joint, seg)] - origin + agent_to_mj(np.asarray(seg.offset))
        u = (b - a) / np.linalg.norm(b - a)
        a, b = a + seg.inset * u, b - seg.inset * u
        attrs.update(type="capsule", fromto=_fmt(np.concatenate([a, b])), size=_fmt(seg.radius))
    else:  # box spanning start -> end horizontally, between the given heights above the ground
        b = layout.landmarks[_end(joint, seg)] - origin
        z0, z1 = seg.z_range or (a[2] + origin[2] - 0.02, a[2] + origin[2] + 0.02)
        d = (b - a)[:2]
        yaw = float(np.arctan2(d[1], d[0]))
        centre = np.array([(a[0] + b[0]) / 2, (a[1] + b[1]) / 2, (z0 + z1) / 2 - origin[2]])
        half = np.array([np.linalg.norm(d) / 2, seg.half_width, (z1 - z0) / 2])
        quat = np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])
        attrs.update(type="box", pos=_fmt(centre), size=_fmt(half), quat=_fmt(quat))
    ET.SubElement(parent, "geom", attrs)


def _add_body(parent: ET.Element, joint: Joint, skeleton: Skeleton, layout: RestLayout,
              actuators: ET.Element | None) -> None:
    i = skeleton.index[joint.name]
    if joint.parent is None:
        pos = layout.joints[i]
    else:
        pos = layout.joints[i] - layout.joints[skeleton.index[joint.parent]]
    body = ET.SubElement(parent, "body", {"name": joint.name, "pos": _fmt(pos)})
    if joint.parent is None:
        ET.SubElement(body, "freejoint", {"name": ROOT_JOINT})
    else:
        for axis in joint.hinge_order:
            lo, hi = joint.ranges[axis]
            vec = {"x": "1 0 0", "y": "0 1 0", "z": "0 0 1"}[axis]
            name = f"{joint.name}_{axis}"
            ET.SubElement(body, "joint", {
                "name": name, "type": "hinge", "axis": vec,
                "range": _fmt(np.radians([lo, hi])),
            })
            if actuators is not None:
                ET.SubElement(actuators, "position", {
                    "name": name, "joint": name, "kp": f"{joint.kp:.6g}", "kv": f"{joint.kd:.6g}",
                    "ctrlrange": _fmt(np.radians([lo, hi])),
                    "forcerange": _fmt([-joint.torque, joint.torque]),
                })
    massive = [seg for seg in joint.segments if not seg.visual_only]
    for k, seg in enumerate(joint.segments):
        _segment_geom(body, joint, seg, layout,
                      0.0 if seg.visual_only else joint.mass / len(massive), k)
    ET.SubElement(body, "site", {"name": joint.name, "size": "0.01", "group": "4"})
    for site, owner in _END_SITE_OWNERS.items():
        if owner == joint.name:
            ET.SubElement(body, "site", {
                "name": site, "size": "0.01", "group": "4",
                "pos": _fmt(layout.landmarks[site] - layout.landmarks[joint.name]),
            })
    for child in skeleton.children[joint.name]:
        _add_body(body, skeleton.joint(child), skeleton, layout, actuators)


_END_SITE_OWNERS = {
    "head_top": "head",
    "left_toes_tip": "left_toes", "right_toes_tip": "right_toes",
    "left_heel": "left_ankle", "right_heel": "right_ankle",
    "left_fingers_tip": "left_fingers", "right_fingers_tip": "right_fingers",
}


def humanoid_xml(
    parts: ModelParts | None = None,
    *,
    actuators: bool = True,
    timestep: float = 1.0 / 120.0,
    skeleton: Skeleton = SKELETON,
) -> str:
    """The MJCF document of the humanoid (standing at its rest layout) plus optional scene parts.

    ``parts`` are inserted into ``<asset>``/``<worldbody>`` and at the end of the document.
    ``timestep`` is in seconds.
    """
    parts = parts or ModelParts()
    layout = rest_layout(skeleton)
    root = ET.Element("mujoco", {"model": "freemotion_humanoid"})
    ET.SubElement(root, "compiler", {"angle": "radian", "autolimits": "true"})
    ET.SubElement(root, "option", {"timestep": f"{timestep:.8g}", "integrator": "implicitfast"})
    default = ET.SubElement(root, "default")
    ET.SubElement(default, "joint", {"armature": "0.02", "damping": "1", "limited": "true"})
    ET.SubElement(default, "geom", {"condim": "3", "friction": "1.0 0.01 0.001",
                                    "solref": "0.015 1", "solimp": "0.9 0.99 0.002"})
    ET.SubElement(root, "asset")  # an empty <asset />, filled with the parts' assets below
    world = ET.SubElement(root, "worldbody")
    act = ET.SubElement(root, "actuator") if actuators else None
    _add_body(world, skeleton.joints[0], skeleton, layout, act)
    text = ET.tostring(root, encoding="unicode")
    if parts.asset_xml:
        text = text.replace("<asset />", f"<asset>{parts.asset_xml}</asset>", 1)
    if parts.worldbody_xml:
        text = text.replace("<worldbody>", f"<worldbody>{parts.worldbody_xml}", 1)
    if parts.extra_xml:
        text = text.replace("</mujoco>", f"{parts.extra_xml}</mujoco>", 1)
    return text
