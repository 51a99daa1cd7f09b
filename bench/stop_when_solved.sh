#!/usr/bin/env bash
# Stops in-process training runs once they are solved by issue 33's sustained rule, to spend the
# machine on the next runs. A row is a candidate when the mean test success of the last ROWS
# progress rows reaches THRESHOLD (a trailing mean of 3 rounds, bench/summarize.sh's sust_0.8);
# its checkpoint (checkpoints/learner.bin, written with the row) is then copied aside and scored
# over 100 fresh test episodes (`tdaher eval --episodes 100`) while the run goes on. Only if that
# score reaches THRESHOLD too does the run get SIGTERM (its rows stay in progress.csv, its last
# checkpoint in checkpoints/); otherwise it trains on and the next candidate row is judged.
# Checks every 5 s (the fast configs write a row every 20-60 s) until every run dir given has a
# progress.csv and no training process (a queued run is waited for).
#   bench/stop_when_solved.sh [--threshold 0.8] [--rows 3] RUN_DIR...
# e.g. beside bench/arms.sh:  bench/stop_when_solved.sh runs/push/relay/seed{0,1,2}
set -euo pipefail
threshold=0.8 rows=3 dirs=()
while [[ $# -gt 0 ]]; do
  case $1 in
    --threshold) threshold=$2; shift 2 ;;
    --rows) rows=$2; shift 2 ;;
    -h|--help) sed -n '2,12p' "$0"; exit 0 ;;
    *) dirs+=("${1%/}"); shift ;;
  esac
done
[[ ${#dirs[@]} -gt 0 ]] || { echo "usage: $0 [--threshold X] [--rows N] RUN_DIR..." >&2; exit 2; }

here=$(cd "$(dirname "$0")" && pwd)
bin=${TDAHER_BIN:-"$here/../build/bin/tdaher"}
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT

train_pid() {  # the `tdaher train` process writing run dir $1 (not an eval of it)
  pgrep -f -- "train .*--run-dir $1( |$)" || true
}
at_least() { awk -v a="$1" -v b="$2" 'BEGIN { exit !(a >= b - 1e-9) }'; }  # a mean of exactly 0.8 counts

declare -A judged  # run dir -> the row count of its last judged candidate
while true; do
  running=0
  for d in "${dirs[@]}"; do
    pid=$(train_pid "$d")
    [[ -n $pid || ! -f $d/progress.csv ]] && running=1
    [[ -n $pid && -f $d/progress.csv ]] || continue
    n=$(($(wc -l < "$d/progress.csv") - 1))
    [[ ${judged[$d]:-} == "$n" ]] && continue
    mean=$(tail -n +2 "$d/progress.csv" | head -n "$n" | tail -n "$rows" |
           awk -F, -v n="$rows" '{ s += $6; k++ } END { if (k == n) printf "%.6f", s / k }')
    [[ -n $mean ]] && at_least "$mean" "$threshold" || continue
    judged[$d]=$n
    sleep 2  # the row is written just before its checkpoint
    copy="$scratch/$(echo "$d" | tr / _)"
    rm -rf "$copy" && mkdir -p "$copy/checkpoints"
    cp "$d/config.yaml" "$copy/" && cp "$d/checkpoints/learner.bin" "$copy/checkpoints/"
    line=$("$bin" eval --run-dir "$copy" --episodes 100 2>&1 | tail -1 || true)
    score=$(sed -n 's/.*test success rate \([0-9.]*\).*/\1/p' <<< "$line")
    if [[ -n $score ]] && at_least "$score" "$threshold"; then
      echo "[$(date +%T)] stopping $d (pid $pid) at row $n: the mean test success of its last $rows rows is $mean and its checkpoint scores $score over 100 test episodes, both >= $threshold"
      kill "$pid" 2> /dev/null || true
      while kill -0 "$pid" 2> /dev/null; do sleep 1; done
    else
      echo "[$(date +%T)] $d row $n: the mean of its last $rows rows is $mean >= $threshold, but its checkpoint scores ${score:-?} over 100 test episodes ($line); it trains on"
    fi
  done
  [[ $running -eq 1 ]] || break
  sleep 5
done
