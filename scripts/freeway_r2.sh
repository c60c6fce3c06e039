#!/usr/bin/env bash
# Freeway, round 2 (REPRODUCE.md, "Freeway, round 2"): Div-A2C (Pro) and (Rea), seeds 0-4, and
# A2C seeds 3-4 (its seeds 0-2 are round 1's), 1M agent steps at fp32 on the CPU, in two
# lanes (one process per core). Every run checkpoints every 100K steps, so rerunning this
# script resumes where it stopped and skips finished runs; the finished runs are exported into
# results/freeway-r2/ at the end.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
source scripts/python.sh
RUNS=${RUNS:-runs/freeway-r2}
run() {
  divrepro atari --game Freeway --method "$1" --seed "$2" --steps 1000000 --precision fp32 \
    --device cpu --runs-dir "$RUNS" --checkpoint-every 100000
}
( for k in 0 1 2 3 4; do run div-a2c-pro "$k"; done; run a2c 3 ) & lane1=$!
( for k in 0 1 2 3 4; do run div-a2c-rea "$k"; done; run a2c 4 ) & lane2=$!
wait "$lane1"
wait "$lane2"
divrepro export --runs-dir "$RUNS" --out results/freeway-r2
