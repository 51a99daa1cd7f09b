#include <gtest/gtest.h>

#include <random>

#include "tdaher/envs/scripted.h"

namespace tdaher::envs {
namespace {

// Success rate (is_success at the last step) over `episodes` seeded episodes.
double success_rate(const TaskSpec& t, bool scripted, int episodes) {
  FetchEnv env(t);
  auto policy = make_scripted_policy(t);
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> u(-1, 1);
  Observation obs = env.make_observation();
  int successes = 0;
  for (int ep = 0; ep < episodes; ++ep) {
    env.reset(1000 + static_cast<std::uint64_t>(ep), &obs);
    policy->reset();
    StepResult r{};
    for (int step = 0; step < kMaxEpisodeSteps; ++step) {
      std::array<double, kActionDim> a;
      if (scripted) {
        a = policy->act(obs);
      } else {
        for (double& x : a) x = u(rng);
      }
      r = env.step(a, &obs);
    }
    successes += r.is_success;
  }
  return static_cast<double>(successes) / episodes;
}

// Bounds sit below the rates measured over 100 seeds (docs/results/envs.md).
TEST(ScriptedTest, SucceedsFarMoreOftenThanRandomOnEveryTask) {
  struct Bound {
    std::string_view task;
    double scripted_at_least;
    double random_at_most;
  };
  const Bound bounds[] = {{"FetchReach", 0.95, 0.1},
                          {"FetchPush", 0.9, 0.15},
                          {"FetchSlide", 0.15, 0.05},
                          {"FetchPickAndPlace", 0.85, 0.1}};
  for (const Bound& b : bounds) {
    const TaskSpec& t = *find_task(b.task);
    const double scripted = success_rate(t, true, 50);
    const double random = success_rate(t, false, 50);
    EXPECT_GE(scripted, b.scripted_at_least) << b.task;
    EXPECT_LE(random, b.random_at_most) << b.task;
    EXPECT_GT(scripted, random + 0.1) << b.task;
  }
}

}  // namespace
}  // namespace tdaher::envs
