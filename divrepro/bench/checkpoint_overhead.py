"""Steps/s of a batched gridworld cell with and without checkpointing (issue: resumable runs).

Usage: python -m divrepro.bench.checkpoint_overhead [--steps 30000] [--seeds 5] [--every 10000]
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
import time
from pathlib import Path

from divrepro.sections.base import run_cell
from divrepro.sections.gridworld import SECTION


def timed(runs: Path, steps: int, seeds: int, every: int) -> float:
    start = time.perf_counter()
    run_cell(SECTION, runs, "sparse-50", "div-dqn", list(range(seeds)), "paper", steps=steps,
             checkpoint_every=every, log=lambda m: None)
    return steps / (time.perf_counter() - start)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--steps", type=int, default=30_000)
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--every", type=int, default=10_000)
    ap.add_argument("--repeats", type=int, default=2)
    args = ap.parse_args()
    rows = []
    for label, every in (("no checkpoints", args.steps + 1), (f"every {args.every}", args.every),
                         ("every 1000", 1000)):
        rates = []
        for _ in range(args.repeats):
            tmp = Path(tempfile.mkdtemp())
            try:
                rates.append(timed(tmp, args.steps, args.seeds, every))
            finally:
                shutil.rmtree(tmp)
        rows.append((label, max(rates)))
    base = rows[0][1]
    print(f"div-dqn, sparse 50x50, {args.seeds} seeds batched, {args.steps} steps "
          f"(best of {args.repeats}); steps/s of each seed:")
    for label, rate in rows:
        print(f"  {label:>16}: {rate:8.1f} steps/s  ({100 * (1 - rate / base):+.1f}% slower)")


if __name__ == "__main__":
    main()
