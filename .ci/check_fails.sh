#!/usr/bin/env bash
# Shows that .ci/run fails when a step of its README test line fails, and stops there: in a clone
# of this repository's HEAD, (1) a setup script that fails and (2) a CMakeLists.txt that does not
# configure must each make .ci/run exit non-zero before the package check runs. Takes ~20 s (no
# build). Usage: .ci/check_fails.sh
set -uo pipefail
src=$(cd "$(dirname "$0")/.." && pwd)
tmp=$(mktemp -d /tmp/tdaher_ci_check.XXXXXX)
trap 'rm -rf "$tmp"' EXIT
failed=0

expect_ci_to_fail() {  # expect_ci_to_fail NAME BREAK_COMMAND
  local name=$1 break=$2 dir=$tmp/$1
  git clone -q "$src" "$dir" || { echo "FAIL: $name: cannot clone $src"; failed=1; return; }
  (cd "$dir" && eval "$break")
  (cd "$dir" && ./.ci/run) >"$tmp/$name.log" 2>&1
  local rc=$?
  if [ "$rc" -eq 0 ]; then
    echo "FAIL: $name: .ci/run exited 0"; failed=1
  elif grep -q "check_package:" "$tmp/$name.log"; then
    echo "FAIL: $name: .ci/run went on to the package check (exit $rc)"; failed=1
  else
    echo "PASS: $name: .ci/run exited $rc at the broken step"
  fi
  tail -3 "$tmp/$name.log" | sed 's/^/    /'
}

expect_ci_to_fail setup 'printf "#!/bin/sh\necho setup: broken on purpose >&2\nexit 3\n" > deploy/setup.sh'
expect_ci_to_fail configure 'echo "message(FATAL_ERROR \"broken on purpose\")" >> CMakeLists.txt'
exit "$failed"
