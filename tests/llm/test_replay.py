"""Replaying recorded transcripts."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from freemotion.llm import (
    Completion,
    GenerationParams,
    LLMConfigError,
    LLMResponseError,
    Message,
    ReplayModel,
    create_model,
    fingerprint,
    response_record,
)

SPEC = "openai:gpt-4o"
P = GenerationParams(temperature=0.0, seed=11)
ASK_A = [Message("system", "designer"), Message("user", "walk")]
ASK_B = [Message("system", "designer"), Message("user", "jump")]


def write_transcript(directory: Path, lines: list[dict]) -> Path:
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / "transcript.jsonl"
    path.write_text("".join(json.dumps(line) + "\n" for line in lines))
    return path


def answer(text: str) -> Completion:
    return Completion(text, "gpt-4o-2024-08-06", 10, 3, latency_s=1.2)


def test_replay_returns_the_recorded_text(tmp_path, png):
    ask_image = [Message("user", "look", images=(png(),))]
    write_transcript(
        tmp_path / "run",
        [
            {"kind": "session", "instruction": "whatever the agents write"},
            response_record(SPEC, ASK_A, P, answer("keyframes for walking")),
            {"kind": "command", "text": "rotate left_knee 30"},
            response_record(SPEC, ask_image, P, answer("the image shows a pose")),
        ],
    )
    model = create_model(f"replay:{tmp_path / 'run'}")
    assert model.name == f"replay:{tmp_path / 'run'}"
    got = model.complete(ask_image, P)
    assert got.text == "the image shows a pose"
    assert got.cached and got.model == "gpt-4o-2024-08-06" and got.input_tokens == 10
    assert model.complete(ASK_A, P).text == "keyframes for walking"


def test_record_format_is_plain(tmp_path):
    write_transcript(
        tmp_path,
        [{"kind": "response", "model_spec": SPEC, "fingerprint": fingerprint(SPEC, ASK_B, P),
          "text": "hop"}],
    )
    assert ReplayModel(tmp_path).complete(ASK_B, P).text == "hop"
    assert ReplayModel(tmp_path / "transcript.jsonl").complete(ASK_B, P).text == "hop"


def test_unknown_request_is_refused_when_strict(tmp_path):
    write_transcript(tmp_path, [response_record(SPEC, ASK_A, P, answer("walk"))])
    model = ReplayModel(tmp_path)
    with pytest.raises(LLMResponseError, match="not in the transcript"):
        model.complete(ASK_B, P)
    with pytest.raises(LLMResponseError, match="not in the transcript"):
        # another seed, another request
        model.complete(ASK_A, GenerationParams(temperature=0.0, seed=12))


def test_non_strict_falls_back_to_order_of_appearance(tmp_path):
    write_transcript(
        tmp_path,
        [response_record(SPEC, ASK_A, P, answer("first")),
         response_record(SPEC, ASK_B, P, answer("second"))],
    )
    model = ReplayModel(tmp_path, strict=False)
    drifted = [Message("system", "designer v2"), Message("user", "walk")]
    assert model.complete(ASK_B, P).text == "second"      # matched
    assert model.complete(drifted, P).text == "first"     # next unused, in order
    with pytest.raises(LLMResponseError, match="no unused answer"):
        model.complete([Message("user", "more")], P)


def test_repeated_requests_replay_in_order_then_repeat(tmp_path):
    write_transcript(
        tmp_path,
        [response_record(SPEC, ASK_A, P, answer("take 1")),
         response_record(SPEC, ASK_A, P, answer("take 2"))],
    )
    model = ReplayModel(tmp_path)
    assert [model.complete(ASK_A, P).text for _ in range(3)] == ["take 1", "take 2", "take 2"]


def test_several_original_specs(tmp_path):
    write_transcript(
        tmp_path,
        [
            response_record("anthropic:claude-x", ASK_A, P, answer("from claude")),
            response_record(SPEC, ASK_B, P, answer("from gpt")),
        ],
    )
    model = ReplayModel(tmp_path)
    assert model.complete(ASK_A, P).text == "from claude"
    assert model.complete(ASK_B, P).text == "from gpt"


def test_bad_transcripts_are_config_errors(tmp_path):
    with pytest.raises(LLMConfigError, match="does not exist"):
        create_model(f"replay:{tmp_path / 'missing'}")
    with pytest.raises(LLMConfigError, match="replay:DIR"):
        create_model("replay")
    write_transcript(tmp_path, [{"kind": "response", "text": "no fingerprint"}])
    with pytest.raises(LLMConfigError, match="line 1"):
        ReplayModel(tmp_path)
    (tmp_path / "transcript.jsonl").write_text('{"kind": "response"\n')
    with pytest.raises(LLMConfigError, match="not JSON"):
        ReplayModel(tmp_path)
