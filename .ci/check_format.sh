#!/usr/bin/env bash
# Fails, naming each file and line, when a tracked C++ file differs from what clang-format-14
# makes of it with the repository's .clang-format. Fix with:
#   git ls-files '*.cc' '*.h' | xargs clang-format-14 -i
set -euo pipefail
cd "$(dirname "$0")/.."
format=$(command -v clang-format-14 || command -v clang-format || true)
[[ -n $format ]] || { echo "check_format: clang-format-14 is not installed (deploy/setup.sh installs it)" >&2; exit 1; }
git ls-files -z '*.cc' '*.h' | xargs -0 "$format" --dry-run --Werror
echo "check_format: $(git ls-files '*.cc' '*.h' | wc -l) files as .clang-format lays them out"
