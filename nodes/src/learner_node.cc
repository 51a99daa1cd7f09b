#include "tdaher/nodes/learner_node.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <stdexcept>

#include "tdaher/console/progress_line.h"
#include "tdaher/experiment/builders.h"
#include "tdaher/experiment/run_folder.h"
#include "tdaher/experiment/schedule.h"
#include "tdaher/learner/ddpg.h"
#include "tdaher/learner/policy.h"
#include "tdaher/launch/supervisor.h"

namespace tdaher::nodes {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

// Update statistics accumulated per eval round (the round the weights version is in).
struct RoundStats {
  double critic = 0, actor = 0, q = 0;
  std::int64_t updates = 0, sampled = 0, augmented = 0, resampled = 0, rejected = 0;
  std::int64_t train_episodes = 0, train_successes = 0;  // exploring episodes stored in the round
  double epsilon = 0;
};

// What a restarted learner needs beside checkpoints/learner.bin: the counters at that checkpoint,
// and the newest weights version the run has seen (written at every publication), so that the
// resumed learner's versions are newer than every one its predecessor sent.
struct NodeState {
  std::uint32_t last_version = 0;
  std::int64_t env_steps = 0, episodes = 0;  // at the checkpoint
  int rows = 0;                              // progress.csv rows at the checkpoint
};

std::filesystem::path state_path(const std::string& run_dir) {
  return std::filesystem::path(run_dir) / "checkpoints" / "learner_node.txt";
}

void write_state(const std::string& run_dir, const NodeState& s) {
  experiment::write_file_atomically(state_path(run_dir).string(), [&](std::ostream& out) {
    out << "last_version " << s.last_version << "\nenv_steps " << s.env_steps << "\nepisodes " << s.episodes
        << "\nrows " << s.rows << "\n";
  });
}

NodeState read_state(const std::string& run_dir) {
  std::ifstream in(state_path(run_dir));
  NodeState s;
  std::string key;
  int seen = 0;
  for (std::int64_t value; in >> key >> value; ++seen) {
    if (key == "last_version") s.last_version = static_cast<std::uint32_t>(value);
    else if (key == "env_steps") s.env_steps = value;
    else if (key == "episodes") s.episodes = value;
    else if (key == "rows") s.rows = static_cast<int>(value);
    else --seen;
  }
  if (seen != 4) throw std::runtime_error("cannot resume: " + state_path(run_dir).string() + " is incomplete");
  return s;
}

// Keeps progress.csv's header and first `rows` rows: rows written after the checkpoint are redone.
void truncate_progress(const std::string& run_dir, int rows) {
  const auto path = std::filesystem::path(run_dir) / "progress.csv";
  std::ifstream in(path);
  std::string kept, line;
  for (int i = 0; i <= rows && std::getline(in, line); ++i) kept += line + "\n";
  in.close();
  std::ofstream(path, std::ios::trunc) << kept;
}

}  // namespace

LearnerNode::LearnerNode(NodeOptions options, std::string run_dir, bool resume)
    : options_(std::move(options)), run_dir_(std::move(run_dir)), resume_(resume) {}

