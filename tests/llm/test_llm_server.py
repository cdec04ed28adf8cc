"""The test server's own contract, which other teams' tests rely on."""

from __future__ import annotations

import pytest

from freemotion.llm import GenerationParams, LLMResponseError, Message, create_model
from tests.support.llm_server import LLMServer, Reply

P = GenerationParams()


def test_script_list_runs_out_loudly(llm_server):
    llm_server.script(["only one"])
    model = create_model("openai:m", config=llm_server.llm_config())
    assert model.complete([Message("user", "a")], P).text == "only one"
    with pytest.raises(LLMResponseError, match="script is exhausted"):
        model.complete([Message("user", "b")], P)


def test_callable_script_sees_the_request(llm_server):
    llm_server.script(lambda request: Reply(f"{request.protocol}:{request.texts[-1]}"))
    for spec in ("openai:m", "anthropic:m"):
        model = create_model(spec, config=llm_server.llm_config(spec))
        assert model.complete([Message("user", "ping")], P).text == f"{spec.split(':')[0]}:ping"


def test_faults_are_recorded_and_do_not_consume_replies(llm_server):
    llm_server.script(["A", "B"])
    llm_server.fail_next(status=500).drop_next()
    model = create_model("openai:m", config=llm_server.llm_config())
    assert model.complete([Message("user", "x")], P).text == "A"
    assert model.complete([Message("user", "y")], P).text == "B"
    kinds = [r.fault.kind if r.fault else None for r in llm_server.requests]
    assert kinds == ["status", "drop", None, None]
    llm_server.reset()
    assert llm_server.requests == []
    assert model.complete([Message("user", "z")], P).text == "ok"


def test_context_manager_and_addresses():
    with LLMServer(["hello"]) as server:
        assert server.openai_base_url == f"http://127.0.0.1:{server.port}/v1"
        assert server.anthropic_base_url == f"http://127.0.0.1:{server.port}"
        assert server.base_url_for("anthropic:x") == server.anthropic_base_url
        assert server.base_url_for("ollama:x") == server.openai_base_url
    with pytest.raises(RuntimeError):
        _ = server.port
