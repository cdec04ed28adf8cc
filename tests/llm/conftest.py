"""Shared fixtures of the llm tests: the fake server, a clean environment, PNG images."""

from __future__ import annotations

import io
import socket
from collections.abc import Callable
from pathlib import Path

import pytest
from PIL import Image

from tests.support.llm_server import llm_server  # noqa: F401  (the fixture)

_ENV_TO_CLEAR = (
    "OPENAI_API_KEY", "OPENAI_BASE_URL", "OPENAI_ORG_ID", "OPENAI_PROJECT_ID",
    "ANTHROPIC_API_KEY", "ANTHROPIC_AUTH_TOKEN", "ANTHROPIC_BASE_URL", "ANTHROPIC_PROFILE",
    "ANTHROPIC_CONFIG_DIR", "OLLAMA_HOST",
    "FREEMOTION_LLM", "FREEMOTION_CONFIG", "FREEMOTION_CACHE_DIR", "FREEMOTION_NO_CACHE",
    "FREEMOTION_HUMAN_REPLY",
    "HTTP_PROXY", "HTTPS_PROXY", "ALL_PROXY", "http_proxy", "https_proxy", "all_proxy",
)


@pytest.fixture(autouse=True)
def clean_env(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> Path:
    """No real keys, proxies or config files; config and cache homes inside the test's tmp dir."""
    for name in _ENV_TO_CLEAR:
        monkeypatch.delenv(name, raising=False)
    home = tmp_path / "home"
    home.mkdir()
    monkeypatch.setenv("HOME", str(home))
    monkeypatch.setenv("XDG_CONFIG_HOME", str(home / ".config"))
    monkeypatch.setenv("XDG_CACHE_HOME", str(home / ".cache"))
    monkeypatch.setenv("ANTHROPIC_CONFIG_DIR", str(home / ".anthropic"))
    monkeypatch.setenv("NO_PROXY", "127.0.0.1,localhost")
    return home


def make_png(
    color: tuple[int, int, int] = (200, 30, 30), size: tuple[int, int] = (16, 12)
) -> bytes:
    buffer = io.BytesIO()
    Image.new("RGB", size, color).save(buffer, format="PNG")
    return buffer.getvalue()


@pytest.fixture
def png() -> Callable[..., bytes]:
    """``png(color=(r, g, b), size=(w, h))`` -> PNG bytes."""
    return make_png


def assert_png(data: bytes, size: tuple[int, int] | None = None) -> None:
    """The bytes decode as a PNG (of *size*, if given)."""
    with Image.open(io.BytesIO(data)) as image:
        assert image.format == "PNG"
        image.load()
        if size is not None:
            assert image.size == size


@pytest.fixture
def free_port() -> int:
    """A TCP port on 127.0.0.1 that nothing listens on (bound, then released)."""
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])
