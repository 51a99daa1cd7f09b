// The replay service: what the replay does, without DDS. It stores the actors' episodes, makes
// the normaliser batch of the fresh ones and the training batches (HER + TDA, BatchSource) against
// the learner's credits, moves the participation factor eps with each eval round, and saves and
// loads all of it. The in-process trainer calls it in one thread; the replay node feeds it from
// DDS and writes what it makes back to DDS. Both call it in the same order, which is what keeps a
// lockstep run over DDS equal to the in-process one.
//
// The order of a cycle (both schedules):
//   add() episodes -> [lockstep: start_cycle()] -> normalizer_batch() + normalizer_batch_sent()
//   -> while may_sample(): next_batch() + batch_sent()
// Training batches wait until the fresh episodes' normaliser batch has been sent, so the learner
// normalises every episode before it learns from batches that may hold it.
//  - async: an episode is stored on arrival; batches are served while the rate limiter allows
//    (dds.samples_per_insert), and accepting_inserts() says when actors must pause;
//  - lockstep: episodes are held per weights version until every actor's rollouts_per_actor of
//    the version are in, then inserted in actor-id order with exactly updates_per_version batches
//    to serve; an epoch's first cycle also waits for the previous epoch's eval round (observe()).
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "tdaher/augment/participation.h"
#include "tdaher/config/config.h"
#include "tdaher/experiment/batch_source.h"
#include "tdaher/experiment/schedule.h"
#include "tdaher/learner/ddpg.h"
#include "tdaher/replay/episode_store.h"
#include "tdaher/replay/rate_limiter.h"

namespace tdaher::experiment {

// A batch the replay made: transitions, and what the learner's progress row counts of them.
struct ReplayBatch {
  learner::TransitionBatch transitions;  // goals goal_input_dim() wide
  std::vector<float> ag2;                // scratch: achieved goals of the next states
  float epsilon = 0;                     // participation factor it was sampled with
  // Training batches: the augmenter's counts for this batch (0 without TDA).
  std::int64_t offered = 0, augmented = 0, resampled = 0, rejected = 0;
  // Normaliser batches: the fresh episodes it holds (T transitions each) and how many succeeded.
  std::int64_t episodes = 0, successes = 0;
};

// Where an episode came from: the actor (worker) id, the weights version it acted with, its success.
struct EpisodeOrigin {
  std::uint32_t actor_id = 0;
  std::uint32_t policy_version = 0;
  bool success = false;
};

// What a replay service is made of, as Reverb's Table is handed its sampler, remover and rate
// limiter: replay_parts(config) builds them from a run config, the one way both drivers use.
struct ReplayParts {
  replay::EpisodeShape shape;  // the task's
  std::int64_t capacity = 0;   // replay.capacity, transitions
  int batch_size = 0;          // train.batch_size
  std::uint64_t seed = 0;      // the run's: the sampler's and the augmenter's random streams
  BatchSource source;          // HER (+ TDA) batches
  // A fresh participation schedule (load() replays the observed rounds into a new one); empty
  // without TDA.
  std::function<std::unique_ptr<augment::ParticipationSchedule>()> participation;
  bool metric_is_return = false;  // tda.metric test_return: rounds move eps by return, not success
};
ReplayParts replay_parts(const config::RunConfig& config);

class ReplayService {
 public:
  // `schedule`: node_schedule(config), or in_process_schedule(config) for the in-process trainer.
  ReplayService(ReplayParts parts, const NodeSchedule& schedule);

  enum class Added { kStored, kHeld, kStale };
  // A valid episode (replay::validate_episode). kHeld: lockstep, waiting for its cycle; kStale:
  // lockstep, of a cycle already inserted (a restarted actor's repeat), ignored. Throws
  // std::invalid_argument for a lockstep actor id outside 0 .. actors - 1.
  Added add(replay::Episode episode, const EpisodeOrigin& origin);

