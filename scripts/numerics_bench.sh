#!/usr/bin/env bash
# The cost of portable numerics (issue 27): each bench native, then at once portable, one JSON
# object per row with a "numerics" field (the two modes of a bench run back to back, so they
# see the same machine load).
# Usage: bash scripts/numerics_bench.sh > results/numerics/bench_<cpu>.jsonl
# Then:  python scripts/numerics_ratio.py results/numerics/bench_<cpu>.jsonl
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/python.sh
D="$(dirname "$PY")/divrepro"
tag() { "$PY" -c "import json,sys; [print(json.dumps({**json.loads(l), 'numerics': '$1'}), flush=True) for l in sys.stdin if l.startswith('{')]"; }
for mode in native portable; do
  "$D" --numerics "$mode" bench gridworld --method dqn --method div-dqn --seeds 1 --seeds 16 \
    --no-sb3 --json | tag "$mode"
done
for mode in native portable; do
  "$D" --numerics "$mode" bench mujoco --method ddpg-ou --method ddpg-div-dis --seeds 1 \
    --seeds 3 --no-sb3 --json | tag "$mode"
done
for mode in native portable; do
  "$D" --numerics "$mode" bench atari --method dqn --method a2c --method div-a2c-rea \
    --precision fp32 --device cpu --no-sb3 --json | tag "$mode"
done
