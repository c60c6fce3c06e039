#!/usr/bin/env bash
# Sets up and runs the main job: the 50x50 gridworld (both rewards, 3 methods with their tuned
# presets, 10 seeds, paper budget), then renders the report into report/. Extra arguments go to
# `divrepro gridworld`. --preset round1: the presets of the first committed Table 1, whose runs
# this job equals on the numerics that made them (README); round 2's Table 1s (`--preset
# round2`, with `--timeouts terminal` for the paper's baseline conditions) are committed beside
# it (REPRODUCE.md, "Table 1, round 2").
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
source scripts/python.sh
divrepro gridworld --size 50 --preset round1 --runs-dir runs "$@"
divrepro report --runs-dir runs --out report
