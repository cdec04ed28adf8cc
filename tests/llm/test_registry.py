"""Specs, the backend table, and building models."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from collections.abc import Sequence
from pathlib import Path

import pytest

from freemotion.llm import (
    CachedModel,
    ChatModel,
    Completion,
    GenerationParams,
    LLMConfig,
    LLMConfigError,
    Message,
    backends,
    create_model,
    parse_spec,
    register_backend,
    unregister_backend,
)

REPO = Path(__file__).resolve().parents[2]


class Echo(ChatModel):
    def __init__(self, name: str) -> None:
        self.name = name

    def complete(self, messages: Sequence[Message], params: GenerationParams) -> Completion:
        return Completion(messages[-1].text[::-1], "echo")


@pytest.mark.parametrize(
    ("spec", "expected"),
    [
        ("openai:gpt-4o", ("openai", "gpt-4o")),
        (" OpenAI:gpt-4o ", ("openai", "gpt-4o")),
        ("human", ("human", None)),
        ("human:", ("human", None)),
        ("replay:C:/runs/a", ("replay", "C:/runs/a")),
        ("ollama:llama3.2-vision:11b", ("ollama", "llama3.2-vision:11b")),
    ],
)
def test_parse_spec(spec, expected):
    assert parse_spec(spec) == expected


def test_unknown_prefix_lists_allowed():
    with pytest.raises(LLMConfigError) as info:
        create_model("gemini:pro")
    message = str(info.value)
    for usage in ("openai:MODEL", "anthropic:MODEL", "ollama:MODEL", "replay:DIR", "human[:DIR]"):
        assert usage in message


def test_builtin_hint_when_agents_not_imported():
    # In this process the agents tests may have registered builtin already: ask a fresh
    # interpreter that imports the llm package alone.
    code = textwrap.dedent("""
        import sys
        from freemotion.llm import LLMConfigError, create_model
        assert "freemotion.agents" not in sys.modules
        try:
            create_model("builtin")
        except LLMConfigError as e:
            print(e)
        else:
            print("no error")
    """)
    env = {**os.environ,
           "PYTHONPATH": os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")])}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                         cwd=REPO, timeout=120)
    assert out.returncode == 0, out.stderr
    assert "unknown LLM backend 'builtin'" in out.stdout
    assert "registered by freemotion.agents: import it first" in out.stdout


def test_empty_spec_and_missing_model():
    with pytest.raises(LLMConfigError):
        create_model("  ")
    with pytest.raises(LLMConfigError, match="openai:MODEL"):
        create_model("openai")


def test_register_backend(tmp_path):
    seen = {}

    def factory(argument, config):
        seen["argument"], seen["config"] = argument, config
        return Echo("ignored")

    register_backend("echo-test", factory, usage="echo-test[:ARG]")
    try:
        config = LLMConfig(spec="echo-test:xyz", timeout_s=3)
        model = create_model(config=config)
        assert model.name == "echo-test:xyz"  # normalised to the spec
        assert model.complete([Message("user", "abc")], GenerationParams()).text == "cba"
        assert seen == {"argument": "xyz", "config": config}
        assert "echo-test[:ARG]" in backends()["echo-test"].usage

        register_backend("echo-test", lambda a, c: Echo("x"), cacheable=True)
        cached = create_model("echo-test", config=LLMConfig(cache=True, cache_dir=tmp_path))
        assert isinstance(cached, CachedModel) and cached.name == "echo-test"
        assert not isinstance(create_model("echo-test", config=LLMConfig(cache=False)), CachedModel)
    finally:
        unregister_backend("echo-test")
    assert "echo-test" not in backends()


def test_bad_prefix_is_refused():
    with pytest.raises(LLMConfigError):
        register_backend("Bad Prefix", lambda a, c: Echo("x"))
