# Sourced by setup.sh, test.sh and reproduce.sh: sets PY, the Python to install into and run.
# The active virtual environment if there is one; otherwise the project's own .venv, made with
# python3 on first use, so a distribution's "externally managed" Python (PEP 668) is never
# written to and a machine with only `python3` works.
if [ -n "${VIRTUAL_ENV:-}" ] && [ -x "$VIRTUAL_ENV/bin/python" ]; then
  PY="$VIRTUAL_ENV/bin/python"
else
  if [ ! -x .venv/bin/python ]; then
    if ! command -v python3 >/dev/null 2>&1; then
      echo "divrepro: python3 (3.10 or newer) is needed to make .venv" >&2
      exit 1
    fi
    echo "divrepro: making the project venv in $PWD/.venv" >&2
    python3 -m venv .venv
  fi
  PY="$PWD/.venv/bin/python"
fi
export PATH="$(dirname "$PY"):$PATH"
