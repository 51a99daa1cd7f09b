// Adam over one flat parameter vector, with the update of baselines' MpiAdam (used by HER).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

namespace tdaher::learner {

// Everything a checkpoint needs to resume the optimiser exactly.
struct AdamState {
  std::vector<float> m;  // first-moment estimate
  std::vector<float> v;  // second-moment estimate
  std::int64_t t = 0;    // steps taken
};

// step: t += 1; m = b1 m + (1 - b1) g; v = b2 v + (1 - b2) g^2;
//       p -= lr sqrt(1 - b2^t) / (1 - b1^t) * m / (sqrt(v) + eps).
// The bias correction is folded into the step size, so eps is added to the uncorrected sqrt(v)
// exactly as in MpiAdam (and TensorFlow's AdamOptimizer).
class Adam {
 public:
  Adam(int n, float lr, float beta1 = 0.9f, float beta2 = 0.999f, float eps = 1e-8f);

  int size() const { return static_cast<int>(state_.m.size()); }
  // Throws std::invalid_argument unless both spans have size() elements.
  void step(std::span<float> params, std::span<const float> grads);
  // The same step in parts, for threads that each take a range: advance() once (it counts the
  // step and returns its size), then apply() on ranges that cover [0, size()) once each.
  float advance();
  void apply(std::span<float> params, std::span<const float> grads, std::size_t begin, std::size_t end,
             float step_size);

  const AdamState& state() const { return state_; }
  // Throws std::invalid_argument if m or v do not have size() elements or t < 0.
  void set_state(AdamState state);

 private:
  float lr_, beta1_, beta2_, eps_;
  AdamState state_;
};

}  // namespace tdaher::learner
