"""The exceptions of :mod:`freemotion.llm`.

Every message passes through :func:`~freemotion.llm.redact.redact`, so an API key never appears
in one. The SDK exception that caused ours is deliberately *not* chained (``raise … from None``):
SDK exceptions carry the request, headers included, and their text can echo a key. A redacted
summary of the cause is part of our message instead.
"""

from __future__ import annotations

from freemotion.errors import FreeMotionError

from .redact import redact

__all__ = [
    "LLMError",
    "LLMConfigError",
    "LLMUnreachable",
    "LLMRateLimited",
    "LLMResponseError",
    "LLMAuthenticationError",
]


class LLMError(FreeMotionError):
    """Base class of every error raised by :mod:`freemotion.llm`; a model that failed (exit 1)."""

    def __init__(self, message: str) -> None:
        super().__init__(redact(message))

    @property
    def message(self) -> str:
        """The (redacted) message."""
        return str(self.args[0]) if self.args else ""


class LLMConfigError(LLMError):
    """The backend cannot be built: a bad spec, a missing API key, a bad config file.

    The message names the environment variable or config key to set.
    """

    exit_code = 2


class LLMUnreachable(LLMError):
    """The model server could not be reached (refused, dropped, timed out, 5xx) after retries."""

    def __init__(self, message: str, *, base_url: str | None = None) -> None:
        super().__init__(message)
        self.base_url = base_url


class LLMRateLimited(LLMUnreachable):
    """The server kept answering HTTP 429 (rate limit / quota) after every retry."""


class LLMResponseError(LLMError):
    """The server answered, but not usefully: malformed or empty answer, or HTTP 4xx (not 429)."""

    def __init__(self, message: str, *, status: int | None = None) -> None:
        super().__init__(message)
        self.status = status


class LLMAuthenticationError(LLMResponseError, LLMConfigError):
    """The server rejected the credentials (HTTP 401/403): both a response and a config problem."""

    #: The user fixes it by setting a key, so it counts as configuration (as LLMConfigError).
    exit_code = 2
