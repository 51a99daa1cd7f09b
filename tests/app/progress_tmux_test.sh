#!/bin/bash
# The live progress line as a user sees it: `tdaher train --inproc` (a short FetchReach run) in a
# detached tmux session (a real terminal), its screen read with `tmux capture-pane` while an epoch
# runs: the line "epoch 0  cycle k/10 [###...]  N env steps/s  M updates/s  ETA ..." is there;
# the same run with stdout piped prints no '\r' and no "cycle k/n" at all.
#
#   progress_tmux_test.sh TDAHER_BINARY CONFIG_YAML
#
# Exit 0: passed; 77: no tmux; else failed. A trap removes the session and the run folders.
set -u
tdaher=${1:?usage: $0 TDAHER_BINARY CONFIG_YAML}
config=${2:?usage: $0 TDAHER_BINARY CONFIG_YAML}
command -v tmux >/dev/null 2>&1 || { echo "SKIP: no tmux"; exit 77; }
dir=$(mktemp -d /tmp/progress_tmux.XXXXXX)
session="tdaher_progress_$$"
trap 'tmux kill-session -t "$session" 2>/dev/null; rm -rf "$dir"' EXIT
fail() { echo "FAIL: $*"; echo "--- screen:"; tmux capture-pane -p -t "$session" 2>/dev/null; exit 1; }

args=(train --config "$config" --inproc --set train.epochs=2 --set train.cycles_per_epoch=10)
tmux new-session -d -s "$session" -x 160 -y 20 "$tdaher ${args[*]} --run-dir $dir/tty; sleep 60"
seen=
for _ in $(seq 300); do
  line=$(tmux capture-pane -p -t "$session" | grep -E '^epoch [01]  cycle [0-9]+/10 \[[#.]+\]  [0-9]+ env steps/s  [0-9.]+ updates/s  ETA [0-9hms]+')
  if [ -n "$line" ]; then seen=$line; break; fi
  sleep 0.1
done
[ -n "$seen" ] || fail "no progress line on the terminal within 30 s"
echo "on a terminal: $seen"

"$tdaher" "${args[@]}" --run-dir "$dir/pipe" | cat > "$dir/piped.out" || fail "the piped run failed"
if grep -q $'\r' "$dir/piped.out" || grep -qE "cycle [0-9]+/" "$dir/piped.out"; then
  fail "a piped run printed the progress line: $(head -c 300 "$dir/piped.out")"
fi
[ "$(grep -cE '^ +[01] +[0-9]+ +[0-9]+' "$dir/piped.out")" = 2 ] || fail "the piped run did not print its 2 epoch lines"
echo "piped: the epoch lines only"
echo "PASS"
