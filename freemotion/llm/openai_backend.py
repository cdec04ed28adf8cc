"""OpenAI and OpenAI-compatible chat servers (vLLM, LM Studio, llama.cpp, Ollama, OpenRouter,
Azure v1).

Everything goes through the official ``openai`` SDK. Images travel as base64 PNG data URLs in
``image_url`` content parts, after the message text.
"""

from __future__ import annotations

import base64
import os
import time
from collections.abc import Sequence
from typing import Any
from urllib.parse import urlsplit

import openai

from .base import ChatModel
from .endpoints import check_base_url, host_of
from .errors import LLMConfigError, LLMResponseError
from .retries import describe, translate_sdk_error, with_delay_cap
from .types import Completion, GenerationParams, Message, sdk_completion

__all__ = [
    "OPENAI_DEFAULT_BASE_URL",
    "OLLAMA_DEFAULT_HOST",
    "OpenAIChatModel",
    "resolve_ollama_base_url",
    "to_openai_messages",
]

OPENAI_DEFAULT_BASE_URL = "https://api.openai.com/v1"
OLLAMA_DEFAULT_HOST = "http://localhost:11434"
OLLAMA_API_KEY = "ollama"

# Sent to servers that need no key (local servers); the SDK refuses to start without one.
DUMMY_API_KEY = "no-key-needed"

_OPENAI_KEY_HINT = (
    "the OPENAI_API_KEY environment variable (or api_key in the [openai] table of the FreeMotion "
    "config file)"
)


def is_openai_host(base_url: str) -> bool:
    """Whether *base_url* points to OpenAI's own API (where a real key is required)."""
    return host_of(base_url) == "api.openai.com"


def resolve_ollama_base_url(base_url: str | None = None) -> str:
    """The OpenAI-compatible endpoint of an Ollama server.

    *base_url* wins; else ``$OLLAMA_HOST`` (``host``, ``host:port`` or a URL, as Ollama accepts
    it); else ``http://localhost:11434``. ``/v1`` is appended when missing.
    """
    if base_url:
        url = base_url
    else:
        host = os.environ.get("OLLAMA_HOST", "").strip() or OLLAMA_DEFAULT_HOST
        if "://" not in host:
            host = "http://" + host
        parts = urlsplit(host)
        hostname = parts.hostname or "localhost"
        if hostname == "0.0.0.0":  # a bind-all address: the server is reachable on loopback
            hostname = "127.0.0.1"
        if ":" in hostname:  # IPv6 literal
            hostname = f"[{hostname}]"
        port = parts.port or 11434
        url = f"{parts.scheme}://{hostname}:{port}{parts.path}"
    url = url.rstrip("/")
    return url if url.endswith("/v1") else url + "/v1"


def _data_url(png: bytes) -> str:
    return "data:image/png;base64," + base64.b64encode(png).decode("ascii")


def to_openai_messages(messages: Sequence[Message]) -> list[dict[str, Any]]:
    """Convert our messages to the Chat Completions format.

    Text-only turns use a plain string ``content`` (what every compatible server understands);
    turns with images use a list of content parts: the text, then one ``image_url`` part per image.
    """
    converted: list[dict[str, Any]] = []
    for message in messages:
        if not message.images:
            converted.append({"role": message.role, "content": message.text})
            continue
        parts: list[dict[str, Any]] = []
        if message.text:
            parts.append({"type": "text", "text": message.text})
        parts.extend(
            {"type": "image_url", "image_url": {"url": _data_url(png)}} for png in message.images
        )
        converted.append({"role": message.role, "content": parts})
    return converted


