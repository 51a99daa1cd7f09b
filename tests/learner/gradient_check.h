// Central finite differences for checking hand-written gradients of float ReLU nets.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <cstddef>
#include <span>

namespace tdaher::learner::testing {

// Compares analytic[i] with the central difference of loss() (computed in double) in
// values[i], within atol + rtol * |numeric|. Where values[i] lies within a step of a ReLU kink
// the forward and backward slopes disagree by more than that tolerance and no derivative
// exists to compare, so the parameter is skipped; at most a tenth may be.
template <class Loss>
void expect_gradient_matches(std::span<const float> analytic, std::span<float> values, Loss loss, double atol,
                             double rtol, const char* what) {
  ASSERT_EQ(analytic.size(), values.size());
  constexpr float kStep = 2e-3f;
  const double at_values = loss();
  std::size_t skipped = 0;
  for (std::size_t i = 0; i < values.size(); ++i) {
    float& value = values[i];
    const float saved = value, up = saved + kStep, down = saved - kStep;
    value = up;
    const double forward = (loss() - at_values) / (static_cast<double>(up) - saved);
    value = down;
    const double backward = (at_values - loss()) / (static_cast<double>(saved) - down);
    value = saved;
    const double numeric = 0.5 * (forward + backward);
    const double tolerance = atol + rtol * std::abs(numeric);
    if (std::abs(forward - backward) > 2 * tolerance) {
      ++skipped;
      continue;
    }
    EXPECT_NEAR(analytic[i], numeric, tolerance) << what << " " << i;
  }
  EXPECT_LE(skipped, values.size() / 10) << what << ": too many kinks to trust the check";
}

}  // namespace tdaher::learner::testing
