#!/usr/bin/env bash
# Freeway, round 2 (REPRODUCE.md, "Freeway, round 2"): Div-A2C (Pro) and (Rea), seeds 0-4, and
# A2C seeds 3-4 (its seeds 0-2 are round 1's), 1M agent steps at fp32 on the CPU. Every run
# checkpoints every 100K steps, so rerunning this script resumes where it stopped and skips
# finished runs (those already exported too); each is exported into results/freeway-r2/ as it
# finishes. Two lanes by default (one process per core): lane 0 Pro's seeds then A2C seed 3,
# lane 1 Rea's then A2C seed 4; LANES="0" (or "1") runs one of them, as in mujoco_r2.sh.
# ONE_LANE=1 runs all twelve in one lane, Pro and Rea alternating seed by seed, so that one
# core beside other work grows both arms together.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
source scripts/python.sh
source scripts/lanes.sh
RUNS=${RUNS:-runs/freeway-r2}
resume_from results/freeway-r2 "$RUNS"
run() {
  divrepro atari --game Freeway --method "$1" --seed "$2" --steps 1000000 --precision fp32 \
    --device cpu --runs-dir "$RUNS" --checkpoint-every 100000
  export_runs "$RUNS" results/freeway-r2
}
order=()
for k in 0 1 2 3 4; do order+=("div-a2c-pro:$k" "div-a2c-rea:$k"); done
order+=("a2c:3" "a2c:4")
# lane FIRST STEP: the runs FIRST, FIRST + STEP, ... of the order above
lane() { local i
         for ((i = $1; i < ${#order[@]}; i += $2)); do
           run "${order[i]%%:*}" "${order[i]#*:}"; done; }
if [ "${ONE_LANE:-0}" = 1 ]; then
  lane 0 1
else
  run_lanes lane 2
fi
