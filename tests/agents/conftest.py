"""Fixtures of the agents tests: a clean environment, the LLM test server, a planner-backed
responder for it."""

from __future__ import annotations

from pathlib import Path

import pytest

from freemotion.agents.builtin import BuiltinPlanner
from freemotion.llm import GenerationParams, Message
from tests.llm.conftest import clean_env  # noqa: F401  (autouse fixture)
from tests.support.llm_server import RecordedRequest, llm_server  # noqa: F401  (fixture)

#: Small pictures keep the sessions fast; the pipeline is the same at any size.
SIZE = 96


def request_messages(request: RecordedRequest) -> list[Message]:
    """The conversation of a recorded request, as text-only messages."""
    out = []
    if request.system:
        out.append(Message("system", request.system))
    for m in request.messages:
        content = m.get("content")
        text = content if isinstance(content, str) else "".join(
            p.get("text", "") for p in content if isinstance(p, dict) and p.get("type") == "text")
        out.append(Message(m["role"], text))
    return out


class PlannerResponder:
    """Answers the test server's requests with the builtin planner (so real SDK round trips
    carry a whole session)."""

    def __init__(self) -> None:
        self.planner = BuiltinPlanner()

    def __call__(self, request: RecordedRequest) -> str:
        params = GenerationParams(temperature=request.json.get("temperature"),
                                  seed=request.json.get("seed"))
        return self.planner.complete(request_messages(request), params).text


@pytest.fixture
def planner_responder() -> PlannerResponder:
    return PlannerResponder()


def all_text(directory: Path) -> str:
    """Every file under ``directory`` decoded as text (binary files latin-1)."""
    return "\n".join(p.read_bytes().decode("latin-1") for p in directory.rglob("*") if p.is_file())
