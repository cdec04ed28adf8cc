"""Base URLs: checking them, and telling a provider's own API from other servers."""

from __future__ import annotations

from urllib.parse import urlsplit

from .errors import LLMConfigError

__all__ = ["check_base_url", "host_of"]


def host_of(base_url: str) -> str:
    """The lower-cased host name of *base_url* (``""`` if it has none)."""
    return (urlsplit(base_url).hostname or "").lower()


def check_base_url(base_url: str, where: str) -> str:
    """Return *base_url* without a trailing slash, or raise :class:`LLMConfigError`.

    Args:
        base_url: the URL to check; it must be ``http://`` or ``https://`` with a host.
        where: how the user sets it, for the message (e.g. "OPENAI_BASE_URL or [openai] base_url").
    """
    parts = urlsplit(base_url.strip())
    if parts.scheme not in ("http", "https") or not parts.hostname:
        raise LLMConfigError(
            f"the base URL {base_url!r} is not an http:// or https:// URL with a host; fix {where} "
            "(e.g. http://localhost:8000/v1)"
        )
    try:
        parts.port  # noqa: B018 - raises on a bad port
    except ValueError:
        raise LLMConfigError(
            f"the base URL {base_url!r} has an invalid port; fix {where}"
        ) from None
    return base_url.strip().rstrip("/")
