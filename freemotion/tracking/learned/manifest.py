"""Exported checkpoints (networks only) and the manifest that records how they were made.

The manifest (``<export>.json``) holds the command line, every training clip with the sha256 of
its file and the hash of its arrays, the scenes, training minutes, iterations and transitions,
the last losses and success rates, and the machine (CPU, cores, torch and MuJoCo versions).
"""

from __future__ import annotations

import hashlib
import json
import os
import platform
from pathlib import Path

import torch

from freemotion.tracking.learned.checkpoint import atomic_write, load_checkpoint, save_checkpoint
from freemotion.tracking.learned.data import clip_hash


def file_sha256(path: str | Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def machine() -> dict:
    import mujoco

    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"cpu": cpu, "cores": os.cpu_count(), "python": platform.python_version(),
            "torch": torch.__version__, "mujoco": mujoco.__version__,
            "cuda": torch.cuda.get_device_name(0) if torch.cuda.is_available() else None}


def export_checkpoint(src: str | Path, dst: str | Path, *, command: list[str], clips: list,
                      scenes: list) -> Path:
    """Write ``src`` without optimiser states and history rows beyond the last 200 to ``dst``,
    and the manifest to ``dst`` with suffix ``.json``."""
    ck = load_checkpoint(src)
    ck.pop("optimizers", None)
    hist = ck.get("history", [])
    ck["history"] = hist[-200:]
    dst = Path(dst)
    save_checkpoint(dst, ck)
    last = hist[-1] if hist else {}
    evals = [h for h in hist if h.get("eval_success") == h.get("eval_success")
             and "eval_success" in h]
    manifest = {
        "checkpoint": dst.name,
        "command": " ".join(command),
        "config": ck.get("config_name"),
        "model_config": ck["model_config"],
        "clips": [{"file": str(p), "sha256": file_sha256(p), "clip_hash": clip_hash(c),
                   "frames": c.num_frames, "fps": c.fps} for p, c in clips],
        "scenes": [s.to_dict() for s in scenes],
        "minutes": round(ck["counters"]["train_wall_s"] / 60.0, 2),
        "iterations": ck["counters"]["iteration"],
        "env_steps": ck["counters"]["env_steps"],
        "world_updates": ck["counters"]["world_updates"],
        "policy_updates": ck["counters"]["policy_updates"],
        "final": {k: last.get(k) for k in ("world_loss", "track_loss", "kl", "episode_success",
                                           "mean_error_m")},
        "eval_success": evals[-1]["eval_success"] if evals else None,
        "eval_mpjpe_mm": evals[-1]["eval_mpjpe_mm"] if evals else None,
        "selection": ("best full-clip evaluation during the run" if "eval_score" in ck
                      else "last iteration of the run"),
        "machine": machine(),
        "size_bytes": dst.stat().st_size,
    }
    atomic_write(dst.with_suffix(".json"),
                 lambda p: p.write_text(json.dumps(manifest, indent=2) + "\n"))
    return dst
