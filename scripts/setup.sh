#!/usr/bin/env bash
# Installs divrepro and its dependencies (torch 2.13.0 first, see README) into the active venv, or
# into the project's .venv, made on first use (scripts/python.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
# one install into this checkout at a time: two scripts started together (a MuJoCo lane
# beside a Freeway lane) would otherwise race pip over the same venv, and the loser fails
# halfway (the lock file is the checkout's, so other checkouts do not wait)
exec 9>.setup.lock
if command -v flock >/dev/null 2>&1; then flock 9; fi
source scripts/python.sh
"$PY" -m pip install -q --upgrade pip >/dev/null 2>&1 || true
if ! "$PY" -c "import torch" >/dev/null 2>&1; then
  # pinned to the build this was made with; where pip finds a CPU wheel of it (as on the
  # 2-core machine this was developed on) it takes that one, while plain PyPI on Linux has
  # only the multi-GB CUDA build: set PIP_EXTRA_INDEX_URL=https://download.pytorch.org/whl/cpu
  "$PY" -m pip install -q "torch==2.13.0"
fi
"$PY" -m pip install -q -e ".[test]"
echo "divrepro: installed into $(dirname "$(dirname "$PY")") ($("$PY" -m divrepro.cli.app --version));" \
  "run it as $(dirname "$PY")/divrepro or activate that venv" >&2