  // Lockstep: inserts the next cycle's episodes when all are in (and, at an epoch's first cycle,
  // the last round has been observed). True when it did. Async: always false.
  bool start_cycle();

  // An eval round's results move eps (tda.metric picks success or return). Rounds are counted
  // for the lockstep gate and kept for save().
  void observe(double success_rate, double mean_return);
  int rounds_observed() const { return static_cast<int>(metrics_.size()); }
  double epsilon() const;

  // The learner asks for `credits` more training batches.
  void grant(std::int64_t credits) { credits_ += credits; }
  std::int64_t credits() const { return credits_; }
  // A new learner: what its predecessor was granted is void.
  void forget_credits() { credits_ = 0; }

  // Episodes stored and not yet in a normaliser batch.
  bool has_fresh() const { return !fresh_.empty(); }
  // The normaliser batch of the fresh episodes into `out` (T HER-relabelled transitions each; draws
  // from the sampler stream). Until normalizer_batch_sent() the episodes stay fresh (a failed send
  // remakes it). `out` is the caller's, so that its buffers can go on to the wire without a copy;
  // they are resized (allocation-free once they have been as large).
  void normalizer_batch(ReplayBatch& out);
  void normalizer_batch_sent();

  // A training batch may be made now: a credit, no fresh episodes, and the rate limiter
  // (lockstep: the cycle's batches left) allows one.
  bool may_sample() const;
  // The next training batch of train.batch_size into `out`; batch_sent() spends its credit and counts it.
  void next_batch(ReplayBatch& out);
  // True when this ended a lockstep cycle.
  bool batch_sent();

  // Async: false while inserts run ahead of samples (actors should pause). Lockstep: true.
  bool accepting_inserts() const;
  // Lockstep: the weights version whose cycle is collected or served.
  std::uint32_t cycle_version() const { return cycle_version_; }

  const replay::EpisodeStore& store() const { return store_; }
  const replay::RateLimiter& limiter() const { return limiter_; }
  int goal_input_dim() const { return source_.goal_input_dim(); }

  // The whole state but the lockstep cycle being collected: the store, the rate limiter's counts,
  // the observed round metrics (replayed into a fresh schedule on load: exact for every schedule)
  // and both random streams. load() throws std::runtime_error naming `context` and what is wrong.
  std::string save() const;
  void load(std::string_view bytes, const std::string& context);
  // RUN_DIR/checkpoints/replay.bin, framed and checksummed (checked_file.h).
  static std::string checkpoint_path(const std::string& run_dir);
  // save_file keeps the checkpoint it replaces as PATH.prev; load_file falls back to that one when
  // `path` is refused, and returns why (empty when `path` loaded). Throws when neither loads.
  void save_file(const std::string& path) const;
  std::string load_file(const std::string& path);

 private:
  bool cycle_complete() const;
  void observe_metric(double metric);
  void size_batch(ReplayBatch& b, int n) const;  // n transitions

  NodeSchedule schedule_;
  replay::EpisodeShape shape_;
  std::int64_t capacity_;
  int batch_size_;
  std::function<std::unique_ptr<augment::ParticipationSchedule>()> make_participation_;
  bool metric_is_return_;
  replay::EpisodeStore store_;
  BatchSource source_;
  replay::RateLimiter limiter_;
  std::mt19937_64 sample_rng_, augment_rng_;                       // the in-process trainer's streams
  std::unique_ptr<augment::ParticipationSchedule> participation_;  // null without TDA
  std::vector<double> metrics_;                                    // observed, in order
  std::vector<replay::Episode> fresh_;                             // stored, not yet normalised
  std::int64_t fresh_successes_ = 0;
  std::int64_t credits_ = 0;
  // lockstep: per version, per actor id, the held episodes (with success)
  std::map<std::uint32_t, std::map<std::uint32_t, std::vector<std::pair<replay::Episode, bool>>>> pending_;
  std::uint32_t cycle_version_ = 0;
  int batches_left_ = 0;  // of the cycle being served; 0 while collecting
};

}  // namespace tdaher::experiment
