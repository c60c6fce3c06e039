#!/usr/bin/env bash
# Sets up and runs the whole test suite (README's test command; .ci/run runs this).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
source scripts/python.sh
# The report test renders index.html in a real headless browser; install Debian's chromium
# where we may (root with apt-get), otherwise that one test says it skipped and why.
if ! command -v chromium >/dev/null 2>&1 && [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
  DEBIAN_FRONTEND=noninteractive apt-get install -y -q chromium >/dev/null 2>&1 \
    || echo "divrepro: could not install chromium; the browser test will skip" >&2
fi
"$PY" -m ruff check divrepro tests
set +e
# Two workers, one per core; --dist loadfile keeps each file (its module fixtures, the Ray
# head tests of test_sweep.py) in one worker, so no fixture runs twice and no two Ray heads meet.
"$PY" -m pytest tests -p no:cacheprovider -n 2 --dist loadfile
status=$?
set -e
if [ "$status" -eq 5 ]; then
  echo "pytest collected no tests: failing" >&2
  exit 1
fi
exit "$status"
