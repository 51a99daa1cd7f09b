#include "tdaher/train/lockstep_trainer.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace tdaher::train {
namespace {

const envs::TaskSpec& require_task(const std::string& name) {
  const envs::TaskSpec* t = envs::find_task(name);
  if (!t) throw std::invalid_argument("unknown task '" + name + "'; choose one of " + envs::task_names());
  return *t;
}

envs::RewardType reward_type(const config::RunConfig& c) {
  return c.reward == "dense" ? envs::RewardType::kDense : envs::RewardType::kSparse;
}

replay::RewardFn reward_fn(const envs::TaskSpec& task, envs::RewardType type) {
  return [&task, type](std::span<const float> ag, std::span<const float> g, std::span<float> r) {
    envs::compute_reward(ag, g, r, type, static_cast<float>(task.distance_threshold));
  };
}

}  // namespace

replay::HerSampler make_her_sampler(const config::RunConfig& c) {
  replay::HerOptions o;
  o.replay_k = c.her.strategy == "none" ? 0 : c.her.replay_k;
  o.actual_goals = c.her.strategy == "futureactual";
  o.goal_jitter = c.her.goal_jitter;
  o.goal_jitter_p = c.her.goal_jitter_p;
  return replay::HerSampler(o, reward_fn(require_task(c.task), reward_type(c)));
}

