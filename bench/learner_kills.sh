#!/usr/bin/env bash
# Kills a distributed FetchReach run's learner again and again, each time after stopping it 3 s
# and continuing it (its weights writer's liveliness lapses, then it writes again, then it dies:
# the sequence that left a Fast DDS data-sharing reader spinning in 2 of 9 WriterLiveliness runs,
# docs/distributed.md). Prints, per actor log, how often the actors followed a successor learner
# and how often one found its weights reader stuck and exited to be restarted; then the
# supervisor's restarts and the last progress rows.
#   bench/learner_kills.sh [--cycles N] [--domain D] [--vendor fastdds|cyclonedds] [--actors A]
# e.g. bench/learner_kills.sh --cycles 6 --domain 141
set -euo pipefail
cycles=6 domain=141 vendor=fastdds actors=2
while [[ $# -gt 0 ]]; do
  case "$1" in
    --cycles) cycles=$2; shift 2 ;;
    --domain) domain=$2; shift 2 ;;
    --vendor) vendor=$2; shift 2 ;;
    --actors) actors=$2; shift 2 ;;
    -h|--help) sed -n 2,9p "$0"; exit 0 ;;
    *) echo "learner_kills: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
here=$(cd "$(dirname "$0")" && pwd)
bin=${TDAHER_BIN:-"$here/../build/bin/tdaher"}
dir=$(mktemp -d)
"$bin" train --config "$here/../config/fetch_reach.yaml" --actors "$actors" --run-dir "$dir/run" \
  --set dds.domain_id="$domain" --set dds.vendor="$vendor" --set train.epochs=1000 > "$dir/train.out" 2>&1 &
train=$!
trap 'kill -INT $train 2> /dev/null || true; wait $train 2> /dev/null || true; rm -rf "$dir"' EXIT
sleep 20
for i in $(seq 1 "$cycles"); do
  learner=$(pgrep -P "$train" -f "tdaher learner" | head -1 || true)
  [[ -n "$learner" ]] || { echo "cycle $i: no learner running"; break; }
  kill -STOP "$learner"; sleep 3; kill -CONT "$learner"; sleep 0.3; kill -KILL "$learner"
  echo "cycle $i: learner $learner stopped 3 s, continued and killed at $(date +%T)"
  sleep 45  # past dds.weights_timeout (30 s), so that a stuck actor shows before the next cycle
done
kill -INT "$train"; wait "$train" && code=0 || code=$?
echo "train exit code $code"
for log in "$dir"/run/logs/actor-*.log; do
  printf "%s: followed a successor %d times, weights reader stuck %d times\n" "$(basename "$log")" \
    "$(grep -c "following its successor" "$log" || true)" "$(grep -c "weights reader took nothing" "$log" || true)"
done
grep -c "supervisor: learner restarted" "$dir/train.out" | sed 's/^/learner restarts: /'
grep "supervisor: actor-" "$dir/train.out" || echo "no actor restarts"
tail -2 "$dir/run/progress.csv"
