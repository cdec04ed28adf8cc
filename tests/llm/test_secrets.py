"""No API key ever appears in an error message, a traceback or a cache file."""

from __future__ import annotations

import traceback
from dataclasses import replace
from pathlib import Path

import pytest

from freemotion.llm import (
    GenerationParams,
    LLMConfig,
    LLMError,
    Message,
    create_model,
    redact,
    register_secret,
    resolve_config,
)
from tests.support.llm_server import FAKE_API_KEY, Fault

P = GenerationParams(temperature=0, seed=1)
ASK = [Message("user", "hi")]


def echo_key(status: int):
    """A script item that answers HTTP *status* with the received key in the error message."""
    return lambda request: Fault(
        "status", status=status, message=f"Incorrect API key provided: {request.api_key}"
    )


def assert_clean(exc: BaseException, secret: str = FAKE_API_KEY) -> None:
    shown = "".join(traceback.format_exception(exc)) + repr(exc) + str(exc)
    assert secret not in shown
    assert "SECRET123" not in shown


@pytest.mark.parametrize("spec", ["openai:m", "anthropic:m"])
@pytest.mark.parametrize("status", [400, 401, 403, 404, 422, 429, 500])
def test_server_echoing_the_key(llm_server, monkeypatch, spec, status):
    env = "ANTHROPIC_API_KEY" if spec.startswith("anthropic") else "OPENAI_API_KEY"
    monkeypatch.setenv(env, FAKE_API_KEY)
    llm_server.script(echo_key(status))
    model = create_model(spec, config=llm_server.llm_config(spec, max_retries=1))
    with pytest.raises(LLMError) as info:
        model.complete(ASK, P)
    assert llm_server.requests[0].api_key == FAKE_API_KEY  # the key was really sent ...
    assert "***" in str(info.value)                          # ... and masked in our message
    assert_clean(info.value)


def test_key_from_the_config_file_is_masked_even_without_sk_shape(llm_server, clean_env):
    secret = "plainFileSecret987654"
    path = clean_env / ".config" / "freemotion" / "config.toml"
    path.parent.mkdir(parents=True)
    path.write_text(f'llm = "openai:m"\n[openai]\nbase_url = "{llm_server.openai_base_url}"\n'
                    f'api_key = "{secret}"\n')
    config, _ = resolve_config(None, cli_no_cache=True)
    llm_server.script(echo_key(401))
    model = create_model(config=replace(config, retry_max_delay_s=0.01))
    with pytest.raises(LLMError) as info:
        model.complete(ASK, P)
    assert llm_server.requests[0].api_key == secret
    assert_clean(info.value, secret)


@pytest.mark.parametrize("fault", ["hang", "drop", "malformed", "unreachable"])
def test_transport_failures_never_show_the_key(llm_server, fault, free_port):
    base_url = llm_server.openai_base_url
    if fault == "hang":
        llm_server.hang_next(times=5)
    elif fault == "drop":
        llm_server.drop_next(times=5)
    elif fault == "malformed":
        llm_server.malformed_next(body=f'{{"key": "{FAKE_API_KEY}", oops'.encode())
    else:
        base_url = f"http://127.0.0.1:{free_port}/v1"
    config = LLMConfig(
        spec="openai:m", base_url=base_url, api_key=FAKE_API_KEY, timeout_s=0.3, max_retries=1,
        retry_max_delay_s=0.01, cache=False,
    )
    with pytest.raises(LLMError) as info:
        create_model(config=config).complete(ASK, P)
    assert_clean(info.value)


def test_cache_files_hold_no_key(llm_server, monkeypatch, tmp_path):
    monkeypatch.setenv("OPENAI_API_KEY", FAKE_API_KEY)
    llm_server.script(["the answer"])
    model = create_model(
        "openai:m",
        config=llm_server.llm_config("openai:m", cache=True, cache_dir=tmp_path / "c"),
    )
    model.complete(ASK, P)
    files = [p for p in Path(tmp_path / "c").rglob("*") if p.is_file()]
    assert files
    for path in files:
        assert "SECRET123" not in path.read_text()


def test_redact(monkeypatch):
    monkeypatch.setenv("OPENAI_API_KEY", "envKeyWithoutPrefix123")
    register_secret("registered-secret-value")
    register_secret("short")  # too short to be treated as a secret
    text = (
        "a sk-proj-AbCdEf123456 b sk-ant-api03-xyzXYZ_0987-abc c envKeyWithoutPrefix123 "
        "d Authorization: Bearer eyJhbGciOi.J9.abc e registered-secret-value f short"
    )
    assert redact(text) == "a *** b *** c *** d Authorization: Bearer *** e *** f short"
    assert redact("nothing secret here: ollama, sk-") == "nothing secret here: ollama, sk-"


@pytest.mark.parametrize("spec", ["openai:m", "anthropic:m"])
def test_a_successful_answer_echoing_the_key_is_stored_without_it(llm_server, monkeypatch,
                                                                 tmp_path, spec):
    env = "ANTHROPIC_API_KEY" if spec.startswith("anthropic") else "OPENAI_API_KEY"
    monkeypatch.setenv(env, FAKE_API_KEY)
    llm_server.script(lambda request: f"your header was Bearer {request.api_key}; key "
                                      f"{request.api_key}; the pose is fine")
    model = create_model(spec, config=llm_server.llm_config(spec, cache=True,
                                                             cache_dir=tmp_path / "c"))
    answer = model.complete(ASK, P)
    assert llm_server.requests[0].api_key == FAKE_API_KEY  # it was sent and echoed ...
    assert FAKE_API_KEY not in answer.text and "SECRET123" not in answer.text  # ... not kept
    assert answer.text.endswith("the pose is fine") and "***" in answer.text
    files = [p for p in (tmp_path / "c").rglob("*") if p.is_file()]
    assert files and all(FAKE_API_KEY not in p.read_text() for p in files)
