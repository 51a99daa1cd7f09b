// RHER's relay (Luo et al. 2022, "Relay Hindsight Experience Replay"): one actor-critic learns
// the task and the sub-task "bring the gripper to the object", told apart by which half of its
// 2 x 3 goal input holds the goal: [reach goal | 0 0 0] for the sub-task, [0 0 0 | task goal] for
// the task. The normaliser's statistics of each half are those of real positions (object
// positions, task goals), so an empty half normalises to a constant far outside them (clipped to
// -norm_clip): it works as the task flag.
#pragma once

#include <algorithm>
#include <cstddef>

namespace tdaher::learner::relay {

inline constexpr int kGoalDim = 3;                  // a position
inline constexpr int kInputGoalDim = 2 * kGoalDim;  // the relay policy's goal input

enum class Task { kReach, kGoal };

// out (n x kInputGoalDim, row-major) = each row of g (n x kGoalDim) in `task`'s half, zeros in
// the other.
inline void widen_goals(Task task, const float* g, int n, float* out) {
  const int at = task == Task::kReach ? 0 : kGoalDim;
  for (int i = 0; i < n; ++i) {
    float* row = out + static_cast<std::ptrdiff_t>(i) * kInputGoalDim;
    std::fill_n(row, kInputGoalDim, 0.0f);
    std::copy_n(g + static_cast<std::ptrdiff_t>(i) * kGoalDim, kGoalDim, row + at);
  }
}

// out (n x kInputGoalDim) = [reach_goal_i | goal_i]: the rows the normaliser's statistics see.
inline void join_goals(const float* reach_goal, const float* goal, int n, float* out) {
  for (int i = 0; i < n; ++i) {
    float* row = out + static_cast<std::ptrdiff_t>(i) * kInputGoalDim;
    std::copy_n(reach_goal + static_cast<std::ptrdiff_t>(i) * kGoalDim, kGoalDim, row);
    std::copy_n(goal + static_cast<std::ptrdiff_t>(i) * kGoalDim, kGoalDim, row + kGoalDim);
  }
}

}  // namespace tdaher::learner::relay
