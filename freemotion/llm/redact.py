"""Scrubbing secrets out of text before it reaches an exception, a log or a file.

Every error message built by :mod:`freemotion.llm` goes through :func:`redact`. It removes

* the current values of the API-key environment variables (``OPENAI_API_KEY``,
  ``ANTHROPIC_API_KEY``, ``ANTHROPIC_AUTH_TOKEN``),
* every secret announced with :func:`register_secret` (the config file's ``api_key`` values are
  registered when the file is read), and
* anything shaped like a provider key (``sk-…``, ``sk-ant-…``) or a bearer token.
"""

from __future__ import annotations

import os
import re
import threading

__all__ = ["MASK", "SECRET_ENV_VARS", "redact", "register_secret"]

#: What a secret is replaced with.
MASK = "***"

#: Environment variables whose values are always treated as secrets.
SECRET_ENV_VARS: tuple[str, ...] = ("OPENAI_API_KEY", "ANTHROPIC_API_KEY", "ANTHROPIC_AUTH_TOKEN")

# Values shorter than this are not treated as secrets: dummy keys such as "ollama" would
# otherwise blank out ordinary words in messages.
_MIN_SECRET_LENGTH = 8

_KEY_PATTERN = re.compile(r"sk-[A-Za-z0-9_\-]{6,}")
_BEARER_PATTERN = re.compile(r"(?i)(bearer\s+)[A-Za-z0-9_\-\.=:/+]{8,}")

_registered: set[str] = set()
_lock = threading.Lock()


def register_secret(value: str | None) -> None:
    """Remember *value* as a secret so that :func:`redact` removes it from now on.

    Short values (under 8 characters) and ``None`` are ignored.
    """
    if value and len(value) >= _MIN_SECRET_LENGTH:
        with _lock:
            _registered.add(value)


def _known_secrets() -> list[str]:
    secrets = {os.environ.get(name, "") for name in SECRET_ENV_VARS}
    with _lock:
        secrets |= _registered
    # Longest first, so that a secret containing another one is removed whole.
    return sorted((s for s in secrets if len(s) >= _MIN_SECRET_LENGTH), key=len, reverse=True)


def redact(text: str) -> str:
    """Return *text* with every known or key-shaped secret replaced by ``***``."""
    for secret in _known_secrets():
        text = text.replace(secret, MASK)
    text = _KEY_PATTERN.sub(MASK, text)
    return _BEARER_PATTERN.sub(lambda m: m.group(1) + MASK, text)
