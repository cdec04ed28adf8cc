"""Answering from a recorded transcript, so a session can be re-run offline and exactly.

``replay:DIR`` reads ``DIR/transcript.jsonl``: one JSON object per line. Lines with
``"kind": "response"`` are answers; they carry ``"fingerprint"`` (of the request, see
:func:`~freemotion.llm.fingerprint.fingerprint`), ``"model_spec"`` (the spec of the model that
answered, e.g. ``"openai:gpt-4o"``), ``"text"`` and optionally ``"model"``, ``"input_tokens"``,
``"output_tokens"``, ``"stop_reason"``. Every other line is ignored, so the agents' transcript
(which also holds commands, renders, notes …) is read as it is. :func:`response_record` builds a
conforming line.

A request is matched by recomputing its fingerprint under each ``model_spec`` the transcript
holds. When the same request was answered several times, the answers are returned in their
order, the last one repeating. A request that matches nothing raises :class:`LLMResponseError`
(``strict=True``, the default) or gets the next unused answer in order of appearance
(``strict=False``, for transcripts whose prompts have drifted).
"""

from __future__ import annotations

import json
import threading
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from .base import ChatModel
from .errors import LLMConfigError, LLMResponseError
from .fingerprint import fingerprint
from .types import Completion, GenerationParams, Message

__all__ = ["TRANSCRIPT_NAME", "ReplayModel", "response_record"]

TRANSCRIPT_NAME = "transcript.jsonl"


def response_record(
    spec: str, messages: Sequence[Message], params: GenerationParams, completion: Completion
) -> dict[str, Any]:
    """The transcript line (as a dict) that lets :class:`ReplayModel` answer this request again.

    Callers may add their own keys; the replay backend ignores them.
    """
    return {
        "kind": "response",
        "fingerprint": fingerprint(spec, messages, params),
        "model_spec": spec,
        "model": completion.model,
        "text": completion.text,
        "input_tokens": completion.input_tokens,
        "output_tokens": completion.output_tokens,
        "stop_reason": completion.stop_reason,
    }


class ReplayModel(ChatModel):
    """Answers requests from a transcript (see the module docstring).

    Args:
        directory: the folder holding ``transcript.jsonl`` (or the ``.jsonl`` file itself).
        strict: refuse requests not in the transcript (default) instead of answering in order.
        name: the spec string; defaults to ``replay:<directory>``.

    Raises:
        LLMConfigError: the transcript is missing, unreadable, or has a bad response line.
    """

    def __init__(
        self, directory: Path | str, *, strict: bool = True, name: str | None = None
    ) -> None:
        given = Path(directory).expanduser()
        self.path = given if given.suffix == ".jsonl" else given / TRANSCRIPT_NAME
        self.strict = strict
        self.name = name or f"replay:{directory}"
        self._records = self._load(self.path)
        self._specs = list(
            dict.fromkeys(r["model_spec"] for r in self._records if r.get("model_spec"))
        )
        self._by_fingerprint: dict[str, list[int]] = {}
        for index, record in enumerate(self._records):
            self._by_fingerprint.setdefault(record["fingerprint"], []).append(index)
        self._used: set[int] = set()
        self._lock = threading.Lock()

    @staticmethod
    def _load(path: Path) -> list[dict[str, Any]]:
        try:
            lines = path.read_text(encoding="utf-8").splitlines()
        except FileNotFoundError:
            raise LLMConfigError(f"no transcript to replay: {path} does not exist") from None
        except (OSError, UnicodeDecodeError) as exc:
            raise LLMConfigError(f"cannot read the transcript {path}: {exc}") from None
        records: list[dict[str, Any]] = []
        for number, line in enumerate(lines, start=1):
            if not line.strip():
                continue
            try:
                record = json.loads(line)
            except ValueError as exc:
                raise LLMConfigError(f"{path} line {number} is not JSON: {exc}") from None
            if not isinstance(record, dict) or record.get("kind") != "response":
                continue
            if not (isinstance(record.get("fingerprint"), str)
                    and isinstance(record.get("text"), str)):
                raise LLMConfigError(
                    f'{path} line {number}: a "response" line needs a string "fingerprint" and a '
                    'string "text"'
                )
            records.append(record)
        return records

    @property
    def responses(self) -> int:
        """How many recorded answers the transcript holds."""
        return len(self._records)

    def complete(self, messages: Sequence[Message], params: GenerationParams) -> Completion:
        with self._lock:
            index = self._match(messages, params)
            if index is None:
                index = self._fallback(messages, params)
            self._used.add(index)
        return self._completion(self._records[index])

    def _match(self, messages: Sequence[Message], params: GenerationParams) -> int | None:
        for spec in self._specs:
            candidates = self._by_fingerprint.get(fingerprint(spec, messages, params))
            if candidates:
                unused = [i for i in candidates if i not in self._used]
                return unused[0] if unused else candidates[-1]
        return None

    def _fallback(self, messages: Sequence[Message], params: GenerationParams) -> int:
        if self.strict:
            specs = ", ".join(self._specs) or "no model spec (its response lines lack model_spec)"
            key = fingerprint(self._specs[0], messages, params)[:12] if self._specs else "?"
            raise LLMResponseError(
                f"this request was not in the transcript {self.path} (fingerprint {key}… under "
                f"{specs}; {len(self._records)} recorded answers): the prompts, images or "
                "generation parameters differ from the recorded session; replay with strict=False "
                "to answer in order of appearance instead"
            )
        for index in range(len(self._records)):
            if index not in self._used:
                return index
        raise LLMResponseError(
            f"the transcript {self.path} has no unused answer left ({len(self._records)} recorded) "
            "and this request matches none of them"
        )

    def _completion(self, record: dict[str, Any]) -> Completion:
        def count(key: str) -> int | None:
            value = record.get(key)
            return value if isinstance(value, int) and not isinstance(value, bool) else None

        return Completion(
            text=record["text"],
            model=str(record.get("model") or record.get("model_spec") or self.name),
            input_tokens=count("input_tokens"),
            output_tokens=count("output_tokens"),
            latency_s=0.0,
            cached=True,
            attempts=0,
            stop_reason=record.get("stop_reason"),
        )
