#include "tdaher/experiment/batch_source.h"

#include <stdexcept>

#include "tdaher/experiment/builders.h"
#include "tdaher/learner/relay.h"

namespace tdaher::experiment {

BatchSource::BatchSource(const config::RunConfig& config)
    : shape_{require_task(config.task).obs_dim(), envs::kGoalDim, envs::kActionDim, envs::kMaxEpisodeSteps},
      sampler_(make_her_sampler(config)),
      augmenter_(make_augmenter(config)),
      relay_(config.her.relay),
      grip_offset_(relay_ ? relay_grip_offset(config) : -1) {}

int BatchSource::goal_input_dim() const { return relay_ ? learner::relay::kInputGoalDim : envs::kGoalDim; }

replay::BatchOut BatchSource::narrow(const replay::BatchOut& out, std::size_t rows) {
  goals_.resize(rows * envs::kGoalDim);
  return {out.o, goals_, out.u, out.o2, out.ag2, out.r};
}

void BatchSource::normalizer_batch(const std::vector<replay::Episode>& fresh, std::mt19937_64& rng,
                                   const replay::BatchOut& out) {
  const auto n = static_cast<std::int64_t>(fresh.size()) * shape_.steps;
  replay::EpisodeStore recent(shape_, n);
  for (const replay::Episode& e : fresh) recent.insert(e);
  if (!relay_) {
    sampler_.sample(recent, static_cast<int>(n), rng, out);
    return;
  }
  if (out.g.size() != static_cast<std::size_t>(n) * learner::relay::kInputGoalDim) {
    throw std::invalid_argument("BatchSource::normalizer_batch: goals are not sized for the relay input");
  }
  sampler_.sample(recent, static_cast<int>(n), rng, narrow(out, static_cast<std::size_t>(n)));
  learner::relay::join_goals(out.ag2.data(), goals_.data(), static_cast<int>(n), out.g.data());
}

void BatchSource::next(const replay::EpisodeStore& store, double epsilon, std::mt19937_64& rng,
                       std::mt19937_64& augment_rng, const replay::BatchOut& out) {
  const auto n = out.r.size();
  if (!relay_) {
    sampler_.sample(store, static_cast<int>(n), rng, out);
    if (augmenter_) augmenter_->apply(epsilon, out, augment_rng);
    return;
  }
  if (out.g.size() != n * learner::relay::kInputGoalDim) {
    throw std::invalid_argument("BatchSource::next: goals are not sized for the relay input");
  }
  const replay::BatchOut sampled = narrow(out, n);
  const bool reach = next_is_reach_;
  next_is_reach_ = !next_is_reach_;
  if (reach) {
    sampler_.sample_reach(store, static_cast<int>(n), rng, grip_offset_, sampled);
  } else {
    sampler_.sample(store, static_cast<int>(n), rng, sampled);
  }
  if (augmenter_) augmenter_->apply(epsilon, sampled, augment_rng);  // positions in world frame, either batch
  learner::relay::widen_goals(reach ? learner::relay::Task::kReach : learner::relay::Task::kGoal, goals_.data(),
                              static_cast<int>(n), out.g.data());
}

}  // namespace tdaher::experiment
