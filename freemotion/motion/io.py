"""Clip files in and out: the one clip loader and the one export switch.

Every door that takes a clip as ``.npz`` or ``.bvh`` (``freemotion import``, ``export``, ``eval
plausibility``, ``track``, ``train-tracker``, ``bench distill-labels``, the benchmarks) reads it
with :func:`load_clip` (a FreeMotion ``.npz`` clip, or a BVH file imported onto our skeleton)
or, where only BVH is allowed, :func:`import_bvh`; so a bad file gives the same one-line
:class:`ClipReadError` everywhere. (``freemotion view`` shows FreeMotion clips only and reads
them with :meth:`Clip.load`.)
:func:`export_clip` writes a clip in any of the :class:`ExportFormat` formats.
"""

from __future__ import annotations

import zipfile
from enum import Enum
from pathlib import Path
from typing import TYPE_CHECKING

from freemotion.errors import InputError
from freemotion.motion.clip import Clip

if TYPE_CHECKING:
    from freemotion.motion.export_bvh import NameStyle

#: File suffixes :func:`load_clip` reads (anything else is tried as a ``.npz`` clip).
CLIP_SUFFIXES = (".npz", ".bvh")
#: What :func:`load_clip` accepts, as error messages say it.
ALLOWED_CLIPS = "a .npz clip or a .bvh file"
#: What :func:`import_bvh` accepts.
ALLOWED_BVH = "a .bvh file"


class ClipReadError(InputError):
    """A clip file that cannot be read or imported (exit code 2). The message is one line: the
    file, what was wrong, what is allowed; ``path``, ``reason`` and ``allowed`` keep the parts."""

    def __init__(self, path: str | Path, reason: str, allowed: str = ALLOWED_CLIPS):
        self.path = Path(path)
        self.reason = reason
        self.allowed = allowed
        super().__init__(f"cannot read clip {path}: {reason} ({allowed})")

    def __reduce__(self) -> tuple[type[ClipReadError], tuple[Path, str, str]]:
        # Rebuilt from its parts (not the message) when it crosses a process boundary.
        return type(self), (self.path, self.reason, self.allowed)


def _reason(error: Exception, path: Path) -> str:
    """The message of ``error`` on one line, without the file name the reader already put in
    front of it (our message names the file once)."""
    text = " ".join(str(error).split())
    for prefix in (f"{path}: ", f"{path}:"):
        if text.startswith(prefix):
            text = text[len(prefix):]
            break
    return text.removeprefix("cannot read clip: ") or type(error).__name__


def import_bvh(path: str | Path, *, fps: float | None = 20.0, scale: float | None = None,
               up: str = "auto", keep_global: bool = False, name_map: str | None = None,
               drop_tpose: bool | None = None, fit_feet: bool | None = None) -> Clip:
    """Read the BVH file ``path`` (whatever its suffix) and retarget it onto our skeleton with
    :func:`freemotion.motion.retarget.retarget`, whose options these are: ``fps`` the output
    frame rate (frames per second; None keeps the file's), ``scale`` metres per file unit (None:
    our leg length over the file's), ``up`` the file's up axis (``"y"``, ``"z"``, ``"auto"``),
    ``keep_global`` keeps the file's placement and heading, ``name_map`` a joint-name map (None:
    detect), ``drop_tpose`` drops a T-pose first line (None: detect), ``fit_feet`` puts the
    planted feet flat on the ground (None: unless the skeleton is FreeMotion's own).

    Raises :class:`ClipReadError` for a missing, unreadable or malformed file or a skeleton that
    cannot be mapped."""
    return _import_bvh(Path(path), ALLOWED_BVH, fps=fps, scale=scale, up=up,
                       keep_global=keep_global, name_map=name_map, drop_tpose=drop_tpose,
                       fit_feet=fit_feet)


