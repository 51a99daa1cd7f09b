#!/bin/bash
# `tdaher monitor` as a user sees it on a terminal: a 3-actor FetchReach run (`tdaher train` in
# the background), the monitor inside a detached tmux session (a real terminal, 200 columns), its
# screen read with `tmux capture-pane`. Checks the live table: its header, one row per node, the
# actor ids 0, 1, 2, cumulative episodes that grow, the weight version lag column; then SIGKILLs
# actor 1 and checks that its new process reports RESTARTS 1 under the same actor id.
#
#   monitor_tmux_test.sh TDAHER_BINARY CONFIG_YAML [DOMAIN]
#
# Exit 0: passed; 77: no tmux; else failed. A trap ends the run, the tmux session and removes the
# run folder on any exit.
set -u
tdaher=${1:?usage: $0 TDAHER_BINARY CONFIG_YAML [DOMAIN]}
config=${2:?usage: $0 TDAHER_BINARY CONFIG_YAML [DOMAIN]}
domain=${3:-114}
command -v tmux >/dev/null 2>&1 || { echo "SKIP: no tmux"; exit 77; }

dir=$(mktemp -d /tmp/monitor_tmux.XXXXXX)
session="tdaher_monitor_$$"
train_pid=
cleanup() {
  tmux kill-session -t "$session" 2>/dev/null
  if [ -n "$train_pid" ]; then
    kill "$train_pid" 2>/dev/null
    for _ in $(seq 100); do kill -0 "$train_pid" 2>/dev/null || break; sleep 0.1; done
    kill -9 "$train_pid" 2>/dev/null
  fi
  rm -rf "$dir"
}
trap cleanup EXIT
fail() {
  echo "FAIL: $*"; echo "--- screen:"; tmux capture-pane -p -t "$session" 2>/dev/null
  echo "--- train (supervisor lines, then the last 10):"; grep -a 'supervisor' "$dir/train.out"; tail -10 "$dir/train.out"
  for log in "$dir"/run/logs/actor-1.log "$dir"/run/logs/replay.log; do
    [ -f "$log" ] && { echo "--- $log (last 20 lines):"; tail -20 "$log"; }
  done
  exit 1
}

# The run dir is mktemp's (a '.' in its name); the monitor finds the run through its config.yaml.
"$tdaher" train --config "$config" --actors 3 --run-dir "$dir/run" --set dds.domain_id="$domain" \
  --set train.max_env_steps=100000 --set train.epochs=1000 > "$dir/train.out" 2>&1 &
train_pid=$!
for _ in $(seq 600); do [ -f "$dir/run/config.yaml" ] && break; sleep 0.1; done
[ -f "$dir/run/config.yaml" ] || fail "the run wrote no config.yaml within 60 s"

tmux new-session -d -s "$session" -x 200 -y 30 "$tdaher monitor --run-dir $dir/run --interval 0.5"
screen() { tmux capture-pane -p -t "$session"; }
# the actor rows: ROLE ACTOR HOST PID RESTARTS STATE EPISODES/S EPISODES ...
actor_rows() { screen | awk '$1 == "actor" && $0 !~ /STALE/'; }
wait_for() {  # description, then a command that succeeds when it holds; up to 60 s
  local what=$1; shift
  for _ in $(seq 120); do "$@" && return 0; sleep 0.5; done
  fail "$what"
}
three_actors() { [ "$(actor_rows | wc -l)" = 3 ]; }
wait_for "the monitor did not list 3 live actors within 60 s" three_actors

header=$(screen | grep -E '^ROLE +ACTOR +HOST +PID +RESTARTS +STATE +EPISODES/S +EPISODES +STEPS/S +UPD/S +BUFFER +TDA_EPS +WVER +LAG +DROPPED +HEARTBEAT')
[ -n "$header" ] || fail "no table header"
screen | grep -q "run run on fastdds domain $domain" || fail "the title does not name run 'run' on domain $domain"
[ "$(actor_rows | awk '{print $2}' | sort | tr '\n' ' ')" = "0 1 2 " ] || fail "actor ids are not 0 1 2"
# The monitor lists each node when it first sees its status: the actors' three rows may come first.
replay_or_learner() { screen | awk '$1 == "replay" || $1 == "learner"' | grep -q .; }
wait_for "no replay or learner row within 60 s" replay_or_learner
episodes_of() { actor_rows | awk -v id="$1" '$2 == id {print $8}'; }
first=$(episodes_of 0)
grows() { [ "$(episodes_of 0)" -gt "$first" ] 2>/dev/null; }
wait_for "actor 0's cumulative episodes did not grow from $first" grows
lag_ok() { actor_rows | awk '$14 !~ /^[0-9]+$/ {bad = 1} END {exit bad}'; }
lag_ok || fail "an actor row has no numeric LAG"

echo "--- before the kill:"; screen | sed -n '1,12p'
victim=$(actor_rows | awk '$2 == "1" {print $4}')
[ -n "$victim" ] || fail "no pid for actor 1"
kill -9 "$victim"
restarted() { actor_rows | awk -v old="$victim" '$2 == "1" && $4 != old && $5 == "1"' | grep -q .; }
wait_for "actor 1's new process did not show RESTARTS 1" restarted
echo "--- after SIGKILL of actor 1 (pid $victim):"; screen | sed -n '1,14p'
echo "PASS"
