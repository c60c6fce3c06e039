# Sourced by the long-run scripts (mujoco_r2.sh, freeway_r2.sh, table1_r2.sh): resuming from
# the committed exports, exporting as runs finish, and waiting on lanes. Not run on its own.

# resume_from SRC DST: copies each finished run exported under SRC (one with a result.json)
# into DST unless DST already holds it finished; copied back, a finished run is skipped. (Not
# `cp -rn`: from coreutils 9.2 it fails when it skips a file, which under `set -e` ended the
# very rerun it is there for.)
resume_from() {
  [ -d "$1" ] || return 0
  local f d
  while IFS= read -r f; do
    d=$(dirname "$f")
    if [ ! -e "$2/$d/result.json" ]; then mkdir -p "$2/$d" && cp -r "$1/$d/." "$2/$d/"; fi
  done < <(cd "$1" && find . -name result.json)
}

# export_runs RUNS OUT: `divrepro export`, one at a time where flock exists (the lanes finish
# at different times); a failed export is reported and does not end the lane that trained
export_runs() {
  local lock=()
  if command -v flock >/dev/null 2>&1; then lock=(flock "$1/.export.lock"); fi
  mkdir -p "$1"
  "${lock[@]}" divrepro export --runs-dir "$1" --out "$2" ||
    echo "divrepro: exporting $1 to $2 failed; rerun the script to export" >&2
}

# wait_all PID...: waits for every lane, then fails if any lane failed (a plain `wait "$p"`
# under `set -e` left the other lane running, unreported)
wait_all() {
  local rc=0 p
  for p in "$@"; do wait "$p" || rc=1; done
  return "$rc"
}

# check_lanes L...: the lanes a two-lane script was asked for (LANES) are 0 and/or 1, at least
# one, each once (a lane asked for twice would train its runs twice over, one waiting on the
# other's lock)
check_lanes() {
  if [ "$#" -eq 0 ] || [ "$#" -gt 2 ] || { [ "$#" -eq 2 ] && [ "$1" = "$2" ]; }; then
    echo "divrepro: LANES takes \"0\", \"1\" or \"0 1\", not \"$*\"" >&2; exit 2
  fi
  local l
  for l in "$@"; do
    case "$l" in 0|1) ;; *) echo "divrepro: LANES takes 0 and/or 1, not \"$l\"" >&2; exit 2;; esac
  done
}

# run_lanes FN ARG...: runs `FN LANE ARG...` in the background for each lane LANES names (by
# default "0 1", one process per core; check_lanes), then waits for all of them (wait_all)
run_lanes() {
  local fn=$1 l lanes pids=()
  shift
  read -ra lanes <<< "${LANES:-0 1}"
  check_lanes "${lanes[@]}"
  for l in "${lanes[@]}"; do ( "$fn" "$l" "$@" ) & pids+=($!); done
  wait_all "${pids[@]}"
}