int LearnerNode::run() {
  const config::RunConfig& c = options_.config;
  const envs::TaskSpec& task = experiment::require_task(c.task);
  const experiment::NodeSchedule sched = experiment::node_schedule(c);
  const learner::DdpgConfig dc = experiment::ddpg_config(c);
  learner::Ddpg ddpg(dc);
  EvalRounds rounds(sched.versions_per_eval, sched.lockstep ? sched.actors : options_.expected_actors);
  const auto per = static_cast<std::uint32_t>(sched.versions_per_eval);
  std::uint32_t version = 0;
  std::int64_t env_steps = 0, episodes = 0;
  int rows_written = 0;
  NodeState state;
  const std::string checkpoint = experiment::learner_checkpoint_path(run_dir_);
  if (resume_ && !run_dir_.empty() && std::filesystem::exists(checkpoint) && std::filesystem::exists(state_path(run_dir_))) {
    experiment::load_learner_checkpoint(checkpoint, ddpg);
    state = read_state(run_dir_);
    env_steps = state.env_steps;
    episodes = state.episodes;
    rows_written = state.rows;
    truncate_progress(run_dir_, rows_written);
    // A fresh eval round above every version the previous learner published: actors take the
    // restored policy at once and evaluate it.
    version = (state.last_version / per + 1) * per;
    rounds.skip_before(static_cast<int>(version / per));
    if (options_.verbose) {
      std::fprintf(stderr, "learner: resumed from %s: %d rows, %lld env steps, %lld updates; weights version %u\n",
                   checkpoint.c_str(), rows_written, static_cast<long long>(env_steps),
                   static_cast<long long>(ddpg.num_updates()), version);
    }
  } else if (!run_dir_.empty()) {
    experiment::start_run_dir(run_dir_, c);
  }
  const auto write_checkpoint = [&] {
    if (run_dir_.empty()) return;
    experiment::write_learner_checkpoint(run_dir_, ddpg);
    state.env_steps = env_steps;
    state.episodes = episodes;
    state.rows = rows_written;
    write_state(run_dir_, state);
  };

  dds::Participant participant(participant_options(c, options_.run));
  auto batches = participant.reader<dds::Batch>();
  auto evals = participant.reader<dds::EvalResult>();
  auto requests = participant.writer<dds::BatchRequest>();
  auto weights = participant.writer<dds::PolicyWeights>();
  auto status_writer = participant.writer<dds::NodeStatus>();
  auto statuses = participant.reader<dds::NodeStatus>();  // the replay's: a new pid is a restart

  std::map<std::uint32_t, std::int64_t> steps_at_version;  // env steps when each eval version was published
  std::map<std::uint32_t, std::int64_t> updates_at_version;
  std::int64_t unpublishable = 0;  // versions whose weights were not finite: never sent
  const auto publish = [&] {
    dds::PolicyWeights w{options_.run, version, ddpg.policy_parameters()};
    if (version % static_cast<std::uint32_t>(sched.versions_per_eval) == 0) {
      steps_at_version[version] = env_steps;
      updates_at_version[version] = ddpg.num_updates();
    }
    // A policy gone NaN is never broadcast: the actors keep the last good one (and say so).
    if (const std::string problem = learner::policy_parameters_problem(dc, w.params); !problem.empty()) {
      ++unpublishable;
      std::fprintf(stderr, "learner: weights version %u not published (%lld so far): %s\n", version,
                   static_cast<long long>(unpublishable), problem.c_str());
    } else if (!weights.write(w) && options_.verbose) {
      std::fprintf(stderr, "learner: weights %u not written\n", version);
    }
    if (!run_dir_.empty()) {
      state.last_version = version;
      write_state(run_dir_, state);
    }
  };
  publish();  // version 0 (or the resumed one): for late joiners too (transient-local)

  const auto start = Clock::now();
  std::map<int, RoundStats> stats;
  std::int64_t outstanding = 0;
  std::uint64_t request_seq = 0;
  auto last_status = Clock::now();
  std::int64_t updates_at_status = 0, steps_at_status = env_steps;
  console::ProgressLine bar;  // when our stdout (the supervisor's) is a terminal
  dds::Batch batch;
  dds::EvalResult eval;
  dds::NodeStatus replay_status;
  std::string replay_id;  // host/pid of the replay serving us
  learner::TransitionBatch tb;
  bool budget_reached = false;
  auto budget_time = Clock::now();
  std::int64_t dropped = 0;
  int bad_in_a_row = 0;  // batches dropped or updates skipped since the last good update

  if (options_.verbose) {
    std::fprintf(stderr, "learner: run %s, budget %lld env steps, epoch %lld env steps, weights every %d updates\n",
                 options_.run.c_str(), static_cast<long long>(sched.budget_env_steps),
                 static_cast<long long>(sched.epoch_env_steps), sched.updates_per_version);
  }

  const auto write_rows = [&](bool flush) {
    for (const auto& round : rounds.take_complete(flush)) {
      experiment::EpochRow row;
      row.epoch = round.round - 1;
      const auto v = static_cast<std::uint32_t>(round.round * sched.versions_per_eval);
      auto s_it = steps_at_version.lower_bound(v);
      row.env_steps = s_it != steps_at_version.end() ? s_it->second : env_steps;
      auto u_it = updates_at_version.lower_bound(v);
      row.updates = u_it != updates_at_version.end() ? u_it->second : ddpg.num_updates();
      row.episodes = row.env_steps / sched.steps_per_episode;
      row.wall_s = std::chrono::duration<double>(Clock::now() - start).count();
      row.test_success_rate = round.success_rate();
      row.test_mean_return = round.mean_return();
      const RoundStats& st = stats[round.round - 1];
      row.train_success_rate = st.train_episodes ? static_cast<double>(st.train_successes) / static_cast<double>(st.train_episodes)
                                                 : std::nan("");
      if (st.updates > 0) {
        row.critic_loss = st.critic / static_cast<double>(st.updates);
        row.actor_loss = st.actor / static_cast<double>(st.updates);
        row.q_mean = st.q / static_cast<double>(st.updates);
        row.epsilon = st.epsilon / static_cast<double>(st.updates);
      }
      row.aug_fraction = st.sampled ? static_cast<double>(st.augmented) / static_cast<double>(st.sampled) : 0.0;
      row.aug_resampled = st.resampled;
      row.aug_rejected = st.rejected;
      rows_.push_back(row);
      if (!run_dir_.empty()) {
        experiment::append_progress_row(run_dir_, row);
        if (++rows_written % c.train.checkpoint_every == 0) write_checkpoint();
      }
      bar.clear();
      std::printf("%6d %10lld %9lld %8.1f %9.3f %10.3f %10.4f %9.3f\n", row.epoch, static_cast<long long>(row.env_steps),
                  static_cast<long long>(row.updates), row.wall_s, row.test_success_rate, row.train_success_rate, row.critic_loss,
                  row.q_mean);
      std::fflush(stdout);
    }
  };
  // Nothing of them reached the nets, so the checkpoint on disk is the last good state: keep it.
  const auto stop_after_bad_batches = [&] {
    write_rows(true);
    std::fprintf(stderr,
                 "learner: stopping the run: %d batches in a row were malformed or gave non-finite losses or "
                 "gradients (the replay's data or the learner diverged); the last good checkpoint is %s\n",
                 bad_in_a_row, experiment::learner_checkpoint_path(run_dir_).c_str());
    return launch::kExitStopRun;
  };

  while (!stopping(options_)) {
    // A restarted replay knows nothing of the credits its predecessor held: grant them anew.
    while (statuses.take(replay_status, 0ms)) {
      if (replay_status.run != options_.run || replay_status.role != "replay") continue;
      const std::string id = replay_status.host + "/" + std::to_string(replay_status.pid);
      if (!replay_id.empty() && id != replay_id) {
        outstanding = 0;
        if (options_.verbose) std::fprintf(stderr, "learner: a new replay (%s): credits granted anew\n", id.c_str());
      }
      replay_id = id;
    }
    // Credits: keep dds.credits batches requested (only once the replay is there to get them).
    if (!budget_reached && outstanding <= c.dds.credits / 2 && requests.matched() > 0) {
      dds::BatchRequest r{options_.run, 0, static_cast<std::uint32_t>(c.dds.credits - outstanding), ++request_seq};
      if (requests.write(r)) outstanding += r.credits;
    }
    if (batches.take(batch, 20ms)) {
      const auto n = static_cast<std::size_t>(batch.size);
      const bool valid = batch.run == options_.run && batch.obs_dim == static_cast<std::uint32_t>(task.obs_dim()) &&
                         batch.o.size() == n * task.obs_dim() && batch.g.size() == n * static_cast<std::size_t>(dc.goal_dim) &&
                         batch.u.size() == n * envs::kActionDim && batch.o2.size() == batch.o.size() &&
                         batch.r.size() == n && n > 0 && all_finite(batch.o) && all_finite(batch.g) &&
                         all_finite(batch.u) && all_finite(batch.o2) && all_finite(batch.r);  // a NaN would spread through every weight
      if (!valid) {
        if (batch.request_seq != 0) outstanding = std::max<std::int64_t>(0, outstanding - 1);
        if (++dropped <= 10 && options_.verbose) std::fprintf(stderr, "learner: dropped a malformed or non-finite batch\n");
        if (++bad_in_a_row >= experiment::kMaxBadUpdatesInARow) return stop_after_bad_batches();
        continue;
      }
      if (batch.request_seq == 0) {  // normaliser batch: new episodes' HER transitions
        ddpg.update_normalizers(batch.o.data(), batch.g.data(), static_cast<int>(batch.size));
        env_steps += batch.size;
        episodes += batch.size / sched.steps_per_episode;
        RoundStats& st = stats[static_cast<int>(version / static_cast<std::uint32_t>(sched.versions_per_eval))];
        st.train_episodes += batch.size / sched.steps_per_episode;
        st.train_successes += batch.augmented;
      } else {
        outstanding = std::max<std::int64_t>(0, outstanding - 1);  // a predecessor's credit, after a restart
        if (!budget_reached) {
          tb.size = static_cast<int>(batch.size);
          tb.o.swap(batch.o);
          tb.g.swap(batch.g);
          tb.u.swap(batch.u);
          tb.o2.swap(batch.o2);
          tb.r.swap(batch.r);
          const learner::UpdateStats s = ddpg.update(tb);  // updates the targets at their interval
          if (s.skipped) {  // a non-finite loss or gradient: nothing changed
            ++dropped;
            if (++bad_in_a_row >= experiment::kMaxBadUpdatesInARow) return stop_after_bad_batches();
            continue;
          }
          bad_in_a_row = 0;
          RoundStats& st = stats[static_cast<int>(version / static_cast<std::uint32_t>(sched.versions_per_eval))];
          st.critic += s.critic_loss;
          st.actor += s.actor_loss;
          st.q += s.q_mean;
          st.updates += 1;
          st.sampled += batch.size;
          st.augmented += batch.augmented;
          st.resampled += batch.resampled;
          st.rejected += batch.rejected;
          st.epsilon += batch.epsilon;
          if (ddpg.num_updates() % sched.updates_per_version == 0) {
            ++version;
            // Lockstep ends after the cycle that reaches the budget, as the in-process trainer
            // does: that cycle's policy is the final eval round's (the next round's version).
            if (sched.lockstep && env_steps >= sched.budget_env_steps) {
              version = (version + per - 1) / per * per;
              budget_reached = true;
              budget_time = Clock::now();
              if (options_.verbose) {
                std::fprintf(stderr, "learner: budget reached (%lld env steps, %lld updates); final eval at version %u\n",
                             static_cast<long long>(env_steps), static_cast<long long>(ddpg.num_updates()), version);
              }
            }
            publish();
          }
        }
      }
    }
    while (evals.take(eval, 0ms)) {
      if (eval.run == options_.run) rounds.add(eval);
    }
    write_rows(false);
    if (!sched.lockstep && !budget_reached && env_steps >= sched.budget_env_steps) {
      budget_reached = true;
      budget_time = Clock::now();
      // One more eval round, on the final policy.
      ddpg.update_target();
      version = (version / per + 1) * per;
      publish();
      if (options_.verbose) {
        std::fprintf(stderr, "learner: budget reached (%lld env steps, %lld updates); final eval at version %u\n",
                     static_cast<long long>(env_steps), static_cast<long long>(ddpg.num_updates()), version);
      }
    }
    if (budget_reached) {
      const int final_round = static_cast<int>(version / static_cast<std::uint32_t>(sched.versions_per_eval));
      const bool final_written = !rows_.empty() && rows_.back().epoch == final_round - 1;
      if (final_written || Clock::now() - budget_time > 120s) break;
    }
    if (Clock::now() - last_status > 1s) {
      const double dt = std::chrono::duration<double>(Clock::now() - last_status).count();
      dds::NodeStatus s = status_of_this_node(options_.run, "learner");
      s.state = budget_reached ? "finishing" : "training";
      s.updates_per_s = static_cast<double>(ddpg.num_updates() - updates_at_status) / dt;
      s.weight_version = version;
      s.dropped = static_cast<std::uint64_t>(dropped);
      s.episodes = static_cast<std::uint64_t>(episodes);
      (void)status_writer.write(s);
      const double steps_per_s = static_cast<double>(env_steps - steps_at_status) / dt;
      bar.update({"epoch " + std::to_string(version / per), "cycle", version % per, per, steps_per_s, s.updates_per_s,
                  steps_per_s > 0 ? static_cast<double>(sched.budget_env_steps - env_steps) / steps_per_s : -1.0});
      updates_at_status = ddpg.num_updates();
      steps_at_status = env_steps;
      last_status = Clock::now();
    }
  }
  write_rows(true);
  write_checkpoint();
  if (options_.verbose) {
    std::fprintf(stderr, "learner: done; %lld env steps, %lld updates, weights version %u\n",
                 static_cast<long long>(env_steps), static_cast<long long>(ddpg.num_updates()), version);
  }
  return budget_reached ? 0 : 1;
}

}  // namespace tdaher::nodes
