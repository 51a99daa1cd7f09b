// DDPG update throughput at FetchPush sizes (obs 25, goal 3, action 4, 3 x 256 hidden; also 512
// wide and with layer norm, mrl's tuned setting), the single-threaded float GEMM throughput of
// Eigen, libxsmm and oneDNN (fp32 and bf16) on the update's product shapes, and the FMA peak.
// BM_DdpgUpdate's GFLOP/s over BM_FmaPeak's all-core figure is the learner's fraction of peak.
#include <benchmark/benchmark.h>
#include <immintrin.h>

#include <random>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>

#if TDAHER_BENCH_LIBXSMM
#include <libxsmm.h>
#endif
#if TDAHER_BENCH_ONEDNN
#include <oneapi/dnnl/dnnl.hpp>
#endif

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
// 2 forwards and 1 backward, the critic 3 forwards, 1 backward and 1 input-only backward; an
// ensemble of N critics with M drawn targets runs M target forwards and, per critic, 2 forwards,
// 1 backward and 1 input-only backward.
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
  const int n = c.twin_critics ? 2 : c.critics, followed = c.twin_critics ? 1 : n;
  const int m = c.twin_critics || c.target_critics == 0 ? n : c.target_critics;
  return (4 * actor - actor_first) + m * critic + 3 * n * critic + followed * (2 * critic - critic_first);
}

