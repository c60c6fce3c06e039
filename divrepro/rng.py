"""Per-seed random streams, drawn in chunks so the hot loop pays one numpy call per chunk.

Each (seed, stream) pair owns a numpy Generator, so seed k draws the same numbers whether it
trains alone or batched with other seeds.
"""

from __future__ import annotations

from typing import Any

import numpy as np

# Stream ids: one per purpose, so changing one purpose's draws never shifts another's.
EPSILON, RANDOM_ACTION, REPLAY, NOISE, INIT = range(5)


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
        self.rngs = [np.random.default_rng([seed, stream]) for seed in seeds]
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
