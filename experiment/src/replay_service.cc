#include "tdaher/experiment/replay_service.h"

#include <filesystem>
#include <sstream>
#include <stdexcept>

#include "tdaher/envs/task.h"
#include "tdaher/experiment/builders.h"
#include "tdaher/experiment/checked_file.h"
#include "tdaher/experiment/run_folder.h"

namespace tdaher::experiment {
namespace {

constexpr Magic kReplayMagic{'T', 'D', 'A', 'H', 'R', 'P', 'L', 'Y'};
constexpr std::int64_t kReplayVersion = 2;  // 1: unframed, no random streams

}  // namespace

ReplayParts replay_parts(const config::RunConfig& c) {
  ReplayParts p{{require_task(c.task).obs_dim(), envs::kGoalDim, envs::kActionDim, envs::kMaxEpisodeSteps},
                c.replay.capacity,
                c.train.batch_size,
                c.seed,
                BatchSource(c),
                {},
                c.tda.metric == "test_return"};
  if (c.tda.enabled) p.participation = [tda = c.tda] { return make_schedule(tda); };
  return p;
}

ReplayService::ReplayService(ReplayParts parts, const NodeSchedule& schedule)
    : schedule_(schedule),
      shape_(parts.shape),
      capacity_(parts.capacity),
      batch_size_(parts.batch_size),
      make_participation_(std::move(parts.participation)),
      metric_is_return_(parts.metric_is_return),
      store_(shape_, capacity_),
      source_(std::move(parts.source)),
      limiter_(schedule.samples_per_insert, schedule.min_replay_size, schedule.error_buffer),
      sample_rng_(stream_seed(parts.seed, kSamplerStream)),
      augment_rng_(stream_seed(parts.seed, kAugmentStream)),
      participation_(make_participation_ ? make_participation_() : nullptr) {}

ReplayService::Added ReplayService::add(replay::Episode episode, const EpisodeOrigin& origin) {
  if (!schedule_.lockstep) {
    store_.insert(episode);
    limiter_.inserted(shape_.steps);
    fresh_.push_back(std::move(episode));
    fresh_successes_ += origin.success ? 1 : 0;
    return Added::kStored;
  }
  if (origin.actor_id >= static_cast<std::uint32_t>(schedule_.actors)) {
    throw std::invalid_argument("actor id " + std::to_string(origin.actor_id) +
                                " out of range: lockstep runs train.n_actors = " + std::to_string(schedule_.actors) +
                                " workers");
  }
  const std::uint32_t v = origin.policy_version;
  if (v < cycle_version_ || (v == cycle_version_ && batches_left_ > 0)) return Added::kStale;
  auto& mine = pending_[v][origin.actor_id];
  if (mine.size() >= static_cast<std::size_t>(schedule_.rollouts_per_actor)) return Added::kStale;
  mine.emplace_back(std::move(episode), origin.success);
  return Added::kHeld;
}

bool ReplayService::cycle_complete() const {
  const auto it = pending_.find(cycle_version_);
  if (it == pending_.end() || it->second.size() != static_cast<std::size_t>(schedule_.actors)) return false;
  for (const auto& [actor, episodes] : it->second) {
    if (episodes.size() < static_cast<std::size_t>(schedule_.rollouts_per_actor)) return false;
  }
  return true;
}

bool ReplayService::start_cycle() {
  if (!schedule_.lockstep || batches_left_ > 0 || !cycle_complete()) return false;
  // The in-process trainer observes a round before the cycle after it.
  if (participation_ && schedule_.round_due(cycle_version_) &&
      rounds_observed() < schedule_.rounds_by(cycle_version_)) {
    return false;
  }
  for (auto& [actor, episodes] : pending_[cycle_version_]) {  // actor-id order, then as published
    for (auto& [e, success] : episodes) {
      store_.insert(e);
      limiter_.inserted(shape_.steps);
      fresh_.push_back(std::move(e));
      fresh_successes_ += success ? 1 : 0;
    }
  }
  pending_.erase(pending_.begin(), pending_.upper_bound(cycle_version_));
  batches_left_ = schedule_.updates_per_version;
  if (batches_left_ == 0) ++cycle_version_;  // an in-process cycle without updates
  return true;
}

void ReplayService::observe(double success_rate, double mean_return) {
  observe_metric(metric_is_return_ ? mean_return : success_rate);
}

void ReplayService::observe_metric(double metric) {
  metrics_.push_back(metric);
  if (participation_) participation_->observe(metric);
}

double ReplayService::epsilon() const { return participation_ ? participation_->epsilon() : 0.0; }

void ReplayService::size_batch(ReplayBatch& b, int n) const {
  const auto N = static_cast<std::size_t>(n);
  learner::TransitionBatch& t = b.transitions;
  t.size = n;
  t.o.resize(N * static_cast<std::size_t>(shape_.obs_dim));
  t.o2.resize(N * static_cast<std::size_t>(shape_.obs_dim));
  t.g.resize(N * static_cast<std::size_t>(source_.goal_input_dim()));
  t.u.resize(N * envs::kActionDim);
  t.r.resize(N);
  b.ag2.resize(N * envs::kGoalDim);
}

void ReplayService::normalizer_batch(ReplayBatch& b) {
  size_batch(b, static_cast<int>(fresh_.size()) * shape_.steps);
  learner::TransitionBatch& t = b.transitions;
  source_.normalizer_batch(fresh_, sample_rng_, {t.o, t.g, t.u, t.o2, b.ag2, t.r});
  b.epsilon = static_cast<float>(epsilon());
  b.episodes = static_cast<std::int64_t>(fresh_.size());
  b.successes = fresh_successes_;
}

void ReplayService::normalizer_batch_sent() {
  fresh_.clear();
  fresh_successes_ = 0;
}

bool ReplayService::may_sample() const {
  if (credits_ <= 0 || !fresh_.empty()) return false;
  if (schedule_.lockstep) return batches_left_ > 0;
  return store_.size_episodes() > 0 && limiter_.can_sample(batch_size_);
}

void ReplayService::next_batch(ReplayBatch& b) {
  size_batch(b, batch_size_);
  augment::Augmenter* augmenter = source_.augmenter();
  const augment::AugmentCounts before = augmenter ? augmenter->counts() : augment::AugmentCounts{};
  const double eps = epsilon();
  learner::TransitionBatch& t = b.transitions;
  source_.next(store_, eps, sample_rng_, augment_rng_, {t.o, t.g, t.u, t.o2, b.ag2, t.r});
  const augment::AugmentCounts after = augmenter ? augmenter->counts() : augment::AugmentCounts{};
  b.epsilon = static_cast<float>(eps);
  b.offered = after.sampled - before.sampled;
  b.augmented = after.augmented - before.augmented;
  b.resampled = after.resampled - before.resampled;
  b.rejected = after.rejected - before.rejected;
}

bool ReplayService::batch_sent() {
  limiter_.sampled(batch_size_);
  --credits_;
  if (!schedule_.lockstep || --batches_left_ > 0) return false;
  ++cycle_version_;
  return true;
}

bool ReplayService::accepting_inserts() const { return schedule_.lockstep || limiter_.can_insert(shape_.steps); }

std::string ReplayService::save() const {
  PayloadWriter p;
  p.put(limiter_.inserts());
  p.put(limiter_.samples());
  p.put<std::uint64_t>(metrics_.size());
  for (const double m : metrics_) p.put(m);
  p.put_rng(sample_rng_);
  p.put_rng(augment_rng_);
  std::ostringstream store;
  store_.save(store);
  p.put_string(store.str());
  return p.bytes();
}

void ReplayService::load(std::string_view bytes, const std::string& context) {
  PayloadReader r(bytes, context);
  const auto inserts = r.get<std::int64_t>(), samples = r.get<std::int64_t>();
  if (inserts < 0 || samples < 0) r.fail("the replay's rate limiter counts are negative");
  std::vector<double> metrics(r.get_count(sizeof(double), "eval round"));
  for (double& m : metrics) m = r.get<double>();
  std::mt19937_64 sample_rng, augment_rng;
  r.get_rng(sample_rng, "sampler's");
  r.get_rng(augment_rng, "augmenter's");
  replay::EpisodeStore store(shape_, capacity_);
  try {
    std::istringstream in(r.get_string());
    store.load(in);
  } catch (const std::runtime_error& e) {
    r.fail(e.what());
  }
  if (!r.done()) r.fail("the replay state has bytes after its end");
  // Every part read: only now does the service change.
  store_ = std::move(store);
  limiter_ = replay::RateLimiter(schedule_.samples_per_insert, schedule_.min_replay_size, schedule_.error_buffer);
  limiter_.inserted(inserts);
  limiter_.sampled(samples);
  participation_ = make_participation_ ? make_participation_() : nullptr;
  metrics_.clear();
  for (const double m : metrics) observe_metric(m);
  sample_rng_ = sample_rng;
  augment_rng_ = augment_rng;
  fresh_.clear();
  fresh_successes_ = 0;
}

std::string ReplayService::checkpoint_path(const std::string& run_dir) {
  return (std::filesystem::path(run_dir) / "checkpoints" / "replay.bin").string();
}

namespace {
CheckpointSlot replay_slot(const std::string& path) {
  return CheckpointSlot(path, kReplayMagic, kReplayVersion, "replay checkpoint");
}
}  // namespace

void ReplayService::save_file(const std::string& path) const {
  std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  replay_slot(path).save(save());
}

std::string ReplayService::load_file(const std::string& path) {
  return replay_slot(path)
      .load([&](std::string_view payload, const std::string& file) { load(payload, file); })
      .warning;
}

}  // namespace tdaher::experiment
