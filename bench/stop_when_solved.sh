#!/usr/bin/env bash
# Stops in-process training runs once they are solved, to spend the machine on the next runs:
# a run whose last ROWS progress rows all have test_success_rate >= THRESHOLD gets SIGTERM (its
# rows so far stay in progress.csv, its last checkpoint in checkpoints/). Checks every 30 s until
# every run dir given has a progress.csv and no training process (a queued run is waited for).
#   bench/stop_when_solved.sh [--threshold 0.8] [--rows 3] RUN_DIR...
# e.g. beside bench/arms.sh:  bench/stop_when_solved.sh runs/push/relay/seed{0,1,2}
set -euo pipefail
threshold=0.8 rows=3 dirs=()
while [[ $# -gt 0 ]]; do
  case $1 in
    --threshold) threshold=$2; shift 2 ;;
    --rows) rows=$2; shift 2 ;;
    -h|--help) sed -n '2,7p' "$0"; exit 0 ;;
    *) dirs+=("${1%/}"); shift ;;
  esac
done
[[ ${#dirs[@]} -gt 0 ]] || { echo "usage: $0 [--threshold X] [--rows N] RUN_DIR..." >&2; exit 2; }

train_pid() {  # the `tdaher train` process writing run dir $1 (not an eval of it)
  pgrep -f -- "train .*--run-dir $1( |$)" || true
}

while true; do
  running=0
  for d in "${dirs[@]}"; do
    pid=$(train_pid "$d")
    [[ -n $pid || ! -f $d/progress.csv ]] && running=1
    [[ -n $pid && -f $d/progress.csv ]] || continue
    solved=$(tail -n +2 "$d/progress.csv" | tail -n "$rows" | awk -F, -v t="$threshold" '$6 >= t' | wc -l)
    if [[ $solved -ge $rows ]]; then
      echo "[$(date +%T)] stopping $d (pid $pid): its last $rows rows have test success >= $threshold"
      kill $pid
    fi
  done
  [[ $running -eq 1 ]] || break
  sleep 30
done
