"""The OpenAI SDK path, end to end against the local test server."""

from __future__ import annotations

import pytest

from freemotion.llm import (
    GenerationParams,
    LLMAuthenticationError,
    LLMConfig,
    LLMConfigError,
    LLMRateLimited,
    LLMResponseError,
    LLMUnreachable,
    Message,
    create_model,
)
from freemotion.llm.openai_backend import OpenAIChatModel, resolve_ollama_base_url
from tests.llm.conftest import assert_png
from tests.support.llm_server import Reply

PARAMS = GenerationParams(temperature=0.0, seed=7, max_tokens=321)


def test_round_trip_text_and_images(llm_server, png):
    red, blue = png((255, 0, 0), (16, 12)), png((0, 0, 255), (8, 8))
    llm_server.script(
        [Reply("three keyframes", model="gpt-test-2024", input_tokens=111, output_tokens=22)]
    )
    model = create_model("openai:gpt-test", config=llm_server.llm_config("openai:gpt-test"))
    answer = model.complete(
        [
            Message("system", "You design keyframes."),
            Message("user", "Look at these.", images=(red, blue)),
            Message("assistant", "Seen."),
            Message("user", "Now answer."),
        ],
        PARAMS,
    )
    assert answer.text == "three keyframes"
    assert answer.model == "gpt-test-2024"
    assert (answer.input_tokens, answer.output_tokens) == (111, 22)
    assert answer.attempts == 1 and not answer.cached and answer.latency_s >= 0

    (request,) = llm_server.requests
    assert request.protocol == "openai" and request.path == "/v1/chat/completions"
    body = request.json
    assert body["model"] == "gpt-test"
    assert body["max_tokens"] == 321 and body["seed"] == 7 and body["temperature"] == 0.0
    roles = [m["role"] for m in body["messages"]]
    assert roles == ["system", "user", "assistant", "user"]
    assert body["messages"][0]["content"] == "You design keyframes."
    parts = body["messages"][1]["content"]
    assert parts[0] == {"type": "text", "text": "Look at these."}
    assert [p["type"] for p in parts[1:]] == ["image_url", "image_url"]
    assert all(p["image_url"]["url"].startswith("data:image/png;base64,") for p in parts[1:])
    images = request.images
    assert images == [red, blue]
    assert_png(images[0], (16, 12))
    assert_png(images[1], (8, 8))


def test_optional_params_are_not_sent_when_unset(llm_server):
    model = create_model("openai:m", config=llm_server.llm_config("openai:m"))
    model.complete([Message("user", "hi")], GenerationParams(max_tokens=10))
    body = llm_server.requests[0].json
    assert "temperature" not in body and "seed" not in body


def test_rate_limits_are_survived(llm_server):
    llm_server.fail_next(status=429, times=2, retry_after=1)
    llm_server.script(["fine now"])
    model = create_model("openai:m", config=llm_server.llm_config("openai:m"))
    answer = model.complete([Message("user", "hi")], PARAMS)
    assert answer.text == "fine now"
    assert answer.attempts == 3
    assert [r.fault.status if r.fault else 200 for r in llm_server.requests] == [429, 429, 200]


def test_server_errors_and_dropped_connections_are_survived(llm_server):
    llm_server.fail_next(status=500)
    llm_server.drop_next()
    llm_server.script(["recovered"])
    model = create_model("openai:m", config=llm_server.llm_config("openai:m"))
    answer = model.complete([Message("user", "hi")], PARAMS)
    assert answer.text == "recovered" and answer.attempts == 3
    assert len(llm_server.requests) == 3


def test_persistent_rate_limit_gives_up(llm_server):
    llm_server.fail_next(status=429, times=10)
    model = create_model("openai:m", config=llm_server.llm_config("openai:m", max_retries=1))
    with pytest.raises(LLMRateLimited) as info:
        model.complete([Message("user", "hi")], PARAMS)
    assert isinstance(info.value, LLMUnreachable)
    assert llm_server.openai_base_url in str(info.value)
    assert len(llm_server.requests) == 2


def test_persistent_server_error_is_unreachable(llm_server):
    llm_server.fail_next(status=503, times=10)
    model = create_model("openai:m", config=llm_server.llm_config("openai:m", max_retries=2))
    with pytest.raises(LLMUnreachable, match="503"):
        model.complete([Message("user", "hi")], PARAMS)
    assert len(llm_server.requests) == 3


def test_hanging_server_times_out_after_retries(llm_server):
    llm_server.hang_next(times=10)
    config = llm_server.llm_config("openai:m", timeout_s=0.3, max_retries=1)
    model = create_model("openai:m", config=config)
    with pytest.raises(LLMUnreachable) as info:
        model.complete([Message("user", "hi")], PARAMS)
    assert info.value.base_url == llm_server.openai_base_url
    assert llm_server.openai_base_url in str(info.value)
    assert "2 attempts" in str(info.value)
    assert len(llm_server.requests) == 2


def test_slow_answer_within_timeout_is_fine(llm_server):
    llm_server.delay_next(0.05)
    llm_server.script(["late but fine"])
    model = create_model("openai:m", config=llm_server.llm_config("openai:m"))
    assert model.complete([Message("user", "hi")], PARAMS).text == "late but fine"


def test_unreachable_port_names_the_url(free_port):
    url = f"http://127.0.0.1:{free_port}/v1"
    config = LLMConfig(spec="openai:m", base_url=url, max_retries=1, retry_max_delay_s=0.01,
                       cache=False)
    model = create_model("openai:m", config=config)
    with pytest.raises(LLMUnreachable) as info:
        model.complete([Message("user", "hi")], PARAMS)
    assert url in str(info.value)
    assert info.value.base_url == url


