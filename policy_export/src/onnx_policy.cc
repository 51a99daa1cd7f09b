#include "tdaher/policy_export/onnx_policy.h"

#include <onnx/checker.h>
#include <onnx/onnx_pb.h>

#include <algorithm>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "tdaher/envs/reward.h"
#include "tdaher/experiment/run_folder.h"
#include "tdaher/learner/relay.h"

namespace tdaher::policy_export {
namespace {

// Graph building on ONNX's protobuf classes: initializers, nodes and float attributes by name.
class GraphBuilder {
 public:
  explicit GraphBuilder(onnx::GraphProto* graph) : graph_(graph) {}

  // A float32 initializer of shape `dims` (row-major values); {} dims is a scalar.
  const std::string& constant(const std::string& name, std::vector<std::int64_t> dims,
                              const std::vector<float>& values) {
    onnx::TensorProto* t = graph_->add_initializer();
    t->set_name(name);
    t->set_data_type(onnx::TensorProto::FLOAT);
    for (std::int64_t d : dims) t->add_dims(d);
    t->mutable_float_data()->Add(values.begin(), values.end());
    return t->name();
  }

  onnx::NodeProto* node(const std::string& op, std::vector<std::string> inputs, const std::string& output) {
    onnx::NodeProto* n = graph_->add_node();
    n->set_op_type(op);
    n->set_name(output);
    for (const std::string& i : inputs) n->add_input(i);
    n->add_output(output);
    return n;
  }

  static void attribute(onnx::NodeProto* n, const std::string& name, std::int64_t value) {
    onnx::AttributeProto* a = n->add_attribute();
    a->set_name(name);
    a->set_type(onnx::AttributeProto::INT);
    a->set_i(value);
  }
  static void attribute(onnx::NodeProto* n, const std::string& name, float value) {
    onnx::AttributeProto* a = n->add_attribute();
    a->set_name(name);
    a->set_type(onnx::AttributeProto::FLOAT);
    a->set_f(value);
  }

  void tensor(onnx::ValueInfoProto* v, const std::string& name, std::int64_t width) {
    v->set_name(name);
    onnx::TypeProto_Tensor* t = v->mutable_type()->mutable_tensor_type();
    t->set_elem_type(onnx::TensorProto::FLOAT);
    t->mutable_shape()->add_dim()->set_dim_param("batch");
    t->mutable_shape()->add_dim()->set_dim_value(width);
  }
  void input(const std::string& name, std::int64_t width) { tensor(graph_->add_input(), name, width); }
  void output(const std::string& name, std::int64_t width) { tensor(graph_->add_output(), name, width); }

