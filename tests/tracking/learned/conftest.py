"""Tiny configurations and clips shared by the tracking tests."""

from __future__ import annotations

from dataclasses import replace

import pytest

from freemotion.tracking.learned.config import TINY_MODEL, TINY_TRAIN, ModelConfig


@pytest.fixture(scope="session", autouse=True)
def one_torch_thread():
    """Small networks on a shared 2-core machine: more threads only oversubscribe it."""
    import torch

    old = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(old)


@pytest.fixture(autouse=True)
def seeded_torch():
    """Every test starts from the same torch random stream: network initialisation and
    ``torch.randn`` inputs are the same on every run (the trainers seed their own streams)."""
    import torch

    torch.manual_seed(0)


@pytest.fixture(scope="session")
def tiny_model() -> ModelConfig:
    return replace(TINY_MODEL, action_mode="residual")


@pytest.fixture(scope="session")
def tiny_train():
    return TINY_TRAIN


@pytest.fixture(scope="session")
def short_clip():
    from freemotion.tracking.synthetic import weight_shift

    clip = weight_shift(seconds=1.0)
    clip.meta["name"] = "weight_shift_1s"
    return clip


@pytest.fixture(scope="session")
def tasks(short_clip):
    from freemotion.physics.scene import Scene
    from freemotion.tracking.learned.data import Task

    return [Task.build(short_clip, Scene.flat(), min_frames=6, name="ws@flat"),
            Task.build(short_clip, Scene("terrain"), min_frames=6, name="ws@terrain")]
