#include "tdaher/nodes/learner_node.h"

#include <algorithm>
#include <chrono>
#include <cstdio>

#include "tdaher/console/progress_line.h"
#include "tdaher/experiment/builders.h"
#include "tdaher/experiment/learner_service.h"
#include "tdaher/experiment/schedule.h"
#include "node_base.h"
#include "tdaher/launch/supervisor.h"
#include "tdaher/learner/policy.h"
#include "tdaher/nodes/sender_binding.h"
#include "tdaher/util/phase_clock.h"

namespace tdaher::nodes {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

// How long credits may stay unanswered before they count as lost (LearnerLoop::grant_credits).
constexpr auto kCreditTimeout = 5s;

// One learner node's loop: take batches and eval results from DDS, hand them to the learner
// service, publish the weights and write the rows it makes.
class LearnerLoop : NodeBase {
 public:
  LearnerLoop(const NodeOptions& options, const std::string& run_dir, std::vector<experiment::EpochRow>& rows)
      : NodeBase(options, "learner"),
        service_(experiment::learner_parts(c_), sched_),
        batch_shape_{task_.obs_dim(), service_.ddpg().config().goal_dim, envs::kActionDim, c_.train.batch_size,
                     sched_.steps_per_episode},
        rounds_(eval_rounds()),
        run_dir_(run_dir),
        rows_(rows),
        batches_(participant_.reader<dds::Batch>()),
        evals_(participant_.reader<dds::EvalResult>()),
        requests_(participant_.writer<dds::BatchRequest>()),
        weights_(participant_.writer<dds::PolicyWeights>()),
        heartbeat_(participant_, o_.run, run_id_, "learner"),
        flow_(participant_.reader<dds::FlowControl>()),
        replay_batches_("replay", [this](dds::WriterId w) { return batches_.writer_alive(w); }),
        replay_flow_("replay", [this](dds::WriterId w) { return flow_.writer_alive(w); }),
        eval_senders_("actor", [this](dds::WriterId w) { return evals_.writer_alive(w); }) {}

  void start(bool resume);
  int run();

 private:
  void grant_credits();
  void take_batch();
  void learn();
  void budget_reached();
  void publish();
  void write_rows(bool flush);
  void report();
  void fill_status(dds::NodeStatus& s, double dt);
  int stop_after_bad_batches();

