"""Where the project's shared reference material lives (real CMU BVH clips, the paper).

The checkout sits next to a ``shared/`` folder (``../shared`` from the repository root); set
``FREEMOTION_SHARED_DIR`` to point elsewhere. Nothing in the package needs these files: tests
and benchmarks that use them skip with a clear reason when they are absent.
"""

from __future__ import annotations

import os
from pathlib import Path

_REPO = Path(__file__).resolve().parents[1]


#: Where the project's workspace keeps ``shared/`` when the checkout is elsewhere (a clone in a
#: temporary folder, as CI makes).
_WORKSPACE_SHARED = Path("/work/shared")


def shared_dir() -> Path:
    """``$FREEMOTION_SHARED_DIR``, else ``<repo>/../shared``, else the workspace's ``shared/``."""
    env = os.environ.get("FREEMOTION_SHARED_DIR")
    if env:
        return Path(env)
    beside = _REPO.parent / "shared"
    return beside if beside.exists() or not _WORKSPACE_SHARED.exists() else _WORKSPACE_SHARED


def cmu_dir() -> Path:
    """Folder of the CMU BVH clips (``$FREEMOTION_CMU_DIR`` overrides)."""
    env = os.environ.get("FREEMOTION_CMU_DIR")
    return Path(env) if env else shared_dir() / "mocap" / "cmu"


def paper_path() -> Path:
    return shared_dir() / "paper" / "freemotion.tex"
