// The batches a run learns from, made one way for both schedules (the in-process trainer and the
// replay node): HER samples of the store, moved by TDA at the schedule's participation, and with
// her.relay a reach batch after each task batch, their goals widened to the relay policy's input
// (learner/relay.h). What they draw from the two random streams is the same in both, which is
// what keeps a lockstep run over DDS equal to the in-process one.
#pragma once

#include <memory>
#include <random>
#include <vector>

#include "tdaher/augment/augmenter.h"
#include "tdaher/config/config.h"
#include "tdaher/replay/episode_store.h"
#include "tdaher/replay/her_sampler.h"

namespace tdaher::experiment {

// Gradient steps per train.batches_per_cycle batch: 2 with her.relay (task, then reach), else 1.
inline int updates_per_batch(const config::RunConfig& config) { return config.her.relay ? 2 : 1; }

class BatchSource {
 public:
  explicit BatchSource(const config::RunConfig& config);

  // Values per row of the batches' goals: envs::kGoalDim, or 6 with her.relay.
  int goal_input_dim() const;
  // The normaliser's batch for fresh episodes (baselines store_episode: T HER-relabelled
  // transitions per episode, so `out` is sized for episodes x T). With her.relay its goal rows are
  // [object position | goal], the statistics each half of the relay input is normalised by.
  void normalizer_batch(const std::vector<replay::Episode>& fresh, std::mt19937_64& rng, const replay::BatchOut& out);

  // The next training batch of out.r.size() transitions (out.g goal_input_dim() wide; out.ag2
  // is scratch). With her.relay the batches alternate task, reach, task, ...
  void next(const replay::EpisodeStore& store, double epsilon, std::mt19937_64& rng, std::mt19937_64& augment_rng,
            const replay::BatchOut& out);

  // nullptr without TDA; otherwise its counts of the batches made so far (reset_counts to restart).
  augment::Augmenter* augmenter() { return augmenter_.get(); }

 private:
  // `out` with the 3-wide goals_ buffer in place of its goals, for the relay.
  replay::BatchOut narrow(const replay::BatchOut& out, std::size_t rows);

  replay::EpisodeShape shape_;
  replay::HerSampler sampler_;
  std::unique_ptr<augment::Augmenter> augmenter_;
  bool relay_ = false;
  int grip_offset_ = -1;
  bool next_is_reach_ = false;
  std::vector<float> goals_;
};

}  // namespace tdaher::experiment
