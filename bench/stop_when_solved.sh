#!/usr/bin/env bash
# Stops in-process training runs once they are solved, to spend the machine on the next runs:
# a run is solved when the mean test success of its last ROWS progress rows reaches THRESHOLD (the
# sustained rule, bench/summarize.sh's sust_0.8: a trailing mean of 3 rounds, decided live). It
# then gets SIGTERM (its rows so far stay in progress.csv, its last checkpoint in checkpoints/), and
# that checkpoint is scored over 100 test episodes (`tdaher eval`), printed beside the rows' mean.
# Checks every 30 s until every run dir given has a progress.csv and no training process (a queued
# run is waited for).
#   bench/stop_when_solved.sh [--threshold 0.8] [--rows 3] RUN_DIR...
# e.g. beside bench/arms.sh:  bench/stop_when_solved.sh runs/push/relay/seed{0,1,2}
set -euo pipefail
threshold=0.8 rows=3 dirs=()
while [[ $# -gt 0 ]]; do
  case $1 in
    --threshold) threshold=$2; shift 2 ;;
    --rows) rows=$2; shift 2 ;;
    -h|--help) sed -n '2,10p' "$0"; exit 0 ;;
    *) dirs+=("${1%/}"); shift ;;
  esac
done
[[ ${#dirs[@]} -gt 0 ]] || { echo "usage: $0 [--threshold X] [--rows N] RUN_DIR..." >&2; exit 2; }

here=$(cd "$(dirname "$0")" && pwd)
bin=${TDAHER_BIN:-"$here/../build/bin/tdaher"}

train_pid() {  # the `tdaher train` process writing run dir $1 (not an eval of it)
  pgrep -f -- "train .*--run-dir $1( |$)" || true
}

while true; do
  running=0
  for d in "${dirs[@]}"; do
    pid=$(train_pid "$d")
    [[ -n $pid || ! -f $d/progress.csv ]] && running=1
    [[ -n $pid && -f $d/progress.csv ]] || continue
    mean=$(tail -n +2 "$d/progress.csv" | tail -n "$rows" |
           awk -F, -v n="$rows" '{ s += $6; k++ } END { if (k == n) printf "%.3f", s / k }')
    if [[ -n $mean ]] && awk -v m="$mean" -v t="$threshold" 'BEGIN { exit !(m >= t) }'; then
      echo "[$(date +%T)] stopping $d (pid $pid): the mean test success of its last $rows rows is $mean >= $threshold"
      kill $pid
      while kill -0 "$pid" 2> /dev/null; do sleep 1; done
      score=$("$bin" eval --run-dir "$d" --episodes 100 2>&1 | tail -1 || true)
      echo "[$(date +%T)] $d: its last checkpoint over 100 test episodes: $score"
    fi
  done
  [[ $running -eq 1 ]] || break
  sleep 30
done
