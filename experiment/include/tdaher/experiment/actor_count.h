// How many actor processes an async run on one host starts when --actors does not say (issue 34
// item 6). The rate limiter lets the actors insert only as many env steps as the learner's
// updates consume, so actors beyond what that demand needs wait, and on a host whose cores the
// learner fills (2 cores: its two threads) each still takes CPU from it (its DDS threads, its
// copy of every weights broadcast) and adds policy lag (episodes in flight).
#pragma once

#include <string>

#include "tdaher/config/config.h"
#include "tdaher/experiment/schedule.h"

namespace tdaher::experiment {

// At most this many actors by the rates (the paper's 8 local workers); --actors may set up to 1024.
inline constexpr int kMaxAutoActors = 8;

// What one update and one env step cost on this host.
struct HostRates {
  double update_s = 0;    // one learner update of the config's batch on its threads
  double env_step_s = 0;  // one exploring env step of an actor, its policy's action included
};

// Times a few updates of a learner of the config's sizes and precision on random rows, and one
// exploring episode of a worker with that learner's policy: about 0.1-0.5 s.
HostRates measure_host_rates(const config::RunConfig& config);

// The count and the rates it came from.
struct ActorCount {
  int actors = 0;
  double updates_per_env_step = 0;  // samples_per_insert / batch_size
  double learner_env_steps_per_s = 0;
  double actor_env_steps_per_s = 0;
  // "actors chosen for this host's rates: the learner takes ~504 env steps a second (...)"
  std::string reason() const;
};

// The actors that feed the learner's demand twice over: it takes 1 / (update_s x U) env steps a
// second (U = samples_per_insert / batch_size updates per env step), an actor gives
// 1 / env_step_s. At least schedule.actors (train.n_actors: the actors that run the test rounds),
// at most kMaxAutoActors. Throws std::invalid_argument for rates that are not positive.
ActorCount auto_actor_count(const NodeSchedule& schedule, int batch_size, const HostRates& rates);

}  // namespace tdaher::experiment
