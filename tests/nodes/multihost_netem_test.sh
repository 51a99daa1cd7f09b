#!/bin/bash
# A three-host run on one machine over emulated network links: three network namespaces made here,
# each with one TAP device that link_emulator joins (a switch whose every port adds DELAY_MS, drops
# LOSS of the frames and caps the rate at RATE_MBIT: what `tc netem` would do, which this kernel
# lacks). Host A runs the replay, B the learner and 2 actors, C 2 more actors, so episodes (B, C to
# A), batches (A to B) and weights (B to C) all cross the emulated links; unicast peers, UDP only.
# Passes when the learner ends with exit 0 and the last test_success_rate in progress.csv is >= 0.9
# after 10,000 env steps, every host received its share of the traffic, the emulator dropped frames
# on the way (so DDS had to repair losses), and no Fast DDS shared-memory port of the domain was
# opened. Prints the wall time and the emulator's counts.
#
#   multihost_netem_test.sh TDAHER_BINARY LINK_EMULATOR CONFIG_YAML [VENDOR [DOMAIN [KEY=VALUE...]]]
#   DELAY_MS=2 LOSS=0.01 RATE_MBIT=100 (environment; these defaults are the ctest's)
# KEY=VALUE: more config overrides for every node (--set), after the script's own.
#
# Exit 0: passed; 77: cannot create network namespaces or TAP devices here; else failed. Nothing is
# created in the host's own network namespace (the TAP devices are made inside theirs); a trap
# removes the namespaces, every process it started (by PID) and its run folder on any exit.
set -u

