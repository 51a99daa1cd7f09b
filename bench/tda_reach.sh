#!/usr/bin/env bash
# FetchReach: HER against TDAHER with R_target at 0.5 / 0.7 / 1.0 of the highest success (the
# paper's Fig. 5), and each transform alone at R_target 0.7; 3 seeds each, 10,000 env steps.
#   bench/tda_reach.sh [OUT=runs/exp/reach]
set -euo pipefail
out=${1:-runs/exp/reach}
here=$(dirname "$0")
cfg=config/fetch_reach.yaml
seeds="0 1 2"
tda=(--set tda.enabled=true --set tda.schedule=reward --set tda.n_steps=10)
[ -n "${SKIP_HER:-}" ] || "$here/run_seeds.sh" "$out/her" $cfg "$seeds"
for rt in 0.5 0.7 1.0; do
  "$here/run_seeds.sh" "$out/tda_rtarget$rt" $cfg "$seeds" "${tda[@]}" --set tda.r_target=$rt
done
alone() { "$here/run_seeds.sh" "$out/tda_$1_only" $cfg "$seeds" "${tda[@]}" --set tda.r_target=0.7 "${@:2}"; }
alone translate --set tda.rotate=false --set tda.mirror=false
alone rotate --set tda.translate=false --set tda.mirror=false
alone mirror --set tda.translate=false --set tda.rotate=false
