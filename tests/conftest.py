"""Suite-wide settings: the ``shared`` marker, the hypothesis profiles and the grouping of tests
for parallel workers (see tests/README.md)."""

from __future__ import annotations

import os

import pytest
from hypothesis import HealthCheck, settings

from tests.support.groups import ONE_RAY_AT_A_TIME
from tests.support.shared import require

# Fixed examples in the suite (a failure reproduces on every run and machine); the "fuzz"
# profile searches afresh with many more: pytest --hypothesis-profile=fuzz tests/commands.
settings.register_profile("suite", max_examples=300, derandomize=True, deadline=None,
                          print_blob=True)
settings.register_profile("fuzz", max_examples=20_000, deadline=None, print_blob=True,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile("suite")


def pytest_configure(config: pytest.Config) -> None:
    if os.environ.get("PYTEST_XDIST_WORKER"):
        # One worker per core (``make test``): the sampling tracker's rollout threads default to
        # every core, so each worker would run two on a 2-core machine, beside the other
        # worker's (measured: 8 % more CPU per tracked clip, same result). A value the user
        # set is kept.
        os.environ.setdefault("OMP_NUM_THREADS", "1")
    config.addinivalue_line(
        "markers", "shared(name): needs the project's shared material 'cmu' (../shared/mocap/cmu) "
                   "or 'paper' or 'transcripts'; skipped without it, failed with "
                   "FREEMOTION_REQUIRE_SHARED=1")


#: Session fixtures that take long to build: every test using one runs on the same worker, so
#: under ``pytest -n N`` (``make test``) each is built once.
_SHARED_FIXTURE_GROUPS = ("cmu_clips", "cmu_bvh")


#: Groups that take minutes on one worker (measured with ``--durations=0``: the README's
#: commands track the demo walk; the task runs track scenes; the files that start a local
#: Ray share one group, :data:`~tests.support.groups.ONE_RAY_AT_A_TIME`). ``make test`` passes
#: ``--no-loadscope-reorder``, so groups go to the workers in collection order: these first,
#: and the many short groups fill in behind them, so the workers finish together.
_LONG_GROUPS = (ONE_RAY_AT_A_TIME.mark.args[0], "cmu_clips", "tests/tasks/test_run.py",
                "tests/pipeline/test_motion_bench.py")


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Group tests for ``--dist loadgroup``: by file (module fixtures are built once), the users
    of a slow session fixture together, and a file's own ``xdist_group`` mark (the files that
    start a local Ray) kept; the long groups first."""
    for item in items:
        names = getattr(item, "fixturenames", ())
        own = item.get_closest_marker("xdist_group")
        group = own.args[0] if own is not None and own.args else next(
            (f for f in _SHARED_FIXTURE_GROUPS if f in names), item.nodeid.split("::")[0])
        if own is None:
            item.add_marker(pytest.mark.xdist_group(group))
    rank = {g: i for i, g in enumerate(_LONG_GROUPS)}
    items.sort(key=lambda it: rank.get(_group(it), len(rank)))  # stable: order kept


def _group(item: pytest.Item) -> str:
    mark = item.get_closest_marker("xdist_group")
    return str(mark.args[0]) if mark is not None and mark.args else ""


def pytest_runtest_setup(item: pytest.Item) -> None:
    for mark in item.iter_markers("shared"):
        for name in mark.args:
            require(name)