namespace {

std::vector<std::unique_ptr<actor::RolloutWorker>> make_workers(const config::RunConfig& c, const envs::TaskSpec& task,
                                                                const learner::DdpgConfig& dc, int n,
                                                                std::uint64_t first_stream) {
  std::vector<std::unique_ptr<actor::RolloutWorker>> workers;
  const actor::Exploration exploration{c.explore.random_eps, c.explore.noise_eps, c.explore.approach_p};
  for (int i = 0; i < n; ++i) {
    workers.push_back(std::make_unique<actor::RolloutWorker>(task, reward_type(c), dc, exploration,
                                                             stream_seed(c.seed, first_stream + i)));
  }
  return workers;
}

// Calls fn(i) once for each i in [0, n), on up to `threads` threads (this one among them). The
// first exception thrown is rethrown here once every call has ended.
void parallel_for(int n, int threads, const std::function<void(int)>& fn) {
  threads = std::clamp(threads, 1, std::max(n, 1));
  std::atomic<int> next{0};
  std::exception_ptr error;
  std::mutex error_mu;
  const auto work = [&] {
    for (int i = next++; i < n; i = next++) {
      try {
        fn(i);
      } catch (...) {
        const std::lock_guard<std::mutex> lock(error_mu);
        if (!error) error = std::current_exception();
      }
    }
  };
  {
    std::vector<std::jthread> helpers;
    for (int t = 1; t < threads; ++t) helpers.emplace_back(work);
    work();
  }  // joined
  if (error) std::rethrow_exception(error);
}

int resolve_threads(int configured) {
  return configured > 0 ? configured : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

}  // namespace

// Distinct, well-mixed seeds for the streams of one run (splitmix64 of seed and stream).
std::uint64_t stream_seed(std::uint64_t seed, std::uint64_t stream) {
  std::uint64_t z = seed * 0x9e3779b97f4a7c15ULL + stream + 1;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

std::string progress_header() {
  return "epoch,env_steps,episodes,updates,wall_s,test_success_rate,test_mean_return,train_success_rate,"
         "critic_loss,actor_loss,q_mean,epsilon,aug_fraction,aug_resampled,aug_rejected";
}

std::string progress_line(const EpochRow& r) {
  char buf[512];
  std::snprintf(buf, sizeof(buf), "%d,%lld,%lld,%lld,%.3f,%.6g,%.6g,%.6g,%.9g,%.9g,%.9g,%.6g,%.6g,%lld,%lld", r.epoch,
                static_cast<long long>(r.env_steps), static_cast<long long>(r.episodes),
                static_cast<long long>(r.updates), r.wall_s, r.test_success_rate, r.test_mean_return,
                r.train_success_rate, r.critic_loss, r.actor_loss, r.q_mean, r.epsilon, r.aug_fraction,
                static_cast<long long>(r.aug_resampled), static_cast<long long>(r.aug_rejected));
  return buf;
}

std::unique_ptr<augment::Augmenter> make_augmenter(const config::RunConfig& c) {
  if (!c.tda.enabled) return nullptr;
  const config::TdaParams& t = c.tda;
  augment::TransformRanges r;
  r.translate = t.translate;
  r.translate_x = t.translate_x;
  r.translate_y = t.translate_y;
  r.translate_z = t.translate_z;
  r.rotate = t.rotate;
  r.rotate_max_deg = t.rotate_max_deg;
  r.pivot_x = t.pivot_x;
  r.pivot_y = t.pivot_y;
  r.mirror = t.mirror;
  r.mirror_y = t.mirror_y;
  r.mirror_prob = t.mirror_prob;
  r.max_resample = t.max_resample;
  const envs::TaskSpec& task = require_task(c.task);
  return std::make_unique<augment::Augmenter>(task.layout, r, t.copies, reward_fn(task, reward_type(c)));
}

std::unique_ptr<augment::ParticipationSchedule> make_schedule(const config::TdaParams& t) {
  if (t.schedule == "constant") return std::make_unique<augment::ConstantSchedule>(t.epsilon);
  if (t.schedule == "exponential") return std::make_unique<augment::ExponentialSchedule>(t.epsilon, t.decay);
  return std::make_unique<augment::RewardBasedSchedule>(t.r_target, t.r_threshold, t.n_steps);
}

std::int64_t budget_env_steps(const config::RunConfig& c) {
  const auto& t = c.train;
  const std::int64_t epoch = std::int64_t{t.cycles_per_epoch} * t.n_actors * t.rollouts_per_actor * envs::kMaxEpisodeSteps;
  return t.max_env_steps > 0 ? std::min(epoch * t.epochs, t.max_env_steps) : epoch * t.epochs;
}

learner::DdpgConfig ddpg_config(const config::RunConfig& c) {
  const envs::TaskSpec& task = require_task(c.task);
  learner::DdpgConfig d;
  d.obs_dim = task.obs_dim();
  d.goal_dim = envs::kGoalDim;
  d.action_dim = envs::kActionDim;
  d.hidden = c.ddpg.hidden;
  d.layers = c.ddpg.layers;
  d.layer_norm = c.ddpg.layer_norm;
  d.twin_critics = c.ddpg.twin_critics;
  d.actor_lr = static_cast<float>(c.ddpg.actor_lr);
  d.critic_lr = static_cast<float>(c.ddpg.critic_lr);
  d.polyak = static_cast<float>(c.ddpg.polyak);
  // 0 in the run config is baselines' once per cycle: after every batches_per_cycle-th step (the
  // learner node's steps per weights version, at least 1).
  d.target_update_every =
      c.ddpg.target_update_every > 0 ? c.ddpg.target_update_every : std::max(1, c.train.batches_per_cycle);
  d.gamma = static_cast<float>(c.ddpg.gamma);
  d.action_l2 = static_cast<float>(c.ddpg.action_l2);
  d.clip_return = static_cast<float>(c.ddpg.clip_return);
  d.norm_eps = static_cast<float>(c.ddpg.norm_eps);
  d.norm_clip = static_cast<float>(c.ddpg.norm_clip);
  d.clip_obs = static_cast<float>(c.ddpg.clip_obs);
  d.seed = c.seed;
  return d;
}

LockstepTrainer::LockstepTrainer(const config::RunConfig& config, std::string run_dir)
    : config_(config),
      run_dir_(std::move(run_dir)),
      task_(require_task(config.task)),
      ddpg_(ddpg_config(config)),
      store_({task_.obs_dim(), envs::kGoalDim, envs::kActionDim, envs::kMaxEpisodeSteps}, config.replay.capacity),
      sampler_(make_her_sampler(config)),
      workers_(make_workers(config, task_, ddpg_config(config), config.train.n_actors, kWorkerStreams)),
      sample_rng_(stream_seed(config.seed, kSamplerStream)),
      augmenter_(make_augmenter(config)),
      schedule_(config.tda.enabled ? make_schedule(config.tda) : nullptr),
      augment_rng_(stream_seed(config.seed, kAugmentStream)),
      rollout_threads_(resolve_threads(config.train.rollout_threads)) {
  if (!run_dir_.empty()) start_run_dir(run_dir_, config_);
}

// baselines her/ddpg.py store_episode: the normaliser sees HER-relabelled transitions of the new
// episodes only (T per episode), clipped like the learner's inputs.
void LockstepTrainer::update_normalizer(const std::vector<replay::Episode>& episodes) {
  replay::EpisodeStore recent(store_.shape(), static_cast<std::int64_t>(episodes.size()) * envs::kMaxEpisodeSteps);
  for (const replay::Episode& e : episodes) recent.insert(e);
  const int n = static_cast<int>(episodes.size()) * envs::kMaxEpisodeSteps;
  const auto N = static_cast<std::size_t>(n);
  std::vector<float> o(N * task_.obs_dim()), g(N * envs::kGoalDim), u(N * envs::kActionDim),
      o2(N * task_.obs_dim()), ag2(N * envs::kGoalDim), r(N);
  sampler_.sample(recent, n, sample_rng_, {o, g, u, o2, ag2, r});
  ddpg_.update_normalizers(o.data(), g.data(), n);
}

std::vector<std::vector<actor::EpisodeResult>> LockstepTrainer::run_workers(bool explore, int episodes_per_worker) {
  const std::vector<float> policy = ddpg_.policy_parameters();
  std::vector<std::vector<actor::EpisodeResult>> results(workers_.size());
  parallel_for(static_cast<int>(workers_.size()), rollout_threads_, [&](int i) {
    actor::RolloutWorker& w = *workers_[static_cast<std::size_t>(i)];
    w.set_policy(policy);
    for (int r = 0; r < episodes_per_worker; ++r) results[static_cast<std::size_t>(i)].push_back(w.run_episode(explore));
  });
  return results;
}

void LockstepTrainer::run_cycle(double* train_successes, double* stats_sum) {
  std::vector<replay::Episode> collected;
  for (auto& worker : run_workers(/*explore=*/true, config_.train.rollouts_per_actor)) {  // in worker order
    for (actor::EpisodeResult& result : worker) {
      *train_successes += result.success;
      collected.push_back(std::move(result.episode));
    }
  }
  for (const replay::Episode& e : collected) store_.insert(e);
  update_normalizer(collected);
  env_steps_ += static_cast<std::int64_t>(collected.size()) * envs::kMaxEpisodeSteps;
  episodes_ += static_cast<std::int64_t>(collected.size());

  const int B = config_.train.batch_size;
  const auto NB = static_cast<std::size_t>(B);
  batch_.size = B;
  batch_.o.resize(NB * task_.obs_dim());
  batch_.o2.resize(NB * task_.obs_dim());
  batch_.g.resize(NB * envs::kGoalDim);
  batch_.u.resize(NB * envs::kActionDim);
  batch_.r.resize(NB);
  ag2_.resize(NB * envs::kGoalDim);
  for (int b = 0; b < config_.train.batches_per_cycle; ++b) {
    const replay::BatchOut out{batch_.o, batch_.g, batch_.u, batch_.o2, ag2_, batch_.r};
    sampler_.sample(store_, B, sample_rng_, out);
    if (augmenter_) augmenter_->apply(schedule_->epsilon(), out, augment_rng_);
    const learner::UpdateStats s = ddpg_.update(batch_);  // updates the targets at their interval
    stats_sum[0] += s.critic_loss;
    stats_sum[1] += s.actor_loss;
    stats_sum[2] += s.q_mean;
  }
}

void LockstepTrainer::run(const std::function<void(const EpochRow&)>& on_epoch,
                          const std::function<void(const CycleDone&)>& on_cycle) {
  const auto start = std::chrono::steady_clock::now();
  const auto& t = config_.train;
  const std::int64_t budget = budget_env_steps(config_);
  for (int epoch = 0; epoch < t.epochs; ++epoch) {
    RowStart from = start_row();
    bool budget_spent = false;
    for (int c = 0; c < t.cycles_per_epoch && !budget_spent; ++c) {
      const std::int64_t steps_before = env_steps_;
      run_cycle(&from.train_successes, from.stats_sum);
      budget_spent = t.max_env_steps > 0 && env_steps_ >= t.max_env_steps;
      const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      if (on_cycle) on_cycle({epoch, c + 1, t.cycles_per_epoch, env_steps_, ddpg_.num_updates(), budget, wall_s});
      const bool epoch_end = c + 1 == t.cycles_per_epoch || budget_spent;
      const bool round_due = t.eval_every > 0 && env_steps_ / t.eval_every > steps_before / t.eval_every;
      if (!epoch_end && !round_due) continue;
      const EpochRow row = finish_row(epoch, from, start);
      if (!run_dir_.empty() && epoch_end && ((epoch + 1) % t.checkpoint_every == 0 || epoch + 1 == t.epochs || budget_spent)) {
        write_learner_checkpoint(run_dir_, ddpg_);
      }
      if (on_epoch) on_epoch(row);
      from = start_row();
    }
    if (budget_spent) break;
  }
}

LockstepTrainer::RowStart LockstepTrainer::start_row() {
  RowStart from;
  from.updates = ddpg_.num_updates();
  from.episodes = episodes_;
  if (augmenter_) {
    from.epsilon = schedule_->epsilon();
    augmenter_->reset_counts();
  }
  return from;
}

EpochRow LockstepTrainer::finish_row(int epoch, const RowStart& from, std::chrono::steady_clock::time_point start) {
  EpochRow row;
  row.epoch = epoch;
  row.epsilon = from.epsilon;
  row.env_steps = env_steps_;
  row.episodes = episodes_;
  row.updates = ddpg_.num_updates();
  row.train_success_rate = from.train_successes / static_cast<double>(episodes_ - from.episodes);
  const auto updates = static_cast<double>(ddpg_.num_updates() - from.updates);
  if (updates > 0) {
    row.critic_loss = from.stats_sum[0] / updates;
    row.actor_loss = from.stats_sum[1] / updates;
    row.q_mean = from.stats_sum[2] / updates;
  }
  const TestResult test = evaluate(config_.train.n_test_rollouts);
  row.test_success_rate = test.success_rate;
  row.test_mean_return = test.mean_return;
  if (augmenter_) {
    const augment::AugmentCounts& n = augmenter_->counts();
    row.aug_fraction = n.sampled ? static_cast<double>(n.augmented) / static_cast<double>(n.sampled) : 0.0;
    row.aug_resampled = n.resampled;
    row.aug_rejected = n.rejected;
    schedule_->observe(config_.tda.metric == "test_return" ? test.mean_return : test.success_rate);
  }
  row.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  rows_.push_back(row);
  if (!run_dir_.empty()) {
    std::ofstream(std::filesystem::path(run_dir_) / "progress.csv", std::ios::app) << progress_line(row) << "\n";
  }
  return row;
}

TestResult LockstepTrainer::evaluate(int episodes_per_worker) {
  TestResult result;
  for (const auto& worker : run_workers(/*explore=*/false, episodes_per_worker)) {  // sums in worker order
    for (const actor::EpisodeResult& e : worker) {
      result.success_rate += e.success;
      result.mean_return += e.episode_return;
    }
  }
  const auto n = static_cast<double>(workers_.size() * static_cast<std::size_t>(episodes_per_worker));
  result.success_rate /= n;
  result.mean_return /= n;
  return result;
}

void start_run_dir(const std::string& run_dir, const config::RunConfig& config) {
  std::filesystem::create_directories(std::filesystem::path(run_dir) / "checkpoints");
  std::ofstream(std::filesystem::path(run_dir) / "config.yaml") << config::to_yaml(config);
  std::ofstream(std::filesystem::path(run_dir) / "progress.csv") << progress_header() << "\n";
}

void write_file_atomically(const std::string& path, const std::function<void(std::ostream&)>& write) {
  const std::string tmp = path + ".tmp";
  // On any failure the temporary goes and `path` keeps its last good contents.
  const auto fail = [&](const std::string& what, int err) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw std::runtime_error("cannot write " + path + ": " + what + ": " + std::strerror(err));
  };
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) fail("cannot create " + tmp, errno);
    errno = 0;
    write(out);
    out.flush();  // a full disk shows here, with errno ENOSPC
    if (!out) fail("writing " + tmp + " failed", errno != 0 ? errno : EIO);
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) fail("renaming " + tmp + " over it failed", ec.value());
}