  experiment::LearnerService service_;
  const BatchShape batch_shape_;
  EvalRounds rounds_;
  const std::string& run_dir_;
  std::vector<experiment::EpochRow>& rows_;
  int last_round_ = 0;  // the round of the newest row
  int rows_written_ = 0;
  dds::Reader<dds::Batch> batches_;
  dds::Reader<dds::EvalResult> evals_;
  dds::Writer<dds::BatchRequest> requests_;
  dds::Writer<dds::PolicyWeights> weights_;
  Heartbeat heartbeat_;
  dds::Reader<dds::FlowControl> flow_;  // the replay's: a successor's writer is a restarted replay
  // Batches and flow control only from the replay's writers, eval results of actor i only from
  // the writer that sent actor i's first (nodes/sender_binding.h).
  SenderBinding replay_batches_, replay_flow_;
  SenderBindings eval_senders_;
  dds::Batch batch_;
  learner::TransitionBatch tb_;
  std::int64_t outstanding_ = 0;
  Drops drops_;
  std::int64_t unpublishable_ = 0;
  Clock::time_point last_training_batch_ = Clock::now();
  const Clock::time_point start_ = Clock::now();
  Clock::time_point budget_time_;
  util::PhaseClock phases_;  // printed at the end with train.profile
  std::int64_t updates_at_status_ = 0, episodes_at_status_ = 0;
  console::ProgressLine bar_;  // when our stdout (the supervisor's) is a terminal
};

void LearnerLoop::start(bool resume) {
  if (resume && experiment::LearnerService::can_resume(run_dir_)) {
    rows_written_ = service_.resume(run_dir_);
    if (!service_.resume_warning().empty()) std::fprintf(stderr, "learner: %s\n", service_.resume_warning().c_str());
    experiment::keep_progress_rows(run_dir_, rows_written_);
    rounds_.skip_before(service_.first_new_round());
    if (o_.verbose) {
      std::fprintf(stderr, "learner: resumed from %s: %d rows, %lld env steps, %lld updates; weights version %u\n",
                   service_.resumed_from().c_str(), rows_written_, static_cast<long long>(service_.env_steps()),
                   static_cast<long long>(service_.ddpg().num_updates()), service_.version());
    }
  } else if (!run_dir_.empty()) {
    experiment::start_run_dir(run_dir_, c_);
  }
  episodes_at_status_ = service_.episodes();
  updates_at_status_ = service_.ddpg().num_updates();
  if (o_.verbose) {
    std::fprintf(stderr, "learner: run %s, budget %lld env steps, epoch %lld env steps, weights every %d updates\n",
                 o_.run.c_str(), static_cast<long long>(sched_.budget_env_steps),
                 static_cast<long long>(sched_.epoch_env_steps), sched_.updates_per_version);
  }
  publish();  // version 0 (or the resumed one): for late joiners too (transient-local)
}

// Keeps dds.credits batches requested, once the replay is there to get them; a restarted replay
// knows nothing of the credits its predecessor held, so they are granted anew.
void LearnerLoop::grant_credits() {
  dds::WriterId from = 0;
  for (dds::FlowControl f; flow_.take(f, 0ms, from);) {
    if (!ours(f, drops_, "flow control")) continue;
    const auto verdict = replay_flow_.judge(from);
    if (verdict == SenderBinding::Verdict::kOther) {
      replay_flow_.refuse(drops_.unexpected, "learner", "flow control", o_.verbose);
    } else if (verdict == SenderBinding::Verdict::kSuccessor) {
      outstanding_ = 0;
      if (o_.verbose) std::fprintf(stderr, "learner: a new replay: credits granted anew\n");
    }
  }
  // Batches sent while no reader of ours was matched (a restart on either side) are lost, and
  // their credits with them: after kCreditTimeout without a training batch they are granted
  // anew (the replay caps what it holds at dds.credits).
  if (outstanding_ > 0 && Clock::now() - last_training_batch_ > kCreditTimeout) {
    outstanding_ = 0;
    last_training_batch_ = Clock::now();
  }
  if (service_.budget_reached() || outstanding_ > c_.dds.credits / 2 || requests_.matched() == 0) return;
  dds::BatchRequest r{{}, 0, static_cast<std::uint32_t>(c_.dds.credits - outstanding_)};
  if (requests_.write(stamp(r))) outstanding_ += r.credits;
}

// A batch costs a credit only once it is known to be the replay's and well formed: a forged
// one neither spends a credit nor reaches the nets. Once the replay's writer is known, another
// writer's batch is dropped before its contents are checked (a flood costs no scans); the first
// writer is bound only by a batch that passed them.
void LearnerLoop::take_batch() {
  dds::WriterId from = 0;
  if (!phases_.time("waiting for batches", [&] { return batches_.take(batch_, 20ms, from); }) ||
      !ours(batch_, drops_, "a batch")) {
    return;
  }
  const bool replay_known = replay_batches_.bound().has_value();
  if (replay_known && !replay_batches_.admit(from, drops_.unexpected, "learner", "a batch", o_.verbose)) return;
  if (!batch_fits(batch_, batch_shape_)) {
    if (++drops_.invalid <= 10 && o_.verbose)
      std::fprintf(stderr, "learner: dropped a malformed or non-finite batch\n");
    service_.reject_batch();
    return;
  }
  if (!replay_known && !replay_batches_.admit(from, drops_.unexpected, "learner", "a batch", o_.verbose)) return;
  const bool training = batch_.kind == dds::BatchKind::kTraining;
  if (training) {
    outstanding_ = std::max<std::int64_t>(0, outstanding_ - 1);  // a predecessor's credit too
    last_training_batch_ = Clock::now();
  }
  tb_.size = static_cast<int>(batch_.size);
  tb_.o.swap(batch_.o);
  tb_.g.swap(batch_.g);
  tb_.u.swap(batch_.u);
  tb_.o2.swap(batch_.o2);
  tb_.r.swap(batch_.r);
  if (!training) {  // the fresh episodes' HER transitions, T per episode
    phases_.time("normaliser",
                 [&] { service_.normalize(tb_, batch_.episodes, batch_.successes, service_.round_key()); });
  } else if (!service_.budget_reached()) {
    learn();
  }
}

void LearnerLoop::learn() {
  const experiment::LearnerService::BatchInfo info{batch_.epsilon, batch_.size, batch_.augmented, batch_.resampled,
                                                   batch_.rejected};
  const auto learned = phases_.time("updates", [&] { return service_.learn(tb_, info, service_.round_key()); });
  if (learned == experiment::LearnerService::Learned::kSkipped) ++drops_.invalid;
  if (learned != experiment::LearnerService::Learned::kVersionDone) return;
  if (service_.budget_reached()) budget_reached();
  publish();
}

// The budget is spent: the final eval round (its version is the next publication) ends the run.
void LearnerLoop::budget_reached() {
  budget_time_ = Clock::now();
  if (o_.verbose) {
    std::fprintf(stderr, "learner: budget reached (%lld env steps, %lld updates); final eval at version %u\n",
                 static_cast<long long>(service_.env_steps()), static_cast<long long>(service_.ddpg().num_updates()),
                 service_.version());
  }
}

// A policy gone NaN is never broadcast: the actors keep the last good one (and say so).
void LearnerLoop::publish() {
  phases_.time("weights out", [&] {
    service_.published();
    dds::PolicyWeights w{{}, 0, service_.version(), service_.ddpg().policy_parameters()};
    stamp(w);
    if (const std::string problem = learner::policy_parameters_problem(service_.ddpg().config(), w.params);
        !problem.empty()) {
      std::fprintf(stderr, "learner: weights version %u not published (%lld so far): %s\n", w.version,
                   static_cast<long long>(++unpublishable_), problem.c_str());
    } else if (!weights_.write(w) && o_.verbose) {
      std::fprintf(stderr, "learner: weights %u not written\n", w.version);
    }
    if (!run_dir_.empty()) service_.save_last_version(run_dir_);
  });
}

void LearnerLoop::write_rows(bool flush) {
  dds::WriterId from = 0;
  for (dds::EvalResult e; evals_.take(e, 0ms, from);) {
    // Results only from the run's actors, for a version it has published, each actor id's from its writer.
    if (!ours(e, drops_, "an eval result")) continue;
    if (!rounds_.plausible(round_result(e), service_.version())) {
      ++drops_.unexpected;
    } else if (eval_senders_[e.actor_id].admit(from, drops_.unexpected, "learner", "an eval result", o_.verbose)) {
      rounds_.add(round_result(e), service_.version());
    }
  }
  for (const auto& round : rounds_.take_complete(flush)) {
    const double wall_s = std::chrono::duration<double>(Clock::now() - start_).count();
    const experiment::EpochRow row = service_.round_row(round.round, round.success_rate(), round.mean_return(), wall_s);
    rows_.push_back(row);
    last_round_ = round.round;
    if (!run_dir_.empty()) {
      experiment::append_progress_row(run_dir_, row);
      ++rows_written_;
      if (sched_.checkpoint_after(round.round)) service_.save(run_dir_, rows_written_);
    }
    bar_.clear();
    experiment::print_progress_row(row);
  }
}

void LearnerLoop::fill_status(dds::NodeStatus& s, double dt) {
  const std::int64_t updates = service_.ddpg().num_updates();
  s.state = service_.budget_reached() ? dds::NodeState::kFinishing : dds::NodeState::kRunning;
  s.updates_per_s = static_cast<double>(updates - updates_at_status_) / dt;
  s.episodes_per_s = static_cast<double>(service_.episodes() - episodes_at_status_) / dt;
  s.env_steps_per_s = s.episodes_per_s * sched_.steps_per_episode;
  s.weight_version = service_.version();
  drops_.fill(s);
  s.episodes = static_cast<std::uint64_t>(service_.episodes());
  updates_at_status_ = updates;
  episodes_at_status_ = service_.episodes();
}

// NodeStatus and the progress line, once a second.
void LearnerLoop::report() {
  heartbeat_.beat([&](dds::NodeStatus& s, double dt) {
    fill_status(s, dt);
    const auto per = static_cast<std::uint32_t>(sched_.versions_per_eval);
    const std::int64_t steps = service_.env_steps();
    bar_.update(
        {"epoch " + std::to_string(service_.version() / per), "cycle", service_.version() % per, per, s.env_steps_per_s,
         s.updates_per_s,
         s.env_steps_per_s > 0 ? static_cast<double>(sched_.budget_env_steps - steps) / s.env_steps_per_s : -1.0});
  });
}

// Nothing of the bad batches reached the nets, so the checkpoint on disk is the last good state: keep it.
int LearnerLoop::stop_after_bad_batches() {
  write_rows(true);
  std::fprintf(stderr,
               "learner: stopping the run: %d batches in a row were malformed or gave non-finite losses or "
               "gradients (the replay's data or the learner diverged); the last good checkpoint is %s\n",
               service_.bad_in_a_row(), experiment::learner_checkpoint_path(run_dir_).c_str());
  return launch::kExitStopRun;
}

int LearnerLoop::run() {
  while (!stopping(o_)) {
    phases_.time("credits", [&] { grant_credits(); });
    take_batch();
    if (service_.diverged()) return stop_after_bad_batches();
    phases_.time("rows, eval results, checkpoints", [&] { write_rows(false); });
    if (service_.finish_if_budget_spent()) {  // async: one more eval round, on the final policy
      budget_reached();
      publish();
    }
    if (service_.budget_reached()) {
      const bool final_written = last_round_ >= service_.final_round();
      if (final_written || Clock::now() - budget_time_ > 120s) break;
    }
    report();
  }
  phases_.time("rows, eval results, checkpoints", [&] {
    write_rows(true);
    if (!run_dir_.empty()) service_.save(run_dir_, rows_written_);
  });
  heartbeat_.stop([&](dds::NodeStatus& s, double dt) { fill_status(s, dt); });
  if (c_.train.profile) {
    std::fprintf(stderr, "%s\n",
                 phases_.summary("learner", std::chrono::duration<double>(Clock::now() - start_).count()).c_str());
  }
  if (o_.verbose) {
    std::fprintf(stderr, "learner: done; %lld env steps, %lld updates, weights version %u; %s\n",
                 static_cast<long long>(service_.env_steps()), static_cast<long long>(service_.ddpg().num_updates()),
                 service_.version(), drops_.text().c_str());
  }
  return service_.budget_reached() ? 0 : 1;
}

}  // namespace

LearnerNode::LearnerNode(NodeOptions options, std::string run_dir, bool resume)
    : options_(std::move(options)), run_dir_(std::move(run_dir)), resume_(resume) {}

int LearnerNode::run() {
  LearnerLoop loop(options_, run_dir_, rows_);
  loop.start(resume_);
  return loop.run();
}

}  // namespace tdaher::nodes
