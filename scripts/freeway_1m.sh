#!/usr/bin/env bash
# Issue 13's Freeway test at 1M agent steps (REPRODUCE.md, "Freeway at 1M agent steps"): A2C,
# Div-A2C (Rea) and Div-A2C (Pro), seeds 0-2, bf16 by default, in two lanes (one process per
# core; each run uses one torch thread). Every run checkpoints every 100K steps, so rerunning
# this script resumes where it stopped and skips finished runs. At the end the finished runs
# are exported into results/freeway-1m/, which the report command in REPRODUCE.md reads.
# PRECISION=fp32 on a CPU without bf16 instructions (AVX2 only), where bf16 is emulated and
# about 7x slower: the committed Rea seed 2 and the three Pro seeds ran so (REPRODUCE.md says
# which run used which precision).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
source scripts/python.sh
RUNS=${RUNS:-runs/freeway-1m}
PRECISION=${PRECISION:-bf16}
run() {
  divrepro atari --game Freeway --method "$1" --seed "$2" --steps 1000000 --precision "$PRECISION" \
    --device cpu --runs-dir "$RUNS" --checkpoint-every 100000
}
# the order the committed runs were made in: A2C and Rea first (the Rea term is active on
# Freeway; Pro's is not until an episode scores), Pro last
( run a2c 0; run div-a2c-rea 1; run a2c 2; run div-a2c-pro 1 ) & lane1=$!
( run div-a2c-rea 0; run a2c 1; run div-a2c-rea 2; run div-a2c-pro 0; run div-a2c-pro 2 ) & lane2=$!
wait "$lane1"
wait "$lane2"
divrepro export --runs-dir "$RUNS" --out results/freeway-1m