tdaher=${1:?usage: $0 TDAHER_BINARY LINK_EMULATOR CONFIG_YAML [VENDOR [DOMAIN]]}
emulator=${2:?usage: $0 TDAHER_BINARY LINK_EMULATOR CONFIG_YAML [VENDOR [DOMAIN]]}
config=${3:?usage: $0 TDAHER_BINARY LINK_EMULATOR CONFIG_YAML [VENDOR [DOMAIN]]}
vendor=${4:-fastdds}
domain=${5:-144}
shift $(( $# < 5 ? $# : 5 ))
extra=()
for kv in "$@"; do extra+=(--set "$kv"); done
delay_ms=${DELAY_MS:-2} loss=${LOSS:-0.01} rate_mbit=${RATE_MBIT:-100}
budget_s=300  # bounded wait for the learner

. "$(dirname "$0")/multihost_lib.sh"

[ -x "$emulator" ] || fail "no link_emulator binary at '$emulator'"
[ -e /dev/net/tun ] || skip "no /dev/net/tun: cannot make TAP devices"

tag="$$"
hosts=(a b c)
octet=$(( $$ % 250 + 1 ))  # 10.251.<octet>.0/24, different for concurrent runs of this script
declare -A ns ip
for i in 0 1 2; do
  h=${hosts[$i]}
  ns[$h]="tdaher_ne_${h}_$tag"
  ip[$h]="10.251.$octet.$(( i + 1 ))"
done
run="ne_${vendor}_$tag"
make_run_dir "tdaher_netem_${vendor}"

for h in "${hosts[@]}"; do make_namespace "${ns[$h]}"; done
"$emulator" --delay-ms "$delay_ms" --loss "$loss" --rate-mbit "$rate_mbit" --seed "$domain" \
  --port "${ns[a]}:tdaher0" --port "${ns[b]}:tdaher0" --port "${ns[c]}:tdaher0" >"$dir/emulator.out" 2>&1 &
emulator_pid=$!
pids+=("$emulator_pid")
for _ in $(seq 100); do grep -q '^ready' "$dir/emulator.out" && break; kill -0 "$emulator_pid" 2>/dev/null || break; sleep 0.1; done
if ! grep -q '^ready' "$dir/emulator.out"; then
  grep -q 'cannot open /dev/net/tun\|cannot create TAP' "$dir/emulator.out" && skip "$(cat "$dir/emulator.out")"
  fail "link_emulator did not start: $(cat "$dir/emulator.out")"
fi
for h in "${hosts[@]}"; do
  ip -n "${ns[$h]}" addr add "${ip[$h]}/24" dev tdaher0 || fail "cannot address tdaher0 in ${ns[$h]}"
  ip -n "${ns[$h]}" link set lo up && ip -n "${ns[$h]}" link set tdaher0 up || fail "cannot bring up the links in ${ns[$h]}"
done
for h in "${hosts[@]}"; do wait_link_up "${ns[$h]}" tdaher0; warn_small_socket_buffers "${ns[$h]}"; done

echo "namespaces ${ns[a]} (${ip[a]}: replay), ${ns[b]} (${ip[b]}: learner, 2 actors), ${ns[c]} (${ip[c]}: 2 actors)"
echo "links: ${delay_ms} ms delay, loss ${loss}, ${rate_mbit} Mbit/s per host; vendor $vendor, domain $domain"
common=(--config "$config" --run "$run"
        --set "dds.vendor=$vendor" --set "dds.domain_id=$domain" --set dds.transport=udp
        --set train.max_env_steps=10000
        --set "dds.peers=${ip[a]},${ip[b]},${ip[c]}"  # listing the host itself does no harm
        --set dds.insecure=true  # its own namespaces: nothing else can reach them
        "${extra[@]}")
mkdir -p "$dir/logs"
start=$SECONDS
# `ip netns exec` execs the command, so $! is the node's own PID.
ip netns exec "${ns[a]}" "$tdaher" replay "${common[@]}" --set "dds.interfaces=${ip[a]}" --actors 4 \
  >"$dir/logs/replay.log" 2>&1 &
pids+=($!); replay_pid=$!
ip netns exec "${ns[b]}" "$tdaher" learner "${common[@]}" --set "dds.interfaces=${ip[b]}" --actors 4 --run-dir "$dir/run" \
  >"$dir/logs/learner.log" 2>&1 &
pids+=($!); learner_pid=$!
ip netns exec "${ns[b]}" "$tdaher" actor "${common[@]}" --set "dds.interfaces=${ip[b]}" --count 2 --id 0 \
  >"$dir/logs/actor_b.log" 2>&1 &
pids+=($!); actor_b_pid=$!
ip netns exec "${ns[c]}" "$tdaher" actor "${common[@]}" --set "dds.interfaces=${ip[c]}" --count 2 --id 2 \
  >"$dir/logs/actor_c.log" 2>&1 &
pids+=($!); actor_c_pid=$!

wait_for_learner "$learner_pid" "$replay_pid" "$actor_b_pid" "$actor_c_pid"
wall=$(( SECONDS - start ))

# What each host received through its link: A the episodes (about 4 KB each for FetchReach), B the
# batches (256 transitions a batch) and C the weights (about 0.55 MB per version, one per 40 updates).
declare -A rx
for h in "${hosts[@]}"; do rx[$h]=$(ip netns exec "${ns[$h]}" cat /sys/class/net/tdaher0/statistics/rx_bytes); done
kill -TERM "$emulator_pid"  # its TAP devices go with it
wait "$emulator_pid"
echo "---- link_emulator"
cat "$dir/emulator.out"
port_count() {  # HOST FIELD
  awk -v p="${ns[$1]}:tdaher0" -v f="$2" '$1 == "port" && $2 == p { for (i = 3; i < NF; i += 2) if ($i == f) print $(i + 1) }' "$dir/emulator.out"
}
for h in "${hosts[@]}"; do
  echo "host $h received ${rx[$h]} bytes, the emulator dropped $(port_count "$h" lost) frames to it"
done
[ "$(port_count a bytes_out)" -gt 500000 ] || fail "only $(port_count a bytes_out) bytes reached A: the episodes did not cross"
[ "$(port_count b bytes_out)" -gt 5000000 ] || fail "only $(port_count b bytes_out) bytes reached B: the batches did not cross"
[ "$(port_count c bytes_out)" -gt 5000000 ] || fail "only $(port_count c bytes_out) bytes reached C: the weights did not cross"
if awk -v l="$loss" 'BEGIN { exit !(l > 0) }'; then
  lost=$(( $(port_count a lost) + $(port_count b lost) + $(port_count c lost) ))
  [ "$lost" -gt 0 ] || fail "the emulator dropped no frame at loss $loss"
fi

check_progress "$dir/run/progress.csv" 0.9
echo "vendor $vendor over ${delay_ms} ms / ${loss} loss / ${rate_mbit} Mbit/s links: learner finished in ${wall} s"
echo "PASS"
