// Reward and success of the Fetch tasks (Gymnasium-Robotics' fetch.py compute_reward and
// _is_success), batched for HER relabelling.
#pragma once

#include <cstddef>
#include <span>

namespace tdaher::envs {

enum class RewardType { kSparse, kDense };

inline constexpr int kGoalDim = 3;
inline constexpr double kDistanceThreshold = 0.05;

// Euclidean distance between two 3-D goals.
double goal_distance(const double* achieved, const double* desired);

// rewards[i] = reward of (achieved[i], desired[i]); inputs are n x 3, row-major.
// sparse: -1 if d > threshold else 0 (strict '>'); dense: -d.
void compute_reward(std::span<const double> achieved, std::span<const double> desired, std::span<double> rewards,
                    RewardType type = RewardType::kSparse, double threshold = kDistanceThreshold);
void compute_reward(std::span<const float> achieved, std::span<const float> desired, std::span<float> rewards,
                    RewardType type = RewardType::kSparse, float threshold = static_cast<float>(kDistanceThreshold));

// Success is d < threshold (strict '<': at exactly d == threshold reward is 0 but success is false).
bool is_success(const double* achieved, const double* desired, double threshold = kDistanceThreshold);

}  // namespace tdaher::envs
