"""Per-seed random streams, drawn in chunks so the hot loop pays one numpy call per chunk.

Each (seed, stream) pair owns a numpy Generator, so seed k draws the same numbers whether it
trains alone or batched with other seeds.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import numpy as np
import torch

# Stream ids: one per purpose, so changing one purpose's draws never shifts another's.
# A stream is numpy's default_rng([seed, id]) (:func:`numpy_stream`), or torch's generator seeded
# seed * 1_000_003 + id (:func:`torch_stream`); every learner draws from these and nothing else.
EPSILON, RANDOM_ACTION, REPLAY, NOISE, INIT = range(5)
# The largest seed: torch's generator seed (seed * 1_000_003 + id) must fit 64 bits, and the
# env reset seeds (seed + 1000 x updates, ALE's included) 31 bits over a paper budget.
MAX_SEED = 1_000_000_000
PERTURB = NOISE + 10  # parameter-noise perturbations (DDPG)
CRITIC_INIT = INIT + 100  # DDPG's critic weights, apart from the actor's


def numpy_stream(seed: int, stream: int) -> np.random.Generator:
    """Seed ``seed``'s numpy generator for the purpose ``stream``."""
    return np.random.default_rng([seed, stream])


def torch_stream_seed(seed: int, stream: int) -> int:
    """The integer that seeds seed ``seed``'s torch generator for ``stream``."""
    return seed * 1_000_003 + stream


def torch_stream(seed: int, stream: int) -> torch.Generator:
    """Seed ``seed``'s torch generator for the purpose ``stream``."""
    return torch.Generator().manual_seed(torch_stream_seed(seed, stream))


@contextmanager
def torch_init(seed: int, stream: int = INIT) -> Iterator[None]:
    """Build modules whose default initialisers draw from torch's global generator (the CNNs)
    from seed ``seed``'s ``stream`` instead, leaving the global generator as it was."""
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(torch_stream_seed(seed, stream))
        yield


class SeedStreams:
    """Per-step draws of a fixed ``shape`` for each seed: :meth:`next` returns (E, *shape)."""

    def __init__(
        self,
        seeds: list[int],
        stream: int,
        shape: tuple[int, ...],
        kind: str = "uniform",
        chunk: int = 1024,
    ) -> None:
        if kind not in ("uniform", "normal"):
            raise ValueError(f"kind must be 'uniform' or 'normal', got {kind!r}")
        self.rngs = [numpy_stream(seed, stream) for seed in seeds]
        self.shape, self.kind, self.chunk = shape, kind, chunk
        self._buf = np.empty((len(seeds), chunk, *shape), dtype=np.float32)
        self._pos = chunk

    def _refill(self) -> None:
        for k, rng in enumerate(self.rngs):
            size = (self.chunk, *self.shape)
            if self.kind == "uniform":
                self._buf[k] = rng.random(size, dtype=np.float32)
            else:
                self._buf[k] = rng.standard_normal(size, dtype=np.float32)
        self._pos = 0

    def next(self) -> np.ndarray:
        if self._pos == self.chunk:
            self._refill()
        out = self._buf[:, self._pos]
        self._pos += 1
        return out

    def state(self) -> dict[str, Any]:
        return {
            "rngs": [rng.bit_generator.state for rng in self.rngs],
            "buf": self._buf.copy(),
            "pos": self._pos,
        }

    def load_state(self, state: dict[str, Any]) -> None:
        for rng, s in zip(self.rngs, state["rngs"]):
            rng.bit_generator.state = s
        self._buf[...] = state["buf"]
        self._pos = state["pos"]


def seed_state(streams: dict[str, SeedStreams]) -> dict[str, Any]:
    """The per-seed part of named streams' state, for a checkpoint's ``per_seed``."""
    return {name: {"rngs": st["rngs"], "buf": st["buf"]}
            for name, st in ((n, s.state()) for n, s in streams.items())}


def shared_state(streams: dict[str, SeedStreams]) -> dict[str, Any]:
    """The part all seeds share (the chunk position), for a checkpoint's ``shared``."""
    return {"stream_pos": {name: s.state()["pos"] for name, s in streams.items()}}


def load_state(streams: dict[str, SeedStreams], per_seed: dict[str, Any],
               shared: dict[str, Any]) -> None:
    for name, stream in streams.items():
        stream.load_state({**per_seed["streams"][name], "pos": shared["stream_pos"][name]})