def test_malformed_body_is_a_response_error(llm_server):
    llm_server.malformed_next()
    model = create_model("openai:m", config=llm_server.llm_config("openai:m"))
    with pytest.raises(LLMResponseError, match="not a JSON"):
        model.complete([Message("user", "hi")], PARAMS)
    assert len(llm_server.requests) == 1  # not retried


def test_json_that_is_not_a_completion_is_a_response_error(llm_server):
    llm_server.malformed_next(body=b'{"unexpected": true}')
    model = create_model("openai:m", config=llm_server.llm_config("openai:m"))
    with pytest.raises(LLMResponseError):
        model.complete([Message("user", "hi")], PARAMS)


def test_empty_answer_is_a_response_error(llm_server):
    llm_server.script([Reply("", stop_reason="length")])
    model = create_model("openai:m", config=llm_server.llm_config("openai:m"))
    with pytest.raises(LLMResponseError, match="empty answer"):
        model.complete([Message("user", "hi")], PARAMS)


def test_client_errors_are_response_errors_and_not_retried(llm_server):
    llm_server.fail_next(status=400)
    model = create_model("openai:m", config=llm_server.llm_config("openai:m"))
    with pytest.raises(LLMResponseError) as info:
        model.complete([Message("user", "hi")], PARAMS)
    assert info.value.status == 400
    assert len(llm_server.requests) == 1


def test_unknown_model_404_says_so(llm_server):
    llm_server.fail_next(status=404)
    model = create_model("openai:nope", config=llm_server.llm_config("openai:nope"))
    with pytest.raises(LLMResponseError, match="404.*'nope'"):
        model.complete([Message("user", "hi")], PARAMS)


def test_rejected_key_is_an_authentication_error(llm_server):
    llm_server.fail_next(status=401)
    model = create_model("openai:m", config=llm_server.llm_config("openai:m"))
    with pytest.raises(LLMAuthenticationError, match="OPENAI_API_KEY") as info:
        model.complete([Message("user", "hi")], PARAMS)
    assert isinstance(info.value, LLMConfigError) and isinstance(info.value, LLMResponseError)


def test_missing_key_for_openai_itself_is_a_config_error():
    with pytest.raises(LLMConfigError, match="OPENAI_API_KEY"):
        create_model("openai:gpt-4o", config=LLMConfig(spec="openai:gpt-4o", cache=False))


def test_local_server_without_key_gets_a_dummy_key(llm_server):
    model = create_model("openai:m", config=llm_server.llm_config("openai:m"))
    model.complete([Message("user", "hi")], PARAMS)
    assert llm_server.requests[0].api_key == "no-key-needed"


def test_environment_key_and_base_url(llm_server, monkeypatch):
    monkeypatch.setenv("OPENAI_BASE_URL", llm_server.openai_base_url)
    monkeypatch.setenv("OPENAI_API_KEY", "sk-from-env-0000")
    model = create_model(
        "openai:m", config=LLMConfig(spec="openai:m", cache=False, retry_max_delay_s=0.01)
    )
    assert model.complete([Message("user", "hi")], PARAMS).text == "ok"
    assert llm_server.requests[0].api_key == "sk-from-env-0000"


def test_config_base_url_and_key_win_over_environment(llm_server, monkeypatch):
    monkeypatch.setenv("OPENAI_BASE_URL", "http://127.0.0.1:9/v1")
    monkeypatch.setenv("OPENAI_API_KEY", "sk-from-env-0000")
    config = llm_server.llm_config("openai:m", api_key="sk-explicit-1111")
    create_model("openai:m", config=config).complete([Message("user", "hi")], PARAMS)
    assert llm_server.requests[0].api_key == "sk-explicit-1111"


def test_openai_host_uses_max_completion_tokens():
    model = OpenAIChatModel("gpt-4o", api_key="sk-whatever-1234")
    assert model._max_tokens_field == "max_completion_tokens"
    assert model.base_url == "https://api.openai.com/v1"


def test_ollama_shortcut_uses_ollama_host(llm_server, monkeypatch):
    monkeypatch.setenv("OLLAMA_HOST", llm_server.url)
    config = LLMConfig(spec="ollama:llava", cache=False, retry_max_delay_s=0.01)
    model = create_model("ollama:llava", config=config)
    assert model.name == "ollama:llava"
    assert model.complete([Message("user", "hi")], PARAMS).text == "ok"
    (request,) = llm_server.requests
    assert request.path == "/v1/chat/completions" and request.model == "llava"
    assert request.api_key == "ollama"


@pytest.mark.parametrize(
    ("host", "expected"),
    [
        (None, "http://localhost:11434/v1"),
        ("127.0.0.1", "http://127.0.0.1:11434/v1"),
        ("0.0.0.0:5000", "http://127.0.0.1:5000/v1"),
        ("https://gpu-box:443", "https://gpu-box:443/v1"),
        ("http://gpu-box:11434/", "http://gpu-box:11434/v1"),
    ],
)
def test_ollama_base_url(monkeypatch, host, expected):
    if host is not None:
        monkeypatch.setenv("OLLAMA_HOST", host)
    assert resolve_ollama_base_url() == expected
    assert resolve_ollama_base_url("http://elsewhere:1/v1") == "http://elsewhere:1/v1"


@pytest.mark.parametrize("bad", ["localhost:8000/v1", "ftp://host/v1", "http://", "http://host:notaport/v1"])
def test_bad_base_url_is_a_config_error(bad):
    with pytest.raises(LLMConfigError, match="base URL"):
        create_model("openai:m", config=LLMConfig(spec="openai:m", base_url=bad, cache=False))
