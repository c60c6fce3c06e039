"""Reference returns on Fig. 5's tasks (divrepro/envs/reference.py): the do-nothing policy and
uniform random actions, over reset seeds 0..N-1; one line per (task, policy), and with --out a
JSON file of the same figures.

    python scripts/reference_returns.py --task Striker --task Thrower --task Pusher \
        --out results/reference/mujoco_returns.json
"""

from __future__ import annotations

import argparse
from pathlib import Path

import gymnasium as gym
import numpy as np

import divrepro.envs  # noqa: F401  (registers divrepro/Thrower-v0 and divrepro/Striker-v0)
from divrepro.core.numerics import record
from divrepro.envs.reference import POLICIES, reference_returns, write_references
from divrepro.sections.mujoco import TASKS


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", action="append", choices=sorted(TASKS), required=True)
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--out", type=Path)
    args = parser.parse_args()
    table: dict[str, dict[str, dict[str, float]]] = {}
    for task in args.task:
        env = gym.make(TASKS[task])
        for policy in POLICIES:
            rs = reference_returns(env, policy, args.episodes)
            row = {"mean": float(np.mean(rs)), "median": float(np.median(rs)),
                   "min": float(rs.min()), "max": float(rs.max()), "episodes": args.episodes}
            table.setdefault(task, {})[policy] = row
            print(f"{task} {policy}: mean {row['mean']:.1f}, median {row['median']:.1f}, range "
                  f"{row['min']:.1f} to {row['max']:.1f} ({args.episodes} episodes, reset seeds "
                  f"0-{args.episodes - 1})")
        env.close()
    if args.out:
        write_references(args.out, table, record())


if __name__ == "__main__":
    main()
