// A fully connected net with hand-written backprop, the building block of the actor and critic.
// Batches hold one sample per column (dims x batch), so a layer is one GEMM: W * X.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <type_traits>
#include <vector>

#include <Eigen/Core>

#include "tdaher/learner/precision.h"

namespace tdaher::learner {

enum class OutputActivation { kIdentity, kTanh };
// kLayerNorm normalises each hidden layer's pre-activation over its units, per sample, then
// scales and shifts it by learned per-unit gains (init 1) and offsets (init 0), before the ReLU
// (the "Linear -> LayerNorm -> ReLU" bodies of mrl's tuned DDPG+HER).
enum class HiddenNorm { kNone, kLayerNorm };
// Added to the variance of a layer norm, as torch.nn.LayerNorm (and ONNX's LayerNormalization) do.
inline constexpr float kLayerNormEps = 1e-5f;

// ReLU hidden layers, then a linear output layer followed by `OutputActivation`.
// Initialisation follows the TensorFlow dense layers of baselines HER: weights Glorot/Xavier
// uniform, U(-sqrt(6 / (fan_in + fan_out)), +sqrt(...)), biases zero.
// All parameters live in ONE flat vector (per layer: W column-major, then b, then with
// kLayerNorm a hidden layer's gains and offsets), so the optimiser,
// polyak averaging, checkpoints and policy broadcast each treat a net as a single array; the
// gradients share that layout. forward() caches activations for backward(); after the first
// call with a given batch size neither allocates buffers of its own (Eigen's GEMM still takes
// packing space from the heap for products above its 128 KiB stack limit).
class Mlp {
 public:
  Mlp(int in, std::vector<int> hidden, int out, OutputActivation activation, std::uint64_t seed,
      HiddenNorm norm = HiddenNorm::kNone);

  int input_dim() const { return layers_.front().in; }
  int output_dim() const { return layers_.back().out; }
  int num_parameters() const { return static_cast<int>(parameters_.size()); }
  // What num_parameters() of such a net is, without building one (whose random initialisation
  // costs about a millisecond at 3 x 256). Throws as the constructor for a width <= 0.
  static std::size_t parameter_count(int in, const std::vector<int>& hidden, int out,
                                     HiddenNorm norm = HiddenNorm::kNone);

  // x: input_dim x batch. Returns output_dim x batch, valid until the next forward().
  const Eigen::MatrixXf& forward(const Eigen::Ref<const Eigen::MatrixXf>& x);
  // What backward() does with gradients(): add this loss's to them, or replace them by it (as
  // zero_grad() then kAdd would, bit for bit, without the pass that zeroes them).
  enum class Gradients { kAdd, kReplace };
  // grad_out: d loss / d output of the last forward(). Adds d loss / d parameters to
  // gradients() (or replaces them, see Gradients) and, if grad_in is not null, writes
  // d loss / d input into it.
  void backward(const Eigen::Ref<const Eigen::MatrixXf>& grad_out, Eigen::MatrixXf* grad_in,
                Gradients gradients = Gradients::kAdd);
  // As backward() but leaves gradients() untouched, for differentiating through a net that
  // this loss does not train (the critic inside the actor loss); skips the weight GEMMs.
  void backward_input(const Eigen::Ref<const Eigen::MatrixXf>& grad_out, Eigen::MatrixXf& grad_in);
  // forward() and backward_input() through `source`'s parameters, read only, in this net's buffers:
  // for a thread that differentiates through a net another thread trains, without a copy of it.
  // source: a net of this one's layers (else std::invalid_argument), the same for both calls.
  const Eigen::MatrixXf& forward_through(const Mlp& source, const Eigen::Ref<const Eigen::MatrixXf>& x);
  void backward_input_through(const Mlp& source, const Eigen::Ref<const Eigen::MatrixXf>& grad_out,
                              Eigen::MatrixXf& grad_in);
  void zero_grad() { gradients_.setZero(); }

  // With kBf16, keep each layer's weights rounded as its products take them (the forward's pairs,
  // the input gradient's transposed pairs) from one parameter change to the next, instead of
  // rounding them in every product: made by the first product that takes them, dropped by any call
  // of the mutable parameters() or of set_parameters(). For a net used more often than it changes
  // (a target net). Off by default: only for a net whose parameters are written through spans
  // taken after its last forward or backward (Ddpg's), since a write through an older one would go
  // unseen.
  void keep_rounded_weights(bool keep) { keep_rounded_weights_ = keep; }

  std::span<float> parameters() {
    parameters_changed_.set();
    return {parameters_.data(), size()};
  }
  std::span<const float> parameters() const { return {parameters_.data(), size()}; }
  std::span<const float> gradients() const { return {gradients_.data(), size()}; }
  std::span<float> gradients() { return {gradients_.data(), size()}; }
  // Throws std::invalid_argument unless values.size() == num_parameters().
  void set_parameters(std::span<const float> values);

  // Layer l's parameters, views into parameters(), for exporters: W (out x in, column-major), b,
  // and for a layer-normed hidden layer its gains and offsets (empty spans otherwise). Every layer
  // but the last is followed by a ReLU, the last by output_activation().
  struct LayerParameters {
    int in, out;
    std::span<const float> weights, bias, norm_gain, norm_offset;
  };
  std::vector<LayerParameters> layer_parameters() const;
  OutputActivation output_activation() const { return activation_; }

  // What forward() and backward() compute their matrix products in (fp32 by default); a copy of
  // the net keeps it. Throws std::invalid_argument for kBf16 where bf16_supported() is false.
  void set_precision(Precision precision);
  Precision precision() const { return precision_; }

