// Random inputs shared by the learner tests; fixed seeds keep every run identical.
#pragma once

#include <cstdint>
#include <random>
#include <vector>

#include <Eigen/Core>

#include "tdaher/learner/ddpg.h"

namespace tdaher::learner::testing {

inline std::vector<float> uniform(std::size_t n, float low, float high, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> dist(low, high);
  std::vector<float> values(n);
  for (float& v : values) v = dist(rng);
  return values;
}

inline Eigen::MatrixXf uniform_matrix(int rows, int cols, float scale, std::uint64_t seed) {
  const std::vector<float> values = uniform(static_cast<std::size_t>(rows * cols), -scale, scale, seed);
  return Eigen::Map<const Eigen::MatrixXf>(values.data(), rows, cols);
}

// Observations and goals in [-1, 1], actions in [-max_u, max_u], sparse rewards in {-1, 0}.
inline TransitionBatch random_batch(const DdpgConfig& c, int size, std::uint64_t seed) {
  const auto n = static_cast<std::size_t>(size);
  TransitionBatch batch;
  batch.size = size;
  batch.o = uniform(n * static_cast<std::size_t>(c.obs_dim), -1.0f, 1.0f, seed);
  batch.g = uniform(n * static_cast<std::size_t>(c.goal_dim), -1.0f, 1.0f, seed + 1);
  batch.u = uniform(n * static_cast<std::size_t>(c.action_dim), -c.max_u, c.max_u, seed + 2);
  batch.o2 = uniform(n * static_cast<std::size_t>(c.obs_dim), -1.0f, 1.0f, seed + 3);
  batch.r = uniform(n, -1.0f, 0.0f, seed + 4);
  for (float& r : batch.r) r = r < -0.5f ? -1.0f : 0.0f;
  return batch;
}

}  // namespace tdaher::learner::testing
