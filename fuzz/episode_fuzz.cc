// validate_episode, the check every Episode message from an actor passes before the replay stores
// it, on arbitrary arrays: the first 4 bytes give the four arrays' lengths, the rest their
// floats. Holds: a rejected episode is a std::invalid_argument; an accepted one has the shape's
// sizes and finite values only, and HER batches sampled from it have finite entries.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>
#include <stdexcept>
#include <vector>

#include "fuzz_util.h"
#include "tdaher/replay/episode_store.h"
#include "tdaher/replay/her_sampler.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 4) return 0;
  const tdaher::replay::EpisodeShape shape{5, 3, 4, 3};
  tdaher::replay::Episode e;
  std::vector<float>* arrays[] = {&e.o, &e.ag, &e.g, &e.u};
  std::size_t at = 4;
  for (int i = 0; i < 4; ++i) {
    const std::size_t n = data[i];
    for (std::size_t k = 0; k < n && at + sizeof(float) <= size; ++k, at += sizeof(float)) {
      float v;
      std::memcpy(&v, data + at, sizeof v);
      arrays[i]->push_back(v);
    }
  }
  try {
    tdaher::replay::validate_episode(shape, e);
  } catch (const std::invalid_argument&) {
    return 0;
  }
  FUZZ_CHECK(e.o.size() == 20 && e.ag.size() == 12 && e.g.size() == 9 && e.u.size() == 12);
  for (const auto* a : arrays) {
    for (float v : *a) FUZZ_CHECK(std::isfinite(v));
  }
  tdaher::replay::EpisodeStore store(shape, 3);
  store.insert(e);
  const tdaher::replay::HerSampler sampler(4, [](auto, auto, std::span<float> r) {
    for (float& x : r) x = -1;
  });
  const int n = 8;
  std::vector<float> o(n * 5), g(n * 3), u(n * 4), o2(n * 5), ag2(n * 3), r(n);
  std::mt19937_64 rng(1);
  sampler.sample(store, n, rng, {o, g, u, o2, ag2, r});
  for (const auto* a : {&o, &g, &u, &o2, &ag2}) {
    for (float v : *a) FUZZ_CHECK(std::isfinite(v));
  }
  return 0;
}
