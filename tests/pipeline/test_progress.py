"""The agents' structured progress events and the live display that reads their fields."""

from __future__ import annotations

import io

import pytest
from rich.console import Console

from freemotion.agents import generate_keyframes
from freemotion.body.skeleton import BODY_PART_ORDER
from freemotion.pipeline.display import DisplayState, PipelineProgress
from freemotion.progress import ProgressEvent, ProgressKind


@pytest.fixture(scope="module")
def events(tmp_path_factory) -> list[ProgressEvent]:
    got: list[ProgressEvent] = []
    generate_keyframes("a person waves", llm="builtin", out_dir=tmp_path_factory.mktemp("kf"),
                       image_size=32, no_cache=True, progress=got.append)
    return got


def test_the_agents_tell_designer_parts_and_commands_as_fields(events):
    assert all(e.stage == "keyframes" for e in events)
    designed = [e for e in events if e.kind is ProgressKind.DESIGNED]
    asked = [e.keyframe for e in events if e.kind is ProgressKind.DESIGNER]
    assert asked == list(range(1, len(designed) + 2))  # the last answer is "Done"
    assert all(e.text for e in designed)
    for d in designed:
        parts = [e.part for e in events if e.kind is ProgressKind.PART and e.keyframe == d.keyframe]
        assert parts == list(BODY_PART_ORDER)
    commands = [e for e in events if e.kind is ProgressKind.COMMAND]
    assert commands and all(e.part in BODY_PART_ORDER and e.command >= 1 for e in commands)
    # numbered 1, 2, … within each (keyframe, part)
    seen: dict[tuple, int] = {}
    for e in commands:
        assert e.command == seen.get((e.keyframe, e.part), 0) + 1
        seen[(e.keyframe, e.part)] = e.command


def test_event_lines():
    assert str(ProgressEvent("keyframes", ProgressKind.DESIGNER, keyframe=3)) == \
        "keyframe 3: designer"
    assert str(ProgressEvent("keyframes", ProgressKind.PART, keyframe=3, part="left_leg")) == \
        "keyframe 3: left leg"
    assert str(ProgressEvent("keyframes", ProgressKind.COMMAND, keyframe=2, part="head",
                             command=1, text="head, command 1, …")) == \
        "keyframe 2: head command 1: head, command 1, …"
    assert str(ProgressEvent("tracking", ProgressKind.WINDOWS, done=4, total=9)) == \
        "window 4 of 9"
    assert str(ProgressEvent("exports", ProgressKind.STAGE)) == ""


def test_the_display_follows_the_events(events):
    state = DisplayState()
    last_command = [e for e in events if e.kind is ProgressKind.COMMAND][-1]
    for e in events[: events.index(last_command) + 1]:
        state.apply(e)
    assert (state.keyframe, state.part, state.commands) == (
        last_command.keyframe, last_command.part, last_command.command)
    assert state.designer == [e for e in events if e.kind is ProgressKind.DESIGNED][-1].text
    state.apply(ProgressEvent("tracking", ProgressKind.WINDOWS, done=2, total=5))
    assert state.stage == "tracking" and state.windows == (2, 5)

    console = Console(file=io.StringIO(), width=200)
    display = PipelineProgress(console, enabled=False, max_keyframes=16)
    display.update(ProgressEvent("keyframes", ProgressKind.PART, keyframe=4, part="right_arm"))
    console.print(display._table())
    text = console.file.getvalue()
    assert "4 of at most 16" in text and "right arm" in text