void set_gflops(benchmark::State& state, double flops_per_iteration) {
  state.counters["GFLOP"] =
      benchmark::Counter(flops_per_iteration * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
}

// Args: batch size, hidden width, layer norm (0 or 1), learner threads (DdpgConfig::threads: the
// batch is cut into that many slices, one per thread, or with 2 threads and up to 512 rows split
// by pass: Ddpg::update; batches 512 and 1024 bracket that bound). The GFLOP counter counts the
// matrix products only, so with layer norm it understates the work done.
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
    ->ArgsProduct({{256, 512, 1024, 2048}, {kHidden}, {0}, {1, 2}})
    ->Args({2048, kHidden, 1, 1})
    ->Args({2048, kHidden, 1, 2})
    ->Args({2048, 512, 0, 1})
    ->Args({2048, 512, 0, 2})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

// The same update with ddpg.precision bf16: the products' operands rounded to bfloat16, their sums,
// and everything else, fp32. Its GFLOP/s counts the same flops as BM_DdpgUpdate's, so the two
// rates compare directly against BM_FmaPeak's fp32 figure.
void BM_DdpgUpdateBf16(benchmark::State& state) {
  if (!tdaher::learner::bf16_supported()) {
    state.SkipWithError("no bf16 products on this build or CPU (bf16_supported() is false)");
    return;
  }
  const int batch_size = static_cast<int>(state.range(0));
  DdpgConfig c = kFetchPush;
  c.threads = static_cast<int>(state.range(1));
  c.precision = tdaher::learner::Precision::kBf16;
  Ddpg ddpg(c);
  const TransitionBatch batch = random_batch(c, batch_size);
  ddpg.update_normalizers(batch.o.data(), batch.g.data(), batch_size);
  ddpg.update(batch);
  for (auto _ : state) {
    benchmark::DoNotOptimize(ddpg.update(batch));
  }
  state.counters["updates"] = benchmark::Counter(1, benchmark::Counter::kIsIterationInvariantRate);
  set_gflops(state, update_flops(c, batch_size));
}
BENCHMARK(BM_DdpgUpdateBf16)
    ->ArgNames({"batch", "threads"})
    ->ArgsProduct({{256, 512, 1024, 2048}, {1, 2}})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

// Ensembles of critics at batch 256 (Args: critics, drawn targets, bf16 0 or 1, actor_every,
// threads): 1 critic is BM_DdpgUpdate's update; REDQ's 5 or 10 with 2 drawn cost ~N critics'
// passes, the actor's loss going through every critic, less with a delayed actor. The GFLOP
// counter counts every update as one with the actor's step. On 2 threads an update with the
// actor's step is split by pass, the actor pass's thread copying every critic it reads.
void BM_DdpgUpdateEnsemble(benchmark::State& state) {
  DdpgConfig c = kFetchPush;
  c.critics = static_cast<int>(state.range(0));
  c.target_critics = static_cast<int>(state.range(1));
  c.actor_every = static_cast<int>(state.range(3));
  c.threads = static_cast<int>(state.range(4));
  if (state.range(2) != 0) {
    if (!tdaher::learner::bf16_supported()) {
      state.SkipWithError("no bf16 products on this build or CPU (bf16_supported() is false)");
      return;
    }
    c.precision = tdaher::learner::Precision::kBf16;
  }
  Ddpg ddpg(c);
  const TransitionBatch batch = random_batch(c, 256);
  ddpg.update_normalizers(batch.o.data(), batch.g.data(), 256);
  ddpg.update(batch);
  for (auto _ : state) {
    benchmark::DoNotOptimize(ddpg.update(batch));
  }
  state.counters["updates"] = benchmark::Counter(1, benchmark::Counter::kIsIterationInvariantRate);
  set_gflops(state, update_flops(c, 256));
}
BENCHMARK(BM_DdpgUpdateEnsemble)
    ->ArgNames({"critics", "targets", "bf16", "actor_every", "threads"})
    ->ArgsProduct({{1}, {0}, {0, 1}, {1}, {1}})
    ->ArgsProduct({{5, 10}, {2}, {0, 1}, {1, 4}, {1}})
    ->ArgsProduct({{5, 10}, {2}, {1}, {1, 4}, {2}})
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

// The matrix products of one update slice, each library side by side on the same operands
// (column-major, as the learner holds them): Eigen (TDAHER_GEMM=eigen), libxsmm's JIT kernels (the
// learner's default, src/gemm.cc) and oneDNN's matmul in fp32 and in bf16 with fp32 results (its
// operands converted beforehand, outside the timing). Args: the product and its batch columns
// (128: a slice of batch 256 on 2 threads). Each library's benchmark then checks its result
// against Eigen's and stops with an error if they differ by more than the precision allows.
enum Product : int {
  kHiddenForward,   // Y = W X, 256 x 256 times 256 x batch (a hidden layer's input gradient is
                    // the same product with W transposed beforehand)
  kWeightGradient,  // G += D X^T, 256 x batch times batch x 256
  kFirstLayer,      // Y = W X, 256 x 32 times 32 x batch (the critic's first layer)
  kOutputLayer,     // Y = W X, 4 x 256 times 256 x batch (the actor's last layer)
};

struct ProductShape {
  int m, n, k;
  bool transpose_b;  // b is n x k and used transposed
  double flops() const { return 2.0 * m * n * k; }
};

ProductShape shape_of(const benchmark::State& state) {
  const int batch = static_cast<int>(state.range(1));
  switch (static_cast<Product>(state.range(0))) {
    case kHiddenForward: return {kHidden, batch, kHidden, false};
    case kWeightGradient: return {kHidden, kHidden, batch, true};
    case kFirstLayer: return {kHidden, batch, 32, false};
    case kOutputLayer: return {4, batch, kHidden, false};
  }
  return {};
}

struct Operands {
  Eigen::MatrixXf a, b, c;
  Eigen::MatrixXf expected;  // Eigen's c after one product
  explicit Operands(const ProductShape& p)
      : a(Eigen::MatrixXf::Random(p.m, p.k)),
        b(p.transpose_b ? Eigen::MatrixXf::Random(p.n, p.k) : Eigen::MatrixXf::Random(p.k, p.n)),
        c(Eigen::MatrixXf::Zero(p.m, p.n)) {
    expected = p.transpose_b ? Eigen::MatrixXf(a * b.transpose()) : Eigen::MatrixXf(a * b);
  }
  // Largest difference from Eigen relative to the largest |value|, after c was zeroed and one
  // product added to it.
  double relative_error() const { return (c - expected).cwiseAbs().maxCoeff() / expected.cwiseAbs().maxCoeff(); }
};

void count_flops(benchmark::State& state, const ProductShape& p) {
  state.counters["GFLOP"] = benchmark::Counter(p.flops() * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
}

// The GFLOP counter, and the check of a library's product (in x.c) against Eigen's.
void report(benchmark::State& state, const ProductShape& p, const Operands& x, double tolerance) {
  if (x.relative_error() > tolerance) state.SkipWithError("the product differs from Eigen's");
  count_flops(state, p);
  state.counters["rel_error"] = x.relative_error();
}

void BM_GemmEigen(benchmark::State& state) {
  const ProductShape p = shape_of(state);
  Operands x(p);
  for (auto _ : state) {
    if (p.transpose_b) {
      x.c.noalias() += x.a * x.b.transpose();
    } else {
      x.c.noalias() = x.a * x.b;
    }
    benchmark::ClobberMemory();
  }
  count_flops(state, p);  // Eigen's product is the reference the others are checked against
}

#define TDAHER_GEMM_ARGS                                                                        \
  ArgNames({"product", "batch"})                                                                \
      ->ArgsProduct({{kHiddenForward, kWeightGradient, kFirstLayer, kOutputLayer}, {128, 256}}) \
      ->Unit(benchmark::kMicrosecond)
BENCHMARK(BM_GemmEigen)->TDAHER_GEMM_ARGS;

#if TDAHER_BENCH_LIBXSMM
void BM_GemmLibxsmm(benchmark::State& state) {
  const ProductShape p = shape_of(state);
  Operands x(p);
  const float alpha = 1, beta = p.transpose_b ? 1.0f : 0.0f;
  const int flags = p.transpose_b ? LIBXSMM_GEMM_FLAG_TRANS_B : LIBXSMM_GEMM_FLAG_NONE;
  const int lda = p.m, ldb = static_cast<int>(x.b.rows()), ldc = p.m;
  const libxsmm_smmfunction kernel =
      libxsmm_smmdispatch(p.m, p.n, p.k, &lda, &ldb, &ldc, &alpha, &beta, &flags, nullptr);
  if (kernel == nullptr) {
    state.SkipWithError("libxsmm has no kernel for this shape");
    return;
  }
  for (auto _ : state) {
    kernel(x.a.data(), x.b.data(), x.c.data());
    benchmark::ClobberMemory();
  }
  x.c.setZero();
  kernel(x.a.data(), x.b.data(), x.c.data());
  report(state, p, x, 1e-5);
  state.SetLabel(libxsmm_get_target_arch());
}
BENCHMARK(BM_GemmLibxsmm)->TDAHER_GEMM_ARGS;
#endif

#if TDAHER_BENCH_ONEDNN
// oneDNN's matmul is row-major in its logical dims: the column-major c = a op(b) is the row-major
// c^T = op(b)^T a^T, each operand a strided view of the same memory.
template <dnnl::memory::data_type kOperand> void gemm_onednn(benchmark::State& state) {
  using dims = dnnl::memory::dims;
  const ProductShape p = shape_of(state);
  Operands x(p);
  const dnnl::engine engine(dnnl::engine::kind::cpu, 0);
  dnnl::stream stream(engine);
  const auto ldb = static_cast<dnnl::memory::dim>(x.b.rows());
  const dims src_dims{p.n, p.k}, src_strides = p.transpose_b ? dims{1, ldb} : dims{ldb, 1};
  const dims weights_dims{p.k, p.m}, weights_strides{p.m, 1};
  const dnnl::memory::desc src(src_dims, kOperand, src_strides), weights(weights_dims, kOperand, weights_strides);
  const dnnl::memory::desc dst({p.n, p.m}, dnnl::memory::data_type::f32, dims{p.m, 1});
  dnnl::primitive_attr attr;
  if (p.transpose_b) {
    dnnl::post_ops accumulate;  // c += ..., as the weight gradient adds to the slice's sum
    accumulate.append_sum(1.0f);
    attr.set_post_ops(accumulate);
  }
  const dnnl::matmul matmul(dnnl::matmul::primitive_desc(dnnl::matmul::desc(src, weights, dst), attr, engine));
  // Operands in the primitive's type: the fp32 matrices themselves, or bf16 copies of them.
  const auto operand = [&](const Eigen::MatrixXf& m, const dims& d, const dims& strides) {
    dnnl::memory f32({d, dnnl::memory::data_type::f32, strides}, engine, const_cast<float*>(m.data()));
    if (kOperand == dnnl::memory::data_type::f32) return f32;
    dnnl::memory converted({d, kOperand, strides}, engine);
    dnnl::reorder(f32, converted).execute(stream, f32, converted);
    stream.wait();
    return converted;
  };
  const dnnl::memory b_memory = operand(x.b, src_dims, src_strides);
  const dnnl::memory a_memory = operand(x.a, weights_dims, weights_strides);
  const dnnl::memory c_memory(dst, engine, x.c.data());
  const std::unordered_map<int, dnnl::memory> args{
      {DNNL_ARG_SRC, b_memory}, {DNNL_ARG_WEIGHTS, a_memory}, {DNNL_ARG_DST, c_memory}};
  for (auto _ : state) {
    matmul.execute(stream, args);
    stream.wait();
  }
  x.c.setZero();
  matmul.execute(stream, args);
  stream.wait();
  // bf16 keeps 8 bits of mantissa: sums of k such products are good to about 1e-2 of their scale.
  report(state, p, x, kOperand == dnnl::memory::data_type::f32 ? 1e-5 : 3e-2);
}
void BM_GemmOnednnF32(benchmark::State& state) { gemm_onednn<dnnl::memory::data_type::f32>(state); }
void BM_GemmOnednnBf16(benchmark::State& state) { gemm_onednn<dnnl::memory::data_type::bf16>(state); }
BENCHMARK(BM_GemmOnednnF32)->TDAHER_GEMM_ARGS;
BENCHMARK(BM_GemmOnednnBf16)->TDAHER_GEMM_ARGS;
#endif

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
