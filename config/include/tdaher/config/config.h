// Run configuration: typed structs with the baselines HER defaults, loaded from YAML with
// `--set key.path=value` overrides and validated against one table of fields (config.cc), so an
// unknown key, a wrong type or an out-of-range value is an error naming file, key and expectation.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "tdaher/actor/exploration.h"
#include "tdaher/augment/transform_ranges.h"
#include "tdaher/learner/ddpg_hyperparams.h"

namespace tdaher::config {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct TrainConfig {
  int epochs = 50;
  int cycles_per_epoch = 50;   // cycles of rollouts -> updates -> target update
  int n_actors = 1;            // rollout workers; an epoch has cycles x n_actors x rollouts episodes
  int rollouts_per_actor = 2;  // episodes each worker collects per cycle
  int batches_per_cycle = 40;  // gradient steps per cycle
  int batch_size = 256;
  int n_test_rollouts = 10;  // deterministic test episodes per actor at each test round
  // Training env steps between test rounds (one progress row each); 0: one round per epoch. A
  // round is taken after the first cycle that reaches the next multiple, and at each epoch's end.
  std::int64_t eval_every = 0;
  std::int64_t max_env_steps = 0;  // stop after this many training env steps (0: epochs decide)
  int checkpoint_every = 1;        // epochs between checkpoints
  // In-process trainer: threads that step the workers' episodes (and the test episodes) at once,
  // each worker with its own env and random stream; 0: one per core. The results are merged in
  // worker order, so progress.csv is the same for any count.
  int rollout_threads = 0;
  // Print at the end where the wall time went: the in-process trainer its parts (rollouts, replay,
  // sampling, updates, test rounds, checkpoints), each distributed node its parts and CPU seconds.
  bool profile = false;
};

// ddpg: learner::DdpgHyperparams (learner/ddpg_hyperparams.h), the learner's own struct and
// defaults, and two values the run derives when they are 0.
struct DdpgParams : learner::DdpgHyperparams {
  // Learner threads: each update's batch is cut into this many slices, one per thread; 0: one
  // per core. A fixed count reproduces a run (progress.csv); runs with different counts differ
  // by float rounding; 1 gives the one-thread results.
  int threads = 0;
  int target_update_every = 0;  // updates between target updates; 0: once per cycle (baselines)
  // The nets' matrix products: fp32, or bf16 (operands rounded to bfloat16, fp32 sums; fp32
  // parameters, Adam and targets), which needs an AVX-512 CPU and the libxsmm build.
  std::string precision = "fp32";
};

// explore: actor::Exploration (actor/exploration.h), the rollout workers' own struct and defaults.

struct HerParams {
  std::string strategy = "future";  // future | futureactual | none
  int replay_k = 4;                 // relabel probability 1 - 1/(1 + k)
  double goal_jitter = 0;           // GER: radius of the ball a sampled goal may move in (0: off)
  double goal_jitter_p = 0.8;       // GER: probability that it moves (0.8: 4 jittered copies of 5)
  bool relay = false;               // RHER's relay: the nets also learn to reach the object
};

struct ReplayParams {
  std::int64_t capacity = 1000000;  // transitions
};

// Transformed data augmentation and its participation factor (augment/).
struct TdaParams {
  bool enabled = false;                 // off: exactly the HER trainer
  int copies = 1;                       // m: a transition is augmented with probability eps m / (1 + eps m)
  augment::TransformRanges ranges;      // tda.translate ... tda.max_resample: the augmenter's own struct
  std::string schedule = "reward";      // reward (paper's Algorithm 1) | constant | exponential
  std::string metric = "test_success";  // test_success | test_return (what Algorithm 1 watches)
  double r_target = 1.0;                // Algorithm 1: eps reaches 0 when the metric reaches r_target
  double r_threshold = 0.0;             // Algorithm 1: the first threshold
  int n_steps = 10;                     // Algorithm 1: steps from eps = 1 to eps = 0
  double epsilon = 1.0;                 // constant schedule's eps, exponential schedule's eps0
  double decay = 0.9;                   // exponential schedule: eps *= decay each epoch
};

// The distributed run (tdaher train without --inproc; tdaher actor/replay/learner): DDS and the
// async schedule's rate limiter and credits. 0 for a derived value means "as the lockstep
// trainer would do it" (see docs/config.md).
struct DdsParams {
  // The run name: the DDS topic prefix every node of the run shares and every message carries.
  // Empty: `tdaher train` derives it (--run, else the run dir's name, else TASK-seedN) and writes
  // it to DIR/config.yaml, where `tdaher monitor --run-dir` finds it.
  std::string run;
  std::string vendor = "fastdds";    // fastdds | cyclonedds
  std::string schedule = "async";    // async (rate limiter) | lockstep (the in-process trainer's order)
  int domain_id = 0;                 // DDS domain; concurrent runs use distinct ids
  double samples_per_insert = 0;     // sampled per inserted transition (0: batches x batch / cycle's steps)
  std::int64_t min_replay_size = 0;  // transitions before the first batch (0: one cycle's worth)
  double error_buffer = 0;           // rate limiter tolerance, samples (0: two cycles' samples)
  int credits = 4;                   // batches the learner keeps requested ahead
  // Async actors: seconds without any weights sample, once the learner's weights writer is gone
  // while a weights writer is matched, before the actor exits to be restarted (0: never).
  double weights_timeout = 30;
  // Async actors' test episodes: inline (between exploring episodes, as lockstep always does) or
  // background (a nice-19 thread of their own, beside exploring; docs/results/scaling.md).
  std::string eval = "inline";
  // Multi-host (docs/cluster.md). Empty lists and strings keep the vendor profile's settings.
  std::vector<std::string> peers;       // unicast discovery peers: the other hosts' IPv4 addresses
  std::vector<std::string> interfaces;  // local IPv4 addresses DDS may use
  std::string transport = "shm";        // shm: the profile's shared memory + UDP | udp: UDP only
  int max_message_size = 0;             // largest UDP datagram, bytes (0: the profile's)
  std::string profile;                  // vendor XML profile (empty: deploy/dds/<vendor>_local.xml)
  // dds.peers or a non-loopback dds.interfaces take a run off the host, where anyone who reaches
  // it can read and write it (no DDS Security yet): refused unless this says the user knows.
  bool insecure = false;
  // DDS Security (docs/security.md): the files of `tdaher security init` in `dir`; each node
  // proves the identity named for its role (replay, learner, actor-ID, monitor).
  struct Security {
    bool enabled = false;
    std::string dir;
  } security;
};

struct RunConfig {
  std::string task = "FetchReach";
  std::uint64_t seed = 0;
  std::string reward = "sparse";  // sparse | dense
  TrainConfig train;
  DdpgParams ddpg;
  actor::Exploration explore;
  HerParams her;
  ReplayParams replay;
  TdaParams tda;
  DdsParams dds;
};

// Loads `path` (YAML), then applies each "key.path=value" of `overrides`. Throws ConfigError.
RunConfig load(const std::string& path, const std::vector<std::string>& overrides = {});
// The defaults with overrides applied (no file).
RunConfig from_overrides(const std::vector<std::string>& overrides);
// Every field, resolved, as YAML (what a run writes to DIR/config.yaml).
std::string to_yaml(const RunConfig& config);
// Every field as (path, value) in the table's order, values as `tdaher config` prints them
// ("tda.enabled", "true"): what tells two configs apart in a label.
std::vector<std::pair<std::string, std::string>> field_values(const RunConfig& config);
// One line per key: path, type, default, range and what it means (for --help and docs).
std::string reference();

}  // namespace tdaher::config
