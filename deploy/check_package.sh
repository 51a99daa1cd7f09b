#!/usr/bin/env bash
# Builds the Debian package from a built tree and checks it unpacked, without installing it:
# the files it must hold (and that no test or benchmark binary is among them), Depends computed
# by dpkg-shlibdeps, the unit files with `systemd-analyze verify`, and that the unpacked
# PREFIX/bin/tdaher, run from another folder with no TDAHER_* variables set, finds its MJCF
# assets and DDS profiles in PREFIX/share/tdaher rather than in the source tree it was built
# from: a broken asset or a missing profile in the unpacked tree must make it fail with that
# tree's path in the message, and (with strace) it opens nothing under the source tree. Then
# `envs`, a scripted rollout, a short `train --inproc` and a short distributed `train` (DDS
# domain 141), `export --onnx` and `import tdaher` from there. Prints one PASS/FAIL line per check and a verdict; exit 1 on any
# failure. Takes about 20-30 s on 2 cores.
# Usage: deploy/check_package.sh [BUILD_DIR]    (default build/, after cmake --build)
set -uo pipefail
cd "$(dirname "$0")/.."
src=$PWD
build=$(cd "${1:-build}" && pwd) || { echo "check_package: FAIL: no build folder ${1:-build}"; exit 1; }
domain=141  # DDS domain of the nodes started below; no test uses it

tmp=$(mktemp -d /tmp/tdaher_pkgcheck.XXXXXX)
replay_pid=""
cleanup() {
  if [ -n "$replay_pid" ]; then kill "$replay_pid" 2>/dev/null; wait "$replay_pid" 2>/dev/null; fi
  rm -rf "$tmp"
}
trap cleanup EXIT
failed=0
checks=0
pass() { checks=$((checks + 1)); echo "PASS: $*"; }
fail() { checks=$((checks + 1)); failed=$((failed + 1)); echo "FAIL: $*"; }
check() {  # check NAME COMMAND...: PASS if the command succeeds
  local name=$1; shift
  if "$@" >"$tmp/last.log" 2>&1; then pass "$name"; else fail "$name"; sed 's/^/    /' "$tmp/last.log" | tail -20; fi
}

# --- build the package -------------------------------------------------------------------
rm -f "$build"/tdaher_*.deb
if ! (cd "$build" && cpack -G DEB) >"$tmp/cpack.log" 2>&1; then
  fail "cpack -G DEB"; tail -30 "$tmp/cpack.log"; echo "check_package: FAIL"; exit 1
fi
debs=("$build"/tdaher_*.deb)
deb=${debs[0]}
pass "cpack -G DEB: $(basename "$deb"), $(du -k "$deb" | cut -f1) KiB"

root=$tmp/root
dpkg-deb -x "$deb" "$root"
bin=$root/usr/bin/tdaher
share=$root/usr/share/tdaher

