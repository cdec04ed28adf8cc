"""BVH files: a generic reader, forward kinematics of what was read, and a writer.

The reader follows the BVH grammar as written by MotionBuilder, Blender, the CMU conversions and
Mixamo: ``HIERARCHY``, ``ROOT``/``JOINT`` blocks with ``OFFSET`` and ``CHANNELS`` (any subset and
order of ``X/Y/Zposition`` and ``X/Y/Zrotation`` per joint), ``End Site`` blocks, then ``MOTION``,
``Frames:``, ``Frame Time:`` and one line of numbers per frame. Lines may end in LF, CRLF or CR in
any mix; tokens may be separated by spaces or tabs. Anything malformed raises :class:`BvhError`
with the 1-based line number.

Conventions (those of every common BVH tool):

* A joint's local transform is ``T(translation) · R``, where ``R`` composes the rotation channels
  *in the order they are listed* as intrinsic rotations: ``Zrotation Yrotation Xrotation`` is
  ``Rz · Ry · Rx`` (degrees in the file).
* ``translation`` is the joint's ``OFFSET``; position channels, where a joint has them, *replace*
  the corresponding offset components (as Blender's importer does). FreeMotion writes the root
  with a zero offset, so readers that add the two instead agree.
* Positions are in the file's units and frame; :mod:`freemotion.motion.retarget` converts them.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from freemotion.atomic import write_text
from freemotion.errors import InputError

ROTATION_CHANNELS = ("Xrotation", "Yrotation", "Zrotation")
POSITION_CHANNELS = ("Xposition", "Yposition", "Zposition")
CHANNEL_NAMES = POSITION_CHANNELS + ROTATION_CHANNELS


class BvhError(InputError):
    """A BVH file that cannot be read; ``line`` is the 1-based line number (or None)."""

    def __init__(self, message: str, line: int | None = None, path: str | Path | None = None):
        where = ""
        if path is not None:
            where += f"{path}"
        if line is not None:
            where += f"{':' if where else ''}line {line}"
        super().__init__(f"{where}: {message}" if where else message)
        self.line = line
        self.path = path


@dataclass
class BvhJoint:
    """One ``ROOT``/``JOINT`` of a BVH hierarchy.

    ``offset``: (3,) in the file's units, parent frame. ``channels``: channel names in file
    order. ``end_site``: the offset (3,) of its ``End Site`` or None. ``channel_start``: column
    of its first channel in the motion array."""

    name: str
    parent: int
    offset: np.ndarray
    channels: tuple[str, ...] = ()
    end_site: np.ndarray | None = None
    channel_start: int = 0

    @property
    def rotation_order(self) -> str:
        """Intrinsic scipy order of the rotation channels, e.g. ``"ZYX"`` (may be shorter)."""
        return "".join(c[0] for c in self.channels if c in ROTATION_CHANNELS)


@dataclass
class Bvh:
    """A parsed BVH file: ``joints`` in file order (parents first), ``frame_time`` (s) and the
    ``motion`` array (F, total channels) in file units and degrees."""

    joints: list[BvhJoint]
    frame_time: float
    motion: np.ndarray
    meta: dict = field(default_factory=dict)

    @property
    def names(self) -> list[str]:
        return [j.name for j in self.joints]

    @property
    def num_frames(self) -> int:
        return len(self.motion)

    @property
    def num_channels(self) -> int:
        return int(self.motion.shape[1])

    @property
    def fps(self) -> float:
        return 1.0 / self.frame_time

    def index(self, name: str) -> int:
        return self.names.index(name)

    def children(self, i: int) -> list[int]:
        return [k for k, j in enumerate(self.joints) if j.parent == i]

    def with_motion(self, motion: np.ndarray) -> Bvh:
        return Bvh(self.joints, self.frame_time, np.asarray(motion, dtype=float), dict(self.meta))

    # --- kinematics ---------------------------------------------------------------------
    def local_rotations(self) -> np.ndarray:
        """(F, J, 3, 3) local rotation matrices of every joint and frame."""
        f, n = self.num_frames, len(self.joints)
        out = np.broadcast_to(np.eye(3), (f, n, 3, 3)).copy()
        for k, j in enumerate(self.joints):
            cols = [j.channel_start + i for i, c in enumerate(j.channels) if c in ROTATION_CHANNELS]
            if cols:
                out[:, k] = Rotation.from_euler(j.rotation_order, self.motion[:, cols],
                                                degrees=True).as_matrix()
        return out

    def local_translations(self) -> np.ndarray:
        """(F, J, 3) local translations: offsets with position channels substituted."""
        f, n = self.num_frames, len(self.joints)
        out = np.broadcast_to(np.stack([j.offset for j in self.joints]), (f, n, 3)).copy()
        for k, j in enumerate(self.joints):
            for i, c in enumerate(j.channels):
                if c in POSITION_CHANNELS:
                    out[:, k, POSITION_CHANNELS.index(c)] = self.motion[:, j.channel_start + i]
        return out

    def forward_kinematics(self) -> tuple[np.ndarray, np.ndarray]:
        """Global joint positions (F, J, 3) and rotations (F, J, 3, 3) in the file's frame."""
        rot = self.local_rotations()
        trans = self.local_translations()
        pos = np.empty_like(trans)
        glob = np.empty_like(rot)
        for k, j in enumerate(self.joints):
            if j.parent < 0:
                glob[:, k] = rot[:, k]
                pos[:, k] = trans[:, k]
            else:
                p = j.parent
                glob[:, k] = glob[:, p] @ rot[:, k]
                pos[:, k] = pos[:, p] + np.einsum("fij,fj->fi", glob[:, p], trans[:, k])
        return pos, glob

    def rest_positions(self) -> np.ndarray:
        """(J, 3) joint positions of the zero pose (all channels 0, root at its offset)."""
        pos = np.zeros((len(self.joints), 3))
        for k, j in enumerate(self.joints):
            pos[k] = j.offset + (pos[j.parent] if j.parent >= 0 else 0.0)
        return pos


