#include "tdaher/experiment/actor_count.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>

#include "tdaher/experiment/builders.h"
#include "tdaher/learner/ddpg.h"

namespace tdaher::experiment {

namespace {

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

HostRates measure_host_rates(const config::RunConfig& config) {
  const learner::DdpgConfig ddpg_cfg = ddpg_config(config);
  learner::Ddpg ddpg(ddpg_cfg);
  learner::TransitionBatch batch;
  batch.size = config.train.batch_size;
  std::mt19937_64 rng(config.seed);
  std::uniform_real_distribution<float> unit(-1.0f, 1.0f);
  const auto fill = [&](std::vector<float>& v, int dim) {
    v.resize(static_cast<std::size_t>(batch.size) * static_cast<std::size_t>(dim));
    for (float& x : v) x = unit(rng);
  };
  fill(batch.o, ddpg_cfg.obs_dim);
  fill(batch.g, ddpg_cfg.goal_dim);
  fill(batch.u, ddpg_cfg.action_dim);
  fill(batch.o2, ddpg_cfg.obs_dim);
  fill(batch.r, 1);
  // The first updates size the buffers and JIT-compile the kernels; the best of 3 runs of 5
  // updates then stands for the update (another process may take a core meanwhile).
  for (int i = 0; i < 3; ++i) ddpg.update(batch);
  HostRates rates;
  rates.update_s = 1e9;
  for (int run = 0; run < 3; ++run) {
    const auto start = std::chrono::steady_clock::now();
    for (int i = 0; i < 5; ++i) ddpg.update(batch);
    rates.update_s = std::min(rates.update_s, seconds_since(start) / 5);
  }
  const auto worker = make_worker(config, config.seed);
  worker->set_policy(ddpg.policy_parameters());
  const auto start = std::chrono::steady_clock::now();
  const std::int64_t steps_before = worker->env_steps();
  (void)worker->run_episode(/*explore=*/true);
  rates.env_step_s =
      seconds_since(start) / static_cast<double>(std::max<std::int64_t>(worker->env_steps() - steps_before, 1));
  return rates;
}

ActorCount auto_actor_count(const NodeSchedule& schedule, int batch_size, const HostRates& rates) {
  if (!(rates.update_s > 0) || !(rates.env_step_s > 0) || batch_size <= 0 || !(schedule.samples_per_insert > 0)) {
    throw std::invalid_argument("auto_actor_count: the rates, the batch size and samples per insert must be positive");
  }
  ActorCount count;
  count.updates_per_env_step = schedule.samples_per_insert / batch_size;
  count.learner_env_steps_per_s = 1.0 / (rates.update_s * count.updates_per_env_step);
  count.actor_env_steps_per_s = 1.0 / rates.env_step_s;
  const double wanted = std::ceil(2.0 * count.learner_env_steps_per_s / count.actor_env_steps_per_s);
  count.actors = std::max(std::max(schedule.actors, 1), static_cast<int>(std::min<double>(wanted, kMaxAutoActors)));
  return count;
}

std::string ActorCount::reason() const {
  char line[320];
  std::snprintf(line, sizeof line,
                "actors chosen for this host's rates: the learner takes ~%.0f env steps a second (%.2f ms an update, "
                "%.2f updates per env step), an actor gives ~%.0f (--actors N to choose)",
                learner_env_steps_per_s, 1e3 / (learner_env_steps_per_s * updates_per_env_step), updates_per_env_step,
                actor_env_steps_per_s);
  return line;
}

}  // namespace tdaher::experiment
