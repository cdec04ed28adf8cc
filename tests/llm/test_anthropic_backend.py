"""The Anthropic SDK path, end to end against the local test server."""

from __future__ import annotations

import pytest

from freemotion.llm import (
    GenerationParams,
    LLMAuthenticationError,
    LLMConfig,
    LLMConfigError,
    LLMResponseError,
    LLMUnreachable,
    Message,
    create_model,
)
from freemotion.llm.anthropic_backend import to_anthropic_request
from tests.llm.conftest import assert_png
from tests.support.llm_server import Reply

PARAMS = GenerationParams(temperature=0.0, seed=3, max_tokens=256)
SPEC = "anthropic:claude-test"


def test_round_trip_text_and_images(llm_server, png):
    image = png((10, 200, 10), (20, 10))
    llm_server.script([Reply("a pose", model="claude-test-1", input_tokens=50, output_tokens=4)])
    model = create_model(SPEC, config=llm_server.llm_config(SPEC))
    answer = model.complete(
        [
            Message("system", "You animate."),
            Message("system", "Use the commands."),
            Message("user", "Here is the render.", images=(image,)),
        ],
        PARAMS,
    )
    assert answer.text == "a pose"
    assert answer.model == "claude-test-1"
    assert (answer.input_tokens, answer.output_tokens) == (50, 4)
    assert answer.attempts == 1 and answer.stop_reason == "end_turn"

    (request,) = llm_server.requests
    assert request.protocol == "anthropic" and request.path == "/v1/messages"
    assert request.system == "You animate.\n\nUse the commands."
    assert request.json["max_tokens"] == 256 and request.json["model"] == "claude-test"
    assert "seed" not in request.json
    (turn,) = request.messages
    assert turn["role"] == "user"
    assert [block["type"] for block in turn["content"]] == ["image", "text"]
    assert turn["content"][0]["source"]["media_type"] == "image/png"
    assert request.images == [image]
    assert_png(request.images[0], (20, 10))
    assert request.headers.get("anthropic-version")


def test_consecutive_turns_of_one_role_are_merged(png):
    system, turns = to_anthropic_request(
        [Message("user", "a"), Message("user", "b", images=(png(),)), Message("assistant", "c"),
         Message("user", "")]
    )
    assert system is None
    assert [t["role"] for t in turns] == ["user", "assistant"]
    assert [b["type"] for b in turns[0]["content"]] == ["text", "image", "text"]


def test_retries_then_success(llm_server):
    llm_server.fail_next(status=429, retry_after=1)
    llm_server.fail_next(status=529)
    llm_server.drop_next()
    llm_server.script(["made it"])
    model = create_model(SPEC, config=llm_server.llm_config(SPEC, max_retries=3))
    answer = model.complete([Message("user", "hi")], PARAMS)
    assert answer.text == "made it" and answer.attempts == 4


def test_hanging_server_is_unreachable(llm_server):
    llm_server.hang_next(times=10)
    model = create_model(SPEC, config=llm_server.llm_config(SPEC, timeout_s=0.3, max_retries=1))
    with pytest.raises(LLMUnreachable) as info:
        model.complete([Message("user", "hi")], PARAMS)
    assert llm_server.anthropic_base_url in str(info.value)
    assert len(llm_server.requests) == 2


def test_unreachable_port(free_port):
    url = f"http://127.0.0.1:{free_port}"
    config = LLMConfig(spec=SPEC, base_url=url, max_retries=0, cache=False)
    with pytest.raises(LLMUnreachable, match=url):
        create_model(SPEC, config=config).complete([Message("user", "hi")], PARAMS)


def test_malformed_and_empty_answers(llm_server):
    model = create_model(SPEC, config=llm_server.llm_config(SPEC))
    llm_server.malformed_next()
    with pytest.raises(LLMResponseError):
        model.complete([Message("user", "hi")], PARAMS)
    llm_server.script([Reply("")])
    with pytest.raises(LLMResponseError, match="empty answer"):
        model.complete([Message("user", "hi")], PARAMS)


def test_rejected_key(llm_server):
    llm_server.fail_next(status=401)
    model = create_model(SPEC, config=llm_server.llm_config(SPEC))
    with pytest.raises(LLMAuthenticationError, match="ANTHROPIC_API_KEY"):
        model.complete([Message("user", "hi")], PARAMS)


def test_missing_key_for_anthropic_itself():
    with pytest.raises(LLMConfigError, match="ANTHROPIC_API_KEY"):
        create_model(SPEC, config=LLMConfig(spec=SPEC, cache=False))


def test_environment_key_and_base_url(llm_server, monkeypatch):
    monkeypatch.setenv("ANTHROPIC_BASE_URL", llm_server.anthropic_base_url)
    monkeypatch.setenv("ANTHROPIC_API_KEY", "sk-ant-from-env-000")
    model = create_model(SPEC, config=LLMConfig(spec=SPEC, cache=False))
    assert model.complete([Message("user", "hi")], PARAMS).text == "ok"
    # x-api-key or Bearer, by SDK version
    assert llm_server.requests[0].api_key == "sk-ant-from-env-000"
