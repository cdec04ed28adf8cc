"""The content-addressed on-disk cache."""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path

import pytest

from freemotion.llm import (
    CachedModel,
    ChatModel,
    Completion,
    GenerationParams,
    LLMResponseError,
    Message,
    create_model,
    default_cache_dir,
    fingerprint,
)

PARAMS = GenerationParams(temperature=0.7, seed=1, max_tokens=64)


class Counting(ChatModel):
    """A tiny model: answers "answer N" and counts calls."""

    def __init__(self) -> None:
        self.name = "count:model"
        self.calls = 0

    def complete(self, messages: Sequence[Message], params: GenerationParams) -> Completion:
        self.calls += 1
        return Completion(f"answer {self.calls}", "counter-1", 5, 2, latency_s=0.5, attempts=1)


def test_hit_makes_no_http_request(llm_server, tmp_path, png):
    config = llm_server.llm_config("openai:m", cache=True, cache_dir=tmp_path / "cache")
    model = create_model("openai:m", config=config)
    assert isinstance(model, CachedModel) and model.name == "openai:m"
    llm_server.script(["fresh", "must not be asked"])
    messages = [Message("user", "describe", images=(png(),))]
    first = model.complete(messages, PARAMS)
    # a new process, same dir
    second = create_model("openai:m", config=config).complete(messages, PARAMS)
    assert len(llm_server.requests) == 1
    assert (first.text, first.cached) == ("fresh", False)
    assert (second.text, second.cached, second.latency_s, second.attempts) == (
        "fresh", True, 0.0, 0)
    assert second.model == first.model and second.output_tokens == first.output_tokens


def test_layout_and_key(tmp_path):
    model = CachedModel(Counting(), tmp_path)
    messages = [Message("system", "s"), Message("user", "u")]
    model.complete(messages, PARAMS)
    key = fingerprint("count:model", messages, PARAMS)
    path = tmp_path / key[:2] / f"{key}.json"
    assert path.is_file()
    entry = json.loads(path.read_text())
    assert (entry["fingerprint"] == key and entry["text"] == "answer 1"
            and entry["model_spec"] == "count:model")
    assert [p.name for p in path.parent.iterdir()] == [path.name]  # no temporary file left behind


def test_params_and_seed_are_part_of_the_key(tmp_path):
    inner = Counting()
    model = CachedModel(inner, tmp_path)
    messages = [Message("user", "u")]
    texts = [
        model.complete(messages, GenerationParams(temperature=0.7, seed=1)).text,
        model.complete(messages, GenerationParams(temperature=0.7, seed=2)).text,
        model.complete(messages, GenerationParams(temperature=0.7, seed=1)).text,
        model.complete(messages, GenerationParams(temperature=0.7, seed=None)).text,
        model.complete(messages, GenerationParams(temperature=None, seed=None)).text,
    ]
    assert texts == ["answer 1", "answer 2", "answer 1", "answer 3", "answer 4"]
    assert inner.calls == 4


def test_unreadable_entry_is_a_miss_and_is_rewritten(tmp_path):
    inner = Counting()
    model = CachedModel(inner, tmp_path)
    messages = [Message("user", "u")]
    model.complete(messages, PARAMS)
    path = model.path_for(fingerprint(model.name, messages, PARAMS))
    path.write_text("{ truncated")
    again = model.complete(messages, PARAMS)
    assert (again.text, again.cached, inner.calls) == ("answer 2", False, 2)
    assert json.loads(path.read_text())["text"] == "answer 2"


def test_no_cache_means_every_request_goes_out(llm_server, tmp_path):
    config = llm_server.llm_config("openai:m", cache=False, cache_dir=tmp_path / "cache")
    model = create_model("openai:m", config=config)
    assert not isinstance(model, CachedModel)
    model.complete([Message("user", "u")], PARAMS)
    model.complete([Message("user", "u")], PARAMS)
    assert len(llm_server.requests) == 2
    assert not (tmp_path / "cache").exists()


def test_errors_are_not_cached(llm_server, tmp_path):
    config = llm_server.llm_config("openai:m", cache=True, cache_dir=tmp_path / "c", max_retries=0)
    model = create_model("openai:m", config=config)
    llm_server.fail_next(status=400)
    with pytest.raises(LLMResponseError):
        model.complete([Message("user", "u")], PARAMS)
    assert model.complete([Message("user", "u")], PARAMS).text == "ok"
    assert len(llm_server.requests) == 2


def test_default_directory(monkeypatch, tmp_path, clean_env: Path):
    assert default_cache_dir() == clean_env / ".cache" / "freemotion" / "llm"
    monkeypatch.delenv("XDG_CACHE_HOME")
    assert default_cache_dir() == clean_env / ".cache" / "freemotion" / "llm"  # ~/.cache
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert default_cache_dir() == tmp_path / "xdg" / "freemotion" / "llm"
    monkeypatch.setenv("FREEMOTION_CACHE_DIR", str(tmp_path / "mine"))
    assert default_cache_dir() == tmp_path / "mine"
    assert CachedModel(Counting()).directory == tmp_path / "mine"
