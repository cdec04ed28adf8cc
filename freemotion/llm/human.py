"""A person (or a model outside FreeMotion) plays the chat model.

Each request is written to the exchange folder as ``request_0001.txt`` (the whole conversation,
with each turn's role) plus its images ``request_0001_image_1.png``, ``…_image_2.png`` (numbered
across the request in order), and the new turns are printed with rich. The answer is then read

* from ``reply_0001.txt`` in the same folder (``reply_mode="file"``): the folder is polled until
  the file exists, is not empty and has stopped growing (writing it elsewhere and renaming it in
  is the safest); or
* from the input stream (``reply_mode="stdin"``): lines up to one holding only ``.`` (or the end
  of input); the reply is then also saved as ``reply_0001.txt``.

``reply_mode="auto"`` (the default) reads stdin when it is a terminal, else the reply file.
Numbering continues after the requests already in the folder, so an old reply is never taken
for a new request.
"""

from __future__ import annotations

import io
import re
import sys
import threading
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Literal, TextIO

from rich.console import Console
from rich.panel import Panel
from rich.text import Text

from .base import ChatModel
from .errors import LLMConfigError, LLMResponseError
from .types import Completion, GenerationParams, Message

__all__ = ["ReplyMode", "REPLY_MODES", "HumanModel", "DEFAULT_HUMAN_DIR"]

ReplyMode = Literal["auto", "file", "stdin"]
REPLY_MODES: tuple[ReplyMode, ...] = ("auto", "file", "stdin")

#: Where ``human`` (without a folder) exchanges files: relative to the working directory.
DEFAULT_HUMAN_DIR = Path("freemotion-human")

_REQUEST_PATTERN = re.compile(r"^request_(\d{4,})\.txt$")


