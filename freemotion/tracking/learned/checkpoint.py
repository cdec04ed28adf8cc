"""Checkpoint files of the learned tracker: atomic writes, checked reads.

A checkpoint is a ``torch.save`` dictionary (read back with ``weights_only=True``) with

=================  ==================================================================
key                meaning
=================  ==================================================================
``format``         ``"freemotion.controlvae/1"``
``model_config``   :class:`~freemotion.tracking.learned.config.ModelConfig` as a dict
``train_config``   :class:`~freemotion.tracking.learned.config.TrainConfig` as a dict
``config_name``    ``cpu`` or ``paper`` (or ``custom``)
``policy``         state dict of :class:`~freemotion.tracking.learned.networks.Policy`
``world_model``    state dict of :class:`~freemotion.tracking.learned.networks.WorldModel`
``optimizers``     ``{"policy": …, "world_model": …}`` (absent in exported checkpoints)
``counters``       iteration, env_steps, train_wall_s, updates
``tasks``          list of {name, hash, scene, frames}
``err_stats``      per-task tensors of the per-frame error statistics
``history``        list of per-iteration log rows
=================  ==================================================================

The replay buffer, when kept, is a sibling ``<ckpt>.buffer.npz``.
"""

from __future__ import annotations

import os
import tempfile
import zipfile
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch

from freemotion.errors import InputError

CHECKPOINT_FORMAT = "freemotion.controlvae/1"
REQUIRED_KEYS = ("format", "model_config", "policy", "world_model", "counters")


class TrackingCheckpointError(InputError):
    """A checkpoint that cannot be used; the message says what is wrong and what was expected."""


def atomic_write(path: Path, write: Callable[[Path], object]) -> None:
    """Call ``write(tmp_path)`` (its return value is ignored) and move the result over ``path``
    (same folder, atomic)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        write(Path(tmp))
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def save_checkpoint(path: str | Path, ckpt: dict) -> Path:
    path = Path(path)
    atomic_write(path, lambda p: torch.save(ckpt, p))
    return path


def buffer_path(path: str | Path) -> Path:
    path = Path(path)
    return path.with_name(path.name + ".buffer.npz")


def save_buffer(path: str | Path, state: dict[str, np.ndarray]) -> Path:
    out = buffer_path(path)

    def write(p: Path) -> None:
        with open(p, "wb") as f:
            np.savez(f, **state)  # type: ignore[arg-type]  # mypy maps ** onto allow_pickle

    atomic_write(out, write)
    return out


def load_checkpoint(path: str | Path) -> dict:
    """Read and check a checkpoint; raises :class:`TrackingCheckpointError`."""
    path = Path(path)
    if not path.is_file():
        raise TrackingCheckpointError(f"no checkpoint file at {path}")
    try:
        ckpt = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as e:  # noqa: BLE001 - torch.load fails in many ways on damaged files
        raise TrackingCheckpointError(
            f"{path} is not a readable tracker checkpoint (corrupted or not a torch.save file: "
            f"{type(e).__name__}: {str(e).splitlines()[0] if str(e) else ''}); expected a "
            f"{CHECKPOINT_FORMAT!r} file written by `freemotion train-tracker`") from None
    if not isinstance(ckpt, dict):
        raise TrackingCheckpointError(f"{path}: expected a dictionary with keys "
                                      f"{', '.join(REQUIRED_KEYS)}, got {type(ckpt).__name__}")
    fmt = ckpt.get("format")
    if fmt != CHECKPOINT_FORMAT:
        raise TrackingCheckpointError(f"{path}: checkpoint format {fmt!r} is not supported; "
                                      f"expected {CHECKPOINT_FORMAT!r}")
    missing = [k for k in REQUIRED_KEYS if k not in ckpt]
    if missing:
        raise TrackingCheckpointError(f"{path}: checkpoint lacks {', '.join(missing)}; expected "
                                      f"keys {', '.join(REQUIRED_KEYS)}")
    return ckpt


def load_state(module: torch.nn.Module, state: dict, what: str, path: str | Path) -> None:
    """``module.load_state_dict(state)`` with a :class:`TrackingCheckpointError` on mismatch."""
    try:
        module.load_state_dict(state)
    except (RuntimeError, KeyError, TypeError, AttributeError) as e:
        first = str(e).strip().splitlines()
        raise TrackingCheckpointError(
            f"{path}: the {what} weights do not fit the network its model_config describes "
            f"({' '.join(s.strip() for s in first[:3])})") from None


def load_buffer(path: str | Path) -> dict[str, np.ndarray] | None:
    p = buffer_path(path)
    if not p.is_file():
        return None
    try:
        with np.load(p) as z:
            return {k: z[k] for k in z.files}
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as e:
        raise TrackingCheckpointError(f"{p}: unreadable replay buffer ({e}); delete it to resume "
                                      "without the buffer") from None
