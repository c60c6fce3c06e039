#!/usr/bin/env bash
# Rebuilds tables/ and figures/ from the committed run summaries: the command at the top of
# REPRODUCE.md ("Every committed table and figure is regenerated ..."), read from there so the
# two cannot drift (tests/report/test_golden.py checks the tables it writes).
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/python.sh
block=$(sed -n '/^Every committed table and figure is regenerated/,/^```$/p' REPRODUCE.md \
  | sed -n '/^```bash$/,/^```$/p' | sed '1d;$d')
eval "$block"
