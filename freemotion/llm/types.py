"""The values that cross the chat-model interface: messages in, a completion out."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal, get_args

__all__ = ["Role", "ROLES", "PNG_SIGNATURE", "Message", "GenerationParams", "Completion"]

Role = Literal["system", "user", "assistant"]

#: The allowed message roles.
ROLES: tuple[str, ...] = get_args(Role)

#: The first eight bytes of every PNG file.
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


@dataclass(frozen=True)
class Message:
    """One turn of a conversation.

    Attributes:
        role: ``"system"``, ``"user"`` or ``"assistant"``.
        text: the text of the turn.
        images: PNG-encoded images attached to the turn. Only user turns may carry images (the
            providers accept images from the user only).
    """

    role: Role
    text: str
    images: tuple[bytes, ...] = ()

    def __post_init__(self) -> None:
        if self.role not in ROLES:
            raise ValueError(f"message role must be one of {', '.join(ROLES)}; got {self.role!r}")
        if not isinstance(self.text, str):
            raise TypeError(f"message text must be a str; got {type(self.text).__name__}")
        images = tuple(self.images)
        object.__setattr__(self, "images", images)
        for index, image in enumerate(images, start=1):
            if not isinstance(image, (bytes, bytearray, memoryview)):
                raise TypeError(f"image {index} must be PNG bytes; got {type(image).__name__}")
            if not bytes(image[:8]) == PNG_SIGNATURE:
                raise ValueError(
                    f"image {index} is not a PNG (its first bytes are not the PNG signature)"
                )
        if images and self.role != "user":
            raise ValueError(
                f"only user messages may carry images; this {self.role} message has {len(images)}"
            )
        if any(not isinstance(image, bytes) for image in images):
            object.__setattr__(self, "images", tuple(bytes(image) for image in images))

    def __repr__(self) -> str:  # keep reprs short: images can be megabytes
        text = self.text if len(self.text) <= 60 else self.text[:57] + "..."
        return f"Message(role={self.role!r}, text={text!r}, images=<{len(self.images)} PNG>)"


@dataclass(frozen=True)
class GenerationParams:
    """How to sample an answer.

    Attributes:
        temperature: sampling temperature; ``None`` leaves the provider's default.
        seed: sampling seed, where the provider supports one (OpenAI-compatible servers do,
            Anthropic ignores it). It is always part of the cache key, so distinct seeds give
            distinct cached samples.
        max_tokens: the most tokens the answer may have.
    """

    temperature: float | None = None
    seed: int | None = None
    max_tokens: int = 4096

    def __post_init__(self) -> None:
        if self.temperature is not None:
            if self.temperature < 0:
                raise ValueError(f"temperature must be >= 0; got {self.temperature}")
            object.__setattr__(self, "temperature", float(self.temperature))
        if self.seed is not None and not isinstance(self.seed, int):
            raise TypeError(f"seed must be an int or None; got {type(self.seed).__name__}")
        if not isinstance(self.max_tokens, int) or self.max_tokens < 1:
            raise ValueError(f"max_tokens must be a positive int; got {self.max_tokens!r}")


@dataclass(frozen=True)
class Completion:
    """A model's answer.

    Attributes:
        text: the answer text.
        model: the model that answered, as the server names it (else the requested model).
        input_tokens: prompt tokens the server counted, if it said.
        output_tokens: answer tokens the server counted, if it said.
        latency_s: seconds the request took, retries included (0 for cache hits).
        cached: whether the answer came from a store (cache, replay) rather than a model.
        attempts: HTTP attempts made (1 without retries; 0 when nothing was sent).
        stop_reason: why generation stopped, as the provider says (``"stop"``, ``"length"``,
            ``"end_turn"``, ``"max_tokens"`` …), if known.
    """

    text: str
    model: str
    input_tokens: int | None = None
    output_tokens: int | None = None
    latency_s: float = 0.0
    cached: bool = False
    attempts: int = 1
    stop_reason: str | None = field(default=None)


def sdk_completion(text: str, response: object, *, model: str, usage_keys: tuple[str, str],
                   latency_s: float, attempts: int, stop_reason: object) -> Completion:
    """The :class:`Completion` of an SDK ``response`` object: the model it names (else
    ``model``) and the token counts under its ``usage`` (``usage_keys``: the provider's names
    for the input and output counts). The text is :func:`~freemotion.llm.redact.redact`-ed:
    an answer that echoes a key (a proxy that puts the request's Authorization header into its
    text) must not carry it into transcripts, caches and reports."""
    from .redact import redact

    usage = getattr(response, "usage", None)
    return Completion(
        text=redact(text),
        model=str(getattr(response, "model", None) or model),
        input_tokens=int_or_none(getattr(usage, usage_keys[0], None)),
        output_tokens=int_or_none(getattr(usage, usage_keys[1], None)),
        latency_s=latency_s,
        cached=False,
        attempts=attempts,
        stop_reason=str(stop_reason) if stop_reason is not None else None,
    )


def int_or_none(value: object) -> int | None:
    """A token count from a provider's usage object: an int, or None when absent or odd."""
    return value if isinstance(value, int) and not isinstance(value, bool) else None
