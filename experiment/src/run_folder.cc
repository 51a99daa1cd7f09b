#include "tdaher/experiment/run_folder.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "tdaher/experiment/builders.h"
#include "tdaher/experiment/trained_policy.h"

namespace tdaher::experiment {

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

std::string default_run_name(const config::RunConfig& config) {
  return config.task + "-seed" + std::to_string(config.seed);
}

std::string default_run_dir(const std::string& run) { return "runs/" + run; }

bool holds_run(const std::string& dir) {
  const std::filesystem::path d(dir);
  std::error_code ec;
  return std::filesystem::exists(d / "config.yaml", ec) || std::filesystem::exists(d / "progress.csv", ec) ||
         std::filesystem::is_directory(d / "checkpoints", ec);
}

namespace {

// The first of make(2), make(3), ... that `taken` says is free (make(1) is the caller's own).
template <class Make, class Taken> std::string first_free(Make&& make, Taken&& taken) {
  for (int n = 2;; ++n) {
    std::string candidate = make(n);
    if (!taken(candidate)) return candidate;
  }
}

}  // namespace

std::string fresh_run_dir(const std::string& dir) {
  std::filesystem::path p = std::filesystem::path(dir).lexically_normal();
  if (!p.has_filename()) p = p.parent_path();  // "runs/x/" is "runs/x"
  const std::string base = p.string();
  if (!holds_run(base)) return dir;
  return first_free([&](int n) { return base + "-" + std::to_string(n); }, holds_run);
}

std::string fresh_file_path(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return path;
  const std::filesystem::path p(path);
  return first_free(
      [&](int n) {
        return (p.parent_path() / (p.stem().string() + "-" + std::to_string(n) + p.extension().string())).string();
      },
      [&](const std::string& candidate) { return std::filesystem::exists(candidate, ec); });
}

void start_run_dir(const std::string& run_dir, const config::RunConfig& config) {
  std::filesystem::create_directories(std::filesystem::path(run_dir) / "checkpoints");
  std::ofstream(std::filesystem::path(run_dir) / "config.yaml") << config::to_yaml(config);
  std::ofstream(std::filesystem::path(run_dir) / "progress.csv") << progress_header() << "\n";
}

void append_progress_row(const std::string& run_dir, const EpochRow& row) {
  std::ofstream(std::filesystem::path(run_dir) / "progress.csv", std::ios::app) << progress_line(row) << "\n";
}

std::string previous_path(const std::string& path) { return path + ".prev"; }

LoadedCheckpoint load_newest(const std::string& path, const std::function<void(const std::string& file)>& load) {
  try {
    load(path);
    return {path, ""};
  } catch (const std::exception& newest) {
    const std::string prev = previous_path(path);
    std::error_code ec;
    if (!std::filesystem::exists(prev, ec)) throw std::runtime_error(newest.what());
    try {
      load(prev);
    } catch (const std::exception& also) {
      throw std::runtime_error(std::string(newest.what()) + "; and the previous one, " + also.what());
    }
    return {prev, std::string(newest.what()) + "; resumed from the previous checkpoint " + prev};
  }
}

void write_file_atomically(const std::string& path, const std::function<void(std::ostream&)>& write,
                           bool keep_previous) {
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
  if (keep_previous && std::filesystem::exists(path)) {
    const std::string prev = previous_path(path);
    std::filesystem::remove(prev, ec);
    std::filesystem::create_hard_link(path, prev, ec);
    if (ec) std::filesystem::copy_file(path, prev, std::filesystem::copy_options::overwrite_existing, ec);
    if (ec) fail("keeping the previous one as " + prev + " failed", ec.value());
  }
  std::filesystem::rename(tmp, path, ec);
  if (ec) fail("renaming " + tmp + " over it failed", ec.value());
}

void print_progress_header() {
  std::printf("%6s %10s %9s %8s %9s %10s %10s %9s\n", "epoch", "env_steps", "updates", "wall_s", "test_succ",
              "train_succ", "critic", "q_mean");
  std::fflush(stdout);
}

void print_progress_row(const EpochRow& r) {
  std::printf("%6d %10lld %9lld %8.1f %9.3f %10.3f %10.4f %9.3f\n", r.epoch, static_cast<long long>(r.env_steps),
              static_cast<long long>(r.updates), r.wall_s, r.test_success_rate, r.train_success_rate, r.critic_loss,
              r.q_mean);
  std::fflush(stdout);
}

void keep_progress_rows(const std::string& run_dir, int rows) {
  const auto path = std::filesystem::path(run_dir) / "progress.csv";
  std::ifstream in(path);
  std::string kept, line;
  int lines = 0;
  for (; lines <= rows && std::getline(in, line); ++lines) kept += line + "\n";
  in.close();
  if (lines != rows + 1) {
    throw std::runtime_error(path.string() + " has fewer rows than its checkpoint (" + std::to_string(rows) +
                             "); start the run anew without --resume");
  }
  write_file_atomically(path.string(), [&](std::ostream& out) { out << kept; });
}

std::string learner_checkpoint_path(const std::string& run_dir) {
  return (std::filesystem::path(run_dir) / "checkpoints" / "learner.bin").string();
}

void write_learner_checkpoint(const std::string& run_dir, const learner::Ddpg& ddpg) {
  write_file_atomically(
      learner_checkpoint_path(run_dir), [&](std::ostream& out) { ddpg.save(out); }, /*keep_previous=*/true);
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

RunPolicy load_run_policy(const std::string& run_dir, std::optional<std::uint64_t> seed) {
  const auto config_path = std::filesystem::path(run_dir) / "config.yaml";
  if (!std::filesystem::exists(config_path))
    throw std::runtime_error("no run at '" + run_dir + "': " + config_path.string() + " is missing");
  const TrainedPolicy trained(run_dir);  // names a missing or refused checkpoint
  RunPolicy run{trained.config(), nullptr};
  config::RunConfig c = run.config;
  if (seed) c.seed = *seed;
  run.worker = make_worker(c, stream_seed(c.seed, kEvalStream));
  run.worker->set_policy(trained.parameters());
  return run;
}

double evaluate_run(const std::string& run_dir, int episodes, const EpisodeCallback& on_episode) {
  RunPolicy run = load_run_policy(run_dir);
  double successes = 0;
  for (int i = 0; i < episodes; ++i) {
    const actor::EpisodeResult r = run.worker->run_episode(/*explore=*/false);
    successes += r.success;
    if (on_episode) on_episode(i + 1, r);
  }
  return successes / episodes;
}

}  // namespace tdaher::experiment
