"""Portable over native steps/s per bench row, from scripts/numerics_bench.sh's JSON lines.

    python scripts/numerics_ratio.py results/bench_numerics_<cpu>.jsonl
"""

from __future__ import annotations

import json
import sys


def main(path: str) -> None:
    rows = [json.loads(line) for line in open(path) if line.strip()]
    key = ("bench", "method", "precision", "threads", "seeds")
    by: dict[tuple, dict[str, float]] = {}
    for r in rows:
        r["bench"] = r.get("grid") or r.get("env") or r.get("game")  # which bench made it
        k = tuple(r.get(f) for f in key)
        by.setdefault(k, {})[r["numerics"]] = r["steps_per_s"]
    print("| row | seeds | native steps/s | portable steps/s | portable / native |")
    print("|---|---|---|---|---|")
    for k, v in by.items():
        if "native" in v and "portable" in v:
            name = " ".join(str(x) for x in (k[0], k[1], k[2]) if x)
            print(f"| {name} | {k[4]} | {v['native']:,.0f} | {v['portable']:,.0f} | "
                  f"{v['portable'] / v['native']:.2f} |")


if __name__ == "__main__":
    main(sys.argv[1])
