#!/usr/bin/env bash
# HER against TDAHER on one task at the same env-step budget, seeds run side by side (one process
# per seed, so use as many seeds as cores), then the summary of both. The HER arm turns tda off
# whatever the config says; both arms get the config's tda block and learner otherwise.
#   bench/tda_compare.sh OUT CONFIG "SEEDS" MAX_ENV_STEPS [--set ...extra TDA settings]
# e.g. bench/tda_compare.sh runs/exp/push config/fetch_push.yaml "0 1" 600000
set -euo pipefail
out=$1 config=$2 seeds=$3 budget=$4
shift 4
here=$(dirname "$0")
bin=${TDAHER_BIN:-"$here/../build/bin/tdaher"}
run() {  # name seed settings...
  local name=$1 seed=$2
  shift 2
  mkdir -p "$out/$name"
  "$bin" train --config "$config" --inproc --run-dir "$out/$name/seed$seed" --set seed="$seed" \
    --set train.max_env_steps="$budget" "$@" > "$out/$name/seed$seed.log" 2>&1
}
for s in $seeds; do
  run her "$s" --set tda.enabled=false &
  run tdaher "$s" --set tda.enabled=true "$@" &
done
wait
for name in her tdaher; do "$here/summarize.sh" "$out/$name"/seed*/; done
