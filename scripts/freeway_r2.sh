#!/usr/bin/env bash
# Freeway, round 2 (REPRODUCE.md, "Freeway, round 2"): Div-A2C (Pro) and (Rea), seeds 0-4, and
# A2C seeds 3-4 (its seeds 0-2 are round 1's), 1M agent steps at fp32 on the CPU, in two
# lanes (one process per core). Every run checkpoints every 100K steps, so rerunning this
# script resumes where it stopped and skips finished runs; each finished run is exported into
# results/freeway-r2/ as it finishes.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
source scripts/python.sh
RUNS=${RUNS:-runs/freeway-r2}
# a run exported by an earlier session (results/ is committed, runs/ is not) is finished:
# copied back, it is skipped
if [ -d results/freeway-r2 ]; then mkdir -p "$RUNS" && cp -rn results/freeway-r2/. "$RUNS/"; fi
# each run is exported as it finishes, one export at a time: a session may end without warning
ex() { mkdir -p "$RUNS"
       flock "$RUNS/.export.lock" divrepro export --runs-dir "$RUNS" --out results/freeway-r2; }
run() {
  divrepro atari --game Freeway --method "$1" --seed "$2" --steps 1000000 --precision fp32 \
    --device cpu --runs-dir "$RUNS" --checkpoint-every 100000
  ex
}
# Pro and Rea alternate seed by seed, so one lane alone (LANES="0" beside other work on the
# other core) grows both arms together; with two lanes, lane 0 takes Pro and lane 1 Rea
order=()
for k in 0 1 2 3 4; do order+=("div-a2c-pro:$k" "div-a2c-rea:$k"); done
order+=("a2c:3" "a2c:4")
lane() { local step=$2
         for ((i = $1; i < ${#order[@]}; i += step)); do
           run "${order[i]%%:*}" "${order[i]#*:}"; done; }
lanes=(${LANES:-0 1})
pids=()
if [ "${#lanes[@]}" -eq 1 ]; then ( lane 0 1 ) & pids+=($!)
else for l in "${lanes[@]}"; do ( lane "$l" 2 ) & pids+=($!); done; fi
for p in "${pids[@]}"; do wait "$p"; done
