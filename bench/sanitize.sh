#!/usr/bin/env bash
# The sanitizer suite: every ctest test built with ASan + UBSan (preset debug, in build-debug/:
# our asserts on), run with the options and the vendor-library suppressions of tests/sanitizers/
# (the debug test preset sets ASAN_OPTIONS, LSAN_OPTIONS and UBSAN_OPTIONS). Any report from our
# own code fails its test. -O2 with Eigen's internal asserts off (ASan checks the bounds; with
# them and -O1 the in-process FetchReach test had not ended after 15 min). Too long for CI.
#   bench/sanitize.sh                 # everything
#   bench/sanitize.sh -R ReplayNode   # extra arguments go to ctest
set -euo pipefail
cd "$(dirname "$0")/.."
start=$(date +%s)
cmake --preset debug > /dev/null
cmake --build --preset debug
echo "sanitize: build done after $(( $(date +%s) - start )) s"
status=0
ctest --preset debug "$@" || status=$?
echo "sanitize: ctest exit $status after $(( $(date +%s) - start )) s"
exit $status
