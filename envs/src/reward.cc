#include "tdaher/envs/reward.h"

#include <cmath>
#include <stdexcept>

namespace tdaher::envs {
namespace {

template <typename T>
void compute_reward_impl(std::span<const T> achieved, std::span<const T> desired, std::span<T> rewards, RewardType type,
                         T threshold) {
  if (achieved.size() != desired.size() || achieved.size() != rewards.size() * kGoalDim) {
    throw std::invalid_argument("compute_reward: expected n x 3 goals and n rewards");
  }
  const std::size_t n = rewards.size();
  for (std::size_t i = 0; i < n; ++i) {
    const T dx = achieved[3 * i] - desired[3 * i];
    const T dy = achieved[3 * i + 1] - desired[3 * i + 1];
    const T dz = achieved[3 * i + 2] - desired[3 * i + 2];
    const T d = std::sqrt(dx * dx + dy * dy + dz * dz);
    rewards[i] = type == RewardType::kSparse ? (d > threshold ? T(-1) : T(0)) : -d;
  }
}

}  // namespace

double goal_distance(const double* a, const double* b) {
  const double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

void compute_reward(std::span<const double> achieved, std::span<const double> desired, std::span<double> rewards,
                    RewardType type, double threshold) {
  compute_reward_impl(achieved, desired, rewards, type, threshold);
}

void compute_reward(std::span<const float> achieved, std::span<const float> desired, std::span<float> rewards,
                    RewardType type, float threshold) {
  compute_reward_impl(achieved, desired, rewards, type, threshold);
}

bool is_success(const double* achieved, const double* desired, double threshold) {
  return goal_distance(achieved, desired) < threshold;
}

}  // namespace tdaher::envs
