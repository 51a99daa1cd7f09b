#!/usr/bin/env bash
# Time to solve: trains CONFIG until it is solved by the sustained rule (the mean test success of a
# round and the two before it reaches THRESHOLD, docs/results/efficiency.md) or the config's budget
# ends, then stops the run and prints, for the first round >= THRESHOLD and for the sustained one,
# the env steps, updates and wall seconds.
#   bench/time_to_solve.sh CONFIG THRESHOLD [--inproc | --distributed]...
#                          [--bin PATH [--bin-set key=value]... [--bin-distributed-arg ARG]...]...
#                          [--seeds "S..."] [--set key=value ...]
# e.g. bench/time_to_solve.sh config/fetch_push.yaml 0.8 --inproc
#      bench/time_to_solve.sh config/fetch_push_fast.yaml 0.8 --inproc --distributed \
#        --bin /tmp/old/bin/tdaher --bin build/bin/tdaher --seeds "11 12 13"
# --bin-set gives the --bin before it one more setting (a key an older binary lacks, e.g. the same
# binary twice: --bin B --bin B --bin-set ddpg.precision=bf16); --bin-distributed-arg one more
# argument of its distributed runs (e.g. --bin B --bin B --bin-distributed-arg --actors=2).
# Without a mode it runs both, in-process first. With several --bin (default build/bin/tdaher)
# the binaries take turns run by run (seed by seed, mode by mode), so that the machine's load
# drifts over all of them alike, and a summary gives each binary's median sustained wall seconds
# per mode and their ratio to the first binary's. Wall seconds are the run's own (progress.csv's
# wall_s: from the trainer's or the learner's start) and the whole command's (process start to the
# row, start-up and DDS discovery included). Run dirs go under $TIME_TO_SOLVE_DIR (default a
# temporary folder, removed at the end).
set -euo pipefail
usage() { sed -n '2,21p' "$0"; }
[[ $# -ge 2 ]] || { usage >&2; exit 2; }
config=$1 threshold=$2
shift 2
modes=() bins=() seeds=() sets=()
declare -A bin_sets bin_dist_args  # bin index -> its own --set arguments, its distributed runs' arguments
while [[ $# -gt 0 ]]; do
  case $1 in
    --inproc | --distributed) modes+=("${1#--}"); shift ;;
    --bin) bins+=("$2"); shift 2 ;;
    --bin-set)
      [[ ${#bins[@]} -gt 0 ]] || { echo "time_to_solve: --bin-set $2 before any --bin" >&2; exit 2; }
      bin_sets[$((${#bins[@]} - 1))]+=" --set $2"; shift 2 ;;
    --bin-distributed-arg)
      [[ ${#bins[@]} -gt 0 ]] || { echo "time_to_solve: --bin-distributed-arg $2 before any --bin" >&2; exit 2; }
      bin_dist_args[$((${#bins[@]} - 1))]+=" $2"; shift 2 ;;
    --seeds) read -r -a seeds <<< "$2"; shift 2 ;;
    --set) sets+=(--set "$2"); shift 2 ;;
    -h | --help) usage; exit 0 ;;
    *) echo "time_to_solve: unknown argument '$1'" >&2; usage >&2; exit 2 ;;
  esac
done
[[ ${#modes[@]} -eq 0 ]] && modes=(inproc distributed)
here=$(cd "$(dirname "$0")" && pwd)
[[ ${#bins[@]} -eq 0 ]] && bins=("${TDAHER_BIN:-"$here/../build/bin/tdaher"}")
for b in "${bins[@]}"; do [[ -x $b ]] || { echo "time_to_solve: no binary at $b" >&2; exit 2; }; done
[[ ${#seeds[@]} -eq 0 ]] && seeds=("")  # the config's own seed
root=${TIME_TO_SOLVE_DIR:-$(mktemp -d)}
mkdir -p "$root"
[[ -z "${TIME_TO_SOLVE_DIR:-}" ]] && trap 'rm -rf "$root"' EXIT
results="$root/results.txt"
: > "$results"

# progress.csv threshold -> "first: steps updates wall success | sustained: steps updates wall mean"
# ("-" where not reached): the sustained row is the first whose trailing mean of 3 rounds reaches it
# (a mean of exactly the threshold counts, as in summarize.sh: 0.74, 0.82, 0.84 sum to 0.7999... in
# floating point).
rows_at() {
  awk -F, -v th="$1" 'NR == 1 { for (i = 1; i <= NF; i++) col[$i] = i; next }
    { s = $col["test_success_rate"]; r[++n] = s
      if (first == "" && s >= th) first = $col["env_steps"] " " $col["updates"] " " $col["wall_s"] " " s
      if (n >= 3 && sustained == "") { m = (r[n] + r[n - 1] + r[n - 2]) / 3
        if (m >= th - 1e-9) sustained = $col["env_steps"] " " $col["updates"] " " $col["wall_s"] " " sprintf("%.3f", m) } }
    END { if (first == "") first = "- - - -"; if (sustained == "") sustained = "- - - -"; print first " " sustained }' "$2"
}

printf "%-3s %-5s %-12s %10s %10s | %10s %9s %10s %6s %9s  %s\n" bin seed mode first_steps first_wall \
  sust_steps updates sust_wall mean total_s result
for seed in "${seeds[@]}"; do
  for mode in "${modes[@]}"; do
    for i in "${!bins[@]}"; do
      dir="$root/bin$i/${mode}_seed${seed:-config}"
      rm -rf "$dir"
      mkdir -p "$(dirname "$dir")"
      args=(train --config "$config" --run-dir "$dir")
      [[ "$mode" == inproc ]] && args+=(--inproc)
      [[ -n "$seed" ]] && args+=(--set "seed=$seed")
      args+=("${sets[@]}")
      read -r -a own <<< "${bin_sets[$i]:-}"
      args+=("${own[@]}")
      if [[ "$mode" == distributed ]]; then
        read -r -a own <<< "${bin_dist_args[$i]:-}"
        args+=("${own[@]}")
      fi
      start=$(date +%s.%N)
      "${bins[$i]}" "${args[@]}" > "$dir.log" 2>&1 &
      pid=$!
      row=""
      while kill -0 "$pid" 2> /dev/null; do
        if [[ -f "$dir/progress.csv" ]]; then
          row=$(rows_at "$threshold" "$dir/progress.csv")
          [[ $(cut -d' ' -f5 <<< "$row") != - ]] && break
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
        wait "$pid" || { echo "time_to_solve: the $mode run of ${bins[$i]} failed; the end of its log:" >&2; tail -5 "$dir.log" >&2; exit 1; }
        row=$(rows_at "$threshold" "$dir/progress.csv")
      fi
      total=$(awk -v a="$start" -v b="$end" 'BEGIN { printf "%.1f", b - a }')
      read -r f_steps _ f_wall _ s_steps s_updates s_wall s_mean <<< "$row"
      result="sustained"
      [[ $s_steps == - ]] && result="not sustained within the budget (last: $(tail -1 "$dir/progress.csv" | cut -d, -f6))"
      printf "%-3s %-5s %-12s %10s %10s | %10s %9s %10s %6s %9s  %s\n" "$i" "${seed:--}" "$mode" "$f_steps" "$f_wall" \
        "$s_steps" "$s_updates" "$s_wall" "$s_mean" "$total" "$result"
      echo "$i $mode $s_wall" >> "$results"
    done
  done
done

if [[ ${#bins[@]} -gt 1 || ${#seeds[@]} -gt 1 ]]; then
  echo
  for i in "${!bins[@]}"; do
    echo "bin $i: ${bins[$i]}${bin_sets[$i]:-}${bin_dist_args[$i]:+ (distributed:${bin_dist_args[$i]})}"
  done
  printf "%-3s %-12s %8s %16s %s\n" bin mode runs median_sust_wall "ratio to bin 0"
  for mode in "${modes[@]}"; do
    base=""
    for i in "${!bins[@]}"; do
      median=$(awk -v b="$i" -v m="$mode" '$1 == b && $2 == m && $3 != "-" { print $3 }' "$results" | sort -g |
               awk '{ v[NR] = $1 } END { if (NR == 0) print "-"; else if (NR % 2) print v[(NR + 1) / 2]; else print (v[NR / 2] + v[NR / 2 + 1]) / 2 }')
      runs=$(awk -v b="$i" -v m="$mode" '$1 == b && $2 == m' "$results" | wc -l)
      [[ $i -eq 0 ]] && base=$median
      ratio=$(awk -v a="$base" -v b="$median" 'BEGIN { if (a == "-" || b == "-" || b == 0) print "-"; else printf "%.2fx faster", a / b }')
      printf "%-3s %-12s %8s %16s %s\n" "$i" "$mode" "$runs" "$median" "$ratio"
    done
  done
fi