 private:
  onnx::GraphProto* graph_;
};

// clip(clip(x, +-clip_obs) - mean) / stddev, +-norm_clip): the actors' input normalisation.
std::string normalized(GraphBuilder& g, const std::string& x, const std::string& part, std::span<const float> mean,
                       std::span<const float> stddev) {
  const auto width = static_cast<std::int64_t>(mean.size());
  g.node("Clip", {x, "neg_clip_obs", "clip_obs"}, part + "_clipped");
  g.node("Sub", {part + "_clipped", g.constant(part + "_mean", {width}, {mean.begin(), mean.end()})},
         part + "_centered");
  g.node("Div", {part + "_centered", g.constant(part + "_stddev", {width}, {stddev.begin(), stddev.end()})},
         part + "_scaled");
  return g.node("Clip", {part + "_scaled", "neg_norm_clip", "norm_clip"}, part + "_normalized")->output(0);
}

}  // namespace

std::string onnx_model(const experiment::TrainedPolicy& policy, OnnxSummary* summary) {
  const learner::DdpgConfig& net = policy.net();
  const learner::Policy& pi = policy.policy();
  const int od = net.obs_dim, gd = envs::kGoalDim, ad = net.action_dim;
  const std::span<const float> norm = pi.normalization();  // obs mean, obs stddev, goal mean, goal stddev
  const auto obs_mean = norm.subspan(0, od), obs_std = norm.subspan(od, od);
  const auto goal_mean = norm.subspan(2 * od, net.goal_dim),
             goal_std = norm.subspan(2 * od + net.goal_dim, net.goal_dim);
  // The relay's task half is the goal input's second half; its reach half is empty (zeros).
  const int task_at = policy.relay() ? learner::relay::kGoalDim : 0;

  onnx::ModelProto model;
  model.set_ir_version(onnx::IR_VERSION);
  model.set_producer_name("tdaher");
  model.set_producer_version(TDAHER_VERSION);
  model.set_doc_string("TDAHER " + policy.config().task + " policy from " + policy.checkpoint() +
                       ": observation [batch, " + std::to_string(od) +
                       "] and desired_goal [batch, 3] -> action [batch, " + std::to_string(ad) +
                       "] in [-max_u, max_u]");
  onnx::OperatorSetIdProto* opset = model.add_opset_import();
  opset->set_domain("");
  opset->set_version(kOnnxOpset);
  const auto meta = [&](const std::string& key, const std::string& value) {
    onnx::StringStringEntryProto* p = model.add_metadata_props();
    p->set_key(key);
    p->set_value(value);
  };
  meta("task", policy.config().task);
  meta("max_u", std::to_string(net.max_u));
  meta("relay", policy.relay() ? "true (reach half folded into the first bias)" : "false");
  meta("checkpoint", policy.checkpoint());

  onnx::GraphProto* graph = model.mutable_graph();
  graph->set_name("tdaher_policy");
  GraphBuilder g(graph);
  g.input("observation", od);
  g.input("desired_goal", gd);
  g.output("action", ad);
  g.constant("clip_obs", {}, {net.clip_obs});
  g.constant("neg_clip_obs", {}, {-net.clip_obs});
  g.constant("norm_clip", {}, {net.norm_clip});
  g.constant("neg_norm_clip", {}, {-net.norm_clip});

  const std::string o = normalized(g, "observation", "obs", obs_mean, obs_std);
  const std::string goal =
      normalized(g, "desired_goal", "goal", goal_mean.subspan(task_at, gd), goal_std.subspan(task_at, gd));
  GraphBuilder::attribute(g.node("Concat", {o, goal}, "input"), "axis", std::int64_t{1});

  const std::vector<learner::Mlp::LayerParameters> layers = pi.actor().layer_parameters();
  std::string x = "input";
  for (std::size_t l = 0; l < layers.size(); ++l) {
    const learner::Mlp::LayerParameters& layer = layers[l];
    const std::string name = "layer" + std::to_string(l);
    // W is out x in, column-major: W(i, j) = weights[j * out + i]. Gemm takes B = W as [out, in]
    // row-major with transB. A relay's reach columns (od .. od + 2) meet constant inputs: their
    // products go into the bias, and the columns out of the graph.
    std::vector<float> w, b(layer.bias.begin(), layer.bias.end());
    std::vector<int> columns;
    for (int j = 0; j < layer.in; ++j) {
      const bool reach = l == 0 && policy.relay() && j >= od && j < od + learner::relay::kGoalDim;
      if (!reach) {
        columns.push_back(j);
        continue;
      }
      const int k = j - od;  // the reach half's input is 0, normalised and clipped
      const float c = std::clamp((std::clamp(0.0f, -net.clip_obs, net.clip_obs) - goal_mean[k]) / goal_std[k],
                                 -net.norm_clip, net.norm_clip);
      for (int i = 0; i < layer.out; ++i) b[i] += layer.weights[static_cast<std::size_t>(j) * layer.out + i] * c;
    }
    w.reserve(columns.size() * layer.out);
    for (int i = 0; i < layer.out; ++i) {
      for (int j : columns) w.push_back(layer.weights[static_cast<std::size_t>(j) * layer.out + i]);
    }
    onnx::NodeProto* gemm =
        g.node("Gemm",
               {x, g.constant(name + "_weight", {layer.out, static_cast<std::int64_t>(columns.size())}, w),
                g.constant(name + "_bias", {layer.out}, b)},
               name + "_linear");
    GraphBuilder::attribute(gemm, "transB", std::int64_t{1});
    x = gemm->output(0);
    if (!layer.norm_gain.empty()) {
      onnx::NodeProto* ln =
          g.node("LayerNormalization",
                 {x, g.constant(name + "_norm_gain", {layer.out}, {layer.norm_gain.begin(), layer.norm_gain.end()}),
                  g.constant(name + "_norm_offset", {layer.out}, {layer.norm_offset.begin(), layer.norm_offset.end()})},
                 name + "_normed");
      GraphBuilder::attribute(ln, "axis", std::int64_t{-1});
      GraphBuilder::attribute(ln, "epsilon", learner::kLayerNormEps);
      x = ln->output(0);
    }
    if (l + 1 < layers.size()) {
      x = g.node("Relu", {x}, name + "_relu")->output(0);
    } else if (pi.actor().output_activation() == learner::OutputActivation::kTanh) {
      x = g.node("Tanh", {x}, name + "_tanh")->output(0);
    }
  }
  g.node("Mul", {x, g.constant("max_u", {}, {net.max_u})}, "action");

  try {
    onnx::checker::check_model(model);
  } catch (const std::exception& e) {
    throw std::runtime_error(std::string("the ONNX checker refused the policy graph: ") + e.what());
  }
  std::string bytes;
  if (!model.SerializeToString(&bytes)) throw std::runtime_error("cannot serialise the ONNX model");
  if (summary) {
    *summary = {od, gd, ad, static_cast<int>(layers.size()), graph->node_size(), bytes.size()};
  }
  return bytes;
}

OnnxSummary write_onnx(const experiment::TrainedPolicy& policy, const std::string& path) {
  OnnxSummary summary;
  const std::string bytes = onnx_model(policy, &summary);
  experiment::write_file_atomically(
      path, [&](std::ostream& out) { out.write(bytes.data(), static_cast<std::streamsize>(bytes.size())); });
  return summary;
}

}  // namespace tdaher::policy_export
