"""``kill -9`` of a tracked run in each stage, then ``--resume``: the run folder ends as an
uninterrupted run's, and no model request is sent twice.

The runs are real ``freemotion generate`` processes; the model is the local chat-model server
(tests/support/llm_server.py) answering with the builtin planner through the OpenAI SDK, so the
server counts and keeps every request; tracking is the PD tracker in real MuJoCo. A run is
frozen at a chosen point of a stage (tests/support/stop_at.py) and killed there with SIGKILL
from this process, or frozen by the server while a request is in flight. One folder is killed
in each stage in turn (each attempt resumes the last), so the keyframe stage is paid once. A
stage killed midway is redone from its start (tracking keeps no checkpoint of its own; the
keyframe stage continues from its last checkpoint and takes later answers from the
transcript).

What "the same" means, file by file:

* byte-identical: every file of the folder but the four below (keyframes.json, run.json, the
  pictures and prompts, the clips, BVH, HumanML3D, SMPL, the viewer);
* ``report.json``, ``state.json`` and ``tracking.json`` hold how long things took (stage and
  model seconds, the tracker's wall time per motion second) and how many answers came from an
  interrupted attempt (``resumed_calls``): equal once those are left out;
* ``transcript.jsonl`` holds each answer's latency, and a resumed run marks the answers it took
  from an interrupted attempt (``resumed``): the same records, in the same order, once those
  two fields are left out.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from collections import Counter
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from freemotion.pipeline.run_folder import RunFolder
from tests.support.llm_server import FAKE_API_KEY, LLMServer, RecordedRequest
from tests.support.planner import PlannerResponder
from tests.support.stop_at import ROOT, run_until_stopped

TEXT = "a person waves"
#: Two keyframes and no preview video keep each run to a few seconds; the PD tracker is the
#: cheap real one (the sampling tracker costs ~10 s per motion second).
ARGS = ["generate", TEXT, "--llm", "openai:planner", "--tracker", "pd", "--max-keyframes", "2",
        "--no-preview", "--no-cache", "--json"]
#: The files that hold timings (and counts of what this process did: answers taken from an
#: interrupted attempt, pictures rendered).
TIMED = {"report.json", "state.json", "tracking.json"}
TIMING_KEYS = {"seconds", "wall_time_s", "render_s", "model_wait_s", "time_outside_model_s",
               "seconds_per_keyframe_outside_model", "wall_s_per_motion_s", "cpu_s_per_motion_s",
               "resumed_calls",
               "render_ms", "renders"}
TRANSCRIPT = "transcript.jsonl"


class Server:
    """The planner behind the chat-model server; ``freeze_at(n)`` freezes the client (SIGSTOP)
    when the n-th request of the next run arrives, before it is answered."""

    def __init__(self) -> None:
        self.server = LLMServer(self._answer)
        self.responder = PlannerResponder()
        self.victim: int | None = None
        self.freeze_on: int | None = None

    def _answer(self, request: RecordedRequest) -> str:
        if self.freeze_on is not None and len(self.server.requests) == self.freeze_on:
            assert self.victim is not None
            os.kill(self.victim, signal.SIGSTOP)
        return self.responder(request)

    def take(self) -> list[str]:
        """The bodies of the requests received since the last call (each as sorted JSON)."""
        bodies = [json.dumps(r.json, sort_keys=True) for r in self.server.requests]
        self.server.reset()
        self.server.script(self._answer)
        return bodies


@pytest.fixture(scope="module")
def server() -> Iterator[Server]:
    s = Server()
    with s.server:
        yield s


@pytest.fixture(scope="module")
def env(server: Server, tmp_path_factory: pytest.TempPathFactory) -> dict[str, str]:
    home = tmp_path_factory.mktemp("home")
    keep = {k: v for k, v in os.environ.items()
            if not k.startswith(("OPENAI_", "ANTHROPIC_", "FREEMOTION_")) and
            "proxy" not in k.lower()}
    return {**keep, "OPENAI_API_KEY": FAKE_API_KEY,
            "OPENAI_BASE_URL": server.server.openai_base_url,
            "HOME": str(home), "XDG_CONFIG_HOME": str(home / ".config"),
            "XDG_CACHE_HOME": str(home / ".cache"), "NO_PROXY": "127.0.0.1,localhost",
            "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"), "PYTHONPATH": str(ROOT)}


def freemotion(*args: str, env: dict[str, str]) -> subprocess.CompletedProcess[str]:
    cmd = [sys.executable, "-c", "from freemotion.cli import app; app(prog_name='freemotion')",
           *args]
    return subprocess.run(cmd, env=env, capture_output=True, text=True, check=False)


def files(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def untimed(value: Any) -> Any:
    """A JSON value without its timing keys (:data:`TIMING_KEYS`), at every depth."""
    if isinstance(value, dict):
        return {k: untimed(v) for k, v in value.items() if k not in TIMING_KEYS}
    if isinstance(value, list):
        return [untimed(v) for v in value]
    return value


def transcript(data: bytes) -> list[dict[str, Any]]:
    records = [json.loads(line) for line in data.decode().splitlines()]
    return [{k: v for k, v in r.items() if k not in ("resumed", "latency_s")} for r in records]


@pytest.fixture(scope="module")
def uninterrupted(server: Server, env: dict[str, str],
                  tmp_path_factory: pytest.TempPathFactory) -> tuple[dict[str, bytes], list[str]]:
    """The folder of a run that nobody stopped, and the requests it sent."""
    out = tmp_path_factory.mktemp("fault") / "whole"
    server.take()
    done = freemotion(*ARGS, "--out", str(out), env=env)
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout)
    assert report["tracking"]["tracker"] == "pd" and report["tracking"]["success"]
    return files(out), server.take()


#: The request the in-flight kill freezes on (1-based): the designer's, for keyframe 2.
IN_FLIGHT = 12


#: Where the run is killed, in turn: each attempt resumes the last one and is killed at the
#: next point (a trap of tests/support/stop_at.py), and the stages the pipeline's report.json
#: lists as finished then (None: the keyframe stage still runs, the folder's report.json is
#: the agents' own).
KILLS: list[tuple[str, list[str], list[str] | None]] = [
    # between two answers: the last ones are not yet in state.json, only in the transcript
    ("keyframes", ["call", "freemotion.agents.caller:ModelCaller.ask", "9"], None),
    # the keyframes saved, the kinematic clip made but not yet written
    ("interpolation", ["call", "freemotion.motion.clip:Clip.save", "1"], ["keyframes"]),
    # halfway through the PD tracker's control windows
    ("tracking", ["event", "tracking", "windows", "3"], ["keyframes", "interpolation"]),
    # motion.npz and the BVH written, HumanML3D not yet
    ("exports", ["call", "freemotion.motion.export_humanml3d:export_humanml3d", "1"],
     ["keyframes", "interpolation", "tracking"]),
    # the SMPL file written to its temporary name, not yet renamed: a temporary file of a
    # dead process is left in the folder
    ("exports, between write and rename", ["call", "os:replace", "1", "motion_smpl"],
     ["keyframes", "interpolation", "tracking"]),
    # writing the viewer page, its keyframe pictures rendered
    ("viewer", ["call", "freemotion.viewer:write_viewer", "1"],
     ["keyframes", "interpolation", "tracking", "exports"]),
]


def resume_args(args: list[str]) -> list[str]:
    return [a if a != "--out" else "--resume" for a in args]


def _differences(a: Any, b: Any, at: str = "") -> list[str]:
    """The paths (``agents.cost_estimate.input_tokens``) where two JSON values differ."""
    if isinstance(a, dict) and isinstance(b, dict):
        return [d for k in sorted(set(a) | set(b))
                for d in _differences(a.get(k), b.get(k), f"{at}.{k}" if at else k)]
    return [] if a == b else [f"{at}: {a!r} != {b!r}"]


def assert_same_folder(got: dict[str, bytes], whole: dict[str, bytes]) -> None:
    assert sorted(got) == sorted(whole)  # no lock file, no temporary file left
    for name, data in whole.items():
        if name in TIMED:
            a, b = untimed(json.loads(got[name])), untimed(json.loads(data))
            assert a == b, (name, _differences(a, b))
        elif name == TRANSCRIPT:
            assert transcript(got[name]) == transcript(data)
        else:
            assert got[name] == data, name


def test_a_run_killed_in_each_stage_in_turn_resumes_to_the_same_folder_asking_nothing_twice(
        server, env, uninterrupted, tmp_path):
    whole, asked = uninterrupted
    out = tmp_path / "run"
    args = [*ARGS, "--out", str(out)]
    sent: list[str] = []
    for i, (stage, trap, finished) in enumerate(KILLS):
        run_until_stopped(trap, args if i == 0 else resume_args(args), env=env)
        sent += server.take()
        assert (out / ".freemotion.lock").exists(), stage  # a kill -9 leaves its lock
        report = RunFolder(out).read_report()
        assert (list(report.stages) if report is not None else None) == finished, stage
        if "rename" in stage:
            assert list(out.glob(".motion_smpl.*.tmp.npz")), "no temporary file was left"
    done = freemotion(*resume_args(args), env=env)
    assert done.returncode == 0, done.stderr
    sent += server.take()
    # All attempts together sent each request of the uninterrupted run once, and no other.
    assert Counter(sent) == Counter(asked)
    assert_same_folder(files(out), whole)


#: Killed while the designer waits for keyframe 2, the resumed process renders the pose of
#: keyframe 1 as its first picture, where the killed one had rendered other poses before it.
#: In a scene the renderer's picture of a pose can depend on what it drew before (issue 17
#: defect 7, render/: a few pixels); until session 16 this run's pictures did, so the request
#: carried another picture and the test was a strict xfail. Since the builtin animator
#: brings the hands and the upper chest within 5 mm, the poses of this run render the same
#: after either history (the old code still fails here: 85b29db), and the test asserts what
#: it says. Should the history show in these pictures again, this fails: see that defect.
def test_a_run_killed_while_a_request_is_in_flight_sends_only_that_request_again(
        server, env, uninterrupted, tmp_path):
    whole, asked = uninterrupted
    out = tmp_path / "run"
    args = [*ARGS, "--out", str(out)]
    server.freeze_on = IN_FLIGHT

    def start(pid: int) -> None:
        server.victim = pid
    try:
        run_until_stopped([], args, env=env, on_start=start)
    finally:
        server.freeze_on = server.victim = None
    before = server.take()
    assert len(before) == IN_FLIGHT
    done = freemotion(*resume_args(args), env=env)
    assert done.returncode == 0, done.stderr
    after = server.take()
    # The request in flight never got its answer: it is the one request sent again.
    assert Counter(before + after) - Counter(asked) == Counter([before[-1]])
    assert Counter(asked) - Counter(before + after) == Counter()
    assert_same_folder(files(out), whole)