# --- reading ------------------------------------------------------------------------------

_NUMBER = re.compile(r"^[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$")


class _Lines:
    """Non-empty lines as token lists, with their 1-based line numbers."""

    def __init__(self, text: str, path: str | Path | None):
        self.path = path
        # str.splitlines() splits on LF, CRLF and CR alike, so mixed endings count correctly.
        self.lines = text.splitlines()
        self.i = 0

    def error(self, message: str, line: int | None = None) -> BvhError:
        return BvhError(message, line if line is not None else self.i, self.path)

    def next(self, what: str) -> tuple[list[str], int]:
        while self.i < len(self.lines):
            self.i += 1
            tokens = self.lines[self.i - 1].split()
            if tokens:
                return tokens, self.i
        raise BvhError(f"unexpected end of file, expected {what}", len(self.lines), self.path)


def _floats(lines: _Lines, tokens: list[str], n: int, lineno: int, what: str) -> np.ndarray:
    if len(tokens) != n:
        raise lines.error(f"{what} needs {n} numbers, got {len(tokens)}: {' '.join(tokens)!r}",
                          lineno)
    try:
        return np.array([float(t) for t in tokens])
    except ValueError:
        bad = next(t for t in tokens if not _is_number(t))
        raise lines.error(f"{what}: {bad!r} is not a number", lineno) from None


def _is_number(t: str) -> bool:
    try:
        float(t)
        return True
    except ValueError:
        return False


def _parse_joint(lines: _Lines, name: str, parent: int, joints: list[BvhJoint],
                 channel_count: list[int]) -> None:
    tokens, ln = lines.next("'{'")
    if tokens != ["{"]:
        raise lines.error(f"expected '{{' after joint {name!r}, got {' '.join(tokens)!r}", ln)
    me = len(joints)
    joint = BvhJoint(name=name, parent=parent, offset=np.zeros(3))
    joints.append(joint)
    seen_offset = False
    while True:
        tokens, ln = lines.next(f"'}}' closing joint {name!r}")
        key = tokens[0]
        if key == "OFFSET":
            joint.offset = _floats(lines, tokens[1:], 3, ln, f"OFFSET of {name!r}")
            seen_offset = True
        elif key == "CHANNELS":
            if len(tokens) < 2 or not tokens[1].isdigit():
                raise lines.error(f"CHANNELS of {name!r} must start with a count", ln)
            n = int(tokens[1])
            chans = tuple(tokens[2:])
            if len(chans) != n:
                raise lines.error(f"CHANNELS of {name!r} says {n} channels but lists "
                                  f"{len(chans)}", ln)
            for c in chans:
                if c not in CHANNEL_NAMES:
                    raise lines.error(f"unknown channel {c!r} in joint {name!r}; allowed: "
                                      f"{', '.join(CHANNEL_NAMES)}", ln)
            if len(set(chans)) != len(chans):
                raise lines.error(f"joint {name!r} lists a channel twice", ln)
            joint.channels = chans
            joint.channel_start = channel_count[0]
            channel_count[0] += n
        elif key == "JOINT":
            if len(tokens) < 2:
                raise lines.error("JOINT needs a name", ln)
            _parse_joint(lines, " ".join(tokens[1:]), me, joints, channel_count)
        elif key == "End" and len(tokens) >= 2 and tokens[1] == "Site":
            t2, ln2 = lines.next("'{' after End Site")
            if t2 != ["{"]:
                raise lines.error("expected '{' after End Site", ln2)
            t3, ln3 = lines.next("End Site OFFSET")
            if t3[0] != "OFFSET":
                raise lines.error(f"expected OFFSET in End Site of {name!r}", ln3)
            joint.end_site = _floats(lines, t3[1:], 3, ln3, f"End Site OFFSET of {name!r}")
            t4, ln4 = lines.next("'}' closing End Site")
            if t4 != ["}"]:
                raise lines.error(f"expected '}}' closing End Site of {name!r}, got "
                                  f"{' '.join(t4)!r}", ln4)
        elif key == "}":
            if len(tokens) != 1:
                raise lines.error(f"unexpected text after '}}': {' '.join(tokens[1:])!r}", ln)
            if not seen_offset:
                raise lines.error(f"joint {name!r} has no OFFSET", ln)
            return
        elif key == "MOTION":
            raise lines.error(f"MOTION before joint {name!r} was closed: unbalanced braces", ln)
        else:
            raise lines.error(f"unexpected {' '.join(tokens)!r} in joint {name!r}; expected "
                              "OFFSET, CHANNELS, JOINT, End Site or '}'", ln)


