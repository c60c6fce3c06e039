"""Peak memory of the Atari DQN replay at a given capacity (default 1M transitions).

Fills a FrameReplay with random 84x84 frames (every page written, so the resident size is
real), samples batches from it, and prints the replay's array sizes and the process's peak RSS.
Run: python -m divrepro.bench.atari_replay_memory [capacity]
"""

from __future__ import annotations

import resource
import sys
import time

import numpy as np

from divrepro.core.frame_replay import FrameReplay


def main(capacity: int = 1_000_000) -> None:
    rng = np.random.default_rng(0)
    rb = FrameReplay(capacity, (84, 84), stack=4, n_actions=18)
    block = rng.integers(0, 255, size=(4096, 84, 84), dtype=np.uint8)
    q = np.zeros(18, dtype=np.float32)
    start = time.perf_counter()
    obs = np.zeros((4, 84, 84), dtype=np.uint8)
    for t in range(capacity):
        obs[-1] = block[t % len(block)]
        rb.add_state(obs, first=t % 2000 == 0)
        rb.record(t % 18, 0.0, t % 2000 == 1999, q)
    filled = time.perf_counter() - start
    start = time.perf_counter()
    for _ in range(200):
        rb.sample(rng, 32)
    sample_ms = (time.perf_counter() - start) / 200 * 1000
    arrays = {k: v.nbytes for k, v in rb.state().items() if isinstance(v, np.ndarray)}
    peak_gb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024**2  # KiB -> GiB
    print(f"capacity {capacity:,} transitions; filled in {filled:.0f} s")
    for k, v in arrays.items():
        print(f"  {k:10s} {v / 1e9:8.3f} GB")
    print(f"  total      {sum(arrays.values()) / 1e9:8.3f} GB")
    print(f"peak RSS {peak_gb:.2f} GiB; sampling a batch of 32 (both stacks) {sample_ms:.2f} ms")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 1_000_000)
