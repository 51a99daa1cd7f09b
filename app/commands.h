// The sub-commands of `tdaher`, each registered on the CLI11 app by one function.
#pragma once

#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "tdaher/config/config.h"

namespace tdaher::app {

// `tdaher envs` and `tdaher rollout`.
void add_envs_commands(CLI::App& app);
// `tdaher train`, `tdaher eval` and `tdaher config`.
void add_train_commands(CLI::App& app);
// `tdaher actor`, `tdaher replay` and `tdaher learner`: the distributed nodes.
void add_node_commands(CLI::App& app);
// `tdaher monitor`: the live view of a distributed run (NodeStatus, EvalResult).
void add_monitor_command(CLI::App& app);
// `tdaher render`: videos of test episodes (offscreen EGL, H.264 MP4).
void add_render_command(CLI::App& app);
// `tdaher plot`: learning curves of runs, mean ± std over seeds, as a PNG.
void add_plot_command(CLI::App& app);
// `tdaher export --onnx`: a run's policy as an ONNX graph.
void add_export_command(CLI::App& app);
// `tdaher security init`: a run's DDS Security files (CA, identities, signed documents).
void add_security_command(CLI::App& app);

// The run name `tdaher train` gives a run dir (and `tdaher monitor --run-dir` expects): the dir's
// last component ("runs/push1/" too), with anything but letters, digits, '_', '-', '.' (what a
// DDS topic prefix may hold) turned into '_'.
std::string run_name_of_dir(const std::string& run_dir);
// The same rule for any name.
std::string sanitize_run_name(std::string name);
// The run name of a run dir whose config.yaml is `recorded`: its dds.run, or for a run dir written
// before dds.run was recorded, run_name_of_dir.
std::string recorded_run_name(const std::string& run_dir, const config::RunConfig& recorded);

// Where `tdaher train` (without --resume) puts a run asked to go into `requested`:
// experiment::fresh_run_dir, and when that is another folder the first line of the output says
// so, with the command that would continue the run found there.
std::string new_run_dir(const std::string& requested);

// `tdaher train` without --inproc: replay, learner and `actors` actor processes of this binary
// under a launch::Supervisor. Returns the learner's exit code.
struct DistributedTrain {
  std::string config_path;
  std::vector<std::string> overrides;
  std::string run;      // empty: derived from the run dir's name
  std::string run_dir;  // empty: runs/RUN
  int actors = 0;       // 0: 8 (async) or train.n_actors (lockstep)
  bool resume = false;  // continue from the run dir's checkpoint
};
int run_distributed_train(const DistributedTrain& options);

}  // namespace tdaher::app
