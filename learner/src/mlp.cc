#include "tdaher/learner/mlp.h"

#include "gemm.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <random>
#include <stdexcept>
#include <string>

namespace tdaher::learner {

namespace {

// Calls f(in, out, offset, normed) for each layer of the flat layout; returns the total size.
template <class F> std::size_t for_each_layer(int in, const std::vector<int>& hidden, int out, HiddenNorm norm, F&& f) {
  std::vector<int> widths{in};
  widths.insert(widths.end(), hidden.begin(), hidden.end());
  widths.push_back(out);
  std::size_t size = 0;
  for (std::size_t l = 0; l + 1 < widths.size(); ++l) {
    if (widths[l] <= 0 || widths[l + 1] <= 0) {
      throw std::invalid_argument("Mlp: every layer width must be positive");
    }
    const bool normed = norm == HiddenNorm::kLayerNorm && l + 2 < widths.size();
    f(widths[l], widths[l + 1], size, normed);
    size += static_cast<std::size_t>(widths[l] + (normed ? 3 : 1)) * static_cast<std::size_t>(widths[l + 1]);
  }
  return size;
}

// ReLU'(z) is 1 exactly where the layer's output a = max(z, 0) is positive, so the gradient
// passes there and is 0 elsewhere. A select in a plain loop, which the compiler vectorises (Eigen's
// multiply by the comparison cast to float ran one value at a time: 8 % of an update).
// With `rounded`, each column is also rounded to bf16 as the next product takes it (gemm.h's
// round_bf16_column) right after it is written, while it is in L1: the product's own pass over
// the fp32 matrix from L2 was about a tenth of a bf16 update (learner_bench, session 33).
void zero_where_inactive(const Eigen::MatrixXf& activation, Eigen::MatrixXf& delta, std::uint16_t* rounded) {
  const Eigen::Index rows = delta.rows(), stride = detail::bf16_column_stride(rows);
  for (Eigen::Index j = 0; j < delta.cols(); ++j) {
    const float* a = activation.col(j).data();
    float* d = delta.col(j).data();
    for (Eigen::Index i = 0; i < rows; ++i) d[i] = a[i] > 0.0f ? d[i] : 0.0f;
    if (rounded != nullptr) detail::round_bf16_column(d, rows, rounded + j * stride);
  }
}

// z = max(z + bias, 0), column by column: one pass where Eigen's broadcast add and max took two.
// `rounded`: as in zero_where_inactive.
void add_bias_and_relu(const Eigen::Ref<const Eigen::VectorXf>& bias, Eigen::MatrixXf& z, std::uint16_t* rounded) {
  const float* b = bias.data();
  const Eigen::Index rows = z.rows(), stride = detail::bf16_column_stride(rows);
  for (Eigen::Index j = 0; j < z.cols(); ++j) {
    float* col = z.col(j).data();
    for (Eigen::Index i = 0; i < rows; ++i) col[i] = std::max(col[i] + b[i], 0.0f);
    if (rounded != nullptr) detail::round_bf16_column(col, rows, rounded + j * stride);
  }
}

void round_columns(const Eigen::MatrixXf& m, std::uint16_t* rounded) {
  const Eigen::Index stride = detail::bf16_column_stride(m.rows());
  for (Eigen::Index j = 0; j < m.cols(); ++j)
    detail::round_bf16_column(m.col(j).data(), m.rows(), rounded + j * stride);
}

// out += value (Gradients::kAdd) or out = value (kReplace): a gradient's part, by backward()'s mode.
template <class Value> void store_gradient(Eigen::Map<Eigen::VectorXf> out, const Value& value, Mlp::Gradients mode) {
  if (mode == Mlp::Gradients::kAdd) {
    out.noalias() += value;
  } else {
    out.noalias() = value;
  }
}

}  // namespace

std::size_t Mlp::parameter_count(int in, const std::vector<int>& hidden, int out, HiddenNorm norm) {
  return for_each_layer(in, hidden, out, norm, [](int, int, std::size_t, bool) {});
}

Mlp::Mlp(int in, std::vector<int> hidden, int out, OutputActivation activation, std::uint64_t seed, HiddenNorm norm)
    : activation_(activation) {
  const std::size_t size = for_each_layer(in, hidden, out, norm, [&](int i, int o, std::size_t offset, bool normed) {
    layers_.push_back({i, o, offset, normed});
  });
  parameters_ = Eigen::VectorXf::Zero(static_cast<Eigen::Index>(size));
  gradients_ = Eigen::VectorXf::Zero(static_cast<Eigen::Index>(size));
  activations_.resize(layers_.size() + 1);
  deltas_.resize(layers_.size());
  rounded_activations_.resize(layers_.size() + 1);
  rounded_deltas_.resize(layers_.size());
  rounded_weights_.resize(layers_.size());
  normalized_.resize(layers_.size());
  inv_std_.resize(layers_.size());

  std::mt19937_64 rng(seed);
  for (const Layer& layer : layers_) {
    const auto limit = static_cast<float>(std::sqrt(6.0 / (layer.in + layer.out)));
    std::uniform_real_distribution<float> glorot(-limit, limit);
    auto w = weights(parameters_, layer);
    for (Eigen::Index i = 0; i < w.size(); ++i) w(i) = glorot(rng);
    if (layer.normed) norm_gain(parameters_, layer).setOnes();
  }
}

void Mlp::require_same_layers(const Mlp& source, const char* caller) const {
  const bool same =
      source.activation_ == activation_ &&
      std::equal(layers_.begin(), layers_.end(), source.layers_.begin(), source.layers_.end(),
                 [](const Layer& a, const Layer& b) { return a.in == b.in && a.out == b.out && a.normed == b.normed; });
  if (!same) throw std::invalid_argument(std::string(caller) + ": the source net's layers are not this net's");
}

std::vector<Mlp::LayerParameters> Mlp::layer_parameters() const {
  std::vector<LayerParameters> out;
  for (const Layer& l : layers_) {
    const float* at = parameters_.data() + l.offset;
    const auto out_n = static_cast<std::size_t>(l.out), weights_n = static_cast<std::size_t>(l.in) * out_n;
    const std::span<const float> none;
    out.push_back({l.in,
                   l.out,
                   {at, weights_n},
                   {at + weights_n, out_n},
                   l.normed ? std::span<const float>(at + weights_n + out_n, out_n) : none,
                   l.normed ? std::span<const float>(at + weights_n + 2 * out_n, out_n) : none});
  }
  return out;
}

void Mlp::set_precision(Precision precision) {
  if (precision == Precision::kBf16 && !bf16_supported()) {
    throw std::invalid_argument(
        "bf16 matrix products need the libxsmm build (TDAHER_GEMM=libxsmm) on an AVX-512 CPU; this one has none: "
        "use fp32");
  }
  precision_ = precision;
}

const Eigen::MatrixXf& Mlp::forward(const Eigen::Ref<const Eigen::MatrixXf>& x) { return forward_through(*this, x); }

const Eigen::MatrixXf& Mlp::forward_through(const Mlp& source, const Eigen::Ref<const Eigen::MatrixXf>& x) {
  if (&source != this) require_same_layers(source, "Mlp::forward_through");
  const Eigen::VectorXf& parameters = source.parameters_;
  if (x.rows() != input_dim()) {
    throw std::invalid_argument("Mlp::forward: input has " + std::to_string(x.rows()) + " rows, the net takes " +
                                std::to_string(input_dim()));
  }
  activations_[0] = x;  // kept for the first layer's weight gradient
  const std::size_t last = layers_.size() - 1;
  const std::uint16_t* rounded_input = nullptr;  // activations_[l] rounded for layer l's product, if it takes that
  for (std::size_t l = 0; l <= last; ++l) {
    Eigen::MatrixXf& z = activations_[l + 1];
    detail::multiply(weights(parameters, layers_[l]), activations_[l], z, precision_, rounded_input,
                     rounded_weights(source, l, false, x.cols()));
    std::uint16_t* rounded_output = nullptr;
    if (l < last) {
      const Layer& next = layers_[l + 1];  // its product: out x in times in x batch
      rounded_output = rounded_buffer(rounded_activations_[l + 1], next.out, z.cols(), next.in);
    }
    rounded_input = rounded_output;
    if (l < last && !layers_[l].normed) {
      add_bias_and_relu(bias(parameters, layers_[l]), z, rounded_output);
      continue;
    }
    z.colwise() += bias(parameters, layers_[l]);
    if (layers_[l].normed) {
      Eigen::MatrixXf& zhat = normalized_[l];
      Eigen::RowVectorXf& inv_std = inv_std_[l];
      inv_std.noalias() = z.colwise().mean();  // the per-sample mean, until it is subtracted
      zhat.noalias() = z.rowwise() - inv_std;
      inv_std.array() = (zhat.array().square().colwise().mean() + kLayerNormEps).rsqrt();
      zhat.array().rowwise() *= inv_std.array();
      z.noalias() = norm_gain(parameters, layers_[l]).asDiagonal() * zhat;
      z.colwise() += norm_offset(parameters, layers_[l]);
    }
    if (l < last) {
      z.array() = z.array().max(0.0f);
      if (rounded_output != nullptr) round_columns(z, rounded_output);
    } else if (activation_ == OutputActivation::kTanh) {
      z.array() = z.array().tanh();
    }
  }
  return activations_.back();
}

void Mlp::backward(const Eigen::Ref<const Eigen::MatrixXf>& grad_out, Eigen::MatrixXf* grad_in, Gradients gradients) {
  backpropagate(*this, grad_out, grad_in, gradients);
}

void Mlp::backward_input(const Eigen::Ref<const Eigen::MatrixXf>& grad_out, Eigen::MatrixXf& grad_in) {
  backpropagate(*this, grad_out, &grad_in, std::nullopt);
}

void Mlp::backward_input_through(const Mlp& source, const Eigen::Ref<const Eigen::MatrixXf>& grad_out,
                                 Eigen::MatrixXf& grad_in) {
  if (&source != this) require_same_layers(source, "Mlp::backward_input_through");
  backpropagate(source, grad_out, &grad_in, std::nullopt);
}

void Mlp::backpropagate(const Mlp& source, const Eigen::Ref<const Eigen::MatrixXf>& grad_out, Eigen::MatrixXf* grad_in,
                        std::optional<Gradients> parameter_gradients) {
  const Eigen::VectorXf& parameters = source.parameters_;
  const Eigen::MatrixXf& output = activations_.back();
  if (grad_out.rows() != output.rows() || grad_out.cols() != output.cols()) {
    throw std::invalid_argument("Mlp::backward: grad_out must match the last forward's output (" +
                                std::to_string(output.rows()) + " x " + std::to_string(output.cols()) + ")");
  }
  const std::size_t last = layers_.size() - 1;
  if (activation_ == OutputActivation::kTanh) {
    deltas_[last] = (grad_out.array() * (1.0f - output.array().square())).matrix();
  } else {
    deltas_[last] = grad_out;
  }
  const std::uint16_t* rounded_delta = nullptr;  // deltas_[l] rounded for layer l's input product, if it takes that
  for (std::size_t l = last + 1; l-- > 0;) {
    const Layer& layer = layers_[l];
    const Eigen::MatrixXf& delta = deltas_[l];
    if (parameter_gradients) {
      detail::product_with_transposed(delta, activations_[l], weights(gradients_, layer),
                                      *parameter_gradients == Gradients::kAdd, precision_);
      store_gradient(bias(gradients_, layer), delta.rowwise().sum(), *parameter_gradients);
    }
    if (l > 0) {
      detail::multiply_transposed(weights(parameters, layer), delta, deltas_[l - 1], precision_, rounded_delta,
                                  rounded_weights(source, l, true, delta.cols()));
      // Layer l - 1's input product (W^T: in x out times out x batch) runs below l - 1 = 0 only for grad_in.
      const Layer& below = layers_[l - 1];
      std::uint16_t* rounded = l - 1 > 0 || grad_in != nullptr
                                   ? rounded_buffer(rounded_deltas_[l - 1], below.in, delta.cols(), below.out)
                                   : nullptr;
      zero_where_inactive(activations_[l], deltas_[l - 1], below.normed ? nullptr : rounded);
      if (below.normed) {
        layer_norm_backward(source, l - 1, deltas_[l - 1], parameter_gradients);
        if (rounded != nullptr) round_columns(deltas_[l - 1], rounded);
      }
      rounded_delta = rounded;
    } else if (grad_in != nullptr) {
      detail::multiply_transposed(weights(parameters, layer), delta, *grad_in, precision_, rounded_delta,
                                  rounded_weights(source, l, true, delta.cols()));
    }
  }
}

// y = gain * zhat + offset with zhat = (z - mean(z)) / std(z) over the layer's units, per sample:
// dz = (dzhat - mean(dzhat) - zhat * mean(dzhat * zhat)) / std, where dzhat = gain * dy.
void Mlp::layer_norm_backward(const Mlp& source, std::size_t l, Eigen::MatrixXf& delta,
                              std::optional<Gradients> parameter_gradients) {
  const Layer& layer = layers_[l];
  const Eigen::MatrixXf& zhat = normalized_[l];
  if (parameter_gradients) {
    store_gradient(norm_gain(gradients_, layer), (delta.array() * zhat.array()).matrix().rowwise().sum(),
                   *parameter_gradients);
    store_gradient(norm_offset(gradients_, layer), delta.rowwise().sum(), *parameter_gradients);
  }
  delta = norm_gain(source.parameters_, layer).asDiagonal() * delta;  // dzhat; a diagonal product aliases safely
  row_.noalias() = delta.colwise().mean();
  delta.rowwise() -= row_;
  row_.array() =
      (delta.array() * zhat.array()).colwise().mean();  // mean(dzhat * zhat): centring dzhat does not change it
  delta.array() -= zhat.array().rowwise() * row_.array();
  delta.array().rowwise() *= inv_std_[l].array();
}

std::uint16_t* Mlp::rounded_buffer(std::vector<std::uint16_t>& buffer, Eigen::Index m, Eigen::Index n,
                                   Eigen::Index k) const {
  if (precision_ != Precision::kBf16 || !detail::bf16_takes_rounded(m, n, k)) return nullptr;
  const auto size = static_cast<std::size_t>(detail::bf16_column_stride(k) * n);
  if (buffer.size() < size) buffer.resize(size);  // grows only: no allocation once warm
  return buffer.data();
}

const std::uint16_t* Mlp::rounded_weights(const Mlp& source, std::size_t l, bool transposed, Eigen::Index n) {
  const Layer& layer = layers_[l];
  const Eigen::Index m = transposed ? layer.in : layer.out, k = transposed ? layer.out : layer.in;
  // Another net's kept weights are not taken: made on the thread that trains that net, they cost a
  // reader on another core more than rounding them itself (learner_bench: 1.20 against 1.14 ms).
  if (&source != this || precision_ != Precision::kBf16 || !keep_rounded_weights_ ||
      !detail::bf16_takes_rounded(m, n, k)) {
    return nullptr;
  }
  if (parameters_changed_.is_set()) {
    for (auto& both : rounded_weights_) both[0].current = both[1].current = false;
    parameters_changed_.clear();
  }
  RoundedWeights& kept = rounded_weights_[l][transposed ? 1 : 0];
  if (!kept.current) {
    kept.values.resize(detail::bf16_left_size(layer.out, layer.in, transposed));  // once: no allocation after
    detail::round_bf16_left(weights(parameters_, layer), transposed, kept.values.data());
    kept.current = true;
  }
  return kept.values.data();
}

void Mlp::set_parameters(std::span<const float> values) {
  parameters_changed_.set();
  if (values.size() != size()) {
    throw std::invalid_argument("Mlp::set_parameters: got " + std::to_string(values.size()) + " values, the net has " +
                                std::to_string(parameters_.size()));
  }
  parameters_ = Eigen::Map<const Eigen::VectorXf>(values.data(), parameters_.size());
}

}  // namespace tdaher::learner
