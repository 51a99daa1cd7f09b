#!/usr/bin/env bash
# The in-process trainer on 1, 2, ... threads, measured in one run of this script: FetchPush with
# the default config (8 workers x 2 episodes per cycle, 40 updates of batch 2048, 10 test episodes
# per worker), each setting run REPS times, alternating, and the median wall time printed per
# thread count with its ratio to the first count:
#  - "rollouts": 10 cycles with no gradient steps (train.batches_per_cycle=0), rollout threads
#    only: the workers' episodes, the normaliser and the test episodes;
#  - "epoch": CYCLES cycles (default 50: a whole 40,000-step epoch) with train.rollout_threads and
#    ddpg.threads (the learner's batch slices) both set to the count.
# A fixed count gives the same rows every time and the rollout threads never change them
# (LockstepTrainerTest checks both); this script only times.
#   bench/threads.sh [THREADS...]      (default: 1 2)   REPS=2, CYCLES=50 by default
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
bin=${TDAHER_BIN:-"$here/../build/bin/tdaher"}
config="$here/../config/fetch_push.yaml"
threads=("${@:-1}")
[ $# -gt 0 ] || threads=(1 2)
reps=${REPS:-2}
cycles=${CYCLES:-50}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
wall() {  # cycles extra-sets...: prints the run's wall seconds
  local c=$1
  shift
  "$bin" train --config "$config" --inproc --run-dir "$tmp/run" --set train.epochs=1 --set train.cycles_per_epoch="$c" \
    "$@" > /dev/null
  awk -F, 'NR == 2 { print $5 }' "$tmp/run/progress.csv"
  rm -rf "$tmp/run"
}
median() { sort -g | awk '{ v[NR] = $1 } END { print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }
echo "FetchPush, default config; $(nproc) cores; $reps reps each, alternating"
for what in rollouts epoch; do
  for ((r = 0; r < reps; r++)); do
    for t in "${threads[@]}"; do
      if [ "$what" = rollouts ]; then
        wall 10 --set train.batches_per_cycle=0 --set train.rollout_threads="$t" >> "$tmp/$what.$t"
      else
        wall "$cycles" --set train.rollout_threads="$t" --set ddpg.threads="$t" >> "$tmp/$what.$t"
      fi
    done
  done
  base=$(median < "$tmp/$what.${threads[0]}")
  label="10 cycles, no updates"
  [ "$what" = epoch ] && label="$cycles cycles"
  for t in "${threads[@]}"; do
    m=$(median < "$tmp/$what.$t")
    printf "%-8s (%s) threads=%-3s median %7.2f s  (runs: %s)  speed-up vs %s thread(s): %.2fx\n" "$what" "$label" "$t" "$m" \
      "$(tr '\n' ' ' < "$tmp/$what.$t")" "${threads[0]}" "$(awk -v a="$base" -v b="$m" 'BEGIN { print a / b }')"
  done
done
