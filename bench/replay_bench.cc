// HER sampling speed and replay memory on a full FetchPush-sized buffer (1M transitions):
//   ./build/bin/replay_bench
// counters: transitions/s sampled (with rewards recomputed), and the store's bytes beside the
// process's resident memory growth when the store was filled.
#include <benchmark/benchmark.h>

#include <fstream>
#include <memory>
#include <random>
#include <string>

#include "tdaher/envs/reward.h"
#include "tdaher/replay/her_sampler.h"

namespace tdaher::replay {
namespace {

const EpisodeShape kPush{25, 3, 4, 50};

long resident_kib() {
  std::ifstream status("/proc/self/status");
  for (std::string line; std::getline(status, line);) {
    if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
  }
  return -1;
}

struct FullStore {
  FullStore() {
    const long before = resident_kib();
    store = std::make_unique<EpisodeStore>(kPush, 1000000);
    std::mt19937_64 rng(1);
    std::uniform_real_distribution<float> u(0.0f, 1.5f);
    Episode ep;
    ep.o.resize(51 * 25);
    ep.ag.resize(51 * 3);
    ep.g.resize(50 * 3);
    ep.u.resize(50 * 4);
    for (std::int64_t i = 0; i < store->capacity_episodes(); ++i) {
      for (auto* v : {&ep.o, &ep.ag, &ep.g, &ep.u}) {
        for (float& x : *v) x = u(rng);
      }
      store->insert(ep);
    }
    rss_growth_kib = resident_kib() - before;
  }
  std::unique_ptr<EpisodeStore> store;
  long rss_growth_kib;
};

FullStore& full_store() {
  static FullStore s;
  return s;
}

void BM_HerSample(benchmark::State& state) {
  FullStore& full = full_store();
  const HerSampler sampler(4, [](std::span<const float> ag, std::span<const float> g, std::span<float> r) {
    envs::compute_reward(ag, g, r);
  });
  const auto n = static_cast<std::size_t>(state.range(0));
  std::vector<float> o(n * 25), g(n * 3), u(n * 4), o2(n * 25), ag2(n * 3), r(n);
  std::mt19937_64 rng(2);
  for (auto _ : state) {
    sampler.sample(*full.store, static_cast<int>(n), rng, {o, g, u, o2, ag2, r});
    benchmark::DoNotOptimize(r.data());
  }
  state.counters["transitions/s"] =
      benchmark::Counter(static_cast<double>(state.iterations() * n), benchmark::Counter::kIsRate);
  state.counters["store_MiB"] = static_cast<double>(full.store->bytes()) / (1 << 20);
  state.counters["rss_growth_MiB"] = static_cast<double>(full.rss_growth_kib) / 1024;
}

BENCHMARK(BM_HerSample)->Arg(256)->Arg(2048);

}  // namespace
}  // namespace tdaher::replay

BENCHMARK_MAIN();
