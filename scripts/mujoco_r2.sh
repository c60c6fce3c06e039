#!/usr/bin/env bash
# MuJoCo, round 2 (REPRODUCE.md, "MuJoCo, round 2"), on the baselines network: STEP=tune (the
# default) runs the tuning grids (6 settings x 3 seeds on SparseReacher and SparseHalfCheetah
# per method) in two lanes, then the protocol's choice (`divrepro tune choose --section
# mujoco`); STEP=tune-dis round 2b's grid for Div-DDPG (Dis), delta on D's measured scale
# (REPRODUCE.md, "MuJoCo, round 2b"); STEP=sparse the evaluation on the sparse tasks (seeds
# 0-9) and STEP=dense Fig. 5's dense panels at 1M steps (seeds 0-4; STEP=humanoid its Humanoid
# panel, each cell split across the two cores), both once the round-2
# presets are in PRESETS["baselines"] of divrepro/sections/mujoco.py. Resumable: rerun to
# continue.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
source scripts/python.sh
source scripts/lanes.sh
STEP=${STEP:-tune}
# a run exported by an earlier session (results/ is committed, runs/ is not) is finished:
# copied back, it is skipped, so a step split across sessions resumes where the last one ended
# NUMERICS=portable before a call passes --numerics portable (the Humanoid panel)
mujoco() { divrepro ${NUMERICS:+--numerics "$NUMERICS"} mujoco --runs-dir runs/mujoco-r2 "$@"; }
# the lanes export as their pieces finish, one at a time (scripts/lanes.sh)
ex() { export_runs runs/mujoco-r2 results/mujoco-r2; }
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
    wait_all "$lane1" "$lane2"
    divrepro tune choose --runs-dir runs/tune-mujoco-r2 --section mujoco
    divrepro export --runs-dir runs/tune-mujoco-r2 --out results/tune-mujoco-r2 ;;
  tune-dis)
    resume_from results/tune-mujoco-r2b runs/tune-mujoco-r2b
    divrepro tune mujoco --task SparseReacher --task SparseHalfCheetah \
      --runs-dir runs/tune-mujoco-r2b --method ddpg-div-dis \
      --grid clip_c=0.2,1.0 --grid delta=0.5,1.0,2.0
    divrepro tune choose --runs-dir runs/tune-mujoco-r2b --section mujoco
    divrepro export --runs-dir runs/tune-mujoco-r2b --out results/tune-mujoco-r2b ;;
  sparse)
    # Each (task, method) trains its 10 seeds as one ensemble; the lanes take one baseline and
    # one Div-DDPG variant of each task (about an hour each on the 2 cores), and each cell is
    # exported as it finishes: a session may end without warning and only commits survive.
    resume_from results/mujoco-r2 runs/mujoco-r2
    cell() { mujoco --task "$1" --method "$2" --seeds 10; ex; }
    ( cell SparseHalfCheetah ddpg-ou; cell SparseHalfCheetah ddpg-div-dis
      cell SparseReacher ddpg-param; cell SparseReacher ddpg-div-linear ) & lane1=$!
    ( cell SparseHalfCheetah ddpg-param; cell SparseHalfCheetah ddpg-div-linear
      cell SparseReacher ddpg-ou; cell SparseReacher ddpg-div-dis ) & lane2=$!
    wait_all "$lane1" "$lane2" ;;
  dense)
    # Each (task, method) trains seeds 0-4 as one ensemble, about an hour on one core for
    # HalfCheetah (a run's replay is too big to commit, so a cell must finish within a
    # session); the lanes take the cells in turn and export each as it finishes.
    resume_from results/mujoco-r2 runs/mujoco-r2
    cells=()
    # Humanoid is STEP=humanoid, below: two of its cells do not fit in memory at once
    for t in HalfCheetah Pusher Thrower Striker; do
      for m in ddpg-ou ddpg-param ddpg-div-dis ddpg-div-linear; do cells+=("$t:$m"); done
    done
    # (checkpoints every 100K steps, not 10K: a seed's checkpoint grows to about 200 MB, and
    # the default wrote five of them every ~30 s of a HalfCheetah cell; runs/ does not outlive
    # a session, so checkpoints only guard against a crash within one)
    lane() { for ((k = $1; k < ${#cells[@]}; k += 2)); do
               mujoco --task "${cells[k]%%:*}" --method "${cells[k]#*:}" --seeds 5 \
                 --checkpoint-every 100000; ex; done; }
    # LANES="0" (or "1") runs one lane's cells only, beside other work on the other core
    run_lanes lane ;;
  humanoid)
    # Fig. 5 (a). A Humanoid seed's replay holds 2.9 GB at 1M steps (348-dim observations), so
    # one cell of 5 seeds (14 GB) is what the 24 GiB machine holds, and two cells at once would
    # not fit. So each cell is split across the cores instead: lane 0 trains seeds 0-2 and
    # lane 1 seeds 3-4, method after method; at any time the lanes hold 5 seeds between them.
    # Under portable numerics a member equals its run alone (tests/cli/test_cli.py), so the
    # split gives the bits one ensemble of 5 would; natively it does not on every CPU (members
    # 3-4 of a Humanoid ensemble parted from their solo runs on the AMD EPYC 25/1: MKL's native
    # products round by alignment), hence --numerics portable for this panel. Humanoid's steps
    # cost about 2.5x a half-cheetah's (round 1's short runs): each half of a cell wants a
    # session to itself from its start.
    # No checkpoint within a run (--checkpoint-every 1000000): writing one materialises every
    # seed's whole 1M-row replay and copies it (a 2-seed process went from 0.4 to 12.6 GB at
    # its first checkpoint, and the two halves were killed for memory at 100K steps on
    # 2026-12-22); runs/ does not outlive a session anyway. Ctrl-C still writes one.
    resume_from results/mujoco-r2 runs/mujoco-r2
    half() { local m seeds
             if [ "$1" = 0 ]; then seeds=(--seed 0 --seed 1 --seed 2); else seeds=(--seed 3 --seed 4); fi
             for m in ddpg-ou ddpg-param ddpg-div-dis ddpg-div-linear; do
               NUMERICS=portable mujoco --task Humanoid --method "$m" "${seeds[@]}" \
                 --checkpoint-every 1000000; ex
             done; }
    run_lanes half ;;
  *) echo "divrepro: STEP is tune, tune-dis, sparse, dense or humanoid, not \"$STEP\"" >&2; exit 2 ;;
esac
