#!/usr/bin/env bash
# MuJoCo, round 2 (REPRODUCE.md, "MuJoCo, round 2"), on the baselines network: STEP=tune (the
# default) runs the tuning grids (6 settings x 3 seeds on SparseReacher and SparseHalfCheetah
# per method) in two lanes, then the protocol's choice (`divrepro tune choose --section
# mujoco`); STEP=sparse the evaluation on the sparse tasks (seeds 0-9) and STEP=dense Fig. 5's
# dense panels at 1M steps (seeds 0-4), both once the round-2 presets are in
# PRESETS["baselines"] of divrepro/sections/mujoco.py. Resumable: rerun to continue.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
source scripts/python.sh
STEP=${STEP:-tune}
# a run exported by an earlier session (results/ is committed, runs/ is not) is finished:
# copied back, it is skipped, so a step split across sessions resumes where the last one ended
resume_from() { if [ -d "$1" ]; then mkdir -p "$2" && cp -rn "$1/." "$2/"; fi; }
case "$STEP" in
  tune)
    resume_from results/tune-mujoco-r2 runs/tune-mujoco-r2
    T=(--task SparseReacher --task SparseHalfCheetah --runs-dir runs/tune-mujoco-r2)
    ( divrepro tune mujoco "${T[@]}" --method ddpg-ou --grid ou_sigma=0.1,0.2,0.3,0.5,0.7,1.0
      divrepro tune mujoco "${T[@]}" --method ddpg-div-dis \
        --grid clip_c=0.01,0.05,0.2 --grid delta=0.02,0.1 ) & lane1=$!
    ( divrepro tune mujoco "${T[@]}" --method ddpg-param \
        --grid param_delta=0.05,0.1,0.2,0.3,0.5,1.0
      divrepro tune mujoco "${T[@]}" --method ddpg-div-linear \
        --grid clip_c=0.01,0.05,0.2 --grid alpha_init=0.1,1 ) & lane2=$!
    wait "$lane1"; wait "$lane2"
    divrepro tune choose --runs-dir runs/tune-mujoco-r2 --section mujoco
    divrepro export --runs-dir runs/tune-mujoco-r2 --out results/tune-mujoco-r2 ;;
  sparse)
    resume_from results/mujoco-r2 runs/mujoco-r2
    ( divrepro mujoco --task SparseReacher --seeds 10 --runs-dir runs/mujoco-r2 ) & lane1=$!
    ( divrepro mujoco --task SparseHalfCheetah --seeds 10 --runs-dir runs/mujoco-r2 ) & lane2=$!
    wait "$lane1"; wait "$lane2"
    divrepro export --runs-dir runs/mujoco-r2 --out results/mujoco-r2 ;;
  dense)
    resume_from results/mujoco-r2 runs/mujoco-r2
    ( for t in HalfCheetah Pusher Striker; do
        divrepro mujoco --task "$t" --seeds 5 --runs-dir runs/mujoco-r2; done ) & lane1=$!
    ( for t in Humanoid Thrower; do
        divrepro mujoco --task "$t" --seeds 5 --runs-dir runs/mujoco-r2; done ) & lane2=$!
    wait "$lane1"; wait "$lane2"
    divrepro export --runs-dir runs/mujoco-r2 --out results/mujoco-r2 ;;
esac
