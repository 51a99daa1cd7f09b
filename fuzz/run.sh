#!/usr/bin/env bash
# Builds the libFuzzer harnesses (preset fuzz: clang-14 with ASan + UBSan, in build-fuzz/) and runs
# each for SECONDS (default 20) from its seed corpus fuzz/corpus/NAME. New inputs go to a scratch
# folder, not the tree. A crash, a sanitizer report or a failed check stops that harness with the
# input saved as build-fuzz/findings/NAME/crash-*, and the script exits 1 after the others ran.
# Each finding, once fixed, goes to fuzz/regressions/NAME/ (replayed before fuzzing) and into a
# unit test of the code it broke.
#   fuzz/run.sh [SECONDS]      (CI runs 20 s each; a long run: fuzz/run.sh 3600)
# The mutations follow FUZZ_SEED (default 1: a CI run tries the same sequence of inputs each time,
# as far as its seconds reach; FUZZ_SEED=0 takes a random seed, as a long run should).
set -euo pipefail
seconds=${1:-20}
fuzz_seed=${FUZZ_SEED:-1}
cd "$(dirname "$0")/.."
cmake --preset fuzz > /dev/null
cmake --build --preset fuzz
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
failed=()
for name in config learner_checkpoint replay_checkpoint episode policy_weights wire; do
  mkdir -p "$scratch/$name" "build-fuzz/findings/$name"
  # Inputs that once failed (fuzz/regressions/NAME) must pass first.
  if compgen -G "fuzz/regressions/$name/*" > /dev/null; then
    if ! build-fuzz/bin/fuzz_$name fuzz/regressions/$name/* > "build-fuzz/findings/$name/regressions.txt" 2>&1; then
      failed+=("$name (regression)")
      tail -30 "build-fuzz/findings/$name/regressions.txt"
      continue
    fi
  fi
  echo "fuzz: $name for ${seconds}s"
  if ! build-fuzz/bin/fuzz_$name -seed="$fuzz_seed" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
        -artifact_prefix="build-fuzz/findings/$name/" "$scratch/$name" "fuzz/corpus/$name" \
        > "build-fuzz/findings/$name/log.txt" 2>&1; then
    failed+=("$name")
    tail -30 "build-fuzz/findings/$name/log.txt"
  fi
  grep -E "^stat::number_of_executed_units|^stat::new_units_added" "build-fuzz/findings/$name/log.txt" | tr '\n' ' '
  echo
done
if [ ${#failed[@]} -gt 0 ]; then
  echo "fuzz: FAILED: ${failed[*]} (inputs in build-fuzz/findings/)" >&2
  exit 1
fi
echo "fuzz: PASS (6 harnesses, ${seconds}s each)"
