"""The recorded run of a real multimodal model (``../shared/transcripts/jump-shot``) replayed:
exactly with the prompts and parser it was recorded with, from any folder, and in order under
today's tolerant parser and grounded feedback."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from freemotion.agents.session import generate_keyframes
from tests.support.shared import TRANSCRIPTS_DIR

pytestmark = pytest.mark.shared("transcripts")

JUMP_SHOT = TRANSCRIPTS_DIR / "jump-shot"
#: In order, the pictures do not decide the answers: small ones keep the tests fast.
SMALL = 96


def _recorded() -> tuple[str, list[dict]]:
    data = json.loads((JUMP_SHOT / "keyframes.json").read_text())
    return data["instruction"], data["keyframes"]


def _lines(run_dir: Path) -> list[dict]:
    return [json.loads(line) for line in (run_dir / "transcript.jsonl").read_text().splitlines()]


def _replay_exactly(source: Path, out: Path) -> None:
    instruction, recorded = _recorded()
    run = generate_keyframes(instruction, llm=f"replay:{source}", out_dir=out)
    # run.json predates the parser, feedback and IK settings: the run's own ones are used
    assert (run.settings.parser, run.settings.feedback, run.settings.ik) == ("strict", "plain",
                                                                          "plain")
    assert run.stop_reason == "done"
    assert run.report["model_calls"] == 53 and run.report["command_errors"] == 1
    got = json.loads((out / "keyframes.json").read_text())["keyframes"]
    assert [k["pose_exact"] for k in got] == [k["pose_exact"] for k in recorded]
    assert [k["pose"] for k in got] == [k["pose"] for k in recorded]
    assert [k["spec"] for k in got] == [k["spec"] for k in recorded]


def test_jump_shot_replays_exactly_from_another_folder(tmp_path):
    """Recorded with ``human:x`` on another machine (whose OpenGL drew the pictures a little
    differently), copied to a folder of its own: its keyframes come back exactly."""
    copy = tmp_path / "elsewhere" / "copied-run"
    shutil.copytree(JUMP_SHOT, copy)
    _replay_exactly(copy, tmp_path / "run")


def test_jump_shot_in_order_under_the_tolerant_parser_and_grounded_feedback(tmp_path):
    instruction, recorded = _recorded()
    out = tmp_path / "run"
    run = generate_keyframes(instruction, llm=f"replay:{JUMP_SHOT}?order=sequential",
                             out_dir=out, image_size=SMALL)
    assert (run.settings.parser, run.settings.feedback) == ("tolerant", "grounded")
    assert run.stop_reason == "done" and len(run.keyframes) == len(recorded)
    # every answer parses now, the one rejected before included
    assert run.report["command_errors"] == 0
    lines = _lines(out)
    commands = [r for r in lines if r["kind"] == "command"]
    assert commands[0]["command"].endswith(
        "support points [left_ankle, left_toes, right_ankle, right_toes]")
    # the poses may differ: the retried pelvis command (ankles only) now runs after the
    # accepted one, so the gather is 0.15 m deeper than recorded
    recorded_pelvis = recorded[1]["pose_exact"]["root_pos"][2]
    assert run.keyframes[1].pose.root_pos[2] == pytest.approx(recorded_pelvis - 0.15, abs=0.01)
    feedback = [r["text"] for r in lines if r["kind"] == "request" and r["agent"] == "animator"
                and r["turn"] > 0]
    assert any("under the ground" in text for text in feedback)


def test_grounded_feedback_leaves_the_recorded_poses_and_says_what_went_under(tmp_path):
    """The recorded parser with today's feedback, in order: the same poses as recorded, and
    the step where the toes went under the ground now says so."""
    instruction, recorded = _recorded()
    out = tmp_path / "run"
    run = generate_keyframes(instruction, llm=f"replay:{JUMP_SHOT}?order=sequential",
                             out_dir=out, parser="strict", image_size=SMALL)
    assert [k.pose.to_dict() for k in run.keyframes] == [k["pose"] for k in recorded]
    lines = _lines(out)
    drop = next(i for i, r in enumerate(lines) if r["kind"] == "command"
                and r["keyframe"] == 4 and r["part"] == "pelvis")
    text = next(r["text"] for r in lines[drop:] if r["kind"] == "request")
    assert "left_toes: " not in text.split("The humanoid's current joint list")[0]
    assert "These body parts are under the ground: left_toes (0.1" in text
    assert "right_toes (0.1" in text
