#!/usr/bin/env bash
# Trains several arms (named sets of --set overrides of one config) for several seeds, JOBS runs
# at a time (one process per run: use as many as cores), then summarises each arm.
#   bench/arms.sh OUT CONFIG "SEEDS" JOBS ARMS_FILE
# ARMS_FILE has one arm per line, "name: key=value key=value ..." (blank lines and # comments
# skipped). Each run writes OUT/name/seedN/{config.yaml,progress.csv,checkpoints/} and
# OUT/name/seedN.log (appended to). A run whose folder holds a checkpoint is resumed where it stopped
# (`train --resume`, bit for bit the same rows with the same binary; a finished run ends at once);
# a folder without one (stopped in its first epoch) is started again.
# e.g. bench/arms.sh runs/exp/push_fast config/fetch_push.yaml "0 1" 2 bench/arms/push_fast.txt
set -euo pipefail
out=$1 config=$2 seeds=$3 jobs=$4 arms=$5
here=$(cd "$(dirname "$0")" && pwd)
bin=${TDAHER_BIN:-"$here/../build/bin/tdaher"}
mkdir -p "$out"
queue=$(mktemp)
trap 'rm -f "$queue"' EXIT
grep -v '^\s*\(#\|$\)' "$arms" | while IFS= read -r line; do
  for s in $seeds; do printf '%s\t%s\n' "$s" "$line" >> "$queue"; done
done

run_one() {  # "seed<TAB>name: settings"
  local seed=${1%%$'\t'*} rest=${1#*$'\t'}
  local name=${rest%%:*} settings=${rest#*:}
  local dir="$out/$name/seed$seed" args=()
  for kv in $settings; do args+=(--set "$kv"); done
  mkdir -p "$out/$name"
  local mode=start resume=()
  if [[ -e "$dir/checkpoints/trainer.bin" || -e "$dir/checkpoints/trainer.bin.prev" ]]; then
    mode=resume resume=(--resume)
  elif [[ -e "$dir" ]]; then
    rm -rf "$dir"  # stopped before its first checkpoint: nothing to keep
  fi
  echo "[$(date +%T)] $mode $name seed $seed"
  "$bin" train --config "$config" --inproc --run-dir "$dir" "${resume[@]}" --set seed="$seed" --set train.rollout_threads=1 \
    "${args[@]}" >> "$dir.log" 2>&1 || echo "[$(date +%T)] $name seed $seed failed: see $dir.log"
  echo "[$(date +%T)] end    $name seed $seed"
}
export -f run_one
export out config bin
tr '\n' '\0' < "$queue" | xargs -0 -P "$jobs" -I{} bash -c 'run_one "$1"' _ {}
grep -v '^\s*\(#\|$\)' "$arms" | while IFS= read -r line; do
  name=${line%%:*}
  "$here/summarize.sh" "$out/$name"/seed*/
done
