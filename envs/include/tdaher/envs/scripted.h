// Hand-written controllers for the four tasks. They prove the physics can do each task and give
// the rollout command a non-learned baseline; they read only what a policy sees (obs and goal).
#pragma once

#include <array>
#include <memory>

#include "tdaher/envs/fetch_env.h"

namespace tdaher::envs {

class ScriptedPolicy {
 public:
  virtual ~ScriptedPolicy() = default;
  virtual void reset() {}
  // The next action for this observation, in [-1, 1]^4.
  virtual std::array<double, kActionDim> act(const Observation& obs) = 0;
};

// Reach: move to the goal. Push: get behind the block and push it along the block-goal line.
// Slide: get behind the puck and strike it just hard enough to coast to the goal.
// PickAndPlace: open, descend around the block, close, lift and carry it to the goal.
std::unique_ptr<ScriptedPolicy> make_scripted_policy(const TaskSpec& task);

}  // namespace tdaher::envs
