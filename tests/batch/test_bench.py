"""``freemotion bench batch``: one tiny batch on a real embedded Ray, its JSON."""

from tests.support.bench import assert_finite, bench_json
from tests.support.groups import ONE_RAY_AT_A_TIME

pytestmark = ONE_RAY_AT_A_TIME


def test_bench_batch_json():
    data = bench_json("batch", "--tracker", "none", "--prompts", "1", "--workers", "1",
                      "--json")
    assert data["benchmark"] == "batch" and data["prompts"] == 1
    row = data["workers"]["1"]
    assert (row["workers"], row["runs"], row["done"], row["failed"]) == (1, 1, 1, 0)
    assert row["runs_per_hour"] > 0 and row["ray_overhead_s_per_run"] is not None
    assert data["speedup"] == 1.0  # one worker count: compared with itself
    assert assert_finite(data) > 5
