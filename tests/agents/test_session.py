"""Whole sessions through the official SDKs against the local LLM test server, resume, replay,
secrets, ablations, samples and the CLI."""

from __future__ import annotations

import io
import json

import pytest
from PIL import Image
from typer.testing import CliRunner

from freemotion.agents import KeyframeRun, generate_keyframes, generate_samples
from freemotion.agents.designer import AgentError
from freemotion.body.pose import Pose
from freemotion.llm import LLMResponseError, create_model
from tests.agents.conftest import SIZE, all_text
from tests.support.llm_server import FAKE_API_KEY
from tests.support.planner import request_messages

DESIGN = ("The humanoid should step.\n[Start of description]\nGeneral next-keyframe description: "
          "The humanoid crouches a little.\nPelvis next-keyframe movement: The pelvis of the "
          "humanoid moves 0.1 meters downward.\nLeft leg next-keyframe posture: The left knee "
          "bends.\nRight leg next-keyframe posture: The right knee bends.\nTorso next-keyframe "
          "posture: Upright.\nHead next-keyframe posture: Level.\nLeft arm next-keyframe "
          "posture: Relaxed.\nRight arm next-keyframe posture: Relaxed.\nThe time interval "
          "between the current state and the predicted next keyframe is 0.5 seconds.\n"
          "[End of description]")
PELVIS = ("[start of command]\ncommand1, rotation [0, 0, 0], movement [0, -0.1, 0], support "
          "points [left_ankle, right_ankle]\n[end of command]")


def _script(*designer_extra: str) -> list:
    """Designer keyframe 1, pelvis command + Done, six parts Done, designer Done."""
    return [*designer_extra, DESIGN, PELVIS, "Done", *["Done"] * 6, "Done"]


def _model(server, spec):
    return create_model(spec, config=server.llm_config(spec, api_key=FAKE_API_KEY))


@pytest.mark.parametrize("spec", ["openai:gpt-test", "anthropic:claude-test"])
def test_whole_session_through_the_sdks(llm_server, tmp_path, spec, monkeypatch):
    monkeypatch.setenv("OPENAI_API_KEY", FAKE_API_KEY)
    monkeypatch.setenv("ANTHROPIC_API_KEY", FAKE_API_KEY)
    llm_server.script(_script())
    llm_server.fail_next(status=429, times=1)
    run = generate_keyframes("a person crouches", llm=_model(llm_server, spec), out_dir=tmp_path,
                             image_size=SIZE)
    assert run.stop_reason == "done" and len(run.keyframes) == 2
    assert run.keyframes[1].interval_s == 0.5
    drop = run.keyframes[0].pose.root_pos[2] - run.keyframes[1].pose.root_pos[2]
    assert drop == pytest.approx(0.1, abs=1e-6)
    for name in ("keyframes.json", "transcript.jsonl", "report.json", "run.json", "state.json",
                 "prompts/designer_v1.txt", "prompts/animator_v1.txt"):
        assert (tmp_path / name).is_file(), name
    data = json.loads((tmp_path / "keyframes.json").read_text())
    assert Pose.from_dict(data["keyframes"][1]["pose"]).root_pos[2] == pytest.approx(
        run.keyframes[1].pose.root_pos[2])
    report = json.loads((tmp_path / "report.json").read_text())
    assert report["model_calls"] == 10 and report["commands_per_part"]["pelvis"] == 1
    images = [img for r in llm_server.requests if not r.fault for img in r.images]
    assert len(images) >= 9
    for img in images:
        with Image.open(io.BytesIO(img)) as im:
            assert im.format == "PNG" and im.size == (SIZE, SIZE)
    records = [json.loads(line) for line in (tmp_path / "transcript.jsonl").open()]
    responses = [r for r in records if r["kind"] == "response"]
    assert len(responses) == 10 and all(r["fingerprint"] and r["model_spec"] == spec
                                        for r in responses)
    for r in records:
        for path in r.get("images", []):
            assert (tmp_path / path).read_bytes()[:4] == b"\x89PNG"
    assert FAKE_API_KEY not in all_text(tmp_path)
    assert "sk-test" not in all_text(tmp_path)


