#include "tdaher/learner/adam.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

namespace tdaher::learner {
namespace {

TEST(AdamTest, ConvergesOnAnIllConditionedQuadratic) {
  // f(p) = sum_i c_i (p_i - t_i)^2 with curvatures four decades apart.
  const std::vector<float> curvature = {100.0f, 1.0f, 0.01f};
  const std::vector<float> optimum = {1.5f, -2.0f, 0.25f};
  std::vector<float> p = {0.0f, 0.0f, 0.0f}, g(3);
  Adam adam(3, 0.01f);
  for (int step = 0; step < 3000; ++step) {
    for (std::size_t i = 0; i < p.size(); ++i) g[i] = 2 * curvature[i] * (p[i] - optimum[i]);
    adam.step(p, g);
  }
  for (std::size_t i = 0; i < p.size(); ++i) EXPECT_NEAR(p[i], optimum[i], 1e-2) << i;
  EXPECT_EQ(adam.state().t, 3000);
}

TEST(AdamTest, FirstStepMovesEveryParameterByTheLearningRate) {
  // After one step the bias-corrected m / sqrt(v) is g / |g|, whatever the gradient's scale.
  std::vector<float> p = {0.0f, 0.0f, 0.0f};
  const std::vector<float> g = {300.0f, -0.5f, 1e-3f};
  Adam adam(3, 0.1f);
  adam.step(p, g);
  EXPECT_NEAR(p[0], -0.1f, 1e-6);
  EXPECT_NEAR(p[1], 0.1f, 1e-6);
  EXPECT_NEAR(p[2], -0.1f, 1e-4);  // eps is 3e-4 of sqrt(v) here
}

TEST(AdamTest, MatchesMpiAdamsFormulaOverSeveralSteps) {
  const double lr = 0.05, b1 = 0.8, b2 = 0.9, eps = 0.1;  // eps large enough to matter
  std::vector<float> p = {1.0f};
  double ref = 1.0, m = 0.0, v = 0.0;
  Adam adam(1, static_cast<float>(lr), static_cast<float>(b1), static_cast<float>(b2), static_cast<float>(eps));
  const std::vector<float> grads = {0.3f, -0.7f, 0.2f, 0.05f};
  for (std::size_t t = 1; t <= grads.size(); ++t) {
    const double g = grads[t - 1];
    m = b1 * m + (1 - b1) * g;
    v = b2 * v + (1 - b2) * g * g;
    const double step_size = lr * std::sqrt(1 - std::pow(b2, double(t))) / (1 - std::pow(b1, double(t)));
    ref -= step_size * m / (std::sqrt(v) + eps);
    adam.step(p, std::vector<float>{grads[t - 1]});
    EXPECT_NEAR(p[0], ref, 1e-6) << "step " << t;
  }
}

TEST(AdamTest, RestoredStateContinuesIdentically) {
  std::vector<float> p = {0.5f, -1.0f}, q;
  Adam adam(2, 0.01f);
  adam.step(p, std::vector<float>{0.3f, 0.1f});
  Adam resumed(2, 0.01f);
  resumed.set_state(adam.state());
  q = p;
  adam.step(p, std::vector<float>{-0.2f, 0.4f});
  resumed.step(q, std::vector<float>{-0.2f, 0.4f});
  EXPECT_EQ(p, q);
  EXPECT_EQ(resumed.state().t, 2);
}

TEST(AdamTest, RejectsMismatchedSizes) {
  Adam adam(2, 0.01f);
  std::vector<float> p(3), g(2);
  EXPECT_THROW(adam.step(p, g), std::invalid_argument);
  EXPECT_THROW(adam.set_state({std::vector<float>(3), std::vector<float>(2), 0}), std::invalid_argument);
}

}  // namespace
}  // namespace tdaher::learner
