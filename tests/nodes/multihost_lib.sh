# Shared by the multi-host tests (multihost_netns_test.sh, multihost_netem_test.sh): sourced after
# they set $tdaher, $config, $domain and $budget_s. Checks what they need (root, iproute2, the
# binary and config), and gives them namespaces, a run folder and one cleanup trap that stops every
# PID in $pids (SIGTERM, then SIGKILL after 5 s), deletes every namespace made here and the folder.

skip() { echo "SKIP: $*"; exit 77; }
fail() { echo "FAIL: $*"; exit 1; }

[ "$(id -u)" = 0 ] || skip "creating network namespaces needs root (uid is $(id -u))"
command -v ip >/dev/null 2>&1 || skip "no 'ip' command (iproute2) to create network namespaces"
[ -x "$tdaher" ] || fail "no tdaher binary at '$tdaher'"
[ -f "$config" ] || fail "no config at '$config'"

pids=()
made_ns=()
dir=""

cleanup() {
  local rc=$?
  trap - EXIT INT TERM
  for pid in "${pids[@]}"; do kill -TERM "$pid" 2>/dev/null; done
  for _ in $(seq 50); do  # up to 5 s for a clean exit, then SIGKILL
    local alive=0
    for pid in "${pids[@]}"; do kill -0 "$pid" 2>/dev/null && alive=1; done
    [ "$alive" = 0 ] && break
    sleep 0.1
  done
  for pid in "${pids[@]}"; do kill -KILL "$pid" 2>/dev/null; wait "$pid" 2>/dev/null; done
  for n in "${made_ns[@]}"; do ip netns del "$n" 2>/dev/null; done
  [ -n "$dir" ] && rm -rf "$dir"
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

make_run_dir() {  # PREFIX: sets $dir
  dir="$(mktemp -d "${TMPDIR:-/tmp}/${1}_XXXXXX")"
}

make_namespace() {  # NAME; the first one that cannot be made skips the test
  local err
  if ! err=$(ip netns add "$1" 2>&1); then
    [ "${#made_ns[@]}" = 0 ] && skip "cannot create a network namespace: $err"
    fail "cannot create network namespace $1: $err"
  fi
  made_ns+=("$1")
}

# The carrier (IFF_RUNNING, which Fast DDS requires of a whitelisted interface) follows `up`
# asynchronously, within about a second.
wait_link_up() {  # NAMESPACE DEVICE
  for _ in $(seq 100); do
    ip -n "$1" link show "$2" | grep -q 'LOWER_UP' && return 0
    sleep 0.1
  done
  fail "$2 in $1 did not come up: $(ip -n "$1" -br link show "$2")"
}

# The profiles ask for 4 MB socket buffers; the kernel caps them at net.core.[rw]mem_max as the
# namespace sees them (on this kernel a new namespace reads the host's values).
warn_small_socket_buffers() {  # NAMESPACE
  local key v
  for key in rmem_max wmem_max; do
    v=$(ip netns exec "$1" cat /proc/sys/net/core/$key)
    [ "$v" -ge 4194304 ] || echo "warning: net.core.$key is $v in $1 (< 4194304): DDS socket buffers are capped"
  done
}

show_logs() {
  for f in "$dir"/logs/*.log; do echo "---- $(basename "$f") (last 25 lines)"; tail -n 25 "$f"; done
}

# Fast DDS shared-memory ports of this domain (7400 + 250 d + [0, 250)).
shm_ports() {
  local n=0 f p port_lo=$(( 7400 + 250 * domain )) port_hi=$(( 7650 + 250 * domain ))
  for f in /dev/shm/fastrtps_port*; do
    [ -e "$f" ] || continue
    p=${f##*/fastrtps_port}; p=${p%%[!0-9]*}
    [ -n "$p" ] && [ "$p" -ge "$port_lo" ] && [ "$p" -lt "$port_hi" ] && n=$((n + 1))
  done
  echo "$n"
}

# Waits up to $budget_s for LEARNER_PID to exit 0 while the other nodes stay up and no Fast DDS
# shared-memory port of the domain appears (the runs are UDP only).
wait_for_learner() {  # LEARNER_PID OTHER_PID...
  local learner=$1 start=$SECONDS shm_seen=0 n pid rc
  shift
  while kill -0 "$learner" 2>/dev/null; do
    if [ $(( SECONDS - start )) -ge "$budget_s" ]; then show_logs; fail "the learner did not finish within ${budget_s} s"; fi
    for pid in "$@"; do
      kill -0 "$pid" 2>/dev/null || { show_logs; fail "a node (pid $pid) exited before the learner finished"; }
    done
    n=$(shm_ports); [ "$n" -gt "$shm_seen" ] && shm_seen=$n
    sleep 1
  done
  wait "$learner"
  rc=$?
  [ "$rc" = 0 ] || { show_logs; fail "the learner exited with $rc"; }
  [ "$shm_seen" = 0 ] || { show_logs; fail "$shm_seen Fast DDS shared-memory ports of domain $domain were opened: not UDP only"; }
}

# Prints CSV and fails unless its last test_success_rate is >= THRESHOLD.
check_progress() {  # CSV THRESHOLD
  local steps rate
  [ -s "$1" ] || { show_logs; fail "no progress.csv at $1"; }
  echo "---- progress.csv"
  cat "$1"
  read -r steps rate < <(awk -F, 'NR == 1 { for (i = 1; i <= NF; ++i) { if ($i == "test_success_rate") c = i; if ($i == "env_steps") s = i } next }
                                 { last = $c; st = $s } END { print st, last }' "$1")
  [ -n "${rate:-}" ] || fail "progress.csv has no test_success_rate column"
  echo "vendor $vendor: last row: env_steps $steps, test_success_rate $rate"
  awk -v r="$rate" -v t="$2" 'BEGIN { exit !(r >= t) }' || { show_logs; fail "test_success_rate $rate < $2"; }
}