def test_server_errors_malformed_designer_and_bad_commands_are_survived(llm_server, tmp_path):
    bad_command = "[start of command]\ncommand9, fly away\n[end of command]"
    llm_server.script(["I forgot the format.", DESIGN, bad_command, PELVIS, "Done",
                       *["Done"] * 6, "Done"])
    llm_server.fail_next(status=500, times=1)
    run = generate_keyframes("a person crouches", llm=_model(llm_server, "openai:m"),
                             out_dir=tmp_path, image_size=SIZE)
    assert run.stop_reason == "done" and run.report["designer_retries"] == 1
    assert run.report["command_errors"] == 1 and run.report["commands_per_part"]["pelvis"] == 2
    texts = [r.texts[-1] for r in llm_server.requests if not r.fault]
    assert "could not be used" in texts[1] and "Start of description" in texts[1]
    assert "command9 does not exist" in texts[3]


def test_two_malformed_designer_answers_end_the_run(llm_server, tmp_path):
    llm_server.script(["no", "still no"])
    with pytest.raises(AgentError, match="time interval|Start of description"):
        generate_keyframes("walk", llm=_model(llm_server, "openai:m"), out_dir=tmp_path,
                           image_size=SIZE)


def _bodies(requests) -> list[str]:
    return [json.dumps(r.json["messages"], sort_keys=True) for r in requests if not r.fault]


def test_resume_after_a_killed_run_asks_nothing_twice(llm_server, tmp_path, planner_responder):
    calls = {"n": 0}

    def dies_after_23(request):
        calls["n"] += 1
        if calls["n"] > 23:
            from tests.support.llm_server import Fault
            return Fault("status", status=400, message="killed")
        return planner_responder(request)

    llm_server.script(dies_after_23)
    model = _model(llm_server, "openai:m")
    with pytest.raises(LLMResponseError):
        generate_keyframes("walk", llm=model, out_dir=tmp_path, image_size=SIZE,
                           max_keyframes=3, commands_per_part=3)
    first = _bodies(llm_server.requests)[:23]
    llm_server.reset()
    llm_server.script(planner_responder)
    run = generate_keyframes("", llm=model, out_dir=tmp_path, resume=True)
    second = _bodies(llm_server.requests)
    assert run.stop_reason == "max_keyframes" and len(run.keyframes) == 4
    assert not set(first) & set(second)  # nothing answered before is asked again
    # the resumed run equals an uninterrupted one
    llm_server.reset()
    llm_server.script(planner_responder)
    fresh = generate_keyframes("walk", llm=model, out_dir=tmp_path / "fresh", image_size=SIZE,
                               max_keyframes=3, commands_per_part=3)
    assert [k.pose.root_pos.tolist() for k in fresh.keyframes] == [
        k.pose.root_pos.tolist() for k in run.keyframes]
    assert len(second) + 23 == len(_bodies(llm_server.requests))


def test_replay_reproduces_a_run_exactly(tmp_path):
    first = generate_keyframes("a person jumps", llm="builtin", out_dir=tmp_path / "a",
                               image_size=SIZE, max_keyframes=3, commands_per_part=3, seed=5)
    again = generate_keyframes("a person jumps", llm=f"replay:{tmp_path / 'a'}",
                               out_dir=tmp_path / "b")
    assert again.settings == first.settings
    a = json.loads((tmp_path / "a" / "keyframes.json").read_text())["keyframes"]
    b = json.loads((tmp_path / "b" / "keyframes.json").read_text())["keyframes"]
    assert a == b
    assert again.report["model_calls"] == first.report["model_calls"]


def test_ablations(tmp_path, llm_server, planner_responder):
    llm_server.script(planner_responder)
    model = _model(llm_server, "openai:m")
    run = generate_keyframes("walk", llm=model, out_dir=tmp_path / "nv", image_size=SIZE,
                             max_keyframes=2, ablation="no-visual-feedback")
    assert all(n <= 2 for n in run.report["commands_per_part"].values())
    animator = [r for r in llm_server.requests if "humanoid motion animator" in r.texts[0]]
    assert animator and all(len(r.images) == 1 and len(r.messages) == 1 for r in animator)
    llm_server.reset()
    llm_server.script(planner_responder)
    run = generate_keyframes("walk", llm=model, out_dir=tmp_path / "nb", image_size=SIZE,
                             max_keyframes=2, ablation="no-body-part-descriptions")
    designer = llm_server.requests[0].texts[0]
    assert "Left leg next-keyframe posture" not in designer
    assert all(not v for v in run.keyframes[1].spec.parts.values())
    # still walks forward: the pelvis advances over the designed keyframes
    assert run.keyframes[-1].pose.root_pos[0] > run.keyframes[0].pose.root_pos[0] + 0.05


