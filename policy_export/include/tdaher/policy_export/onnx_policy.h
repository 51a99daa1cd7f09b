// A run's deterministic policy as an ONNX graph that a robot stack loads with ONNX Runtime (or
// any ONNX backend), with the observation and goal normalisation and all clipping folded in:
//
//   inputs   observation   float32 [batch, obs_dim]   the task's observation, as the env gives it
//            desired_goal  float32 [batch, 3]         the goal position
//   output   action        float32 [batch, 4]         in [-max_u, max_u], what `tdaher eval` takes
//
// It computes: each input clipped to +-clip_obs, normalised by the run's mean and stddev and
// clipped to +-norm_clip; the actor's Gemm (+ LayerNormalization) + Relu layers; Tanh times
// max_u. A relay policy's empty reach half is a constant, folded into the first layer's bias, so
// its graph takes the task goal alone. Opset 17 (LayerNormalization), IR version 8.
#pragma once

#include <string>

#include "tdaher/experiment/trained_policy.h"

namespace tdaher::policy_export {

inline constexpr int kOnnxOpset = 17;

struct OnnxSummary {
  int obs_dim = 0, goal_dim = 0, action_dim = 0;
  int layers = 0;         // Gemm layers
  int nodes = 0;          // graph nodes
  std::size_t bytes = 0;  // of the file
};

// The model's serialised bytes, after onnx::checker::check_model accepted it (std::runtime_error
// with the checker's message otherwise).
std::string onnx_model(const experiment::TrainedPolicy& policy, OnnxSummary* summary = nullptr);
// Writes onnx_model(policy) to `path` atomically (a temporary file renamed over it); throws
// std::runtime_error naming the file on a failure.
OnnxSummary write_onnx(const experiment::TrainedPolicy& policy, const std::string& path);

}  // namespace tdaher::policy_export
