// Run configuration: typed structs with the baselines HER defaults, loaded from YAML with
// `--set key.path=value` overrides and validated against one table of fields (schema.cc), so an
// unknown key, a wrong type or an out-of-range value is an error naming file, key and expectation.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace tdaher::config {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct TrainConfig {
  int epochs = 50;
  int cycles_per_epoch = 50;    // cycles of rollouts -> updates -> target update
  int n_actors = 1;             // rollout workers; an epoch has cycles x n_actors x rollouts episodes
  int rollouts_per_actor = 2;   // episodes each worker collects per cycle
  int batches_per_cycle = 40;   // gradient steps per cycle
  int batch_size = 256;
  int n_test_rollouts = 10;     // deterministic test episodes per actor at each epoch end
  std::int64_t max_env_steps = 0;  // stop after this many training env steps (0: epochs decide)
  int checkpoint_every = 1;        // epochs between checkpoints
};

struct DdpgParams {
  int hidden = 256;
  int layers = 3;
  double actor_lr = 1e-3;
  double critic_lr = 1e-3;
  double polyak = 0.95;
  double gamma = 0.98;        // 1 - 1/T for T = 50
  double action_l2 = 1.0;
  double clip_return = 50.0;  // critic targets clipped to [-clip_return, 0]
  double norm_eps = 0.01;
  double norm_clip = 5.0;
  double clip_obs = 200.0;
};

struct ExploreParams {
  double random_eps = 0.3;  // probability of a uniformly random action
  double noise_eps = 0.2;   // Gaussian std as a fraction of the action range
};

struct HerParams {
  std::string strategy = "future";  // future | none
  int replay_k = 4;                 // relabel probability 1 - 1/(1 + k)
};

struct ReplayParams {
  std::int64_t capacity = 1000000;  // transitions
};

struct RunConfig {
  std::string task = "FetchReach";
  std::uint64_t seed = 0;
  std::string reward = "sparse";  // sparse | dense
  TrainConfig train;
  DdpgParams ddpg;
  ExploreParams explore;
  HerParams her;
  ReplayParams replay;
};

// Loads `path` (YAML), then applies each "key.path=value" of `overrides`. Throws ConfigError.
RunConfig load(const std::string& path, const std::vector<std::string>& overrides = {});
// The defaults with overrides applied (no file).
RunConfig from_overrides(const std::vector<std::string>& overrides);
// Every field, resolved, as YAML (what a run writes to DIR/config.yaml).
std::string to_yaml(const RunConfig& config);
// One line per key: path, type, default, range and what it means (for --help and docs).
std::string reference();

}  // namespace tdaher::config