def parse_bvh(text: str, path: str | Path | None = None) -> Bvh:
    """Parse BVH text; ``path`` only labels error messages."""
    lines = _Lines(text.lstrip("\ufeff"), path)
    tokens, ln = lines.next("HIERARCHY")
    if tokens != ["HIERARCHY"]:
        raise lines.error(f"a BVH file starts with HIERARCHY, got {' '.join(tokens)!r}", ln)
    tokens, ln = lines.next("ROOT")
    if tokens[0] != "ROOT" or len(tokens) < 2:
        raise lines.error(f"expected 'ROOT name', got {' '.join(tokens)!r}", ln)
    joints: list[BvhJoint] = []
    count = [0]
    _parse_joint(lines, " ".join(tokens[1:]), -1, joints, count)
    tokens, ln = lines.next("MOTION")
    if tokens == ["}"]:
        raise lines.error("unbalanced braces: '}' after the root joint was closed", ln)
    if tokens[0] == "ROOT":
        raise lines.error("more than one ROOT is not supported", ln)
    if tokens != ["MOTION"]:
        raise lines.error(f"expected MOTION, got {' '.join(tokens)!r}", ln)
    tokens, ln = lines.next("Frames:")
    if tokens[0] != "Frames:" or len(tokens) != 2 or not tokens[1].isdigit():
        raise lines.error(f"expected 'Frames: N', got {' '.join(tokens)!r}", ln)
    n_frames = int(tokens[1])
    tokens, ln = lines.next("Frame Time:")
    if tokens[:2] != ["Frame", "Time:"] or len(tokens) != 3:
        raise lines.error(f"expected 'Frame Time: seconds', got {' '.join(tokens)!r}", ln)
    try:
        frame_time = float(tokens[2])
    except ValueError:
        raise lines.error(f"Frame Time {tokens[2]!r} is not a number", ln) from None
    if not (np.isfinite(frame_time) and frame_time > 0):
        raise lines.error(f"Frame Time must be > 0 seconds, got {frame_time}", ln)
    n_ch = count[0]
    motion = np.empty((n_frames, n_ch))
    for f in range(n_frames):
        try:
            tokens, ln = lines.next(f"frame {f + 1} of {n_frames}")
        except BvhError as e:
            raise BvhError(f"truncated motion: 'Frames: {n_frames}' but the file ends after "
                           f"{f} frame lines", e.line, path) from None
        motion[f] = _floats(lines, tokens, n_ch, ln, f"motion frame {f + 1}")
    for rest in lines.lines[lines.i:]:
        lines.i += 1
        if rest.split():
            raise lines.error(f"more motion lines than 'Frames: {n_frames}'")
    if not np.all(np.isfinite(motion)):
        raise BvhError("motion contains NaN or infinite values", None, path)
    return Bvh(joints=joints, frame_time=frame_time, motion=motion,
               meta={"source": str(path) if path is not None else None})


def read_bvh(path: str | Path) -> Bvh:
    """Read a BVH file (any line endings; UTF-8 or Latin-1 names)."""
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as e:
        raise BvhError(f"cannot read file: {e.strerror}", None, path) from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        text = raw.decode("latin-1")
    return parse_bvh(text, path)


# --- writing ------------------------------------------------------------------------------

def format_bvh(bvh: Bvh, decimals: int = 6) -> str:
    """BVH text for ``bvh`` (tabs for indentation, LF line endings)."""
    out = ["HIERARCHY"]

    def block(k: int, depth: int) -> None:
        j = bvh.joints[k]
        ind = "\t" * depth
        out.append(f"{ind}{'ROOT' if j.parent < 0 else 'JOINT'} {j.name}")
        out.append(f"{ind}{{")
        out.append(f"{ind}\tOFFSET " + " ".join(f"{v:.{decimals}f}" for v in j.offset))
        out.append(f"{ind}\tCHANNELS {len(j.channels)} " + " ".join(j.channels))
        kids = bvh.children(k)
        for c in kids:
            block(c, depth + 1)
        if j.end_site is not None:
            out.append(f"{ind}\tEnd Site")
            out.append(f"{ind}\t{{")
            out.append(f"{ind}\t\tOFFSET " + " ".join(f"{v:.{decimals}f}" for v in j.end_site))
            out.append(f"{ind}\t}}")
        out.append(f"{ind}}}")

    block(0, 0)
    out.append("MOTION")
    out.append(f"Frames: {bvh.num_frames}")
    out.append(f"Frame Time: {bvh.frame_time:.8f}")
    for row in bvh.motion:
        out.append(" ".join(f"{v:.{decimals}f}" for v in row))
    return "\n".join(out) + "\n"


def write_bvh(bvh: Bvh, path: str | Path, decimals: int = 6) -> Path:
    return write_text(path, format_bvh(bvh, decimals))
