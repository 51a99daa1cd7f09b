#!/usr/bin/env bash
# The learner's matrix products on each library, in one run (the machines are shared and noisy:
# compare the figures of one call): Ddpg::update at batch 256 and 2048 on 1 and 2 threads with
# libxsmm (learner_bench, the default TDAHER_GEMM) and with Eigen (learner_bench_eigen), the
# single-threaded products of an update slice on Eigen, libxsmm and oneDNN (fp32, bf16), and the
# FMA peak on one thread and on every core; and the update with ddpg.precision bf16 (BM_DdpgUpdateBf16).
#   bench/gemm_compare.sh [BUILD_DIR]          (default build/; prints the raw benchmark output)
# The update's fraction of peak is BM_DdpgUpdate's GFLOP/s over BM_FmaPeak/threads:2's.
set -euo pipefail
build=${1:-"$(cd "$(dirname "$0")/.." && pwd)/build"}
update='BM_DdpgUpdate/batch:(256|2048)/hidden:256/layer_norm:0'
for bench in learner_bench_eigen learner_bench; do
  [[ -x "$build/bin/$bench" ]] || { echo "gemm_compare: $build/bin/$bench is not built (cmake --build $build)" >&2; exit 1; }
done
echo "== $(date -u +%FT%TZ), $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2-), $(nproc) cores"
echo "== Ddpg::update with Eigen's products (learner_bench_eigen)"
"$build/bin/learner_bench_eigen" --benchmark_filter="$update" --benchmark_min_time=1
echo "== Ddpg::update with libxsmm's (learner_bench), the products per library, the FMA peak"
OMP_NUM_THREADS=1 "$build/bin/learner_bench" --benchmark_filter="$update|BM_DdpgUpdateBf16|BM_Gemm|BM_FmaPeak" --benchmark_min_time=0.5
