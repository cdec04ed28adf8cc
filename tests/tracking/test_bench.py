"""``freemotion bench sim`` on half a second: its JSON keys and finite numbers, and what PD
alone does in each case (holds standing, falls when stepping)."""

from __future__ import annotations

import pytest

from tests.support.bench import assert_finite, bench_json


def test_bench_sim_runs_each_motion_in_each_scene():
    data = bench_json("sim", "--seconds", "0.5", "--json")
    assert data["benchmark"] == "sim" and data["threads"] == 1
    assert data["timestep_s"] == pytest.approx(1 / 120)
    cases = {(c["scene"], c["motion"]): c for c in data["cases"]}
    assert sorted(cases) == [("flat", "standing"), ("flat", "stepping"),
                             ("terrain", "standing"), ("terrain", "stepping")]
    for (scene, motion), c in cases.items():
        assert set(c) == {"scene", "motion", "simulated_s", "wall_s", "realtime_factor",
                          "steps_per_s", "final_pelvis_z"}
        assert c["realtime_factor"] == pytest.approx(c["simulated_s"] / c["wall_s"])
        assert c["steps_per_s"] == pytest.approx(c["simulated_s"] / data["timestep_s"]
                                                 / c["wall_s"], rel=1e-6)
        if motion == "standing":
            # Half a second asked; PD holds the standing pose (pelvis about 0.94 m up).
            assert c["simulated_s"] == pytest.approx(0.5, abs=1e-6)
            assert c["final_pelvis_z"] > 0.85, scene
        else:
            # One stepping cycle at least (2.4 s of the clip and its ends); PD falls (the
            # pelvis far below standing's 0.94 m: about 0.5 m on its knees, less lying).
            assert c["simulated_s"] > 2.4 and c["final_pelvis_z"] < 0.6, scene
    assert data["realtime_factor"] == min(c["realtime_factor"] for c in data["cases"])
    assert_finite(data)
