"""The content address of a request: which model, which conversation, which sampling."""

from __future__ import annotations

import hashlib
import json
from collections.abc import Sequence

from .types import GenerationParams, Message

__all__ = ["FINGERPRINT_VERSION", "fingerprint"]

#: Bumped whenever the hashed layout changes, so old cache entries are simply not found.
FINGERPRINT_VERSION = 1


def fingerprint(spec: str, messages: Sequence[Message], params: GenerationParams) -> str:
    """Return the hex SHA-256 identifying a request.

    It hashes a canonical JSON document holding the model spec (e.g. ``"openai:gpt-4o"``), each
    message's role, text and the SHA-256 of each of its images, and every generation parameter
    (seed included). Equal requests give equal fingerprints on any machine; the cache uses it as
    its key and the replay backend matches transcripts on it.
    """
    document = {
        "v": FINGERPRINT_VERSION,
        "spec": spec,
        "messages": [
            {
                "role": m.role,
                "text": m.text,
                "images": [hashlib.sha256(image).hexdigest() for image in m.images],
            }
            for m in messages
        ],
        "params": {
            "temperature": params.temperature,
            "seed": params.seed,
            "max_tokens": params.max_tokens,
        },
    }
    canonical = json.dumps(document, sort_keys=True, separators=(",", ":"), ensure_ascii=False)
    return hashlib.sha256(canonical.encode("utf-8")).hexdigest()
