"""The human backend: requests as files, replies from a file or a stream (no TTY needed)."""

from __future__ import annotations

import io
import threading
import time
from pathlib import Path

import pytest
from rich.console import Console

from freemotion.llm import GenerationParams, LLMResponseError, Message, create_model
from freemotion.llm.human import HumanModel
from tests.llm.conftest import assert_png

P = GenerationParams(temperature=0.2, seed=5, max_tokens=99)


def quiet_console() -> tuple[Console, io.StringIO]:
    out = io.StringIO()
    return Console(file=out, width=100, color_system=None), out


def reply_when_asked(directory: Path, number: int, text: str) -> threading.Thread:
    """Play the human: wait for request N, then write reply N (atomically, via rename)."""

    def play() -> None:
        request = directory / f"request_{number:04d}.txt"
        deadline = time.monotonic() + 10
        while not request.exists() and time.monotonic() < deadline:
            time.sleep(0.005)
        tmp = directory / f".reply_{number:04d}.tmp"
        tmp.write_text(text)
        tmp.rename(directory / f"reply_{number:04d}.txt")

    thread = threading.Thread(target=play, daemon=True)
    thread.start()
    return thread


def test_reply_file(tmp_path, png):
    console, out = quiet_console()
    model = HumanModel(tmp_path, reply_mode="file", poll_interval_s=0.01, timeout_s=10,
                       console=console)
    image_1, image_2 = png((1, 2, 3), (5, 4)), png((9, 9, 9), (3, 3))
    messages = [
        Message("system", "You are the designer. Use [brackets] freely."),
        Message("user", "Describe keyframes.", images=(image_1, image_2)),
    ]
    player = reply_when_asked(tmp_path, 1, "keyframe 1: stand\n")
    answer = model.complete(messages, P)
    player.join()
    assert answer.text == "keyframe 1: stand"
    assert answer.model == "human" and not answer.cached

    request = (tmp_path / "request_0001.txt").read_text()
    assert "=== system ===" in request and "You are the designer." in request
    assert "request_0001_image_1.png" in request and "request_0001_image_2.png" in request
    assert "seed=5" in request and "reply_0001.txt" in request
    assert (tmp_path / "request_0001_image_1.png").read_bytes() == image_1
    assert_png((tmp_path / "request_0001_image_2.png").read_bytes(), (3, 3))
    printed = out.getvalue()
    assert "[brackets]" in printed and "Describe keyframes." in printed


def test_numbering_and_only_new_turns_printed(tmp_path):
    console, out = quiet_console()
    model = HumanModel(tmp_path, reply_mode="file", poll_interval_s=0.01, timeout_s=10,
                       console=console)
    first = [Message("system", "SYSTEM PROMPT"), Message("user", "one")]
    reply_when_asked(tmp_path, 1, "A1")
    model.complete(first, P)
    second = first + [Message("assistant", "A1"), Message("user", "two")]
    reply_when_asked(tmp_path, 2, "A2")
    assert model.complete(second, P).text == "A2"
    assert out.getvalue().count("SYSTEM PROMPT") == 1

    # A new session in the same folder continues the numbering: old replies are never reused.
    again = HumanModel(tmp_path, reply_mode="file", poll_interval_s=0.01, timeout_s=10,
                       console=console)
    reply_when_asked(tmp_path, 3, "A3")
    assert again.complete(first, P).text == "A3"


def test_stdin_reply(tmp_path):
    console, _ = quiet_console()
    stream = io.StringIO("line one\n\nline three\n.\nnext reply\n.\n")
    model = HumanModel(tmp_path, reply_mode="stdin", input_stream=stream, console=console)
    assert model.complete([Message("user", "q1")], P).text == "line one\n\nline three"
    assert model.complete([Message("user", "q2")], P).text == "next reply"
    assert (tmp_path / "reply_0001.txt").read_text() == "line one\n\nline three\n"
    with pytest.raises(LLMResponseError, match="no reply"):
        model.complete([Message("user", "q3")], P)


def test_auto_mode_without_a_tty_uses_files(tmp_path):
    model = HumanModel(tmp_path, input_stream=io.StringIO(""), console=quiet_console()[0])
    assert model.reply_mode == "file"


def test_reply_file_timeout(tmp_path):
    model = HumanModel(tmp_path, reply_mode="file", poll_interval_s=0.01, timeout_s=0.05,
                       console=quiet_console()[0])
    with pytest.raises(LLMResponseError, match="reply_0001.txt"):
        model.complete([Message("user", "anyone?")], P)


def test_spec(tmp_path, monkeypatch):
    monkeypatch.setenv("FREEMOTION_HUMAN_REPLY", "file")
    model = create_model(f"human:{tmp_path / 'ex'}")
    assert isinstance(model, HumanModel) and model.reply_mode == "file"
    assert model.directory == tmp_path / "ex" and (tmp_path / "ex").is_dir()
    monkeypatch.chdir(tmp_path)
    assert create_model("human").directory == Path("freemotion-human")
