#!/usr/bin/env bash
# The in-process trainer's rollout threads (train.rollout_threads), measured in one run of this
# script: FetchPush with the default config (8 workers x 2 episodes per cycle, 10 test episodes
# per worker), each setting run REPS times, alternating, and the median wall time printed per
# thread count with its ratio to 1 thread:
#  - "rollouts": 10 cycles with no gradient steps (train.batches_per_cycle=0): the workers'
#    episodes, the normaliser and the test episodes only — what the threads run in parallel;
#  - "epoch": 10 cycles of the default config (40 updates of batch 2048 each), i.e. a fifth of an
#    epoch, where the single-threaded learner takes most of the time.
# The rows must not depend on the thread count (LockstepTrainerTest checks that); this script
# only times.
#   bench/rollout_threads.sh [THREADS...]      (default: 1 2)   REPS=3 by default
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
bin=${TDAHER_BIN:-"$here/../build/bin/tdaher"}
config="$here/../config/fetch_push.yaml"
threads=("${@:-1}")
[ $# -gt 0 ] || threads=(1 2)
reps=${REPS:-3}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
wall() {  # threads extra-sets...: prints the run's wall seconds
  local t=$1
  shift
  "$bin" train --config "$config" --inproc --run-dir "$tmp/run" --set train.epochs=1 --set train.cycles_per_epoch=10 \
    --set train.rollout_threads="$t" "$@" > /dev/null
  awk -F, 'NR == 2 { print $5 }' "$tmp/run/progress.csv"
  rm -rf "$tmp/run"
}
median() { sort -g | awk '{ v[NR] = $1 } END { print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }
echo "FetchPush, 10 cycles of 8 workers x 2 episodes + 80 test episodes; $(nproc) cores; $reps reps each, alternating"
for what in rollouts epoch; do
  sets=()
  [ "$what" = rollouts ] && sets=(--set train.batches_per_cycle=0)
  for ((r = 0; r < reps; r++)); do
    for t in "${threads[@]}"; do wall "$t" "${sets[@]}" >> "$tmp/$what.$t"; done
  done
  base=$(median < "$tmp/$what.${threads[0]}")
  for t in "${threads[@]}"; do
    m=$(median < "$tmp/$what.$t")
    printf "%-8s rollout_threads=%-3s median %7.2f s  (runs: %s)  speed-up vs %s thread(s): %.2fx\n" "$what" "$t" "$m" \
      "$(tr '\n' ' ' < "$tmp/$what.$t")" "${threads[0]}" "$(awk -v a="$base" -v b="$m" 'BEGIN { print a / b }')"
  done
done
