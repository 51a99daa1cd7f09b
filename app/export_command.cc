#include <cstdio>
#include <memory>
#include <string>

#include "commands.h"
#include "tdaher/experiment/trained_policy.h"
#include "tdaher/policy_export/onnx_policy.h"

namespace tdaher::app {

void add_export_command(CLI::App& app) {
  auto run_dir = std::make_shared<std::string>();
  auto onnx = std::make_shared<std::string>();
  auto* cmd = app.add_subcommand("export",
                                 "Write a run's trained policy as an ONNX graph for a robot stack (ONNX Runtime, ...)");
  cmd->footer(
      "The graph is the deterministic actor that `tdaher eval` runs, with the run's observation and goal\n"
      "normalisation and every clipping folded in:\n"
      "  inputs   observation   float32 [batch, obs_dim]   (tdaher envs lists obs_dim per task)\n"
      "           desired_goal  float32 [batch, 3]\n"
      "  output   action        float32 [batch, 4]         in [-1, 1]\n"
      "ONNX opset 17, checked by ONNX's checker before it is written; the file named by --onnx is replaced.\n"
      "Example:\n"
      "  tdaher export --run-dir runs/FetchPush-seed0 --onnx push.onnx");
  cmd->add_option("--run-dir", *run_dir,
                  "The run folder written by train (or one of its checkpoints/learner.bin files)")
      ->required();
  cmd->add_option("--onnx", *onnx, "The ONNX file to write")->required();
  cmd->callback([run_dir, onnx] {
    const experiment::TrainedPolicy policy(*run_dir);
    const policy_export::OnnxSummary s = policy_export::write_onnx(policy, *onnx);
    std::printf("wrote %s: the %s policy of %s (%d Gemm layers, %d nodes, %.1f KiB, opset %d)\n", onnx->c_str(),
                policy.config().task.c_str(), policy.checkpoint().c_str(), s.layers, s.nodes,
                static_cast<double>(s.bytes) / 1024.0, policy_export::kOnnxOpset);
    std::printf(
        "  inputs: observation float32 [batch, %d], desired_goal float32 [batch, %d]; output: action float32 [batch, "
        "%d]\n",
        s.obs_dim, s.goal_dim, s.action_dim);
  });
}

}  // namespace tdaher::app
