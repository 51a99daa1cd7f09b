#!/usr/bin/env bash
# Many actor processes on one host: for each count N, a distributed FetchReach run with N actor
# processes (tdaher train --actors N), rate-limited as usual, and the figures of issue 12 item 5:
# env steps/s over the run, the time from the command's start until the replay had episodes from
# every actor (process start-up and discovery), memory per actor process (RSS, the largest sample), episodes lost (gaps in an
# actor's episode_seq, counted by the replay), final test success.
#
#   bench/many_actors.sh [--vendor fastdds|cyclonedds] [--domain D] [--steps S] [--spi X] [--out DIR] N...
#   e.g. bench/many_actors.sh --steps 20000 --spi 10.24 1 2 4 8 16 32 64
#
# --spi sets dds.samples_per_insert (FetchReach's default 102.4 = 0.4 updates per env step; 10.24
# makes the learner do a tenth of that, so that the actors' side sets the pace); epochs are 10,000
# env steps (train.cycles_per_epoch=100) with 1 test episode per epoch (train.n_test_rollouts=1;
# a test round is the config's, run by actor 0 alone, however many actors), so that test episodes
# stay a small part of the work. (Until af9c706 each actor ran its own round: N episodes.) Cyclone DDS needs
# MaxAutoParticipantIndex above N + 3 (deploy/dds/cyclonedds_local.xml has 127).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
bin=${TDAHER_BIN:-"$here/../build/bin/tdaher"}
vendor=fastdds domain=143 steps=20000 spi=10.24 out=""
counts=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --vendor) vendor=$2; shift 2 ;;
    --domain) domain=$2; shift 2 ;;
    --steps) steps=$2; shift 2 ;;
    --spi) spi=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    -h|--help) sed -n 2,15p "$0"; exit 0 ;;
    -*) echo "many_actors.sh: unknown option $1" >&2; exit 2 ;;
    *) counts+=("$1"); shift ;;
  esac
done
[[ ${#counts[@]} -gt 0 ]] || { echo "many_actors.sh: give actor counts, e.g. 8 32 64" >&2; exit 2; }
out=${out:-$(mktemp -d /tmp/many_actors.XXXXXX)}
mkdir -p "$out"
printf '%-7s %9s %10s %12s %10s %9s %6s %8s %8s\n' actors env_steps steps_per_s all_seen_s rss_actor_mb rss_node_mb lost episodes success | tee "$out/summary.txt"
for n in "${counts[@]}"; do
  dir="$out/n$n"
  rm -rf "$dir"
  start=$(date +%s.%N)
  "$bin" train --config "$here/../config/fetch_reach.yaml" --actors "$n" --run "many$n" --run-dir "$dir" \
    --set dds.vendor="$vendor" --set dds.domain_id="$domain" --set train.max_env_steps="$steps" \
    --set dds.samples_per_insert="$spi" --set train.n_test_rollouts=1 --set train.cycles_per_epoch=100 \
    > "$out/n$n.out" 2>&1 &
  train=$!
  peak_actor=0 peak_node=0
  while kill -0 "$train" 2>/dev/null; do
    # RSS (kB) of the children: the mean over actor processes, the larger of replay and learner
    read -r a_sum a_n node < <(ps -o rss=,args= --ppid "$train" 2>/dev/null | awk '
      / actor / {s += $1; n++} / (replay|learner) / {if ($1 > m) m = $1} END {print s + 0, n + 0, m + 0}') || true
    if [[ ${a_n:-0} -gt 0 ]]; then
      mean=$((a_sum / a_n)); [[ $mean -gt $peak_actor ]] && peak_actor=$mean
    fi
    [[ ${node:-0} -gt $peak_node ]] && peak_node=$node
    sleep 2
  done
  wait "$train" || echo "many_actors.sh: the $n-actor run exited non-zero (see $out/n$n.out)" >&2
  wall=$(echo "$(date +%s.%N) - $start" | bc)
  last=$(tail -n 1 "$dir/progress.csv")
  env_steps=$(cut -d, -f2 <<< "$last")
  run_wall=$(cut -d, -f5 <<< "$last")
  success=$(cut -d, -f6 <<< "$last")
  # from this command's start (process start-up and discovery included) to the replay's line
  seen_at=$(grep -o 'episodes from all [0-9]* actors after [0-9.]* s (unix time [0-9.]*)' "$dir/logs/replay.log" |
            grep -o 'unix time [0-9.]*' | awk '{print $3}' || true)
  seen=$([[ -n "$seen_at" ]] && printf '%.1f' "$(echo "$seen_at - $start" | bc)" || echo -)
  stop=$(grep 'replay: stopping;' "$dir/logs/replay.log" | tail -n 1)
  lost=$(grep -o '[0-9]* lost' <<< "$stop" | awk '{print $1}')
  inserted=$(grep -o '[0-9]* episodes inserted' <<< "$stop" | awk '{print $1}')
  printf '%-7s %9s %10.0f %12s %10.1f %9.1f %6s %8s %8s\n' "$n" "$env_steps" "$(echo "$env_steps / $run_wall" | bc -l)" \
    "${seen:--}" "$(echo "$peak_actor / 1024" | bc -l)" "$(echo "$peak_node / 1024" | bc -l)" "${lost:--}" \
    "${inserted:--}" "$success" | tee -a "$out/summary.txt"
  echo "  ($n actors: command wall ${wall%.*} s; rows $dir/progress.csv)" >> "$out/summary.txt"
done
echo "summary: $out/summary.txt"
