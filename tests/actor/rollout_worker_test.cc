#include "tdaher/actor/rollout_worker.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

#include "tdaher/learner/ddpg.h"
#include "tdaher/learner/relay.h"

namespace tdaher::actor {
namespace {

const envs::TaskSpec& task(const char* name) { return *envs::find_task(name); }

learner::DdpgConfig policy_config(const envs::TaskSpec& t) {
  learner::DdpgConfig dc;
  dc.obs_dim = t.obs_dim(), dc.goal_dim = envs::kGoalDim, dc.action_dim = envs::kActionDim;
  return dc;
}

struct Contact {
  double min_distance = 1e9;  // gripper to object, over the episode
  double object_moved = 0;    // object displacement from its start, at the end
};

Contact watch(const RolloutWorker& w, const replay::Episode& e) {
  const envs::ObsLayout& L = w.env().spec().layout;
  const int od = L.dim, grip = L.find("grip_pos")->offset, obj = L.find("object_pos")->offset;
  Contact c;
  const auto at = [&](int t, int off, int i) { return double{e.o[static_cast<std::size_t>(t * od + off + i)]}; };
  for (int t = 0; t <= envs::kMaxEpisodeSteps; ++t) {
    double d2 = 0;
    for (int i = 0; i < 3; ++i) d2 += std::pow(at(t, obj, i) - at(t, grip, i), 2);
    c.min_distance = std::min(c.min_distance, std::sqrt(d2));
  }
  double m2 = 0;
  for (int i = 0; i < 3; ++i) m2 += std::pow(at(envs::kMaxEpisodeSteps, obj, i) - at(0, obj, i), 2);
  c.object_moved = std::sqrt(m2);
  return c;
}

// Random exploration rarely touches the FetchPush object; with approach_p the gripper reaches it
// in every episode and the object moves in most: the contact data the early epochs lack.
TEST(RolloutWorkerTest, ApproachStepsBringTheGripperToTheObject) {
  const envs::TaskSpec& push = task("FetchPush");
  RolloutWorker random(push, envs::RewardType::kSparse, policy_config(push), {1.0, 0.2, 0.0}, false, 5);
  RolloutWorker guided(push, envs::RewardType::kSparse, policy_config(push), {1.0, 0.2, 0.5}, false, 5);
  int random_reached = 0, guided_reached = 0, random_moved = 0, guided_moved = 0;
  const int episodes = 10;
  for (int i = 0; i < episodes; ++i) {
    const Contact r = watch(random, random.run_episode(true).episode);
    const Contact g = watch(guided, guided.run_episode(true).episode);
    // At contact the gripper site stays ~4 cm from the box's centre (its half size plus a finger).
    random_reached += r.min_distance < 0.05;
    guided_reached += g.min_distance < 0.05;
    random_moved += r.object_moved > 0.01;
    guided_moved += g.object_moved > 0.01;
  }
  EXPECT_EQ(guided_reached, episodes);
  EXPECT_GE(guided_moved, episodes * 9 / 10);
  EXPECT_LE(random_reached, 3);
  EXPECT_LE(random_moved, 3);
}

TEST(RolloutWorkerTest, ApproachNeedsATaskWithAnObject) {
  const envs::TaskSpec& reach = task("FetchReach");
  EXPECT_THROW(RolloutWorker(reach, envs::RewardType::kSparse, policy_config(reach), {0.3, 0.2, 0.5}, false, 1),
               std::invalid_argument);
}

learner::DdpgConfig relay_config(const envs::TaskSpec& t) {
  learner::DdpgConfig dc = policy_config(t);
  dc.goal_dim = learner::relay::kInputGoalDim;
  dc.hidden = 32;
  return dc;
}

// A relay worker's policy acts on [0 | g] in test episodes; when exploring with relay_p 1 it acts
// on [object | 0] at every step while the gripper is far from the object, and there the random
// actions (random_eps 1 here) never replace it.
TEST(RolloutWorkerTest, RelayPolicyActsOnTheTaskGoalInTestsAndReachesForTheObjectWhenExploring) {
  const envs::TaskSpec& push = task("FetchPush");
  const learner::DdpgConfig dc = relay_config(push);
  learner::Ddpg ddpg(dc);
  const std::vector<float> params = ddpg.policy_parameters();
  learner::Policy reference(dc, params);
  const int od = push.obs_dim(), grip = push.layout.find("grip_pos")->offset,
            obj = push.layout.find("object_pos")->offset;
  const auto expected = [&](const float* o, const float* g3, learner::relay::Task t) {
    float g6[learner::relay::kInputGoalDim];
    learner::relay::widen_goals(t, g3, 1, g6);
    std::array<float, envs::kActionDim> u{};
    reference.act(o, g6, 1, u.data());
    return u;
  };
  RolloutWorker test(push, envs::RewardType::kSparse, dc, {0.3, 0.2, 0.0, 0.5}, /*relay=*/true, 3);
  test.set_policy(params);
  const replay::Episode e = test.run_episode(false).episode;
  for (int t = 0; t < envs::kMaxEpisodeSteps; ++t) {
    const float* o = &e.o[static_cast<std::size_t>(t * od)];
    const auto u = expected(o, &e.g[static_cast<std::size_t>(t * 3)], learner::relay::Task::kGoal);
    for (int i = 0; i < envs::kActionDim; ++i)
      EXPECT_EQ(e.u[static_cast<std::size_t>(t * 4 + i)], u[static_cast<std::size_t>(i)]);
  }
  RolloutWorker explore(push, envs::RewardType::kSparse, dc,
                        {/*random_eps=*/1.0, /*noise_eps=*/0.0, 0.0, /*relay_p=*/1.0}, /*relay=*/true, 3);
  explore.set_policy(params);
  int far_steps = 0;
  for (int episode = 0; episode < 3; ++episode) {
    const replay::Episode x = explore.run_episode(true).episode;
    for (int t = 0; t < envs::kMaxEpisodeSteps; ++t) {
      const float* o = &x.o[static_cast<std::size_t>(t * od)];
      double d2 = 0;
      for (int i = 0; i < 3; ++i) d2 += std::pow(double{o[obj + i]} - o[grip + i], 2);
      if (d2 <= kApproachRadius * kApproachRadius) continue;
      ++far_steps;
      const auto u = expected(o, o + obj, learner::relay::Task::kReach);
      for (int i = 0; i < envs::kActionDim; ++i)
        EXPECT_EQ(x.u[static_cast<std::size_t>(t * 4 + i)], u[static_cast<std::size_t>(i)]);
    }
  }
  EXPECT_GT(far_steps, 100);
}

TEST(RolloutWorkerTest, RelayNeedsAnObjectAndAWideGoalInput) {
  const envs::TaskSpec& reach = task("FetchReach");
  const envs::TaskSpec& push = task("FetchPush");
  EXPECT_THROW(RolloutWorker(reach, envs::RewardType::kSparse, relay_config(reach), {0.3, 0.2, 0.0, 0.5}, true, 1),
               std::invalid_argument);
  EXPECT_THROW(RolloutWorker(push, envs::RewardType::kSparse, policy_config(push), {0.3, 0.2, 0.0, 0.5}, true, 1),
               std::invalid_argument);
  EXPECT_THROW(RolloutWorker(push, envs::RewardType::kSparse, relay_config(push), {0.3, 0.2, 0.0, 0.5}, false, 1),
               std::invalid_argument);
}

}  // namespace
}  // namespace tdaher::actor