class HumanModel(ChatModel):
    """Lets a person answer each request (see the module docstring).

    Args:
        directory: the exchange folder (created if missing).
        reply_mode: ``"file"``, ``"stdin"`` or ``"auto"``.
        poll_interval_s: how often the folder is checked for a reply file.
        timeout_s: how long to wait for a reply file (``None``: forever).
        input_stream: where stdin-mode replies are read (default ``sys.stdin``).
        console: where requests are printed (default: a rich console on stderr).
        name: the spec string (default ``human:<directory>``).
    """

    def __init__(
        self,
        directory: Path | str = DEFAULT_HUMAN_DIR,
        *,
        reply_mode: ReplyMode = "auto",
        poll_interval_s: float = 0.5,
        timeout_s: float | None = None,
        input_stream: TextIO | None = None,
        console: Console | None = None,
        name: str | None = None,
    ) -> None:
        if reply_mode not in REPLY_MODES:
            raise LLMConfigError(
                f"human reply mode must be auto, file or stdin; got {reply_mode!r}"
            )
        self.directory = Path(directory).expanduser()
        try:
            self.directory.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise LLMConfigError(
                f"cannot create the human exchange folder {self.directory}: {exc}"
            ) from None
        self.input_stream = input_stream
        if reply_mode == "auto":
            stream = input_stream if input_stream is not None else sys.stdin
            reply_mode = "stdin" if _isatty(stream) else "file"
        self.reply_mode: ReplyMode = reply_mode
        self.poll_interval_s = poll_interval_s
        self.timeout_s = timeout_s
        self.console = console or Console(stderr=True)
        self.name = name or f"human:{directory}"
        self._number = self._last_request_number()
        self._shown: list[Message] = []
        self._lock = threading.Lock()  # one question at a time, even from several threads

    def _last_request_number(self) -> int:
        numbers = [
            int(m.group(1))
            for p in self.directory.iterdir()
            if (m := _REQUEST_PATTERN.match(p.name))
        ]
        return max(numbers, default=0)

    def request_path(self, number: int) -> Path:
        return self.directory / f"request_{number:04d}.txt"

    def reply_path(self, number: int) -> Path:
        return self.directory / f"reply_{number:04d}.txt"

    def complete(self, messages: Sequence[Message], params: GenerationParams) -> Completion:
        with self._lock:
            return self._ask(messages, params)

    def _ask(self, messages: Sequence[Message], params: GenerationParams) -> Completion:
        self._number += 1
        number = self._number
        started = time.perf_counter()
        self._write_request(number, messages, params)
        self._show(number, messages)
        if self.reply_mode == "file":
            text = self._read_file_reply(number)
        else:
            text = self._read_stdin_reply(number)
        self._shown = list(messages)
        return Completion(
            text=text,
            model="human",
            input_tokens=None,
            output_tokens=None,
            latency_s=time.perf_counter() - started,
            cached=False,
            attempts=1,
            stop_reason="human",
        )

    # -- writing the request -----------------------------------------------------------------
    def _write_request(
        self, number: int, messages: Sequence[Message], params: GenerationParams
    ) -> None:
        lines = [
            f"# FreeMotion request {number:04d}",
            f"# generation: temperature={params.temperature} seed={params.seed} "
            f"max_tokens={params.max_tokens}",
            f"# reply: {self._how_to_reply(number)}",
            "",
        ]
        image_number = 0
        for message in messages:
            names = []
            for png in message.images:
                image_number += 1
                image_path = self.directory / f"request_{number:04d}_image_{image_number}.png"
                image_path.write_bytes(png)
                names.append(image_path.name)
            header = f"=== {message.role} ==="
            if names:
                header = f"=== {message.role} (images: {', '.join(names)}) ==="
            lines += [header, message.text, ""]
        try:
            self.request_path(number).write_text("\n".join(lines), encoding="utf-8")
        except OSError as exc:
            raise LLMResponseError(
                f"cannot write the request {self.request_path(number)}: {exc}"
            ) from None

    def _how_to_reply(self, number: int) -> str:
        if self.reply_mode == "file":
            return f"write the answer to {self.reply_path(number)}"
        return "type the answer, then a line holding only ."

    def _show(self, number: int, messages: Sequence[Message]) -> None:
        # Print only the turns the person has not seen yet (a conversation grows by appending).
        seen = len(self._shown)
        new = messages[seen:] if list(messages[:seen]) == self._shown else messages
        for message in new:
            title = f"request {number:04d} · {message.role}"
            if message.images:
                title += f" · {len(message.images)} image(s) in {self.directory}"
            # Text objects, not markup strings: prompts are full of [brackets].
            self.console.print(Panel(Text(message.text), title=title, title_align="left"))
        self.console.print(
            Text(f"→ {self._how_to_reply(number)}  (full request: {self.request_path(number)})")
        )

    # -- reading the reply -------------------------------------------------------------------
    def _read_file_reply(self, number: int) -> str:
        path = self.reply_path(number)
        deadline = None if self.timeout_s is None else time.monotonic() + self.timeout_s
        last_size = -1
        while True:
            try:
                size = path.stat().st_size
            except FileNotFoundError:
                size = -1
            if size > 0 and size == last_size:
                text = path.read_text(encoding="utf-8")
                if text.strip():
                    return text.strip("\n")
            last_size = size
            if deadline is not None and time.monotonic() >= deadline:
                raise LLMResponseError(f"no reply appeared in {path} within {self.timeout_s:g} s")
            time.sleep(self.poll_interval_s)

    def _read_stdin_reply(self, number: int) -> str:
        stream = self.input_stream if self.input_stream is not None else sys.stdin
        lines: list[str] = []
        for line in stream:
            line = line.rstrip("\r\n")
            if line.strip() == ".":
                break
            lines.append(line)
        text = "\n".join(lines).strip("\n")
        if not text.strip():
            raise LLMResponseError(
                f"no reply was typed for request {number:04d} "
                "(input ended or the reply was empty)"
            )
        self.reply_path(number).write_text(text + "\n", encoding="utf-8")
        return text


def _isatty(stream: TextIO | None) -> bool:
    try:
        return stream is not None and bool(stream.isatty())
    except (AttributeError, ValueError, io.UnsupportedOperation):
        return False
