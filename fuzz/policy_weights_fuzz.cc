// The check an actor runs on every PolicyWeights message, on arbitrary float vectors. Holds:
// policy_parameters_problem names a reason or accepts; an accepted vector makes a Policy (no
// throw) whose actions on ordinary inputs are finite and within +-max_u.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include "fuzz_util.h"
#include "tdaher/learner/policy.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const tdaher::learner::DdpgConfig c = [] {
    tdaher::learner::DdpgConfig d;
    d.obs_dim = 5, d.goal_dim = 2, d.action_dim = 2, d.hidden = 4, d.layers = 1;
    return d;
  }();
  const auto need = static_cast<std::size_t>(tdaher::learner::Policy::num_parameters(c));
  // Inputs shorter than a policy are padded with a pattern, so the fuzzer reaches the values check.
  std::vector<float> p(size / sizeof(float) >= need ? size / sizeof(float) : need, 0.5f);
  std::memcpy(p.data(), data, std::min(size / sizeof(float) * sizeof(float), p.size() * sizeof(float)));
  if (size % 2 == 1 && p.size() > need) p.resize(need);  // odd sizes: the right length
  if (!tdaher::learner::policy_parameters_problem(c, p).empty()) return 0;
  tdaher::learner::Policy policy(c, p);
  const float o[5] = {0.1f, -0.2f, 0.3f, 1.0f, 0.0f}, g[2] = {0.5f, -0.5f};
  float u[2];
  policy.act(o, g, 1, u);
  for (float x : u) FUZZ_CHECK(std::isfinite(x) && std::abs(x) <= c.max_u);
  return 0;
}
