#!/usr/bin/env bash
# The bench of issue 28's DDPG bisect: make a git worktree of each commit at /tmp/wt-<commit> first
# (git worktree add -f /tmp/wt-<commit> <commit>); output in results/bench_ddpg_bisect_epyc.txt.
# DDPG bench per commit, sequential, one core; HEAD from the main checkout.
for c in 25ab007 e1bcd82 e939048 626a933 HEAD 25ab007 HEAD; do
  if [ "$c" = HEAD ]; then root=/work/main; else root=/tmp/wt-$c; fi
  cd "$root"
  PYTHONPATH="$root" /work/main/.venv/bin/python -m divrepro.cli.app bench mujoco \
    --method ddpg-ou --method ddpg-div-dis --seeds 1 --no-sb3 --json 2>/dev/null \
    | /work/main/.venv/bin/python -c "import json,sys; [print('$c', json.loads(l)['method'], json.loads(l)['steps_per_s'], flush=True) for l in sys.stdin if l.startswith('{')]"
done