class OpenAIChatModel(ChatModel):
    """A chat model behind the OpenAI Chat Completions API.

    Args:
        model: the model name the server knows (``gpt-4o``, ``llama3.2-vision`` …).
        name: the spec string of this model (defaults to ``openai:<model>``).
        base_url: the API root, e.g. ``http://localhost:8000/v1``. Defaults to
            ``$OPENAI_BASE_URL``, then ``https://api.openai.com/v1``.
        api_key: the key; defaults to ``$OPENAI_API_KEY``. Without one, a dummy key is sent to
            any server that is not OpenAI's (local servers need none); for OpenAI's own API a
            missing key raises :class:`LLMConfigError`.
        timeout_s: seconds one HTTP attempt may take.
        max_retries: retries the SDK makes on 408/409/429/5xx, dropped connections and timeouts.
        retry_max_delay_s: the longest wait between retries (``None``: the SDK's backoff).
        provider: a human name for messages.
        key_hint: what to tell the user to set when the key is missing or rejected.
        base_url_hint: what to tell the user to fix when the base URL is not a URL.
    """

    def __init__(
        self,
        model: str,
        *,
        name: str | None = None,
        base_url: str | None = None,
        api_key: str | None = None,
        timeout_s: float = 120.0,
        max_retries: int = 4,
        retry_max_delay_s: float | None = None,
        provider: str = "OpenAI-compatible",
        key_hint: str = _OPENAI_KEY_HINT,
        base_url_hint: str = "OPENAI_BASE_URL or base_url in the [openai] table of the config file",
    ) -> None:
        if not model:
            raise LLMConfigError("an OpenAI model spec needs a model name, e.g. openai:gpt-4o")
        self.model = model
        self.name = name or f"openai:{model}"
        self.base_url = check_base_url(
            base_url or os.environ.get("OPENAI_BASE_URL") or OPENAI_DEFAULT_BASE_URL,
            base_url_hint,
        )
        self.timeout_s = float(timeout_s)
        self.max_retries = int(max_retries)
        self.provider = provider
        self.key_hint = key_hint
        key = api_key or os.environ.get("OPENAI_API_KEY")
        if not key:
            if is_openai_host(self.base_url):
                raise LLMConfigError(
                    f"no API key for {self.name}: set {key_hint}; or, for a local "
                    "OpenAI-compatible server, set its base URL (OPENAI_BASE_URL or base_url in "
                    "the [openai] table)"
                )
            key = DUMMY_API_KEY
        client_class = with_delay_cap(openai.OpenAI, retry_max_delay_s)
        self._client = client_class(
            api_key=key,
            base_url=self.base_url,
            timeout=self.timeout_s,
            max_retries=self.max_retries,
        )
        # The official API wants max_completion_tokens (max_tokens is deprecated there and
        # refused by reasoning models); compatible servers mostly know only max_tokens.
        self._max_tokens_field = (
            "max_completion_tokens" if is_openai_host(self.base_url) else "max_tokens"
        )

    def complete(self, messages: Sequence[Message], params: GenerationParams) -> Completion:
        request: dict[str, Any] = {
            "model": self.model,
            "messages": to_openai_messages(messages),
            self._max_tokens_field: params.max_tokens,
        }
        if params.temperature is not None:
            request["temperature"] = params.temperature
        if params.seed is not None:
            request["seed"] = params.seed
        started = time.perf_counter()
        try:
            raw = self._client.chat.completions.with_raw_response.create(**request)
            response = raw.parse()
        except openai.OpenAIError as exc:
            raise self._translate(exc) from None
        except ValueError as exc:  # the body is not JSON (json.JSONDecodeError) or not the schema
            raise LLMResponseError(
                f"the {self.provider} server at {self.base_url} sent a body that is not a JSON "
                f"chat completion: {describe(exc)}"
            ) from None
        latency = time.perf_counter() - started
        attempts = int(getattr(raw, "retries_taken", 0) or 0) + 1
        return self._read(response, latency, attempts)

    def close(self) -> None:
        self._client.close()

    def _translate(self, exc: Exception) -> Exception:
        return translate_sdk_error(
            exc,
            openai,
            provider=self.provider,
            model=self.model,
            base_url=self.base_url,
            key_hint=self.key_hint,
            timeout_s=self.timeout_s,
            max_retries=self.max_retries,
        )

    def _read(self, response: Any, latency: float, attempts: int) -> Completion:
        where = f"the {self.provider} server at {self.base_url}"
        try:
            choices = response.choices
            choice = choices[0]
            text = choice.message.content
        except (AttributeError, IndexError, TypeError, KeyError) as exc:
            raise LLMResponseError(
                f"{where} sent something that is not a chat completion ({describe(exc)}); "
                f"it began: {str(response)[:200]!r}"
            ) from None
        stop_reason = getattr(choice, "finish_reason", None)
        if not isinstance(text, str) or not text.strip():
            raise LLMResponseError(
                f"{where} sent an empty answer for model {self.model!r} "
                f"(finish_reason={stop_reason!r})"
            )
        return sdk_completion(text, response, model=self.model,
                              usage_keys=("prompt_tokens", "completion_tokens"), latency_s=latency,
                              attempts=attempts, stop_reason=stop_reason)

