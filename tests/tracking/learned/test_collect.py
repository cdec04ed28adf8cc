"""The collector's worker processes give one result per episode, in the episodes' order."""

from __future__ import annotations

from freemotion.tracking.learned.collect import Collector, Episode
from freemotion.tracking.learned.networks import Policy


def test_worker_results_come_back_in_episode_order(tiny_model, tasks):
    # Two workers split the episodes round-robin (0, 2 | 1): results must not come back as
    # 0, 2, 1, or the trainer's evaluation pairs each result with another episode.
    episodes = [Episode(0, 0, 2), Episode(1, 1, 3), Episode(0, 2, 4)]
    collector = Collector(tasks, tiny_model, workers=2)
    try:
        results = collector.run(Policy(tiny_model), episodes, sample=False, seed=0)
    finally:
        collector.close()
    assert [(r.task, r.start) for r in results] == [(e.task, e.start) for e in episodes]
    assert all(len(r.actions) <= e.length for r, e in zip(results, episodes, strict=True))
