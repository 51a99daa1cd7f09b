// DDPG update throughput at FetchPush sizes (obs 25, goal 3, action 4, 3 x 256 hidden; also 512
// wide and with layer norm, mrl's tuned setting) and
// Eigen's single-threaded float GEMM throughput on the learner's hidden-layer shapes.
// Compare BM_DdpgUpdate's GFLOP/s with BM_EigenGemm*'s at the same batch to see how close the
// learner runs to the machine's GEMM limit.
#include <benchmark/benchmark.h>
#include <immintrin.h>

#include <random>
#include <vector>

#include <Eigen/Core>

#include "tdaher/learner/ddpg.h"
#include "tdaher/learner/policy.h"

namespace {

using tdaher::learner::Ddpg;
using tdaher::learner::DdpgConfig;
using tdaher::learner::TransitionBatch;

const DdpgConfig kFetchPush = [] {
  DdpgConfig c;
  c.obs_dim = 25, c.goal_dim = 3, c.action_dim = 4;
  return c;
}();
const int kHidden = kFetchPush.hidden;  // 256

std::vector<float> uniform(std::size_t n, float low, float high, std::mt19937& rng) {
  std::uniform_real_distribution<float> dist(low, high);
  std::vector<float> values(n);
  for (float& v : values) v = dist(rng);
  return values;
}

TransitionBatch random_batch(const DdpgConfig& c, int size) {
  std::mt19937 rng(1);
  const auto n = static_cast<std::size_t>(size);
  TransitionBatch batch{size,
                        uniform(n * static_cast<std::size_t>(c.obs_dim), -1, 1, rng),
                        uniform(n * static_cast<std::size_t>(c.goal_dim), -1, 1, rng),
                        uniform(n * static_cast<std::size_t>(c.action_dim), -1, 1, rng),
                        uniform(n * static_cast<std::size_t>(c.obs_dim), -1, 1, rng),
                        uniform(n, -1, 0, rng)};
  return batch;
}

// Matrix-product FLOPs of one Ddpg::update, elementwise work left out. A net's forward pass
// costs sum_l 2 B w_l w_(l+1); its weight gradients cost the same; its input gradients cost
// the same less the first layer unless d loss / d input is wanted. Per update the actor runs
// 2 forwards and 1 backward, the critic 3 forwards, 1 backward and 1 input-only backward.
double update_flops(const DdpgConfig& c, int batch) {
  auto products = [&](int in, int out, double* first_layer) {
    std::vector<int> widths{in};
    widths.insert(widths.end(), static_cast<std::size_t>(c.layers), c.hidden);
    widths.push_back(out);
    double total = 0;
    for (std::size_t l = 0; l + 1 < widths.size(); ++l) {
      total += 2.0 * batch * widths[l] * widths[l + 1];
    }
    *first_layer = 2.0 * batch * widths[0] * widths[1];
    return total;
  };
  double actor_first = 0, critic_first = 0;
  const double actor = products(c.obs_dim + c.goal_dim, c.action_dim, &actor_first);
  const double critic = products(c.obs_dim + c.goal_dim + c.action_dim, 1, &critic_first);
  return (4 * actor - actor_first) + (6 * critic - critic_first);
}

void set_gflops(benchmark::State& state, double flops_per_iteration) {
  state.counters["GFLOP"] =
      benchmark::Counter(flops_per_iteration * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
}

// Args: batch size, hidden width, layer norm (0 or 1), learner threads (DdpgConfig::threads: the
// batch is cut into that many slices, one per thread). The GFLOP counter counts the matrix
// products only, so with layer norm it understates the work done.
void BM_DdpgUpdate(benchmark::State& state) {
  const int batch_size = static_cast<int>(state.range(0));
  DdpgConfig c = kFetchPush;
  c.hidden = static_cast<int>(state.range(1));
  c.layer_norm = state.range(2) != 0;
  c.threads = static_cast<int>(state.range(3));
  Ddpg ddpg(c);
  const TransitionBatch batch = random_batch(c, batch_size);
  ddpg.update_normalizers(batch.o.data(), batch.g.data(), batch_size);
  ddpg.update(batch);  // sizes the reused buffers
  for (auto _ : state) {
    benchmark::DoNotOptimize(ddpg.update(batch));
  }
  state.counters["updates"] = benchmark::Counter(1, benchmark::Counter::kIsIterationInvariantRate);
  set_gflops(state, update_flops(c, batch_size));
}
BENCHMARK(BM_DdpgUpdate)
    ->ArgNames({"batch", "hidden", "layer_norm", "threads"})
    ->ArgsProduct({{256, 2048}, {kHidden}, {0}, {1, 2}})
    ->Args({2048, kHidden, 1, 1})
    ->Args({2048, kHidden, 1, 2})
    ->Args({2048, 512, 0, 1})
    ->Args({2048, 512, 0, 2})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

// An actor's policy forward pass (learner::Policy::act) for n rows at once: n = 1 is what an
// actor does per env step today; n = 10 is one step of a test round's 10 episodes side by side.
// The "actions" counter is rows per second.
void BM_PolicyAct(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const Ddpg ddpg(kFetchPush);
  tdaher::learner::Policy policy(kFetchPush, ddpg.policy_parameters());
  std::mt19937 rng(1);
  const std::vector<float> o = uniform(static_cast<std::size_t>(n * kFetchPush.obs_dim), -1, 1, rng);
  const std::vector<float> g = uniform(static_cast<std::size_t>(n * kFetchPush.goal_dim), -1, 1, rng);
  std::vector<float> u(static_cast<std::size_t>(n * kFetchPush.action_dim));
  for (auto _ : state) {
    policy.act(o.data(), g.data(), n, u.data());
    benchmark::DoNotOptimize(u.data());
  }
  state.counters["actions"] = benchmark::Counter(n, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_PolicyAct)->Arg(1)->Arg(10)->Unit(benchmark::kMicrosecond);

// Y = W X, 256 x 256 times 256 x batch: a hidden layer's forward pass (its input gradient is the
// same product with W transposed).
void BM_EigenGemmLayerForward(benchmark::State& state) {
  const auto batch = static_cast<Eigen::Index>(state.range(0));
  const Eigen::MatrixXf w = Eigen::MatrixXf::Random(kHidden, kHidden);
  const Eigen::MatrixXf x = Eigen::MatrixXf::Random(kHidden, batch);
  Eigen::MatrixXf y(kHidden, batch);
  for (auto _ : state) {
    y.noalias() = w * x;
    benchmark::DoNotOptimize(y.data());
    benchmark::ClobberMemory();
  }
  set_gflops(state, 2.0 * kHidden * kHidden * static_cast<double>(batch));
}
BENCHMARK(BM_EigenGemmLayerForward)->Arg(256)->Arg(2048)->Unit(benchmark::kMicrosecond);

// G += D X^T, 256 x batch times batch x 256: a hidden layer's weight gradient.
void BM_EigenGemmWeightGradient(benchmark::State& state) {
  const auto batch = static_cast<Eigen::Index>(state.range(0));
  const Eigen::MatrixXf d = Eigen::MatrixXf::Random(kHidden, batch);
  const Eigen::MatrixXf x = Eigen::MatrixXf::Random(kHidden, batch);
  Eigen::MatrixXf g = Eigen::MatrixXf::Zero(kHidden, kHidden);
  for (auto _ : state) {
    g.noalias() += d * x.transpose();
    benchmark::DoNotOptimize(g.data());
    benchmark::ClobberMemory();
  }
  set_gflops(state, 2.0 * kHidden * kHidden * static_cast<double>(batch));
}
BENCHMARK(BM_EigenGemmWeightGradient)->Arg(256)->Arg(2048)->Unit(benchmark::kMicrosecond);

// The machine's float FMA peak: kChains independent chains of fused multiply-adds on the widest
// vectors this build targets (AVX-512, else AVX2), enough chains to hide the FMA latency on every
// FMA unit. Run on one thread and on one thread per core; BM_DdpgUpdate's GFLOP/s over the
// all-core figure is the learner's fraction of peak.
#if defined(__AVX512F__)
using FmaVector = __m512;
inline FmaVector splat(float x) { return _mm512_set1_ps(x); }
inline FmaVector fused(FmaVector a, FmaVector b, FmaVector c) { return _mm512_fmadd_ps(a, b, c); }
inline float first_lane(FmaVector v) { return _mm512_cvtss_f32(v); }
#elif defined(__FMA__)
using FmaVector = __m256;
inline FmaVector splat(float x) { return _mm256_set1_ps(x); }
inline FmaVector fused(FmaVector a, FmaVector b, FmaVector c) { return _mm256_fmadd_ps(a, b, c); }
inline float first_lane(FmaVector v) { return _mm256_cvtss_f32(v); }
#endif

void BM_FmaPeak(benchmark::State& state) {
#if defined(__AVX512F__) || defined(__FMA__)
  constexpr int kChains = 16;
  constexpr int kRepeats = 1024;
  constexpr double kLanes = sizeof(FmaVector) / sizeof(float);
  FmaVector acc[kChains];  // NOLINT: a std::array of a vector type drops its alignment attribute
  for (int c = 0; c < kChains; ++c) acc[c] = splat(static_cast<float>(c));
  const FmaVector a = splat(0.999999f), b = splat(1e-7f);  // acc * a + b stays bounded
  for (auto _ : state) {
    for (int r = 0; r < kRepeats; ++r) {
      for (FmaVector& v : acc) v = fused(v, a, b);
    }
  }
  float sink = 0;
  for (const FmaVector& v : acc) sink += first_lane(v);
  benchmark::DoNotOptimize(sink);
  // Google Benchmark adds up a counter over the threads and also divides by the real time per
  // iteration across all of them; per thread's share, the figure is the threads' total FLOP/s.
  state.counters["GFLOP"] = benchmark::Counter(2.0 * kLanes * kChains * kRepeats * 1e-9 / state.threads(),
                                               benchmark::Counter::kIsIterationInvariantRate);
  state.SetLabel(kLanes == 16 ? "AVX-512" : "AVX2");
#else
  state.SkipWithError("built without FMA instructions (TDAHER_NATIVE=OFF on a generic x86-64 target)");
#endif
}
BENCHMARK(BM_FmaPeak)->Threads(1)->ThreadPerCpu()->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
