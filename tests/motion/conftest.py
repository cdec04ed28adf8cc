"""Shared fixtures: the CMU files are parsed and retargeted once per session."""

from __future__ import annotations

import pytest

from tests.support.shared import CMU_FILES, require


@pytest.fixture(scope="session")
def cmu_bvh():
    from freemotion.motion.bvh import read_bvh

    require("cmu")
    return {f.stem: read_bvh(f) for f in CMU_FILES}


@pytest.fixture(scope="session")
def cmu_clips(cmu_bvh):
    from freemotion.motion.retarget import retarget

    return {k: retarget(b) for k, b in cmu_bvh.items()}
