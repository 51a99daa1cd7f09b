#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "tdaher/config/config.h"
#include "tdaher/console/progress_line.h"
#include "tdaher/envs/task.h"
#include "tdaher/experiment/builders.h"
#include "tdaher/experiment/run_folder.h"
#include "tdaher/train/lockstep_trainer.h"

namespace tdaher::app {
namespace {

struct TrainOptions {
  std::string config_path;
  std::vector<std::string> overrides;
  std::string run_dir;
  std::string run;
  int actors = 0;
  bool inproc = false;
  bool resume = false;
};

}  // namespace

std::string new_run_dir(const std::string& requested) {
  const std::string dir = experiment::fresh_run_dir(requested);
  if (dir != requested) {
    std::printf("%s holds a run: this one goes to %s (to continue that one instead: --resume --run-dir %s)\n",
                requested.c_str(), dir.c_str(), requested.c_str());
  }
  return dir;
}

namespace {

void run_train(const TrainOptions& opt) {
  if (!opt.inproc) {
    const int code =
        run_distributed_train({opt.config_path, opt.overrides, opt.run, opt.run_dir, opt.actors, opt.resume});
    if (code != 0) throw CLI::RuntimeError(code);
    return;
  }
  const config::RunConfig cfg = config::load(opt.config_path, opt.overrides);
  std::string run_dir =
      opt.run_dir.empty() ? experiment::default_run_dir(experiment::default_run_name(cfg)) : opt.run_dir;
  if (!opt.resume) run_dir = new_run_dir(run_dir);
  const auto& t = cfg.train;
  if (opt.resume && !std::filesystem::exists(train::LockstepTrainer::checkpoint_path(run_dir)) &&
      !std::filesystem::exists(train::LockstepTrainer::previous_checkpoint_path(run_dir))) {
    throw CLI::ValidationError("--resume",
                               "no in-process run to resume in '" + run_dir + "' (" +
                                   train::LockstepTrainer::checkpoint_path(run_dir) +
                                   " is missing: a run writes it at its first epoch's end); start it without --resume");
  }
  std::printf("tdaher train (in-process lockstep): %s, seed %llu -> %s%s\n", cfg.task.c_str(),
              static_cast<unsigned long long>(cfg.seed), run_dir.c_str(), opt.resume ? " (resumed)" : "");
  std::printf(
      "  epoch = %d cycles x %d workers x %d episodes = %d env steps; %d updates of batch %d per cycle\n"
      "  threads: %d rollout, %d learner (ddpg.threads)\n",
      t.cycles_per_epoch, t.n_actors, t.rollouts_per_actor, t.cycles_per_epoch * t.n_actors * t.rollouts_per_actor * 50,
      t.batches_per_cycle, t.batch_size, experiment::resolve_threads(t.rollout_threads),
      experiment::resolve_threads(cfg.ddpg.threads));
  if (t.eval_every > 0)
    std::printf("  a test round (a row) every %lld env steps and at each epoch's end\n",
                static_cast<long long>(t.eval_every));
  train::LockstepTrainer trainer(cfg, run_dir, opt.resume);
  if (opt.resume) {
    std::printf("  resumed after epoch %d, at %lld env steps\n", trainer.first_epoch() - 1,
                static_cast<long long>(trainer.env_steps()));
  }
  experiment::print_progress_header();
  console::ProgressLine bar;  // on a terminal only
  experiment::EpochRow last;  // where the running row started
  const auto on_epoch = [&](const experiment::EpochRow& r) {
    bar.clear();
    experiment::print_progress_row(r);
    last = r;
  };
  const auto on_cycle = [&](const train::CycleDone& c) {
    const double dt = c.wall_s - last.wall_s;  // rates of this row's cycles; ETA at the run's rate (tests included)
    const auto per_s = [&](std::int64_t n) { return dt > 0 ? static_cast<double>(n) / dt : -1.0; };
    const double eta = c.env_steps > 0 ? c.wall_s / static_cast<double>(c.env_steps) *
                                             static_cast<double>(c.budget_env_steps - c.env_steps)
                                       : -1.0;
    bar.update({"epoch " + std::to_string(c.epoch), "cycle", c.cycle, c.cycles, per_s(c.env_steps - last.env_steps),
                per_s(c.updates - last.updates), eta});
  };
  const auto started = std::chrono::steady_clock::now();
  trainer.run(on_epoch, on_cycle);
  if (cfg.train.profile) {
    const auto& p = trainer.phase_seconds();
    const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    const double other = total - p.sum();
    std::printf("profile: %.1f s in all:", total);
    for (const auto& [name, s] : {std::pair{"rollouts", p.rollouts},
                                  {"replay", p.replay},
                                  {"normalize", p.normalize},
                                  {"sampling", p.sampling},
                                  {"updates", p.updates},
                                  {"test", p.test},
                                  {"checkpoints", p.checkpoints},
                                  {"other", other}}) {
      std::printf(" %s %.1f s (%.0f%%)", name, s, total > 0 ? 100.0 * s / total : 0.0);
    }
    std::printf("; and beside the updates, on their idle thread: sampling %.1f s\n", p.sampling_beside);
  }
  std::printf("done: %s/progress.csv, checkpoint %s/checkpoints/learner.bin\n", run_dir.c_str(), run_dir.c_str());
}

}  // namespace

void add_train_commands(CLI::App& app) {
  auto opt = std::make_shared<TrainOptions>();
  auto* train = app.add_subcommand(
      "train", "Train DDPG + HER (+ TDA) from a YAML config: replay, learner and actors over DDS, or --inproc");
  train->add_option("--config", opt->config_path, "YAML run config, e.g. config/fetch_reach.yaml")
      ->required()
      ->check(CLI::ExistingFile);
  train->add_option("--set", opt->overrides, "Override a config key: --set train.epochs=5 (repeatable)");
  train->add_option("--run-dir", opt->run_dir,
                    "Where config.yaml, progress.csv and checkpoints go (default runs/TASK-seedN); without --resume, a "
                    "folder that holds a run is left as it is and the run goes to the first free DIR-2, DIR-3, ...");
  train->add_flag("--inproc", opt->inproc, "Run the lockstep trainer in this one process (no DDS)");
  train->add_option("--run", opt->run, "Distributed: run name (DDS topic prefix; default the run dir's name)");
  train
      ->add_option("--actors", opt->actors,
                   "Distributed: actor processes (default: what this host's measured update and env step rates "
                   "call for, at least train.n_actors, at most 8; lockstep: train.n_actors)")
      ->check(CLI::Range(1, 1024));
  train->add_flag(
      "--resume", opt->resume,
      "Continue the run in --run-dir from its last checkpoint (--inproc: exactly, from checkpoints/trainer.bin, "
      "the config may change only train.epochs, train.max_env_steps, the threads and train.profile; distributed: from "
      "the "
      "learner's and the replay's checkpoints)");
  train->callback([opt] { run_train(*opt); });

  auto run_dir = std::make_shared<std::string>();
  auto episodes = std::make_shared<int>(100);
  auto json = std::make_shared<bool>(false);
  auto* eval = app.add_subcommand("eval", "Load a run's last checkpoint and measure its test success rate");
  eval->add_option("--run-dir", *run_dir, "The run folder written by train")->required();
  eval->add_option("--episodes", *episodes, "Deterministic test episodes")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  eval->add_flag("--json", *json, "Print one JSON object");
  eval->callback([run_dir, episodes, json] {
    console::ProgressLine bar;
    const auto start = std::chrono::steady_clock::now();
    const double rate = experiment::evaluate_run(*run_dir, *episodes, [&](int done, const actor::EpisodeResult&) {
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      bar.update({"eval", "episode", done, *episodes, s > 0 ? done * envs::kMaxEpisodeSteps / s : -1, -1,
                  s / done * (*episodes - done)});
    });
    bar.clear();
    if (*json) {
      std::cout << nlohmann::json{{"run_dir", *run_dir}, {"episodes", *episodes}, {"success_rate", rate}}.dump(2)
                << "\n";
    } else {
      std::printf("%s: test success rate %.3f over %d episodes\n", run_dir->c_str(), rate, *episodes);
    }
  });

  auto* cfg = app.add_subcommand("config", "Print every config key with its type, default and meaning");
  cfg->callback([] { std::cout << config::reference(); });
}

}  // namespace tdaher::app
