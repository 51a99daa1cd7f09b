#!/bin/bash
# A two-host run on one machine: two network namespaces made here, joined by a veth pair with
# their own 10.250.N.0/24; replay + learner in namespace A, `tdaher actor --count 2` in B, UDP
# only (dds.transport=udp: the namespaces share /dev/shm, over which Fast DDS would otherwise
# talk). Passes when the learner ends with exit 0 and the last test_success_rate in progress.csv
# is >= 0.9 after 10,000 env steps, the episodes and weights went through the veth (counted in
# bytes), and no Fast DDS shared-memory port of the domain was opened.
#
#   multihost_netns_test.sh TDAHER_BINARY CONFIG_YAML [VENDOR [DOMAIN [DISCOVERY]]]
#
# DISCOVERY (how B finds A; docs/cluster.md shows the same profiles):
#   peers      (default, the ctest) each side on its own address (dds.interfaces), the other's
#              in dds.peers: unicast discovery;
#   multicast  no dds.peers; a profile that allows multicast (Cyclone: the default profile with
#              AllowMulticast true; Fast DDS: per side, the default profile without its initial
#              peers and with its UDP allow-list on the side's address, dds.interfaces empty);
#   server     Fast DDS only: the replay is the discovery server (SERVER profile, port 11811),
#              the learner and the actors its clients, no dds.peers.
#
# Exit 0: passed; 77: cannot create network namespaces here (not root, no iproute2); else failed.
# Nothing is created in the host's own network namespace; a trap removes both namespaces, every
# process it started (by PID) and its run folder on any exit.
set -u

tdaher=${1:?usage: $0 TDAHER_BINARY CONFIG_YAML [VENDOR [DOMAIN]]}
config=${2:?usage: $0 TDAHER_BINARY CONFIG_YAML [VENDOR [DOMAIN]]}
vendor=${3:-fastdds}
domain=${4:-122}
discovery=${5:-peers}
budget_s=300  # bounded wait for the learner

. "$(dirname "$0")/multihost_lib.sh"
profiles="$(cd "$(dirname "$0")/../../deploy/dds" && pwd)"
case "$discovery" in
  peers | multicast) ;;
  server) [ "$vendor" = fastdds ] || fail "the discovery server is Fast DDS's (Cyclone cannot be its client)" ;;
  *) fail "unknown discovery mode '$discovery' (peers | multicast | server)" ;;
esac

tag="$$"
ns_a="tdaher_mh_a_$tag"
ns_b="tdaher_mh_b_$tag"
octet=$(( $$ % 250 + 1 ))  # 10.250.<octet>.0/24, different for concurrent runs of this script
ip_a="10.250.$octet.1"
ip_b="10.250.$octet.2"
run="mh_${vendor}_$tag"
make_run_dir "tdaher_multihost_${vendor}"

make_namespace "$ns_a"
make_namespace "$ns_b"
# The veth is made inside A and its peer end moved straight into B: never in the host's namespace.
ip -n "$ns_a" link add veth0 type veth peer name veth0 netns "$ns_b" || fail "cannot create the veth pair"
ip -n "$ns_a" addr add "$ip_a/24" dev veth0 || fail "cannot address veth0 in A"
ip -n "$ns_b" addr add "$ip_b/24" dev veth0 || fail "cannot address veth0 in B"
for ns in "$ns_a" "$ns_b"; do
  ip -n "$ns" link set lo up && ip -n "$ns" link set veth0 up || fail "cannot bring up the links in $ns"
done
for ns in "$ns_a" "$ns_b"; do wait_link_up "$ns" veth0; done

for ns in "$ns_a" "$ns_b"; do warn_small_socket_buffers "$ns"; done

echo "namespaces $ns_a ($ip_a: replay, learner) and $ns_b ($ip_b: 2 actors), vendor $vendor, domain $domain"
common=(--config "$config" --run "$run"
        --set "dds.vendor=$vendor" --set "dds.domain_id=$domain" --set dds.transport=udp
        --set train.max_env_steps=10000
        --set dds.insecure=true)  # its own namespaces: nothing else can reach them
