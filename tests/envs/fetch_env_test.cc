#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>

#include <unistd.h>

#include "tdaher/envs/fetch_env.h"

namespace tdaher::envs {
namespace {

const TaskSpec& task(std::string_view name) {
  const TaskSpec* t = find_task(name);
  if (!t) throw std::runtime_error("no task " + std::string(name));
  return *t;
}

std::array<double, 4> random_action(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  return {u(rng), u(rng), u(rng), u(rng)};
}

class EveryTask : public ::testing::TestWithParam<std::string_view> {};
INSTANTIATE_TEST_SUITE_P(Fetch, EveryTask,
                         ::testing::Values("FetchReach", "FetchPush", "FetchSlide", "FetchPickAndPlace"));

TEST_P(EveryTask, HasTheFieldsDimensions) {
  const TaskSpec& t = task(GetParam());
  FetchEnv env(t);
  Observation obs = env.make_observation();
  env.reset(0, &obs);
  const int dim = t.name == "FetchReach" ? 10 : 25;
  EXPECT_EQ(t.obs_dim(), dim);
  EXPECT_EQ(obs.observation.size(), static_cast<std::size_t>(dim));
  EXPECT_EQ(obs.achieved_goal.size(), 3u);
  EXPECT_EQ(obs.desired_goal.size(), 3u);
  EXPECT_EQ(env.model()->nq, t.has_object ? 22 : 15);
  EXPECT_EQ(env.model()->nv, t.has_object ? 21 : 15);
  EXPECT_DOUBLE_EQ(env.model()->opt.timestep, 0.002);
  EXPECT_EQ(env.model()->nu, t.name == "FetchPickAndPlace" ? 2 : 0);
}

TEST_P(EveryTask, SeededResetReproducesTheEpisodeBitForBit) {
  const TaskSpec& t = task(GetParam());
  FetchEnv a(t), b(t);
  Observation oa = a.make_observation(), ob = b.make_observation();
  // b first plays an unrelated episode, so its state differs before the seeded reset
  b.reset(99, &ob);
  std::mt19937_64 noise(5);
  for (int i = 0; i < 10; ++i) b.step(random_action(noise), &ob);

  a.reset(1234, &oa);
  b.reset(1234, &ob);
  std::mt19937_64 ra(42), rb(42);
  for (int step = 0; step < kMaxEpisodeSteps; ++step) {
    ASSERT_EQ(oa.observation, ob.observation) << "step " << step;
    ASSERT_EQ(oa.desired_goal, ob.desired_goal);
    const StepResult sa = a.step(random_action(ra), &oa);
    const StepResult sb = b.step(random_action(rb), &ob);
    ASSERT_EQ(sa.reward, sb.reward);
  }
  EXPECT_EQ(oa.observation, ob.observation);
}

TEST_P(EveryTask, DifferentSeedsGiveDifferentGoals) {
  FetchEnv env(task(GetParam()));
  Observation o1 = env.make_observation(), o2 = env.make_observation();
  env.reset(1, &o1);
  env.reset(2, &o2);
  EXPECT_NE(o1.desired_goal, o2.desired_goal);
}

TEST_P(EveryTask, SamplesObjectAndGoalInTheirRanges) {
  const TaskSpec& t = task(GetParam());
  FetchEnv env(t);
  Observation obs = env.make_observation();
  const double* g0 = env.initial_gripper_xpos();
  const double tr = t.target_range;
  const double eps = 1e-9;
  int in_air = 0;
  const int n = 400;
  for (int seed = 0; seed < n; ++seed) {
    env.reset(static_cast<std::uint64_t>(seed), &obs);
    const double* goal = obs.desired_goal.data();
    for (int i = 0; i < 2; ++i) {
      EXPECT_GE(goal[i], g0[i] + t.target_offset[i] - tr - eps);
      EXPECT_LE(goal[i], g0[i] + t.target_offset[i] + tr + eps);
    }
    if (!t.has_object) {
      EXPECT_GE(goal[2], g0[2] - tr - eps);
      EXPECT_LE(goal[2], g0[2] + tr + eps);
      continue;
    }
    const double* obj = obs.observation.data() + 3;
    EXPECT_LE(std::abs(obj[0] - g0[0]), t.obj_range + 1e-6);
    EXPECT_LE(std::abs(obj[1] - g0[1]), t.obj_range + 1e-6);
    EXPECT_GE(std::hypot(obj[0] - g0[0], obj[1] - g0[1]), 0.1 - 1e-6);
    // height_offset is read one substep stale at setup, as in the original
    EXPECT_NEAR(obj[2], env.height_offset(), 1e-4);
    if (goal[2] > env.height_offset()) {
      ++in_air;
      EXPECT_LE(goal[2], env.height_offset() + 0.45 + eps);
    } else {
      EXPECT_EQ(goal[2], env.height_offset());
    }
  }
  if (t.target_in_the_air && t.has_object) {
    EXPECT_GT(in_air, n * 0.4);
    EXPECT_LT(in_air, n * 0.6);
  } else {
    EXPECT_EQ(in_air, 0);
  }
}

// Gymnasium-Robotics' fetch.py _env_setup, measured on the original model in MuJoCo 2.2.2 (our MJCF is primitives,
// so it agrees to a few millimetres, not bit for bit).
TEST(FetchEnvTest, InitialGripperPositionsMatchTheFactSheet) {
  struct Expect {
    std::string_view task;
    double x, y, z;
  };
  const Expect expected[] = {{"FetchReach", 1.341855, 0.749101, 0.534707},
                             {"FetchPush", 1.348206, 0.748949, 0.413618},
                             {"FetchSlide", 0.996120, 0.748906, 0.412666},
                             {"FetchPickAndPlace", 1.341955, 0.749100, 0.534707}};
  for (const Expect& e : expected) {
    FetchEnv env(task(e.task));
    const double* g = env.initial_gripper_xpos();
    EXPECT_NEAR(g[0], e.x, 0.005) << e.task;
    EXPECT_NEAR(g[1], e.y, 0.002) << e.task;
    EXPECT_NEAR(g[2], e.z, 0.002) << e.task;
  }
  FetchEnv push(task("FetchPush"));
  EXPECT_NEAR(push.height_offset(), 0.4247, 0.001);
  FetchEnv slide(task("FetchSlide"));
  EXPECT_NEAR(slide.height_offset(), 0.4140, 0.001);
}

// Gymnasium-Robotics' fetch.py _set_action (measured on the original, arm mid-air): a full +x
// action moves the grip site 0.029-0.032 m per
// step, full -z about 0.033 m, and a zero action sags about 0.19 mm per step.
TEST(FetchEnvTest, PerStepGripperMotionForAFullAction) {
  FetchEnv env(task("FetchReach"));
  Observation obs = env.make_observation();
  env.reset(0, &obs);
  double prev[3] = {obs.observation[0], obs.observation[1], obs.observation[2]};
  const double plus_x[4] = {1, 0, 0, 0};
  for (int step = 0; step < 3; ++step) {
    env.step(plus_x, &obs);
    const double dx = obs.observation[0] - prev[0];
    EXPECT_GT(dx, 0.027) << "step " << step;
    EXPECT_LT(dx, 0.034) << "step " << step;
    EXPECT_NEAR(obs.observation[1], prev[1], 0.002);
    std::copy_n(obs.observation.begin(), 3, prev);
  }
  const double minus_z[4] = {0, 0, -1, 0};
  env.step(minus_z, &obs);
  std::copy_n(obs.observation.begin(), 3, prev);
  env.step(minus_z, &obs);
  const double dz = obs.observation[2] - prev[2];
  EXPECT_GT(dz, -0.036);
  EXPECT_LT(dz, -0.030);

  env.reset(1, &obs);
  const double z0 = obs.observation[2];
  const double zero[4] = {0, 0, 0, 0};
  for (int i = 0; i < 10; ++i) env.step(zero, &obs);
  const double sag_mm_per_step = (z0 - obs.observation[2]) / 10 * 1000;
  EXPECT_GT(sag_mm_per_step, 0.1);
  EXPECT_LT(sag_mm_per_step, 0.3);
}

TEST(FetchEnvTest, BlockedGripperStaysShutAndPickAndPlaceFingersOpen) {
  const double open[4] = {0, 0, 0, 1};
  FetchEnv push(task("FetchPush"));
  Observation obs = push.make_observation();
  push.reset(0, &obs);
  push.step(open, &obs);
  EXPECT_EQ(obs.observation[9], 0.0);
  EXPECT_EQ(obs.observation[10], 0.0);

  FetchEnv pnp(task("FetchPickAndPlace"));
  obs = pnp.make_observation();
  pnp.reset(0, &obs);
  pnp.step(open, &obs);
  // measured on the original: 0.0407 m after one step, at the 0.05 limit after two
  EXPECT_NEAR(obs.observation[9], 0.0407, 0.004);
  EXPECT_NEAR(obs.observation[10], 0.0407, 0.004);
  pnp.step(open, &obs);
  EXPECT_NEAR(obs.observation[9], 0.05, 0.003);
}

TEST(FetchEnvTest, ActionsAreClippedToTheUnitBox) {
  FetchEnv a(task("FetchPush")), b(task("FetchPush"));
  Observation oa = a.make_observation(), ob = b.make_observation();
  a.reset(3, &oa);
  b.reset(3, &ob);
  const double big[4] = {5, -7, 2, 9};
  const double unit[4] = {1, -1, 1, 1};
  a.step(big, &oa);
  b.step(unit, &ob);
  EXPECT_EQ(oa.observation, ob.observation);
}

TEST(FetchEnvTest, RejectsActionsOfTheWrongSizeOrNotFinite) {
  FetchEnv env(task("FetchReach"));
  Observation obs = env.make_observation();
  env.reset(0, &obs);
  const double three[3] = {0, 0, 0};
  EXPECT_THROW(env.step(three, &obs), EnvError);
  const double nan[4] = {0, std::numeric_limits<double>::quiet_NaN(), 0, 0};
  try {
    env.step(nan, &obs);
    FAIL() << "NaN action accepted";
  } catch (const EnvError& e) {
    EXPECT_NE(std::string(e.what()).find("action[1]"), std::string::npos) << e.what();
  }
  const double inf[4] = {std::numeric_limits<double>::infinity(), 0, 0, 0};
  EXPECT_THROW(env.step(inf, &obs), EnvError);
  // the env is still usable after rejected input
  const double ok[4] = {0, 0, 0, 0};
  EXPECT_NO_THROW(env.step(ok, &obs));
}

TEST(FetchEnvTest, MissingOrBrokenMjcfIsAClearError) {
  const auto dir = std::filesystem::temp_directory_path() / ("tdaher_envs_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  try {
    FetchEnv env(task("FetchReach"), RewardType::kSparse, dir.string());
    FAIL() << "loaded a model from an empty folder";
  } catch (const EnvError& e) {
    EXPECT_NE(std::string(e.what()).find("reach.xml"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("not found"), std::string::npos) << e.what();
  }
  std::ofstream(dir / "reach.xml") << "<mujoco><worldbody><body><geom type='box'/>";
  try {
    FetchEnv env(task("FetchReach"), RewardType::kSparse, dir.string());
    FAIL() << "loaded a broken model";
  } catch (const EnvError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot load MJCF"), std::string::npos) << e.what();
  }
  // a valid model that is not a Fetch robot
  std::ofstream(dir / "reach.xml") << "<mujoco><worldbody><body><geom size='0.1'/></body></worldbody></mujoco>";
  try {
    FetchEnv env(task("FetchReach"), RewardType::kSparse, dir.string());
    FAIL() << "loaded a model without the robot";
  } catch (const EnvError& e) {
    EXPECT_NE(std::string(e.what()).find("robot0:grip"), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);
}

TEST(FetchEnvTest, FindsTasksByNameAndRejectsUnknownOnes) {
  ASSERT_NE(find_task("FetchPush"), nullptr);
  EXPECT_EQ(find_task("Push"), find_task("FetchPush"));
  EXPECT_EQ(find_task("FetchPush-v4"), find_task("FetchPush"));
  EXPECT_EQ(find_task("FetchPsuh"), nullptr);
  EXPECT_EQ(find_task(""), nullptr);
  EXPECT_EQ(all_tasks().size(), 4u);
}

// A numerically broken state is not silent: MuJoCo's warning (here a NaN velocity, which MuJoCo
// answers by resetting the simulation) is counted by step() with its text.
TEST(FetchEnvTest, CountsMuJoCoWarningsOfUnstableSteps) {
  // Run in a folder of its own: MuJoCo's default handler would write MUJOCO_LOG.TXT here.
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("tdaher_warnings_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::filesystem::path before = std::filesystem::current_path();
  std::filesystem::current_path(dir);
  FetchEnv env(*find_task("FetchPush"));
  Observation obs = env.make_observation();
  env.reset(1, &obs);
  const std::array<double, kActionDim> still{0, 0, 0, 0};
  for (int t = 0; t < 5; ++t) env.step(still, &obs);
  EXPECT_EQ(env.sim_warnings(), 0);
  EXPECT_EQ(env.last_sim_warning(), "");
  env.data()->qvel[3] = std::nan("");
  env.step(still, &obs);
  EXPECT_GE(env.sim_warnings(), 1);
  EXPECT_NE(env.last_sim_warning().find("QVEL at DOF 3"), std::string::npos) << env.last_sim_warning();
  const std::int64_t after = env.sim_warnings();
  env.step(still, &obs);  // MuJoCo reset the state: stable again, nothing new
  EXPECT_EQ(env.sim_warnings(), after);
  env.reset(2, &obs);
  env.step(still, &obs);
  EXPECT_EQ(env.sim_warnings(), after);  // the count is the env's, across episodes
  EXPECT_FALSE(std::filesystem::exists(dir / "MUJOCO_LOG.TXT")) << "MuJoCo wrote its log file into the working folder";
  std::filesystem::current_path(before);
  std::filesystem::remove_all(dir);
}

TEST(FetchEnvTest, StepRewardMatchesComputeReward) {
  FetchEnv env(task("FetchPush"));
  Observation obs = env.make_observation();
  env.reset(11, &obs);
  std::mt19937_64 rng(1);
  for (int i = 0; i < 20; ++i) {
    const StepResult r = env.step(random_action(rng), &obs);
    double batched;
    env.compute_reward(obs.achieved_goal, obs.desired_goal, std::span(&batched, 1));
    EXPECT_EQ(r.reward, batched);
    EXPECT_EQ(r.is_success, is_success(obs.achieved_goal.data(), obs.desired_goal.data()));
  }
}

}  // namespace
}  // namespace tdaher::envs
