#!/usr/bin/env bash
# Time to solve: trains CONFIG until a test round reaches THRESHOLD success (or the config's budget
# ends), then stops the run and prints the wall seconds, env steps and updates of that first row.
#   bench/time_to_solve.sh CONFIG THRESHOLD [--inproc | --distributed] [--set key=value ...]
# e.g. bench/time_to_solve.sh config/fetch_push.yaml 0.8 --inproc
#      bench/time_to_solve.sh config/fetch_reach.yaml 0.9 --distributed --set dds.domain_id=142
# Without a mode it runs both, in-process first. Wall seconds are the run's own (progress.csv's
# wall_s: from the trainer's or the learner's start) and the whole command's (process start to the
# row, start-up and DDS discovery included). Run dirs go under $TIME_TO_SOLVE_DIR (default a
# temporary folder, removed at the end).
set -euo pipefail
config=$1 threshold=$2
shift 2
modes=()
while [[ $# -gt 0 && ( "$1" == "--inproc" || "$1" == "--distributed" ) ]]; do modes+=("${1#--}"); shift; done
[[ ${#modes[@]} -eq 0 ]] && modes=(inproc distributed)
here=$(cd "$(dirname "$0")" && pwd)
bin=${TDAHER_BIN:-"$here/../build/bin/tdaher"}
root=${TIME_TO_SOLVE_DIR:-$(mktemp -d)}
mkdir -p "$root"
[[ -z "${TIME_TO_SOLVE_DIR:-}" ]] && trap 'rm -rf "$root"' EXIT
sets=("$@")

first_row_at() {  # progress.csv threshold -> "env_steps updates wall_s success" of the first row >= threshold
  awk -F, -v th="$1" 'NR == 1 { for (i = 1; i <= NF; i++) col[$i] = i; next }
    $col["test_success_rate"] >= th { print $col["env_steps"], $col["updates"], $col["wall_s"], $col["test_success_rate"]; exit }' "$2"
}

printf "%-12s %9s %10s %9s %10s %10s %s\n" mode threshold env_steps updates run_wall_s total_s result
for mode in "${modes[@]}"; do
  dir="$root/$mode"
  rm -rf "$dir"
  args=(train --config "$config" --run-dir "$dir")
  [[ "$mode" == inproc ]] && args+=(--inproc)
  for kv in "${sets[@]}"; do args+=("$kv"); done
  start=$(date +%s.%N)
  "$bin" "${args[@]}" > "$root/$mode.log" 2>&1 &
  pid=$!
  row=""
  while kill -0 "$pid" 2> /dev/null; do
    if [[ -f "$dir/progress.csv" ]]; then
      row=$(first_row_at "$threshold" "$dir/progress.csv")
      [[ -n "$row" ]] && break
    fi
    sleep 1
  done
  end=$(date +%s.%N)
  if kill -0 "$pid" 2> /dev/null; then
    # SIGTERM, not SIGINT: a background child of a script ignores SIGINT. The distributed
    # supervisor stops its children on it; the in-process trainer just ends.
    kill -TERM "$pid"
    wait "$pid" || true
  else
    wait "$pid" || { echo "time_to_solve: the $mode run failed; the end of its log:" >&2; tail -5 "$root/$mode.log" >&2; exit 1; }
    row=$(first_row_at "$threshold" "$dir/progress.csv")
  fi
  total=$(awk -v a="$start" -v b="$end" 'BEGIN { printf "%.1f", b - a }')
  if [[ -n "$row" ]]; then
    read -r steps updates wall success <<< "$row"
    printf "%-12s %9s %10s %9s %10.1f %10s %s\n" "$mode" "$threshold" "$steps" "$updates" "$wall" "$total" "reached ($success)"
  else
    last=$(tail -1 "$dir/progress.csv")
    printf "%-12s %9s %10s %9s %10s %10s %s\n" "$mode" "$threshold" "$(cut -d, -f2 <<< "$last")" "$(cut -d, -f4 <<< "$last")" \
      "-" "$total" "not reached within the budget (last: $(cut -d, -f6 <<< "$last"))"
  fi
done