def load_clip(path: str | Path, *, fps: float | None = 20.0, scale: float | None = None,
              up: str = "auto", keep_global: bool = False, name_map: str | None = None,
              drop_tpose: bool | None = None, fit_feet: bool | None = None) -> Clip:
    """The clip in ``path``: a ``.bvh`` file is imported as :func:`import_bvh` does (the keyword
    options are its options; ``fps`` is the frame rate of the import); any other file is read
    as a FreeMotion clip (``freemotion.clip/1`` ``.npz``, :meth:`Clip.load`), which keeps its
    own frame rate and ignores the options.

    ``meta["name"]`` is set to the file stem when the clip has no name. Raises
    :class:`ClipReadError` (one line: the file, what was wrong, what is allowed) for anything
    that cannot be read."""
    path = Path(path)
    _check_file(path, ALLOWED_CLIPS)
    if path.suffix.lower() == ".bvh":
        clip = _import_bvh(path, ALLOWED_CLIPS, fps=fps, scale=scale, up=up,
                           keep_global=keep_global, name_map=name_map, drop_tpose=drop_tpose,
                           fit_feet=fit_feet)
    else:
        if not zipfile.is_zipfile(path):  # numpy would try it as a pickle and say so
            raise ClipReadError(path, "not a .npz archive",
                                ALLOWED_CLIPS)
        try:
            clip = Clip.load(path)
        except (OSError, ValueError) as e:  # ClipError is a ValueError
            raise ClipReadError(path, _reason(e, path), ALLOWED_CLIPS) from None
    if not clip.meta.get("name"):
        clip.meta["name"] = path.stem
    return clip


def _check_file(path: Path, allowed: str) -> None:
    if path.is_dir():
        raise ClipReadError(path, "a folder, not a file", allowed)
    if not path.exists():
        raise ClipReadError(path, "no such file", allowed)


def _import_bvh(path: Path, allowed: str, *, fps: float | None, scale: float | None, up: str,
                keep_global: bool, name_map: str | None, drop_tpose: bool | None,
                fit_feet: bool | None) -> Clip:
    from freemotion.motion.bvh import read_bvh
    from freemotion.motion.retarget import retarget

    _check_file(path, allowed)
    try:
        return retarget(read_bvh(path), scale=scale, up=up, fps=fps, keep_global=keep_global,
                        drop_tpose=drop_tpose, name_map=name_map, fit_feet=fit_feet)
    except (OSError, ValueError) as e:  # BvhError, RetargetError and ClipError are ValueErrors
        raise ClipReadError(path, _reason(e, path), allowed) from None


class ExportFormat(str, Enum):
    """What :func:`export_clip` writes."""

    bvh = "bvh"
    glb = "glb"
    fbx = "fbx"
    humanml3d = "humanml3d"
    smpl = "smpl"  # the AMASS SMPL-H layout, Z-up
    smpl_yup = "smpl-yup"  # plain SMPL (T, 72), Y-up
    mp4 = "mp4"
    gif = "gif"


def export_clip(clip: Clip, fmt: ExportFormat | str, out: str | Path, *, names: NameStyle = "ours",
                fps: float | None = None, width: int = 512, height: int = 512,
                max_frames: int | None = None) -> Path:
    """Write ``clip`` to ``out`` as ``fmt``: BVH (``names``: joint names ``"ours"`` or
    ``"mixamo"``), glTF binary (``glb``), FBX through Blender (``fbx``), HumanML3D joints
    (``.npy``), the AMASS SMPL-H ``.npz`` (``smpl``), plain SMPL in Y-up (``smpl-yup``), or a
    video (``mp4``, or
    ``gif`` written to ``out`` with suffix ``.gif``; ``fps`` frames per second, default the
    clip's; ``width`` × ``height`` pixels; ``max_frames`` only the first frames). Returns the
    path written."""
    try:
        fmt = ExportFormat(fmt)
    except ValueError:
        raise InputError(f"unknown export format {fmt!r}; formats: "
                         f"{', '.join(f.value for f in ExportFormat)}") from None
    if fmt is ExportFormat.bvh:
        from freemotion.motion.export_bvh import export_bvh

        return export_bvh(clip, out, names)
    if fmt is ExportFormat.humanml3d:
        from freemotion.motion.export_humanml3d import export_humanml3d

        return export_humanml3d(clip, out)
    if fmt is ExportFormat.smpl:
        from freemotion.motion.export_smpl import export_amass

        return export_amass(clip, out)
    if fmt is ExportFormat.smpl_yup:
        from freemotion.motion.export_smpl import export_smpl_yup

        return export_smpl_yup(clip, out)
    if fmt is ExportFormat.glb:
        from freemotion.motion.export_gltf import export_gltf

        return export_gltf(clip, out)
    if fmt is ExportFormat.fbx:
        from freemotion.motion.export_fbx import export_fbx

        return export_fbx(clip, out)
    from freemotion.motion.video import export_video

    target = Path(out) if fmt is ExportFormat.mp4 else Path(out).with_suffix(".gif")
    return export_video(clip, target, fps=fps, width=width, height=height,
                        max_frames=max_frames)


__all__ = ["ALLOWED_BVH", "ALLOWED_CLIPS", "CLIP_SUFFIXES", "ClipReadError", "ExportFormat",
           "export_clip", "import_bvh", "load_clip"]