 private:
  struct Layer {
    int in, out;
    std::size_t offset;  // of W in the flat vector; b follows W
    bool normed;         // layer norm on this (hidden) layer: gains and offsets follow b
  };
  // A view of part of a flat vector (parameters or gradients), read only if that vector is const.
  template <class Flat, class Part>
  using MapOf = Eigen::Map<std::conditional_t<std::is_const_v<Flat>, const Part, Part>>;
  // Whether the parameters may have been written since the kept rounded weights were made: set by
  // the mutable parameters(), which the threads of an update call at once (hence an atomic; the
  // update's barriers order it against the next products).
  class ChangeFlag {
   public:
    ChangeFlag() = default;
    ChangeFlag(const ChangeFlag& other) : set_(other.is_set()) {}
    ChangeFlag& operator=(const ChangeFlag& other) {
      set_.store(other.is_set(), std::memory_order_relaxed);
      return *this;
    }
    void set() { set_.store(true, std::memory_order_relaxed); }
    bool is_set() const { return set_.load(std::memory_order_relaxed); }
    void clear() { set_.store(false, std::memory_order_relaxed); }

   private:
    std::atomic<bool> set_{true};
  };
  struct RoundedWeights {
    std::vector<std::uint16_t> values;  // gemm.h's round_bf16_left layout
    bool current = false;               // made from the parameters as they are
  };

  std::size_t size() const { return static_cast<std::size_t>(parameters_.size()); }
  // Layer `layer`'s parts in a flat vector (Flat: Eigen::VectorXf, const or not): W, then b, then
  // a normed layer's gains and offsets.
  template <class Flat> static MapOf<Flat, Eigen::MatrixXf> weights(Flat& flat, const Layer& layer) {
    return {flat.data() + layer.offset, layer.out, layer.in};
  }
  template <class Flat> static MapOf<Flat, Eigen::VectorXf> bias(Flat& flat, const Layer& layer) {
    return vector_part(flat, layer, 0);
  }
  template <class Flat> static MapOf<Flat, Eigen::VectorXf> norm_gain(Flat& flat, const Layer& layer) {
    return vector_part(flat, layer, 1);
  }
  template <class Flat> static MapOf<Flat, Eigen::VectorXf> norm_offset(Flat& flat, const Layer& layer) {
    return vector_part(flat, layer, 2);
  }
  // The layer's out values after W and `after` vectors of out values (0: b).
  template <class Flat>
  static MapOf<Flat, Eigen::VectorXf> vector_part(Flat& flat, const Layer& layer, std::size_t after) {
    const auto out = static_cast<std::size_t>(layer.out);
    return {flat.data() + layer.offset + (static_cast<std::size_t>(layer.in) + after) * out, layer.out};
  }
  // Throws std::invalid_argument unless `source` has this net's layers and output activation.
  void require_same_layers(const Mlp& source, const char* caller) const;
  // Layer l's kept weights rounded for its forward product (or, transposed, its input gradient's)
  // at batch n, made now if not current; nullptr (the product rounds them) unless that product
  // takes its left operand rounded and this net keeps them, and for another source.
  const std::uint16_t* rounded_weights(const Mlp& source, std::size_t l, bool transposed, Eigen::Index n);
  // On entry delta holds d loss / d (layer norm output); on exit d loss / d pre-activation.
  // parameter_gradients: empty for backward_input (gradients() left alone), else what to do with them.
  void layer_norm_backward(const Mlp& source, std::size_t l, Eigen::MatrixXf& delta,
                           std::optional<Gradients> parameter_gradients);
  void backpropagate(const Mlp& source, const Eigen::Ref<const Eigen::MatrixXf>& grad_out, Eigen::MatrixXf* grad_in,
                     std::optional<Gradients> parameter_gradients);
  // `buffer`, grown to hold the rounded right operand (k x n) of a bf16 product m x k times k x n,
  // if this net's products are bf16 and that one rounds its operands; else nullptr.
  std::uint16_t* rounded_buffer(std::vector<std::uint16_t>& buffer, Eigen::Index m, Eigen::Index n,
                                Eigen::Index k) const;

  std::vector<Layer> layers_;
  OutputActivation activation_;
  Precision precision_ = Precision::kFp32;
  // Eigen::VectorXf rather than std::vector: its aligned storage gives every copy of a net the
  // same data alignment in Eigen's kernels, so equal parameters give bit-identical outputs.
  Eigen::VectorXf parameters_;
  Eigen::VectorXf gradients_;
  std::vector<Eigen::MatrixXf> activations_;  // [0] the input, [l + 1] layer l's output
  std::vector<Eigen::MatrixXf> deltas_;       // [l] d loss / d pre-activation of layer l
  // With kBf16: activations_[l] and deltas_[l] rounded to bf16 as they are written, for the
  // products that take them next (the next layer's, the input gradient's; gemm.h's b_rounded).
  std::vector<std::vector<std::uint16_t>> rounded_activations_, rounded_deltas_;
  // The kept rounded weights ([l][0] forward, [l][1] transposed), with keep_rounded_weights.
  std::vector<std::array<RoundedWeights, 2>> rounded_weights_;
  bool keep_rounded_weights_ = false;
  ChangeFlag parameters_changed_;
  // Layer norm caches, for normed layers only: the normalised pre-activation and 1 / stddev
  // per sample; row_ is scratch for the per-sample means of the backward pass.
  std::vector<Eigen::MatrixXf> normalized_;
  std::vector<Eigen::RowVectorXf> inv_std_;
  Eigen::RowVectorXf row_;
};

}  // namespace tdaher::learner
