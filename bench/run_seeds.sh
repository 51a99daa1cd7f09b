#!/usr/bin/env bash
# Trains one configuration for several seeds, one after another, then summarises them.
#   bench/run_seeds.sh OUT_DIR CONFIG "SEEDS" [--set key=value ...]
# e.g. bench/run_seeds.sh runs/exp/reach_her config/fetch_reach.yaml "0 1 2"
# Each seed writes OUT_DIR/seedN/{config.yaml,progress.csv,checkpoints/} and OUT_DIR/seedN.log.
set -euo pipefail
out=$1 config=$2 seeds=$3
shift 3
bin=${TDAHER_BIN:-"$(dirname "$0")/../build/bin/tdaher"}
mkdir -p "$out"
for s in $seeds; do
  echo "[$(date +%T)] $out seed $s"
  "$bin" train --config "$config" --inproc --run-dir "$out/seed$s" --set seed="$s" "$@" > "$out/seed$s.log" 2>&1
done
"$(dirname "$0")/summarize.sh" "$out"/seed*/
