#!/usr/bin/env bash
# Table 1, round 2 (REPRODUCE.md, "Table 1, round 2"): for one time-out convention
# (CONVENTION=bootstrap, the default, or terminal), first the tuning (16 settings x 3 seeds x
# the three sparse cells per method, in two lanes: Noisy-DQN alone, DQN then Div-DQN), the
# pooled choice (`divrepro tune choose`), then, once PRESETS_ROUND2 in
# divrepro/sections/gridworld.py holds the chosen presets of the convention, Table 1 itself
# (six cells, 3 methods, seeds 0-9). Every run checkpoints, so rerunning this script resumes
# where it stopped and skips finished runs; finished runs are exported into results/ as each
# step ends. STEP=tune (the default) or STEP=table. SIZES="50 100" tunes only those sizes (a
# session too short for the whole tuning runs it in parts; the pooled choice waits for all three).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
source scripts/python.sh
source scripts/lanes.sh
CONVENTION=${CONVENTION:-bootstrap}
STEP=${STEP:-tune}
SIZES=${SIZES:-50 100 200}
TUNE=runs/tune-r2-$CONVENTION
# a run exported by an earlier session (results/ is committed, runs/ is not) is finished:
# copied back, it is skipped, so a step split across sessions resumes where the last one ended
# (scripts/lanes.sh's resume_from)
if [ "$STEP" = tune ]; then
  resume_from "results/tune-r2-$CONVENTION" "$TUNE"
  R=(--reward sparse --timeouts "$CONVENTION" --runs-dir "$TUNE")
  for s in $SIZES; do R+=(--size "$s"); done
  ( divrepro tune gridworld "${R[@]}" --method noisy-dqn \
      --grid lr=1e-3,5e-4,2.5e-4,1e-4 --grid noisy_sigma0=0.1,0.25,0.5,1.0 ) & lane1=$!
  ( divrepro tune gridworld "${R[@]}" --method dqn \
      --grid lr=1e-3,5e-4,2.5e-4,1e-4 --grid exploration_fraction=0.1,0.2,0.3,0.5
    divrepro tune gridworld "${R[@]}" --method div-dqn \
      --grid lr=5e-4,1e-4 --grid exploration_fraction=0.1,0.3 \
      --setting rule=fixed,alpha_init=0.01,clip_c=0.01 \
      --setting rule=fixed,alpha_init=0.1,clip_c=0.01 \
      --setting rule=linear,alpha_init=0.1,decay_fraction=0.5,clip_c=0.01 \
      --setting rule=distance,alpha_init=1,delta=1e-3,clip_c=0.01 ) & lane2=$!
  wait_all "$lane1" "$lane2"
  if [ "$SIZES" = "50 100 200" ]; then divrepro tune choose --runs-dir "$TUNE"; fi
  divrepro export --runs-dir "$TUNE" --out "results/tune-r2-$CONVENTION"
else
  EVAL=runs/table1-r2-$CONVENTION
  resume_from "results/table1-r2-$CONVENTION" "$EVAL"
  divrepro gridworld --preset round2 --timeouts "$CONVENTION" --runs-dir "$EVAL"
  divrepro export --runs-dir "$EVAL" --out "results/table1-r2-$CONVENTION"
fi
