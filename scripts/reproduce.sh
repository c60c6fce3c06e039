#!/usr/bin/env bash
# Sets up and runs the main job: the 50x50 gridworld (both rewards, 3 methods with their tuned
# presets, 10 seeds, paper budget), then renders the report into report/. Extra arguments go to
# `divrepro gridworld`.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
source scripts/python.sh
divrepro gridworld --size 50 --runs-dir runs "$@"
divrepro report --runs-dir runs --out report
