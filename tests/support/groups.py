"""Worker groups for ``pytest -n N --dist loadgroup`` (``make test``; see tests/conftest.py)."""

from __future__ import annotations

import pytest

#: The files that start a local Ray (``freemotion batch``, ``bench batch``, the batch API) share
#: one worker, so that at most one Ray (a head and its workers, about ten processes) runs at a
#: time on the 2 cores. Ray runs its workers at nice 15: beside full-priority load (the other
#: worker, or anything else on the machine) they get the leftovers, and two Rays side by side
#: beside three task trials both ran into the 600 s test timeout.
ONE_RAY_AT_A_TIME = pytest.mark.xdist_group("ray")
