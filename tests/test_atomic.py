"""Atomic writes (freemotion/atomic.py): the old file or the new one, never half of one."""

from __future__ import annotations

import os
import stat

import pytest

from freemotion.atomic import atomic_path, write_text
from freemotion.motion.clip import Clip
from freemotion.tracking.synthetic import standing


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path):
    target = write_text(tmp_path / "a.json", "old")
    with pytest.raises(RuntimeError, match="killed"):
        with atomic_path(target) as tmp:
            tmp.write_text("half of the ne")
            assert tmp.parent == target.parent and tmp.suffix == target.suffix
            raise RuntimeError("killed")
    assert target.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.json"]


def test_a_written_file_has_the_usual_permissions(tmp_path):
    mask = os.umask(0)
    os.umask(mask)
    path = write_text(tmp_path / "sub" / "b.txt", "new")
    assert path.read_text() == "new"
    assert stat.S_IMODE(path.stat().st_mode) == 0o666 & ~mask


def test_a_clip_that_cannot_be_saved_leaves_the_saved_one(tmp_path):
    clip = standing(0.5)
    path = clip.save(tmp_path / "c.npz")
    bad = standing(1.0)
    bad.meta["not json"] = object()  # json.dumps fails in the middle of the write
    with pytest.raises(TypeError):
        bad.save(path)
    assert Clip.load(path).num_frames == clip.num_frames
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.npz"]


def test_writing_onto_a_folder_names_the_folder_and_leaves_nothing(tmp_path):
    (tmp_path / "d").mkdir()
    with pytest.raises(IsADirectoryError) as info:
        write_text(tmp_path / "d", "x")
    assert info.value.filename == str(tmp_path / "d")
    assert [p.name for p in tmp_path.iterdir()] == ["d"] and not any((tmp_path / "d").iterdir())
