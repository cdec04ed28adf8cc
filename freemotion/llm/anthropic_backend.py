"""Anthropic's Messages API through the official ``anthropic`` SDK.

System messages go to the ``system`` parameter; images travel as base64 ``image`` blocks
(``media_type`` ``image/png``) placed before the text of their turn, as Anthropic recommends.
Anthropic has no sampling seed: ``GenerationParams.seed`` is not sent (it still keys the cache).
``temperature`` is sent only when the installed SDK's ``messages.create`` still takes it (recent
SDKs dropped sampling parameters; the model's default sampling then applies).
"""

from __future__ import annotations

import base64
import inspect
import os
import time
from collections.abc import Sequence
from typing import Any

import anthropic

from .base import ChatModel
from .endpoints import check_base_url, host_of
from .errors import LLMConfigError, LLMResponseError
from .retries import describe, translate_sdk_error, with_delay_cap
from .types import Completion, GenerationParams, Message, sdk_completion

__all__ = ["ANTHROPIC_DEFAULT_BASE_URL", "AnthropicChatModel", "to_anthropic_request"]

ANTHROPIC_DEFAULT_BASE_URL = "https://api.anthropic.com"
DUMMY_API_KEY = "no-key-needed"


def _create_accepts(parameter: str) -> bool:
    try:
        from anthropic.resources.messages import Messages

        return parameter in inspect.signature(Messages.create).parameters
    except (ImportError, AttributeError, TypeError, ValueError):
        return True


#: Whether this SDK version still sends a sampling temperature.
SDK_TAKES_TEMPERATURE = _create_accepts("temperature")

_KEY_HINT = (
    "the ANTHROPIC_API_KEY environment variable (or api_key in the [anthropic] table of the "
    "FreeMotion config file)"
)


def _is_anthropic_host(base_url: str) -> bool:
    return host_of(base_url) == "api.anthropic.com"


def _blocks(message: Message) -> list[dict[str, Any]]:
    blocks: list[dict[str, Any]] = [
        {
            "type": "image",
            "source": {
                "type": "base64",
                "media_type": "image/png",
                "data": base64.b64encode(png).decode("ascii"),
            },
        }
        for png in message.images
    ]
    if message.text:  # the API refuses empty text blocks
        blocks.append({"type": "text", "text": message.text})
    return blocks


def to_anthropic_request(messages: Sequence[Message]) -> tuple[str | None, list[dict[str, Any]]]:
    """Split our messages into Anthropic's ``system`` text and ``messages`` list.

    System turns are joined (blank line between them) into the ``system`` parameter wherever they
    appear; consecutive turns of the same role are merged into one turn, as the API expects
    alternating roles.
    """
    system_parts = [m.text for m in messages if m.role == "system" and m.text]
    turns: list[dict[str, Any]] = []
    for message in messages:
        if message.role == "system":
            continue
        blocks = _blocks(message)
        if not blocks:
            continue
        if turns and turns[-1]["role"] == message.role:
            turns[-1]["content"].extend(blocks)
        else:
            turns.append({"role": message.role, "content": blocks})
    return ("\n\n".join(system_parts) or None), turns


class AnthropicChatModel(ChatModel):
    """A Claude model behind Anthropic's Messages API.

    Args:
        model: the model name (``claude-sonnet-4-5`` …).
        name: the spec string (defaults to ``anthropic:<model>``).
        base_url: the API root without ``/v1``; defaults to ``$ANTHROPIC_BASE_URL``, then
            ``https://api.anthropic.com``.
        api_key: the key; defaults to ``$ANTHROPIC_API_KEY``. Missing for Anthropic's own API:
            :class:`LLMConfigError`; missing for another host (a proxy, a test server): a dummy.
        timeout_s, max_retries, retry_max_delay_s: as for
            :class:`~freemotion.llm.openai_backend.OpenAIChatModel`.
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
    ) -> None:
        if not model:
            raise LLMConfigError(
                "an Anthropic model spec needs a model name, e.g. anthropic:claude-sonnet-4-5"
            )
        self.model = model
        self.name = name or f"anthropic:{model}"
        self.base_url = check_base_url(
            base_url or os.environ.get("ANTHROPIC_BASE_URL") or ANTHROPIC_DEFAULT_BASE_URL,
            "ANTHROPIC_BASE_URL or base_url in the [anthropic] table of the config file",
        )
        self.timeout_s = float(timeout_s)
        self.max_retries = int(max_retries)
        key = api_key or os.environ.get("ANTHROPIC_API_KEY")
        if not key:
            if _is_anthropic_host(self.base_url):
                raise LLMConfigError(f"no API key for {self.name}: set {_KEY_HINT}")
            key = DUMMY_API_KEY
        client_class = with_delay_cap(anthropic.Anthropic, retry_max_delay_s)
        # An explicit api_key also stops the SDK from looking for other credentials (profiles,
        # workload identity), so what is used is exactly what FreeMotion was configured with.
        self._client = client_class(
            api_key=key,
            base_url=self.base_url,
            timeout=self.timeout_s,
            max_retries=self.max_retries,
        )

    def complete(self, messages: Sequence[Message], params: GenerationParams) -> Completion:
        system, turns = to_anthropic_request(messages)
        if not turns:
            raise LLMResponseError(
                "nothing to send to Anthropic: the conversation has no user or assistant text"
            )
        request: dict[str, Any] = {
            "model": self.model,
            "messages": turns,
            "max_tokens": params.max_tokens,
        }
        if system:
            request["system"] = system
        if params.temperature is not None and SDK_TAKES_TEMPERATURE:
            request["temperature"] = params.temperature
        started = time.perf_counter()
        try:
            raw = self._client.messages.with_raw_response.create(**request)
            response = raw.parse()
        except anthropic.AnthropicError as exc:
            raise translate_sdk_error(
                exc,
                anthropic,
                provider="Anthropic",
                model=self.model,
                base_url=self.base_url,
                key_hint=_KEY_HINT,
                timeout_s=self.timeout_s,
                max_retries=self.max_retries,
            ) from None
        except ValueError as exc:  # the body is not JSON (json.JSONDecodeError) or not the schema
            raise LLMResponseError(
                f"the Anthropic server at {self.base_url} sent a body that is not a JSON message: "
                f"{describe(exc)}"
            ) from None
        latency = time.perf_counter() - started
        attempts = int(getattr(raw, "retries_taken", 0) or 0) + 1
        return self._read(response, latency, attempts)

    def close(self) -> None:
        self._client.close()

    def _read(self, response: Any, latency: float, attempts: int) -> Completion:
        where = f"the Anthropic server at {self.base_url}"
        try:
            blocks = list(response.content)
            texts = [block.text for block in blocks if getattr(block, "type", None) == "text"]
        except (AttributeError, TypeError) as exc:
            raise LLMResponseError(
                f"{where} sent something that is not a message ({describe(exc)}); it began: "
                f"{str(response)[:200]!r}"
            ) from None
        text = "".join(t for t in texts if isinstance(t, str))
        stop_reason = getattr(response, "stop_reason", None)
        if not text.strip():
            raise LLMResponseError(
                f"{where} sent an empty answer for model {self.model!r} "
                f"(stop_reason={stop_reason!r})"
            )
        return sdk_completion(text, response, model=self.model,
                              usage_keys=("input_tokens", "output_tokens"), latency_s=latency,
                              attempts=attempts, stop_reason=stop_reason)

