#include "tdaher/experiment/learner_service.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <stdexcept>

#include "tdaher/experiment/builders.h"
#include "tdaher/experiment/checked_file.h"
#include "tdaher/util/crc32.h"
#include "tdaher/experiment/run_folder.h"

namespace tdaher::experiment {
namespace {

std::filesystem::path state_path(const std::string& run_dir) {
  return std::filesystem::path(run_dir) / "checkpoints" / "learner_node.txt";
}

struct NodeState {
  std::uint32_t last_version = 0;
  std::int64_t env_steps = 0, episodes = 0;
  int rows = 0;
};

// learner_node.txt: four "key value" lines and a last "crc32 N" of the text before it.
std::string state_text(const NodeState& s) {
  std::ostringstream out;
  out << "last_version " << s.last_version << "\nenv_steps " << s.env_steps << "\nepisodes " << s.episodes << "\nrows "
      << s.rows << "\n";
  return out.str();
}

NodeState read_state(const std::string& path) {
  std::ifstream file(path);
  const std::string all((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
  const auto crc_at = all.rfind("crc32 ");
  const std::string text = crc_at == std::string::npos ? all : all.substr(0, crc_at);
  if (crc_at == std::string::npos || std::to_string(util::crc32_of(text)) + "\n" != all.substr(crc_at + 6)) {
    throw std::runtime_error("cannot resume: " + path + " is damaged or incomplete (its checksum does not match)");
  }
  std::istringstream in(text);
  NodeState s;
  std::string key;
  int seen = 0;
  for (std::int64_t value; in >> key >> value; ++seen) {
    if (key == "last_version")
      s.last_version = static_cast<std::uint32_t>(value);
    else if (key == "env_steps")
      s.env_steps = value;
    else if (key == "episodes")
      s.episodes = value;
    else if (key == "rows")
      s.rows = static_cast<int>(value);
    else
      --seen;
  }
  if (seen != 4) throw std::runtime_error("cannot resume: " + path + " is incomplete");
  return s;
}

void write_state(const std::string& run_dir, const NodeState& s, bool keep_previous) {
  const std::string text = state_text(s);
  write_file_atomically(
      state_path(run_dir).string(), [&](std::ostream& out) { out << text << "crc32 " << util::crc32_of(text) << "\n"; },
      keep_previous);
}

// The checkpoint and its counters; throws naming the file that is refused.
NodeState load_pair(const std::string& checkpoint, const std::string& state, learner::Ddpg& ddpg) {
  const NodeState s = read_state(state);
  load_learner_checkpoint(checkpoint, ddpg);  // leaves ddpg as it was when it throws
  return s;
}

}  // namespace

LearnerParts learner_parts(const config::RunConfig& c) { return {ddpg_config(c), c.tda.enabled}; }

LearnerService::LearnerService(const LearnerParts& parts, const NodeSchedule& schedule)
    : tda_(parts.tda), schedule_(schedule), ddpg_(parts.ddpg) {}

void LearnerService::normalize(const learner::TransitionBatch& batch, std::int64_t episodes, std::int64_t successes,
                               int key) {
  ddpg_.update_normalizers(batch.o.data(), batch.g.data(), batch.size);
  env_steps_ += episodes * schedule_.steps_per_episode;
  episodes_ += episodes;
  RowStats& st = stats_[key];
  st.train_episodes += episodes;
  st.train_successes += successes;
}

LearnerService::Learned LearnerService::learn(const learner::TransitionBatch& batch, const BatchInfo& info, int key,
                                              const std::function<void()>& beside) {
  const learner::UpdateStats s = ddpg_.update(batch, beside);  // updates the targets at their interval
  if (s.skipped) {
    ++bad_in_a_row_;
    return Learned::kSkipped;
  }
  bad_in_a_row_ = 0;
  RowStats& st = stats_[key];
  st.critic += s.critic_loss;
  if (s.actor_stepped) {  // ddpg.actor_every > 1: the actor's loss is taken on its updates only
    st.actor += s.actor_loss;
    st.actor_updates += 1;
  }
  st.q += s.q_mean;
  st.updates += 1;
  st.epsilon += info.epsilon;
  st.offered += info.offered;
  st.augmented += info.augmented;
  st.resampled += info.resampled;
  st.rejected += info.rejected;
  if (schedule_.updates_per_version <= 0 || ddpg_.num_updates() % schedule_.updates_per_version != 0) {
    return Learned::kUpdated;
  }
  ++version_;
  // Lockstep ends after the cycle that reaches the budget, as the in-process trainer does: that
  // cycle's policy is the final eval round's (the next round's version).
  if (schedule_.lockstep && env_steps_ >= schedule_.budget_env_steps) {
    version_ = schedule_.next_round_version(version_);
    budget_reached_ = true;
  }
  return Learned::kVersionDone;
}

bool LearnerService::finish_if_budget_spent() {
  if (schedule_.lockstep || budget_reached_ || env_steps_ < schedule_.budget_env_steps) return false;
  budget_reached_ = true;
  ddpg_.update_target();
  version_ = schedule_.round_version(schedule_.rounds_by(version_) + 1);
  return true;
}

void LearnerService::published() {
  if (schedule_.round_due(version_)) at_version_[version_] = {env_steps_, ddpg_.num_updates()};
}

EpochRow LearnerService::make_row(int key, EpochRow row, std::optional<double> epsilon) {
  const RowStats st = stats_[key];
  stats_.erase(key);
  row.train_success_rate = st.train_episodes
                               ? static_cast<double>(st.train_successes) / static_cast<double>(st.train_episodes)
                               : std::nan("");
  row.epsilon = epsilon.value_or(0.0);
  if (st.updates > 0) {
    const auto n = static_cast<double>(st.updates);
    row.critic_loss = st.critic / n;
    row.actor_loss = st.actor_updates > 0 ? st.actor / static_cast<double>(st.actor_updates) : std::nan("");
    row.q_mean = st.q / n;
    if (!epsilon) row.epsilon = st.epsilon / n;
  }
  if (tda_) {
    row.aug_fraction = st.offered ? static_cast<double>(st.augmented) / static_cast<double>(st.offered) : 0.0;
    row.aug_resampled = st.resampled;
    row.aug_rejected = st.rejected;
  }
  return row;
}

EpochRow LearnerService::round_row(int round, double test_success_rate, double test_mean_return, double wall_s) {
  EpochRow row;
  row.epoch = schedule_.round_epoch(round);
  const auto at = at_version_.lower_bound(schedule_.round_version(round));
  row.env_steps = at != at_version_.end() ? at->second.first : env_steps_;
  row.updates = at != at_version_.end() ? at->second.second : ddpg_.num_updates();
  row.episodes = row.env_steps / schedule_.steps_per_episode;
  row.wall_s = wall_s;
  row.test_success_rate = test_success_rate;
  row.test_mean_return = test_mean_return;
  return make_row(round - 1, row);
}

std::string LearnerService::save_state() const {
  PayloadWriter p;
  p.put(version_);
  p.put(env_steps_);
  p.put(episodes_);
  p.put(static_cast<std::int64_t>(bad_in_a_row_));
  std::ostringstream ddpg;
  ddpg_.save(ddpg);
  p.put_string(ddpg.str());
  return p.bytes();
}

void LearnerService::load_state(std::string_view bytes, const std::string& context) {
  PayloadReader r(bytes, context);
  const auto version = r.get<std::uint32_t>();
  const auto env_steps = r.get<std::int64_t>(), episodes = r.get<std::int64_t>(), bad = r.get<std::int64_t>();
  if (env_steps < 0 || episodes < 0 || bad < 0 || bad > kMaxBadUpdatesInARow)
    r.fail("the learner's counters are out of range");
  const std::string ddpg = r.get_string();
  if (!r.done()) r.fail("the learner state has bytes after its end");
  try {
    std::istringstream in(ddpg);
    ddpg_.load(in);  // all or nothing
  } catch (const std::runtime_error& e) {
    r.fail(e.what());
  }
  version_ = version;
  env_steps_ = env_steps;
  episodes_ = episodes;
  bad_in_a_row_ = static_cast<int>(bad);
}

void LearnerService::save(const std::string& run_dir, int rows) {
  write_learner_checkpoint(run_dir, ddpg_);  // keeps learner.bin.prev
  saved_env_steps_ = env_steps_;
  saved_episodes_ = episodes_;
  saved_rows_ = rows;
  write_state(run_dir, {version_, saved_env_steps_, saved_episodes_, saved_rows_}, /*keep_previous=*/true);
}

void LearnerService::save_last_version(const std::string& run_dir) const {
  write_state(run_dir, {version_, saved_env_steps_, saved_episodes_, saved_rows_}, false);
}

bool LearnerService::can_resume(const std::string& run_dir) {
  return !run_dir.empty() && std::filesystem::exists(learner_checkpoint_path(run_dir)) &&
         std::filesystem::exists(state_path(run_dir));
}

int LearnerService::resume(const std::string& run_dir) {
  const std::string checkpoint = learner_checkpoint_path(run_dir), state = state_path(run_dir).string();
  NodeState s;
  // learner.bin and learner_node.txt are saved as a pair, and their .prev files as the pair before.
  const LoadedCheckpoint loaded = load_newest(checkpoint, [&](const std::string& file) {
    s = load_pair(file, file == checkpoint ? state : previous_path(state), ddpg_);
  });
  resumed_from_ = loaded.path;
  resume_warning_ = loaded.warning;
  if (loaded.path != checkpoint) {
    // The newest version published is in the newer state file, if it can still be read.
    try {
      s.last_version = std::max(s.last_version, read_state(state).last_version);
    } catch (const std::exception&) {
    }
  }
  env_steps_ = saved_env_steps_ = s.env_steps;
  episodes_ = saved_episodes_ = s.episodes;
  saved_rows_ = s.rows;
  // The version after every one the previous learner published: actors take the restored policy
  // at once. It starts an eval round only where the next version would have: a fresh round here
  // tested the restored policy at once, a row at the env steps of the row before it when the run
  // had stopped right after that row (a resume after Ctrl-C).
  version_ = s.last_version + 1;
  return s.rows;
}

}  // namespace tdaher::experiment
