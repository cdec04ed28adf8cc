"""Replay buffer of simulated transitions, sampled as short sequences of one episode.

Each slot holds one transition: state ``s_t`` (24, 13), height map ``o_t`` (121), PD targets
``a_t`` (69), next state ``s_{t+1}`` and its height map, the task and the reference frame of
``s_t``, and the episode id and step that let :meth:`ReplayBuffer.sample` return runs of
consecutive transitions of one episode (with a mask where an episode ends early). A ring: the
oldest transitions are overwritten once ``capacity`` is reached.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from freemotion.tracking.learned.collect import EpisodeResult

_FIELDS = {"state": (24, 13), "hm": (121,), "action": (69,), "next_state": (24, 13),
           "next_hm": (121,)}
_INDEX = ("task", "frame", "episode", "step")


class ReplayBuffer:
    def __init__(self, capacity: int):
        self.capacity = int(capacity)
        self.data = {k: np.zeros((self.capacity, *s), np.float32) for k, s in _FIELDS.items()}
        self.index = {k: np.full(self.capacity, -1, np.int64) for k in _INDEX}
        self.size = 0
        self.head = 0
        self.episodes = 0

    def __len__(self) -> int:
        return self.size

    def add(self, ep: EpisodeResult) -> int:
        """Store an episode's transitions; returns how many."""
        n = len(ep.actions)
        for j in range(n):
            i = self.head
            self.data["state"][i] = ep.states[j]
            self.data["hm"][i] = ep.hms[j]
            self.data["action"][i] = ep.actions[j]
            self.data["next_state"][i] = ep.states[j + 1]
            self.data["next_hm"][i] = ep.hms[j + 1]
            self.index["task"][i] = ep.task
            self.index["frame"][i] = ep.start + j
            self.index["episode"][i] = self.episodes
            self.index["step"][i] = j
            self.head = (self.head + 1) % self.capacity
            self.size = min(self.size + 1, self.capacity)
        self.episodes += 1
        return n

    def sample(self, batch: int, length: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
        """``batch`` runs of ``length`` transitions: every field as (batch, length, …), ``task``
        and ``frame`` of the first, and ``mask`` (batch, length): 1 where the transition belongs
        to the run's episode (runs are cut where an episode ended)."""
        if self.size == 0:
            raise ValueError("the replay buffer is empty")
        start = rng.integers(0, self.size, batch)
        idx = (start[:, None] + np.arange(length)[None]) % self.capacity
        ep, st = self.index["episode"], self.index["step"]
        mask = (ep[idx] == ep[start][:, None]) & (st[idx] == st[start][:, None]
                                                  + np.arange(length)[None])
        mask &= idx < self.size if self.size < self.capacity else True
        mask = np.cumprod(mask, axis=1).astype(np.float32)
        out: dict[str, np.ndarray] = {k: v[idx] for k, v in self.data.items()}
        out["mask"] = mask
        out["task"] = self.index["task"][start]
        out["frame"] = self.index["frame"][start]
        return out

    # --- saving ------------------------------------------------------------------------
    def state_dict(self) -> dict[str, np.ndarray]:
        d: dict[str, np.ndarray] = {k: v[:self.size] for k, v in self.data.items()}
        d.update({f"i_{k}": v[:self.size] for k, v in self.index.items()})
        d["meta"] = np.array([self.capacity, self.size, self.head, self.episodes])
        return d

    def load_state_dict(self, d: Mapping[str, np.ndarray]) -> None:
        cap, size, head, episodes = (int(x) for x in d["meta"])
        size = min(size, self.capacity)
        for k in self.data:
            self.data[k][:size] = d[k][:size]
        for k in self.index:
            self.index[k][:size] = d[f"i_{k}"][:size]
        self.size = size
        self.head = head % self.capacity if size == self.capacity else size % self.capacity
        self.episodes = episodes