def test_samples_use_distinct_seeds(tmp_path):
    runs = generate_samples("warm up", 2, out_dir=tmp_path, llm="builtin", seed=3,
                            image_size=SIZE, max_keyframes=1, commands_per_part=1)
    assert [r.settings.seed for r in runs] == [3, 4]
    assert (tmp_path / "sample_01" / "keyframes.json").is_file()


def test_run_keyframes_runs_one_samples_or_resumes(tmp_path):
    from freemotion.agents.session import run_keyframes

    opts = dict(llm="builtin", image_size=SIZE, max_keyframes=1, commands_per_part=1)
    one = run_keyframes("warm up", out_dir=tmp_path / "one", seed=7, **opts)
    assert [r.directory for r in one] == [tmp_path / "one"] and one[0].settings.seed == 7
    many = run_keyframes("warm up", out_dir=tmp_path / "many", samples=2, seed=7, **opts)
    assert [r.directory.name for r in many] == ["sample_00", "sample_01"]
    assert [r.settings.seed for r in many] == [7, 8]
    again = run_keyframes("", out_dir=tmp_path / "one", samples=3, resume=True)
    assert len(again) == 1 and again[0].settings == one[0].settings
    assert [k.pose.root_pos.tolist() for k in again[0].keyframes] == [
        k.pose.root_pos.tolist() for k in one[0].keyframes]


def test_cli_generate_and_default_notice(tmp_path, monkeypatch):
    from freemotion.cli import app

    result = CliRunner().invoke(app, ["keyframes", "walk", "--out", str(tmp_path / "r"),
                                      "--max-keyframes", "1", "--commands-per-part", "2",
                                      "--image-size", str(SIZE), "--json"])
    assert result.exit_code == 0, result.output
    out = json.loads(result.stdout.strip().splitlines()[-1])
    assert out["model"] == "builtin" and out["keyframes"] == 1
    assert "builtin planner" in result.output
    assert KeyframeRun.load(tmp_path / "r").keyframes[1].interval_s > 0
    bad = CliRunner().invoke(app, ["keyframes", "dance the tango", "--out", str(tmp_path / "x"),
                                   "--image-size", str(SIZE)])
    # refused before any work (a usage error): no folder, no resume hint
    assert bad.exit_code == 2 and "catalogue" in bad.output and "--resume" not in bad.output
    assert not (tmp_path / "x" / "state.json").exists()


def test_request_messages_helper_matches_the_prompt(llm_server, tmp_path, planner_responder):
    llm_server.script(planner_responder)
    generate_keyframes("stand", llm=_model(llm_server, "anthropic:c"), out_dir=tmp_path,
                       image_size=SIZE, max_keyframes=1, commands_per_part=1)
    assert "human motion animation designer" in request_messages(llm_server.requests[0])[0].text


@pytest.mark.parametrize("damage", ["{not json", '{"no": "settings"}'])
def test_resume_from_a_damaged_state_names_the_file(tmp_path, damage):
    from freemotion.agents.session import SessionError

    (tmp_path / "state.json").write_text(damage)
    with pytest.raises(SessionError, match=r"cannot resume: .*state\.json is damaged"):
        generate_keyframes("a person waves", llm="builtin", out_dir=tmp_path, image_size=SIZE,
                           resume=True)
    assert (tmp_path / "state.json").read_text() == damage  # left as it was


def test_the_ik_setting_is_recorded_and_a_record_without_it_is_the_plain_ik():
    from freemotion.agents.session import KeyframeSettings, SessionError

    assert KeyframeSettings("a person waves").ik == "range_scaled"
    assert KeyframeSettings.from_dict({"instruction": "a person waves"}).ik == "plain"
    with pytest.raises(SessionError, match=r"^unknown ik 'twisted'; allowed: range_scaled, "
                                           r"plain$"):
        KeyframeSettings("a person waves", ik="twisted")
