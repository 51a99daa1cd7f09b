// Env steps/s per task, raw mj_step/s on the same models, and the env's own overhead:
//   ./build/bin/envs_bench
// BM_Overhead times, on one physics state, 20 raw mj_step calls (on a copy of the env's mjData)
// and then the env step from that state, alternating, so the ratio is measured in one run.
#include <benchmark/benchmark.h>
#include <mujoco/mujoco.h>

#include <chrono>
#include <random>
#include <vector>

#include "tdaher/envs/fetch_env.h"

namespace tdaher::envs {
namespace {

const TaskSpec& task_of(const benchmark::State& state) { return all_tasks()[state.range(0)]; }

std::vector<double> random_actions(int n) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<double> a(static_cast<std::size_t>(n) * kActionDim);
  for (double& x : a) x = u(rng);
  return a;
}

constexpr int kActions = 1000;

void BM_EnvStep(benchmark::State& state) {
  FetchEnv env(task_of(state));
  Observation obs = env.make_observation();
  const std::vector<double> actions = random_actions(kActions);
  std::uint64_t seed = 0;
  env.reset(seed, &obs);
  int t = 0;
  for (auto _ : state) {
    env.step(std::span(actions).subspan((t % kActions) * kActionDim, kActionDim), &obs);
    if (++t % kMaxEpisodeSteps == 0) {
      state.PauseTiming();
      env.reset(++seed, &obs);
      state.ResumeTiming();
    }
  }
  state.SetItemsProcessed(state.iterations());
  state.SetLabel(std::string(task_of(state).name) + ", items = env steps");
}

void BM_RawMjStep(benchmark::State& state) {
  FetchEnv env(task_of(state));
  Observation obs = env.make_observation();
  env.reset(0, &obs);
  const mjModel* m = env.model();
  mjData* d = env.data();
  for (auto _ : state) mj_step(m, d);
  state.SetItemsProcessed(state.iterations());
  state.SetLabel(std::string(task_of(state).name) + ", items = mj_step calls");
}

void BM_Overhead(benchmark::State& state) {
  using clock = std::chrono::steady_clock;
  FetchEnv env(task_of(state));
  Observation obs = env.make_observation();
  const std::vector<double> actions = random_actions(kActions);
  const mjModel* m = env.model();
  mjData* raw = mj_makeData(m);
  std::uint64_t seed = 0;
  env.reset(seed, &obs);
  double env_s = 0, raw_s = 0;
  int t = 0;
  for (auto _ : state) {
    mj_copyData(raw, m, env.data());
    const auto t0 = clock::now();
    for (int i = 0; i < kSubsteps; ++i) mj_step(m, raw);
    const auto t1 = clock::now();
    env.step(std::span(actions).subspan((t % kActions) * kActionDim, kActionDim), &obs);
    const auto t2 = clock::now();
    raw_s += std::chrono::duration<double>(t1 - t0).count();
    env_s += std::chrono::duration<double>(t2 - t1).count();
    state.SetIterationTime(std::chrono::duration<double>(t2 - t1).count());
    if (++t % kMaxEpisodeSteps == 0) env.reset(++seed, &obs);
  }
  mj_deleteData(raw);
  const double n = static_cast<double>(state.iterations());
  state.counters["env_step_us"] = env_s / n * 1e6;
  state.counters["raw20_us"] = raw_s / n * 1e6;
  state.counters["overhead_ratio"] = env_s / raw_s;
  state.SetLabel(std::string(task_of(state).name) + ", time = env step only");
}

BENCHMARK(BM_EnvStep)->DenseRange(0, 3);
BENCHMARK(BM_RawMjStep)->DenseRange(0, 3);
BENCHMARK(BM_Overhead)->DenseRange(0, 3)->UseManualTime()->MinTime(2.0);

}  // namespace
}  // namespace tdaher::envs

BENCHMARK_MAIN();