# --- contents --------------------------------------------------------------------------------
has_all() {  # has_all DEST_DIR SRC_FILES...: every source file is in DEST_DIR, byte for byte
  local dest=$1; shift
  for f in "$@"; do cmp -s "$f" "$dest/$(basename "$f")" || { echo "missing or different: $dest/$(basename "$f")"; return 1; }; done
}
check "only usr/bin/tdaher in usr/bin" test "$(ls "$root/usr/bin")" = tdaher
check "no test or bench binary" test -z "$(find "$root" -type f \( -name '*_test' -o -name '*_bench' -o -name '*.a' \) -print)"
check "MJCF assets in share/tdaher/assets/fetch" has_all "$share/assets/fetch" "$src"/envs/assets/fetch/*.xml
check "configs in share/tdaher/config" has_all "$share/config" "$src"/config/*.yaml
check "DDS profiles in share/tdaher/dds" has_all "$share/dds" "$src"/deploy/dds/*.xml
check "README.md in share/doc/tdaher" has_all "$root/usr/share/doc/tdaher" "$src/README.md"
check "docs/ in share/doc/tdaher/docs" diff -r "$src/docs" "$root/usr/share/doc/tdaher/docs"
check "systemd units in lib/systemd/system" has_all "$root/usr/lib/systemd/system" "$src"/deploy/systemd/*.service
check "example env file" test -f "$root/usr/share/doc/tdaher/examples/tdaher.env.example"
depends=$(dpkg-deb -f "$deb" Depends)
check "Depends from dpkg-shlibdeps (libc6, libmujoco, libfastrtps, libddsc, libyaml-cpp): $depends" \
  bash -c '[[ $1 == *libc6* && $1 == *libmujoco* && $1 == *libfastrtps* && $1 == *libddsc* && $1 == *libyaml-cpp* ]]' _ "$depends"
check "binary has no RUNPATH into the build tree" bash -c '! readelf -d "$1" | grep -q "$2"' _ "$bin" "$build"

# The unit templates as systemd reads them, for one instance, with ExecStart pointed at the
# unpacked binary (verify wants an executable there).
if command -v systemd-analyze >/dev/null; then
  mkdir -p "$tmp/units"
  for f in "$root"/usr/lib/systemd/system/tdaher-*@.service; do
    u=$(basename "$f" .service)
    sed "s|^ExecStart=/usr/bin/tdaher |ExecStart=$bin |" "$f" >"$tmp/units/${u}pkgcheck.service"
  done
  units_ok() {  # exit 0 and no message about our units (others' may be loaded as dependencies)
    local out rc
    out=$(timeout 60 systemd-analyze verify "$tmp"/units/*.service 2>&1); rc=$?
    echo "$out"
    [ "$rc" -eq 0 ] && ! grep -q "tdaher-" <<<"$out"
  }
  check "systemd-analyze verify the three units (instance pkgcheck)" units_ok
else
  echo "SKIP: systemd-analyze not installed (the unit check)"
fi

# --- the unpacked binary, from another folder, no TDAHER_* variables -----------------------
mkdir -p "$tmp/work"
cd "$tmp/work"
unset TDAHER_ASSETS TDAHER_DDS_PROFILES
check "tdaher envs" "$bin" envs
check "tdaher rollout --task FetchPush --episodes 2 --seed 0 --policy scripted" \
  "$bin" rollout --task FetchPush --episodes 2 --seed 0 --policy scripted
sed 's/^/    /' "$tmp/last.log"

# Assets: the same file broken in the unpacked tree only must break the rollout, naming it.
expect_fail_naming() {  # expect_fail_naming PATH COMMAND...: the command fails and prints PATH
  local path=$1; shift
  if "$@" >"$tmp/neg.log" 2>&1; then echo "succeeded, expected a failure naming $path"; return 1; fi
  grep -qF "$path" "$tmp/neg.log" || { echo "failed without naming $path:"; cat "$tmp/neg.log"; return 1; }
  cat "$tmp/neg.log"
}
xml=$share/assets/fetch/push.xml
cp "$xml" "$tmp/push.xml.orig"
echo '<mujoco><broken' >"$xml"
check "assets come from the unpacked share/tdaher (broken there: rollout fails naming $xml)" \
  expect_fail_naming "$xml" "$bin" rollout --task FetchPush --episodes 1 --seed 0 --policy scripted
cp "$tmp/push.xml.orig" "$xml"

# DDS profiles: a replay node (a participant with the default profile) starts and stays up;
# with the unpacked tree's profile moved away it stops at once, naming the missing file.
cfg=$share/config/fetch_reach.yaml
replay_up() {
  "$bin" replay --config "$cfg" --run pkgcheck --set dds.domain_id=$domain >"$tmp/replay.log" 2>&1 &
  replay_pid=$!
  sleep 3
  if ! kill -0 "$replay_pid" 2>/dev/null; then wait "$replay_pid"; replay_pid=""; cat "$tmp/replay.log"; return 1; fi
  kill "$replay_pid"; wait "$replay_pid"
  local rc=$?
  replay_pid=""
  [ "$rc" -eq 0 ] || { echo "replay exit $rc after SIGTERM"; cat "$tmp/replay.log"; return 1; }
}
check "tdaher replay starts with the packaged DDS profile and stops on SIGTERM" replay_up
profile=$share/dds/fastdds_local.xml
mv "$profile" "$tmp/fastdds_local.xml"
check "DDS profile comes from the unpacked share/tdaher (moved away: replay fails naming $profile)" \
  expect_fail_naming "$profile" timeout 20 "$bin" replay --config "$cfg" --run pkgcheck --set dds.domain_id=$domain
mv "$tmp/fastdds_local.xml" "$profile"

# Nothing under the source tree is opened (a rollout and a DDS participant), where strace is.
if command -v strace >/dev/null && strace -o /dev/null true 2>/dev/null; then
  no_source_access() {
    strace -f -qq -e trace=%file -o "$tmp/strace.log" "$bin" rollout --task FetchPush --episodes 1 --seed 0 --policy scripted || return 1
    ! grep -F "\"$src/" "$tmp/strace.log" || return 1
    grep -qF "\"$share/assets/fetch/push.xml\"" "$tmp/strace.log"
  }
  check "strace: the rollout opens $share/assets/fetch/push.xml and nothing under $src" no_source_access
else
  echo "SKIP: strace missing or not allowed to trace here (the file-access check)"
fi

# A short in-process training run of the packaged config, writing runs/ in this folder.
check "tdaher train --inproc (packaged fetch_reach.yaml, 1 epoch of 1 cycle)" \
  "$bin" train --config "$cfg" --inproc --set train.epochs=1 --set train.cycles_per_epoch=1 \
  --set train.batches_per_cycle=5 --set train.n_test_rollouts=2
check "train wrote runs/FetchReach-seed0/progress.csv in the working folder" \
  test -s "$tmp/work/runs/FetchReach-seed0/progress.csv"

# A short distributed run: replay, learner and one actor process over DDS, spawned from the
# unpacked binary, with the packaged profile.
check "tdaher train (distributed, 1 actor, 500 env steps, domain $domain)" \
  timeout 120 "$bin" train --config "$cfg" --actors 1 --run-dir runs/dist --set dds.domain_id=$domain \
  --set train.epochs=1 --set train.cycles_per_epoch=5 --set train.n_test_rollouts=2
check "the distributed run wrote a progress.csv row with updates" \
  awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "updates") c = i } NR == 2 && $c > 0 { ok = 1 } END { exit !ok }' \
  "$tmp/work/runs/dist/progress.csv"

# The exported policy and the Python module from the unpacked tree (from this folder, so nothing
# of the build tree's package is on the path): the env finds the unpacked tree's assets from the
# module's own location, and a trained run's policy loads.
check "tdaher export --onnx of the in-process run" \
  "$bin" export --run-dir runs/FetchReach-seed0 --onnx "$tmp/work/reach.onnx"
pkg=$root/usr/lib/python3/dist-packages
if [ -d "$pkg/tdaher" ]; then
  check "python3: import tdaher from $pkg; FetchPush reset and step; the run's policy acts" \
    env PYTHONPATH="$pkg" /usr/bin/python3 -c "
import tdaher, sys
assert tdaher._core.default_asset_dir().startswith('$share'), tdaher._core.default_asset_dir()
e = tdaher.make('FetchPush'); o, _ = e.reset(seed=0); print(e.step(e.action_space.sample())[1])
print(tdaher.load_policy('runs/FetchReach-seed0')(tdaher.make('FetchReach').reset(seed=0)[0]))"
  check "the module is the unpacked one" env PYTHONPATH="$pkg" /usr/bin/python3 -c "
import tdaher; assert tdaher.__file__.startswith('$pkg'), tdaher.__file__"
else
  echo "SKIP: the package holds no Python module (built with TDAHER_PYTHON=OFF)"
fi

if [ "$failed" -eq 0 ]; then
  echo "check_package: PASS ($checks checks, $(basename "$deb"))"
else
  echo "check_package: FAIL ($failed of $checks checks failed)"
  exit 1
fi