void load_learner_checkpoint(const std::string& path, learner::Ddpg& ddpg) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open the learner checkpoint " + path);
  try {
    ddpg.load(in);
  } catch (const std::exception& e) {
    throw std::runtime_error("refusing the learner checkpoint " + path + ": " + e.what());
  }
}

void write_learner_checkpoint(const std::string& run_dir, const learner::Ddpg& ddpg) {
  const auto path = std::filesystem::path(run_dir) / "checkpoints" / "learner.bin";
  write_file_atomically(path.string(), [&](std::ostream& out) { ddpg.save(out); });
}

RunPolicy load_run_policy(const std::string& run_dir, std::optional<std::uint64_t> seed) {
  const auto dir = std::filesystem::path(run_dir);
  const auto config_path = dir / "config.yaml";
  const auto checkpoint = dir / "checkpoints" / "learner.bin";
  if (!std::filesystem::exists(config_path)) throw std::runtime_error("no run at '" + run_dir + "': " + config_path.string() + " is missing");
  if (!std::filesystem::exists(checkpoint)) throw std::runtime_error("run '" + run_dir + "' has no checkpoint yet (" + checkpoint.string() + ")");
  RunPolicy run{config::load(config_path.string()), nullptr};
  config::RunConfig c = run.config;
  if (seed) c.seed = *seed;
  learner::Ddpg ddpg(ddpg_config(c));
  load_learner_checkpoint(checkpoint.string(), ddpg);
  run.worker = std::move(make_workers(c, require_task(c.task), ddpg_config(c), 1, kEvalStream)[0]);
  run.worker->set_policy(ddpg.policy_parameters());
  return run;
}

double evaluate_run(const std::string& run_dir, int episodes, const std::function<void(int)>& on_episode) {
  RunPolicy run = load_run_policy(run_dir);
  double successes = 0;
  for (int i = 0; i < episodes; ++i) {
    successes += run.worker->run_episode(/*explore=*/false).success;
    if (on_episode) on_episode(i + 1);
  }
  return successes / episodes;
}

}  // namespace tdaher::train