# Per side: the options of A's two nodes (replay_a for the replay alone) and of B's actor.
replay_a=()
case "$discovery" in
  peers)
    side_a=(--set "dds.interfaces=$ip_a" --set "dds.peers=$ip_b")
    side_b=(--set "dds.interfaces=$ip_b" --set "dds.peers=$ip_a") ;;
  multicast)
    if [ "$vendor" = cyclonedds ]; then
      sed 's|<AllowMulticast>false</AllowMulticast>|<AllowMulticast>true</AllowMulticast>|' \
        "$profiles/cyclonedds_local.xml" >"$dir/multicast.xml"
      side_a=(--set "dds.interfaces=$ip_a" --set "dds.profile=$dir/multicast.xml")
      side_b=(--set "dds.interfaces=$ip_b" --set "dds.profile=$dir/multicast.xml")
    else  # dds.interfaces would set unicast initial peers, which turns multicast announcing off
      for side in a b; do
        addr=$ip_a; [ "$side" = b ] && addr=$ip_b
        sed -e '/<initialPeersList>/,/<\/initialPeersList>/d' -e "s|<address>127.0.0.1</address>|<address>$addr</address>|" \
          "$profiles/fastdds_local.xml" >"$dir/multicast_$side.xml"
      done
      side_a=(--set "dds.profile=$dir/multicast_a.xml")
      side_b=(--set "dds.profile=$dir/multicast_b.xml")
    fi ;;
  server)
    prefix=44.53.00.5f.45.50.52.4f.53.49.4d.41  # Fast DDS's default for server 0
    locator="<metatrafficUnicastLocatorList><locator><udpv4><address>$ip_a</address><port>11811</port></udpv4></locator></metatrafficUnicastLocatorList>"
    head='<?xml version="1.0" encoding="UTF-8"?><dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"><profiles><participant profile_name="tdaher"><rtps>'
    tail='</rtps></participant></profiles></dds>'
    echo "$head<prefix>$prefix</prefix><builtin><discovery_config><discoveryProtocol>SERVER</discoveryProtocol></discovery_config>$locator</builtin>$tail" >"$dir/server.xml"
    echo "$head<builtin><discovery_config><discoveryProtocol>CLIENT</discoveryProtocol><discoveryServersList><RemoteServer prefix=\"$prefix\">$locator</RemoteServer></discoveryServersList></discovery_config></builtin>$tail" >"$dir/client.xml"
    side_a=(--set "dds.interfaces=$ip_a" --set "dds.profile=$dir/client.xml")
    replay_a=(--set "dds.profile=$dir/server.xml")  # later --set wins
    side_b=(--set "dds.interfaces=$ip_b" --set "dds.profile=$dir/client.xml") ;;
esac
echo "discovery: $discovery"
mkdir -p "$dir/logs"
# `ip netns exec` execs the command, so $! is the node's own PID.
ip netns exec "$ns_a" "$tdaher" replay "${common[@]}" "${side_a[@]}" "${replay_a[@]}" --actors 2 \
  >"$dir/logs/replay.log" 2>&1 &
pids+=($!); replay_pid=$!
ip netns exec "$ns_a" "$tdaher" learner "${common[@]}" "${side_a[@]}" --actors 2 --run-dir "$dir/run" \
  >"$dir/logs/learner.log" 2>&1 &
pids+=($!); learner_pid=$!
ip netns exec "$ns_b" "$tdaher" actor "${common[@]}" "${side_b[@]}" --count 2 >"$dir/logs/actor.log" 2>&1 &
pids+=($!); actor_pid=$!

start=$SECONDS
wait_for_learner "$learner_pid" "$replay_pid" "$actor_pid"
wall=$(( SECONDS - start ))

# What crossed the veth: episodes B -> A (about 4 KB each for FetchReach, 200 of them and the
# test episodes' results), weights A -> B (about 0.55 MB per version, one per 40 updates).
rx_a=$(ip netns exec "$ns_a" cat /sys/class/net/veth0/statistics/rx_bytes)
rx_b=$(ip netns exec "$ns_b" cat /sys/class/net/veth0/statistics/rx_bytes)
echo "veth bytes received: A (replay, learner) $rx_a, B (actors) $rx_b"
[ "$rx_a" -gt 500000 ] || fail "only $rx_a bytes reached A through the veth: the episodes did not cross it"
[ "$rx_b" -gt 5000000 ] || fail "only $rx_b bytes reached B through the veth: the weights did not cross it"

check_progress "$dir/run/progress.csv" 0.9
echo "vendor $vendor: learner finished in ${wall} s"
echo "PASS"
