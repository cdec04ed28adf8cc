"""``freemotion.batch`` on a real local Ray with 2 workers and the builtin planner.

One batch serves most tests (a Ray start and each run take seconds): 4 builtin prompts and 2
bad ones, interrupted (Ctrl-C, as a KeyboardInterrupt from the progress hook) after 2 runs are
done, then run again with one request slot, while a worker is killed once mid-run.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from freemotion.batch.manifest import Manifest, ManifestRow, RunStatus
from freemotion.batch.run import batch
from tests.support.groups import ONE_RAY_AT_A_TIME

pytestmark = ONE_RAY_AT_A_TIME

GOOD = {"walk": "a person walks forward", "jump": "a person jumps", "wave": "a person waves",
        "squat": "a person squats"}
#: An empty instruction, and one the builtin planner refuses (not in its catalogue).
BAD = {"empty": "", "violin": "a person plays the violin"}
ORDER = ["walk", "empty", "jump", "violin", "wave", "squat"]
LOCK = ".freemotion.lock"


@pytest.fixture(scope="module")
def ray_session():
    from freemotion.batch.scheduler import BatchError, start_ray

    try:
        session = start_ray(2)
    except BatchError as e:
        pytest.skip(f"a local Ray cannot start on this machine: {e}")
    assert session.started and session.workers == 2
    yield session
    session.shutdown()


def _prompts_file(folder: Path, names: list[str]) -> Path:
    path = folder / "prompts.jsonl"
    texts = {**GOOD, **BAD}
    path.write_text("".join(json.dumps({"id": n, "text": texts[n]}) + "\n" for n in names))
    return path


class _Interrupt:
    """The progress hook that presses Ctrl-C once 2 runs are done."""

    def __call__(self, state) -> None:
        if state.done >= 2:
            raise KeyboardInterrupt


class _WorkerKiller(threading.Thread):
    """Kills (SIGKILL) the first worker seen holding a run folder's lock, once: only a live
    worker of this test's Ray (a descendant of this process), never the pid of a stale lock."""

    def __init__(self, runs: Path) -> None:
        super().__init__(daemon=True)
        self.runs = runs
        self.killed: tuple[str, int] | None = None
        self.stop = threading.Event()

    def run(self) -> None:
        while not self.stop.is_set() and self.killed is None:
            for lock in self.runs.glob(f"*/{LOCK}"):
                try:
                    pid = int(lock.read_text())
                except (OSError, ValueError):
                    continue
                if pid in _descendants(os.getpid()):
                    try:
                        os.kill(pid, signal.SIGKILL)
                    except ProcessLookupError:  # the run ended between the look and the kill
                        continue
                    self.killed = (lock.parent.name, pid)
                    return
            time.sleep(0.1)


@dataclass
class Made:
    dataset: Path
    at_interrupt: dict[str, ManifestRow]
    interrupted_summary: dict
    report_mtimes: dict[str, int]
    summary: object
    killed: tuple[str, int] | None


@pytest.fixture(scope="module")
def made(ray_session, tmp_path_factory) -> Made:
    root = tmp_path_factory.mktemp("batch")
    prompts = _prompts_file(root, ORDER)
    dataset = root / "dataset"
    kwargs = dict(llm="builtin", tracker="none", workers=2)
    with pytest.raises(KeyboardInterrupt):
        batch(prompts, dataset, progress=_Interrupt(), **kwargs)
    at_interrupt = Manifest(dataset / "manifest.jsonl").read()
    interrupted_summary = json.loads((dataset / "summary.json").read_text())
    mtimes = {i: (dataset / "runs" / i / "report.json").stat().st_mtime_ns
              for i, r in at_interrupt.items() if r.done}
    killer = _WorkerKiller(dataset / "runs")
    killer.start()
    try:
        summary = batch(prompts, dataset, max_concurrent_requests=1, **kwargs)
    finally:
        killer.stop.set()
        killer.join()
    return Made(dataset, at_interrupt, interrupted_summary, mtimes, summary, killer.killed)


def test_dataset_layout_reads_with_numpy(made):
    rows = Manifest(made.dataset / "manifest.jsonl").read()
    for name in GOOD:
        run_id = f"{name}_s00"
        row = rows[run_id]
        joints = np.load(made.dataset / "humanml3d" / "new_joints" / f"{run_id}.npy")
        assert joints.dtype == np.float32 and joints.shape == (row.metrics.frames, 22, 3)
        assert np.isfinite(joints).all()
        assert 0.8 < joints[0, 0, 1] < 1.0 and joints[..., 1].min() > -0.1  # Y-up, on the floor
        line = (made.dataset / "humanml3d" / "texts" / f"{run_id}.txt").read_text()
        caption, tokens, start, end = line.rstrip("\n").split("#")
        assert caption == GOOD[name] and (start, end) == ("0.0", "0.0")
        assert [t.split("/")[1] for t in tokens.split()][:2] == ["DET", "NOUN"]
        with np.load(made.dataset / "amass" / f"{run_id}.npz") as amass:
            frames = row.metrics.frames
            assert amass["poses"].shape[0] == frames and amass["poses"].shape[1] == 156
            assert amass["trans"].shape == (frames, 3)
            assert float(amass["mocap_framerate"]) == 20.0
        assert (made.dataset / row.paths["run"] / "motion.npz").is_file()
        assert row.paths == {"run": f"runs/{run_id}",
                             "joints": f"humanml3d/new_joints/{run_id}.npy",
                             "text": f"humanml3d/texts/{run_id}.txt",
                             "amass": f"amass/{run_id}.npz"}
        assert row.model_calls > 0 and row.wall_s > 0 and row.metrics.keyframes > 0


