"""A content-addressed on-disk cache in front of any chat model."""

from __future__ import annotations

import json
import logging
import os
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

from .base import ChatModel
from .fingerprint import fingerprint
from .types import Completion, GenerationParams, Message

__all__ = ["CachedModel", "default_cache_dir", "fingerprint"]

log = logging.getLogger(__name__)

_ENTRY_VERSION = 1


def default_cache_dir() -> Path:
    """``$FREEMOTION_CACHE_DIR``, else ``$XDG_CACHE_HOME/freemotion/llm``, else
    ``~/.cache/freemotion/llm``."""
    explicit = os.environ.get("FREEMOTION_CACHE_DIR")
    if explicit:
        return Path(explicit).expanduser()
    xdg = os.environ.get("XDG_CACHE_HOME")
    base = Path(xdg).expanduser() if xdg else Path.home() / ".cache"
    return base / "freemotion" / "llm"


class CachedModel(ChatModel):
    """Answers repeated requests from disk instead of asking *inner* again.

    The key is :func:`~freemotion.llm.fingerprint.fingerprint` of (``inner.name``, messages,
    params): every request is cached, whatever its temperature, and a different seed is a
    different entry (agents pass distinct seeds for distinct samples). Entries are JSON files
    ``<directory>/<key[:2]>/<key>.json`` holding the answer and its metadata, never the request
    nor any credential; they are written atomically (temporary file + rename), so concurrent
    runs sharing a directory never read half an entry. An unreadable entry counts as a miss and
    is overwritten.

    A hit returns ``cached=True``, ``latency_s=0`` and ``attempts=0``.
    """

    def __init__(self, inner: ChatModel, directory: Path | str | None = None) -> None:
        self.inner = inner
        self.name = inner.name
        self.directory = (Path(directory).expanduser() if directory is not None
                          else default_cache_dir())

    def path_for(self, key: str) -> Path:
        """Where the entry for fingerprint *key* lives."""
        return self.directory / key[:2] / f"{key}.json"

    def complete(self, messages: Sequence[Message], params: GenerationParams) -> Completion:
        key = fingerprint(self.name, messages, params)
        hit = self._load(key)
        if hit is not None:
            return hit
        completion = self.inner.complete(messages, params)
        self._store(key, completion)
        return completion

    def close(self) -> None:
        self.inner.close()

    def _load(self, key: str) -> Completion | None:
        path = self.path_for(key)
        try:
            entry = json.loads(path.read_text(encoding="utf-8"))
            if entry.get("fingerprint") != key or not isinstance(entry.get("text"), str):
                raise ValueError("not a cache entry for this key")
            return Completion(
                text=entry["text"],
                model=str(entry.get("model") or self.name),
                input_tokens=entry.get("input_tokens"),
                output_tokens=entry.get("output_tokens"),
                latency_s=0.0,
                cached=True,
                attempts=0,
                stop_reason=entry.get("stop_reason"),
            )
        except FileNotFoundError:
            return None
        except (OSError, ValueError, TypeError, AttributeError) as exc:
            log.warning("ignoring unreadable LLM cache entry %s (%s)", path, exc)
            return None

    def _store(self, key: str, completion: Completion) -> None:
        entry = {
            "version": _ENTRY_VERSION,
            "fingerprint": key,
            "model_spec": self.name,
            "model": completion.model,
            "text": completion.text,
            "input_tokens": completion.input_tokens,
            "output_tokens": completion.output_tokens,
            "stop_reason": completion.stop_reason,
            "latency_s": completion.latency_s,
            "created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        }
        path = self.path_for(key)
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{key[:8]}.", suffix=".tmp")
            try:
                with os.fdopen(fd, "w", encoding="utf-8") as handle:
                    json.dump(entry, handle, ensure_ascii=False, indent=1)
                os.replace(tmp, path)
            except BaseException:
                Path(tmp).unlink(missing_ok=True)
                raise
        except OSError as exc:  # a full or read-only disk must not lose the answer
            log.warning("could not write LLM cache entry %s (%s)", path, exc)
