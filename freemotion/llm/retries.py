"""Retries through the SDKs, and the translation of SDK failures into our exceptions.

Both official SDKs (``openai`` and ``anthropic``) already retry HTTP 408/409/429/5xx, dropped
connections and timeouts ``max_retries`` times with exponential backoff (0.5 s doubling up to
8 s, minus up to 25 % jitter) and honour a server's ``Retry-After``. We use that machinery as it is
and add one knob, :func:`with_delay_cap`, which bounds each wait; tests set it to a few
milliseconds. The two SDKs are generated from one template and share exception names, so one
translator serves both.
"""

from __future__ import annotations

import functools
from types import ModuleType
from typing import Any, TypeVar

from .errors import (
    LLMAuthenticationError,
    LLMError,
    LLMRateLimited,
    LLMResponseError,
    LLMUnreachable,
)
from .redact import redact

__all__ = ["with_delay_cap", "translate_sdk_error", "describe"]

C = TypeVar("C", bound=type)

_DETAIL_LIMIT = 400


@functools.cache
def with_delay_cap(client_class: C, max_delay_s: float | None) -> C:
    """Return *client_class*, or a subclass whose every retry wait is at most *max_delay_s*.

    The SDK computes each wait in ``_calculate_retry_timeout``; the subclass takes the minimum of
    that and the cap. Should a future SDK rename the method, the override is simply never called
    and the SDK's own backoff applies: retries keep working, only slower.
    """
    if max_delay_s is None:
        return client_class
    cap = max(0.0, float(max_delay_s))

    class Capped(client_class):  # type: ignore[valid-type,misc]
        def _calculate_retry_timeout(self, *args: Any, **kwargs: Any) -> float:
            return min(float(super()._calculate_retry_timeout(*args, **kwargs)), cap)

    Capped.__name__ = Capped.__qualname__ = f"{client_class.__name__}WithDelayCap"
    return Capped  # type: ignore[return-value]


def describe(exc: BaseException, *, with_cause: bool = True) -> str:
    """A one-line, redacted, bounded description of *exc* (and of its direct cause)."""
    text = f"{type(exc).__name__}: {exc}"
    cause = exc.__cause__ or exc.__context__
    if with_cause and cause is not None and str(cause) and str(cause) not in text:
        text += f" ({type(cause).__name__}: {cause})"
    text = redact(" ".join(text.split()))
    return text if len(text) <= _DETAIL_LIMIT else text[: _DETAIL_LIMIT - 3] + "..."


def translate_sdk_error(
    exc: Exception,
    sdk: ModuleType,
    *,
    provider: str,
    model: str,
    base_url: str,
    key_hint: str,
    timeout_s: float,
    max_retries: int,
) -> LLMError:
    """Map an exception raised by an SDK call to the matching :class:`LLMError`.

    Args:
        exc: what the SDK raised (after its own retries).
        sdk: the SDK module (``openai`` or ``anthropic``), whose exception classes are used.
        provider: a human name for messages ("OpenAI-compatible", "Anthropic").
        model: the model asked for.
        base_url: the server's base URL (shown in unreachable/timeout messages).
        key_hint: what to set when credentials are rejected.
        timeout_s: the per-attempt timeout.
        max_retries: the retries the SDK was allowed.
    """
    attempts = max_retries + 1
    tried = f"{attempts} attempt{'s' if attempts != 1 else ''}"
    if isinstance(exc, sdk.APITimeoutError):
        return LLMUnreachable(
            f"the {provider} server at {base_url} did not answer within {timeout_s:g} s "
            f"({tried}); raise the timeout or check the server",
            base_url=base_url,
        )
    if isinstance(exc, sdk.APIConnectionError):
        return LLMUnreachable(
            f"cannot reach the {provider} server at {base_url} ({tried}): {describe(exc)}; "
            "is it running, and is the base URL right?",
            base_url=base_url,
        )
    if isinstance(exc, sdk.APIStatusError):
        status = int(getattr(exc, "status_code", 0) or 0)
        detail = describe(exc, with_cause=False)
        if status == 429:
            return LLMRateLimited(
                f"the {provider} server at {base_url} kept refusing with HTTP 429 (rate limit or "
                f"quota) after {tried}: {detail}",
                base_url=base_url,
            )
        if status >= 500 or status in (408, 409):
            return LLMUnreachable(
                f"the {provider} server at {base_url} kept failing with HTTP {status} after "
                f"{tried}: {detail}",
                base_url=base_url,
            )
        if status in (401, 403):
            return LLMAuthenticationError(
                f"the {provider} server at {base_url} rejected the credentials (HTTP {status}); "
                f"set {key_hint}: {detail}",
                status=status,
            )
        if status == 404:
            return LLMResponseError(
                f"the {provider} server at {base_url} answered HTTP 404 for model {model!r}: is "
                "the model name right, and does the base URL end where the API starts (e.g. /v1)? "
                f"{detail}",
                status=status,
            )
        return LLMResponseError(
            f"the {provider} server at {base_url} refused the request for model {model!r} "
            f"with HTTP {status}: {detail}",
            status=status,
        )
    return LLMResponseError(
        f"the {provider} server at {base_url} sent an answer that could not be read: "
        f"{describe(exc)}"
    )
