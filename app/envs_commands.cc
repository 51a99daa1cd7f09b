#include <chrono>
#include <cstdio>
#include <iostream>
#include <random>
#include <string>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "tdaher/envs/fetch_env.h"
#include "tdaher/util/random.h"
#include "tdaher/envs/scripted.h"

namespace tdaher::app {
namespace {

using envs::FetchEnv;
using envs::TaskSpec;

const TaskSpec& require_task(const std::string& name) {
  const TaskSpec* t = envs::find_task(name);
  if (!t) throw CLI::ValidationError("--task", "unknown task '" + name + "'; choose one of " + envs::task_names());
  return *t;
}

void run_envs(bool json) {
  if (json) {
    nlohmann::json out = nlohmann::json::array();
    for (const TaskSpec& t : envs::all_tasks()) {
      out.push_back({{"name", t.name},
                     {"obs_dim", t.obs_dim()},
                     {"goal_dim", envs::kGoalDim},
                     {"action_dim", envs::kActionDim},
                     {"max_episode_steps", envs::kMaxEpisodeSteps}});
    }
    std::cout << out.dump(2) << "\n";
    return;
  }
  std::printf("%-20s %7s %8s %10s %17s\n", "name", "obs_dim", "goal_dim", "action_dim", "max_episode_steps");
  for (const TaskSpec& t : envs::all_tasks()) {
    std::printf("%-20s %7d %8d %10d %17d\n", std::string(t.name).c_str(), t.obs_dim(), envs::kGoalDim, envs::kActionDim,
                envs::kMaxEpisodeSteps);
  }
}

struct RolloutOptions {
  std::string task = "FetchReach";
  int episodes = 10;
  std::uint64_t seed = 0;
  std::string policy = "scripted";
  bool json = false;
  bool dense = false;
  std::string assets = envs::default_asset_dir();
};

// Episode i uses reset seed (seed + i), so any episode can be replayed alone.
void run_rollout(const RolloutOptions& opt) {
  const TaskSpec& task = require_task(opt.task);
  FetchEnv env(task, opt.dense ? envs::RewardType::kDense : envs::RewardType::kSparse, opt.assets);
  auto scripted = envs::make_scripted_policy(task);
  std::mt19937_64 action_rng(opt.seed ^ 0x9e3779b97f4a7c15ULL);

  envs::Observation obs = env.make_observation();
  int successes = 0;
  double total_return = 0;
  long steps = 0;
  const auto start = std::chrono::steady_clock::now();
  for (int ep = 0; ep < opt.episodes; ++ep) {
    env.reset(opt.seed + static_cast<std::uint64_t>(ep), &obs);
    scripted->reset();
    envs::StepResult r{};
    for (int t = 0; t < envs::kMaxEpisodeSteps; ++t) {
      std::array<double, envs::kActionDim> a;
      if (opt.policy == "scripted") {
        a = scripted->act(obs);
      } else {
        for (double& x : a) x = tdaher::uniform(action_rng, -1.0, 1.0);
      }
      r = env.step(a, &obs);
      total_return += r.reward;
      ++steps;
    }
    successes += r.is_success ? 1 : 0;  // success = is_success at the last step
    if (!opt.json && (ep + 1) % 10 == 0 && ep + 1 < opt.episodes) {
      std::fprintf(stderr, "  %d/%d episodes, success so far %.3f\n", ep + 1, opt.episodes,
                   static_cast<double>(successes) / (ep + 1));
    }
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const double success_rate = static_cast<double>(successes) / opt.episodes;
  const double mean_return = total_return / opt.episodes;
  const double steps_per_s = static_cast<double>(steps) / seconds;
  if (opt.json) {
    nlohmann::json out = {{"task", task.name},  {"policy", opt.policy},           {"episodes", opt.episodes},
                          {"seed", opt.seed},   {"success_rate", success_rate},   {"mean_return", mean_return},
                          {"env_steps", steps}, {"env_steps_per_s", steps_per_s}, {"sim_warnings", env.sim_warnings()}};
    std::cout << out.dump(2) << "\n";
  } else {
    std::printf("%s, %s policy, %d episodes from seed %llu\n", std::string(task.name).c_str(), opt.policy.c_str(),
                opt.episodes, static_cast<unsigned long long>(opt.seed));
    std::printf("  success rate  %.3f\n  mean return   %.2f\n  env steps/s   %.0f\n", success_rate, mean_return,
                steps_per_s);
    if (env.sim_warnings() > 0) {
      std::printf("  MuJoCo warnings %lld (the simulation went unstable; last: %s)\n",
                  static_cast<long long>(env.sim_warnings()), env.last_sim_warning().c_str());
    }
  }
}

}  // namespace

void add_envs_commands(CLI::App& app) {
  auto* envs_cmd = app.add_subcommand("envs", "List the tasks with their observation, goal and action sizes");
  auto envs_json = std::make_shared<bool>(false);
  envs_cmd->add_flag("--json", *envs_json, "Print a JSON list instead of a table");
  envs_cmd->callback([envs_json] { run_envs(*envs_json); });

  auto opt = std::make_shared<RolloutOptions>();
  auto* rollout = app.add_subcommand(
      "rollout", "Run episodes with a random or scripted policy; print success rate, mean return and env steps/s");
  rollout->add_option("--task", opt->task, "Task: " + envs::task_names())->capture_default_str();
  rollout->add_option("--episodes", opt->episodes, "Number of episodes")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  rollout->add_option("--seed", opt->seed, "Episode i is reset with seed + i")->capture_default_str();
  rollout->add_option("--policy", opt->policy, "random | scripted")
      ->check(CLI::IsMember({"random", "scripted"}))
      ->capture_default_str();
  rollout->add_flag("--dense", opt->dense, "Dense reward (-distance) instead of sparse");
  rollout->add_flag("--json", opt->json, "Print one JSON object");
  rollout
      ->add_option("--assets", opt->assets,
                   "Folder of the task MJCF files (default: $TDAHER_ASSETS, else an installed "
                   "PREFIX/share/tdaher/assets/fetch, else the source tree)")
      ->capture_default_str();
  rollout->callback([opt] { run_rollout(*opt); });
}

}  // namespace tdaher::app
