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
mujoco() { divrepro mujoco --runs-dir runs/mujoco-r2 "$@"; }
# the lanes export as their pieces finish, one at a time (flock)
ex() { mkdir -p runs/mujoco-r2
       flock runs/mujoco-r2/.export.lock divrepro export --runs-dir runs/mujoco-r2 \
         --out results/mujoco-r2; }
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
    # SparseHalfCheetah (200K steps) is split by seeds so the lanes finish together; a
    # member equals its solo run, so the split changes no run. Each piece is exported as it
    # finishes: a session may end without warning and only commits survive.
    resume_from results/mujoco-r2 runs/mujoco-r2
    ( mujoco --task SparseHalfCheetah --seed 0 --seed 1 --seed 2 --seed 3 --seed 4; ex ) & lane1=$!
    ( mujoco --task SparseReacher --seeds 10; ex
      mujoco --task SparseHalfCheetah --seed 5 --seed 6 --seed 7 --seed 8 --seed 9; ex ) & lane2=$!
    wait "$lane1"; wait "$lane2" ;;
  dense)
    # 1M steps of 4 methods x 5 seeds is 2-3 h a task on one core, and a run's replay is too
    # big to commit, so each task runs in two pieces (seeds 0-1, then 2-4) that each finish
    # within a session, exported as they finish.
    resume_from results/mujoco-r2 runs/mujoco-r2
    dense() { mujoco --task "$1" --seed 0 --seed 1; ex
              mujoco --task "$1" --seed 2 --seed 3 --seed 4; ex; }
    ( for t in HalfCheetah Pusher Striker; do dense "$t"; done ) & lane1=$!
    ( for t in Humanoid Thrower; do dense "$t"; done ) & lane2=$!
    wait "$lane1"; wait "$lane2" ;;
esac