def test_manifest_holds_one_line_per_run_in_prompt_order(made):
    lines = (made.dataset / "manifest.jsonl").read_text().splitlines()
    assert [json.loads(ln)["id"] for ln in lines] == [f"{n}_s00" for n in ORDER]
    summary = json.loads((made.dataset / "summary.json").read_text())
    assert summary == made.summary.to_dict()
    assert (summary["runs"], summary["done"], summary["failed"], summary["pending"]) == \
        (6, 4, 2, 0)
    assert summary["success_rate"] == pytest.approx(4 / 6)
    assert summary["penetration_mm_median"] is not None and not summary["interrupted"]


def test_bad_prompts_fail_and_the_others_are_done(made):
    rows = Manifest(made.dataset / "manifest.jsonl").read()
    assert {i for i, r in rows.items() if r.done} == {f"{n}_s00" for n in GOOD}
    assert "instruction is empty" in rows["empty_s00"].reason
    assert "builtin planner does not know" in rows["violin_s00"].reason
    assert rows["empty_s00"].status is RunStatus.FAILED and rows["empty_s00"].metrics is None
    assert set(made.summary.failures) == {"empty_s00", "violin_s00"}


def test_interrupted_batch_goes_on_without_redoing_finished_runs(made):
    assert made.interrupted_summary["interrupted"]
    before = {i for i, r in made.at_interrupt.items() if r.done}
    assert len(before) >= 2
    for run_id in before:
        assert made.dataset.joinpath("amass", f"{run_id}.npz").is_file()  # done means written
    rows = Manifest(made.dataset / "manifest.jsonl").read()
    for run_id in before:
        assert rows[run_id] == made.at_interrupt[run_id]  # the same row: the run was not redone
        assert (made.dataset / "runs" / run_id / "report.json").stat().st_mtime_ns == \
            made.report_mtimes[run_id]
    assert made.summary.skipped == len(before)
    assert made.summary.ran == 6 - len(before)


def test_a_killed_worker_is_retried(made):
    assert made.killed is not None, "no run held its folder lock while the batch ran"
    run_id, pid = made.killed
    row = Manifest(made.dataset / "manifest.jsonl").read()[run_id]
    assert row.status is RunStatus.DONE and row.resumed
    assert row.worker.split(":")[1] != str(pid)


def test_requests_hold_one_slot_at_a_time(made):
    slots = made.summary.request_slots
    assert slots.slots == 1 and slots.peak == 1
    # Every model request of the runs made again went through the slots (the builtin planner
    # is not cached; requests answered before the interrupt are not asked again).
    assert slots.granted > 0


def _descendants(pid: int) -> list[int]:
    children: dict[int, list[int]] = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        children.setdefault(int(fields[1]), []).append(int(stat.parent.name))
    found, todo = [], [pid]
    while todo:
        for child in children.get(todo.pop(), []):
            found.append(child)
            todo.append(child)
    return found


def test_manifest_is_valid_jsonl_after_kill_9_of_the_driver(tmp_path):
    prompts = _prompts_file(tmp_path, ["empty", "violin", "walk", "jump"])
    dataset = tmp_path / "dataset"
    code = (f"import freemotion; freemotion.batch({str(prompts)!r}, {str(dataset)!r}, "
            "llm='builtin', tracker='none', workers=2)")
    env = {**os.environ, "MUJOCO_GL": "egl"}
    env.pop("RAY_ADDRESS", None)
    driver = subprocess.Popen([sys.executable, "-c", code], env=env,
                              stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    manifest = dataset / "manifest.jsonl"
    ray_processes: set[int] = set()
    try:
        deadline = time.monotonic() + 300
        while time.monotonic() < deadline and driver.poll() is None:
            ray_processes.update(_descendants(driver.pid))
            if manifest.exists() and manifest.read_text().count("\n") >= 2:
                break
            time.sleep(0.1)
        assert driver.poll() is None, driver.stderr.read().decode()[-2000:]
        ray_processes.update(_descendants(driver.pid))
        driver.kill()  # SIGKILL: no handler runs
        driver.wait()
    finally:
        # Ray's processes of that driver leave with it; any that linger are ended here.
        time.sleep(1.0)
        for pid in ray_processes:
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        driver.stderr.close()
    text = manifest.read_text()
    assert text.endswith("\n")
    rows = [ManifestRow.from_dict(json.loads(line)) for line in text.splitlines()]
    assert {r.id for r in rows} >= {"empty_s00", "violin_s00"}
    assert all(r.status is RunStatus.FAILED for r in rows if r.id in ("empty_s00", "violin_s00"))


def test_without_ray_the_error_says_what_to_install():
    code = ("import sys; sys.modules['ray'] = None\n"
            "from freemotion.batch.scheduler import import_ray\n"
            "try:\n    import_ray()\nexcept Exception as e:\n    print(type(e).__name__, e)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.startswith("RayMissing ") and out.rstrip().endswith("pip install freemotion[batch]")
