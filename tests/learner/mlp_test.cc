#include "tdaher/learner/mlp.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdlib>
#include <fstream>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include "gradient_check.h"
#include "test_data.h"

namespace tdaher::learner {
namespace {

using testing::uniform;
using testing::uniform_matrix;

// loss = sum(weights .* net(x)), so d loss / d output = weights. Summed in double so that the
// finite differences see only the net's own float rounding.
double weighted_output(Mlp& net, const Eigen::MatrixXf& x, const Eigen::MatrixXf& weights) {
  return (net.forward(x).cast<double>().array() * weights.cast<double>().array()).sum();
}

// A small net with non-zero biases (and layer-norm gains and offsets) so every parameter's
// gradient is exercised.
Mlp small_net(OutputActivation activation, HiddenNorm norm = HiddenNorm::kNone) {
  Mlp net(4, {6, 5}, 3, activation, 7, norm);
  net.set_parameters(uniform(static_cast<std::size_t>(net.num_parameters()), -0.8f, 0.8f, 11));
  return net;
}

class MlpGradientTest : public ::testing::TestWithParam<std::tuple<OutputActivation, HiddenNorm>> {
 protected:
  Mlp net() const { return small_net(std::get<0>(GetParam()), std::get<1>(GetParam())); }
};

TEST_P(MlpGradientTest, ParameterGradientsMatchCentralDifferences) {
  Mlp net = this->net();
  const Eigen::MatrixXf x = uniform_matrix(4, 5, 1.5f, 1);
  const Eigen::MatrixXf weights = uniform_matrix(3, 5, 1.0f, 2);
  net.zero_grad();
  net.forward(x);
  net.backward(weights, nullptr);
  const std::vector<float> analytic(net.gradients().begin(), net.gradients().end());
  testing::expect_gradient_matches(
      analytic, net.parameters(), [&] { return weighted_output(net, x, weights); }, 1e-3, 1e-2, "parameter");
}

TEST_P(MlpGradientTest, InputGradientsMatchCentralDifferences) {
  Mlp net = this->net();
  Eigen::MatrixXf x = uniform_matrix(4, 5, 1.5f, 3);
  const Eigen::MatrixXf weights = uniform_matrix(3, 5, 1.0f, 4);
  net.forward(x);
  Eigen::MatrixXf grad_in;
  net.backward(weights, &grad_in);
  ASSERT_EQ(grad_in.rows(), 4);
  ASSERT_EQ(grad_in.cols(), 5);
  testing::expect_gradient_matches(
      std::span<const float>(grad_in.data(), static_cast<std::size_t>(grad_in.size())),
      std::span<float>(x.data(), static_cast<std::size_t>(x.size())), [&] { return weighted_output(net, x, weights); },
      1e-3, 1e-2, "input");
}

INSTANTIATE_TEST_SUITE_P(OutputsAndNorms, MlpGradientTest,
                         ::testing::Combine(::testing::Values(OutputActivation::kIdentity, OutputActivation::kTanh),
                                            ::testing::Values(HiddenNorm::kNone, HiddenNorm::kLayerNorm)),
                         [](const auto& param_info) {
                           return std::string(std::get<0>(param_info.param) == OutputActivation::kTanh ? "Tanh"
                                                                                                       : "Identity") +
                                  (std::get<1>(param_info.param) == HiddenNorm::kLayerNorm ? "LayerNorm" : "");
                         });

TEST(MlpTest, LayerNormAddsUnitGainsAndZeroOffsetsAfterEachHiddenBias) {
  Mlp net(2, {3}, 1, OutputActivation::kIdentity, 0, HiddenNorm::kLayerNorm);
  ASSERT_EQ(net.num_parameters(), 2 * 3 + 3 + 3 + 3 + 3 * 1 + 1);  // no norm on the output layer
  const std::span<const float> p = net.parameters();
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(p[9 + i], 1.0f);   // gain
    EXPECT_EQ(p[12 + i], 0.0f);  // offset
  }
}

// Each sample's hidden pre-activations are standardised, so scaling a layer's weights and bias
// by a positive factor leaves the output unchanged (up to the variance epsilon).
TEST(MlpTest, LayerNormMakesTheOutputInvariantToTheScaleOfAHiddenLayer) {
  Mlp net = small_net(OutputActivation::kIdentity, HiddenNorm::kLayerNorm);
  const Eigen::MatrixXf x = uniform_matrix(4, 8, 1.5f, 12);
  const Eigen::MatrixXf before = net.forward(x);
  std::vector<float> scaled(net.parameters().begin(), net.parameters().end());
  for (int i = 0; i < (4 + 1) * 6; ++i) scaled[static_cast<std::size_t>(i)] *= 10.0f;  // W0 and b0
  net.set_parameters(scaled);
  EXPECT_LT((net.forward(x) - before).cwiseAbs().maxCoeff(), 1e-4f);
  Mlp plain = small_net(OutputActivation::kIdentity);
  const Eigen::MatrixXf plain_before = plain.forward(x);
  std::vector<float> plain_scaled(plain.parameters().begin(), plain.parameters().end());
  for (int i = 0; i < (4 + 1) * 6; ++i) plain_scaled[static_cast<std::size_t>(i)] *= 10.0f;
  plain.set_parameters(plain_scaled);
  EXPECT_GT((plain.forward(x) - plain_before).cwiseAbs().maxCoeff(), 1e-2f);
}

TEST(MlpTest, BackwardAccumulatesUntilZeroGrad) {
  Mlp net = small_net(OutputActivation::kTanh);
  const Eigen::MatrixXf x = uniform_matrix(4, 3, 1.0f, 5);
  const Eigen::MatrixXf weights = uniform_matrix(3, 3, 1.0f, 6);
  net.zero_grad();
  net.forward(x);
  net.backward(weights, nullptr);
  const std::vector<float> once(net.gradients().begin(), net.gradients().end());
  net.forward(x);
  net.backward(weights, nullptr);
  for (std::size_t i = 0; i < once.size(); ++i) EXPECT_FLOAT_EQ(net.gradients()[i], 2 * once[i]);
  net.zero_grad();
  for (float g : net.gradients()) EXPECT_EQ(g, 0.0f);
}

// kReplace is zero_grad() then kAdd, bit for bit, whatever gradients() held before (the update's
// way, without the pass that zeroes them), with and without layer norm.
TEST(MlpTest, BackwardReplacingGradientsEqualsZeroGradThenAdding) {
  for (const HiddenNorm norm : {HiddenNorm::kNone, HiddenNorm::kLayerNorm}) {
    Mlp net(4, {16, 16}, 3, OutputActivation::kTanh, 3, norm);
    const Eigen::MatrixXf x = uniform_matrix(4, 5, 1.0f, 11);
    const Eigen::MatrixXf weights = uniform_matrix(3, 5, 1.0f, 12);
    net.zero_grad();
    net.forward(x);
    Eigen::MatrixXf added, replaced;
    net.backward(weights, &added);
    const std::vector<float> expected(net.gradients().begin(), net.gradients().end());
    for (float& g : net.gradients()) g = 7.0f;  // stale gradients that kReplace must overwrite
    net.backward(weights, &replaced, Mlp::Gradients::kReplace);
    EXPECT_EQ(std::vector<float>(net.gradients().begin(), net.gradients().end()), expected);
    EXPECT_EQ(added, replaced);
  }
}

TEST(MlpTest, BackwardInputGivesTheSameInputGradientAndLeavesGradientsAlone) {
  Mlp net = small_net(OutputActivation::kIdentity);
  const Eigen::MatrixXf x = uniform_matrix(4, 3, 1.0f, 7);
  const Eigen::MatrixXf weights = uniform_matrix(3, 3, 1.0f, 8);
  net.zero_grad();
  net.forward(x);
  Eigen::MatrixXf full, input_only;
  net.backward(weights, &full);
  const std::vector<float> gradients(net.gradients().begin(), net.gradients().end());
  net.backward_input(weights, input_only);
  EXPECT_EQ(full, input_only);
  EXPECT_EQ(std::vector<float>(net.gradients().begin(), net.gradients().end()), gradients);
}

TEST(MlpTest, TanhOutputIsBoundedAndIdentityIsNot) {
  const Eigen::MatrixXf x = uniform_matrix(4, 64, 100.0f, 9);
  Mlp tanh_net(4, {16, 16}, 3, OutputActivation::kTanh, 1);
  Mlp linear_net(4, {16, 16}, 3, OutputActivation::kIdentity, 1);
  const Eigen::MatrixXf& bounded = tanh_net.forward(x);
  EXPECT_LE(bounded.cwiseAbs().maxCoeff(), 1.0f);
  EXPECT_GT(bounded.cwiseAbs().maxCoeff(), 0.99f);  // saturated, not merely small
  EXPECT_GT(linear_net.forward(x).cwiseAbs().maxCoeff(), 1.0f);
}

// parameter_count is what a built net holds, so that Policy can size a broadcast without building
// (and randomly initialising) one.
TEST(MlpTest, ParameterCountIsTheBuiltNetsWithoutBuildingIt) {
  for (const HiddenNorm norm : {HiddenNorm::kNone, HiddenNorm::kLayerNorm}) {
    for (const std::vector<int>& hidden : {std::vector<int>{}, {3}, {256, 256, 256}, {5, 7}}) {
      const Mlp net(28, hidden, 4, OutputActivation::kTanh, 1, norm);
      EXPECT_EQ(Mlp::parameter_count(28, hidden, 4, norm), static_cast<std::size_t>(net.num_parameters()))
          << hidden.size() << " hidden layers";
    }
  }
  EXPECT_THROW((void)Mlp::parameter_count(28, {0}, 4), std::invalid_argument);
}

TEST(MlpTest, FlatLayoutIsEachLayersColumnMajorWeightsThenBias) {
  Mlp net(2, {3}, 1, OutputActivation::kIdentity, 0);
  ASSERT_EQ(net.num_parameters(), 2 * 3 + 3 + 3 * 1 + 1);
  const std::vector<float> flat = {1,    2,  3,   4, 5, 6,  // W0 (3 x 2), column-major
                                   -100, 0,  1,             // b0: the first unit stays off
                                   1,    10, 100,           // W1 (1 x 3)
                                   0.5f};                   // b1
  net.set_parameters(flat);
  const Eigen::Vector2f x(1, -1);
  // Hidden pre-activations W0 x + b0 = (1 - 4 - 100, 2 - 5, 3 - 6 + 1) -> ReLU -> (0, 0, 0).
  EXPECT_FLOAT_EQ(net.forward(x)(0, 0), 0.5f);
  const Eigen::Vector2f y(2, 1);
  // (2 + 4 - 100, 4 + 5, 6 + 6 + 1) -> (0, 9, 13) -> 10 * 9 + 100 * 13 + 0.5.
  EXPECT_FLOAT_EQ(net.forward(y)(0, 0), 1390.5f);
}

TEST(MlpTest, ParametersRoundTripThroughTheFlatVector) {
  Mlp source(5, {8, 8}, 2, OutputActivation::kTanh, 1);
  Mlp copy(5, {8, 8}, 2, OutputActivation::kTanh, 2);
  const Eigen::MatrixXf x = uniform_matrix(5, 4, 1.0f, 10);
  const Eigen::MatrixXf before = copy.forward(x);
  copy.set_parameters(source.parameters());
  EXPECT_NE(copy.forward(x), before);
  EXPECT_EQ(copy.forward(x), source.forward(x));
  EXPECT_THROW(copy.set_parameters(std::vector<float>(3)), std::invalid_argument);
}

TEST(MlpTest, GlorotUniformWeightsZeroBiasesReproducibleBySeed) {
  Mlp net(60, {40}, 20, OutputActivation::kIdentity, 3);
  const std::span<const float> p = net.parameters();
  const float limit0 = std::sqrt(6.0f / (60 + 40));
  const Eigen::Map<const Eigen::ArrayXf> w0(p.data(), 60 * 40);
  const Eigen::Map<const Eigen::ArrayXf> b0(p.data() + 60 * 40, 40);
  EXPECT_LE(w0.abs().maxCoeff(), limit0);
  // U(-a, a) has variance a^2 / 3; 2400 samples pin it to a few percent.
  EXPECT_NEAR(w0.square().mean(), limit0 * limit0 / 3, 0.1 * limit0 * limit0 / 3);
  EXPECT_EQ(b0.abs().maxCoeff(), 0.0f);
  const float limit1 = std::sqrt(6.0f / (40 + 20));
  const Eigen::Map<const Eigen::ArrayXf> w1(p.data() + 60 * 40 + 40, 40 * 20);
  EXPECT_LE(w1.abs().maxCoeff(), limit1);
  EXPECT_GT(w1.abs().maxCoeff(), 0.9f * limit1);

  Mlp same(60, {40}, 20, OutputActivation::kIdentity, 3);
  Mlp other(60, {40}, 20, OutputActivation::kIdentity, 4);
  const std::vector<float> flat(p.begin(), p.end());
  EXPECT_EQ(std::vector<float>(same.parameters().begin(), same.parameters().end()), flat);
  EXPECT_NE(std::vector<float>(other.parameters().begin(), other.parameters().end()), flat);
}

TEST(MlpTest, RejectsMismatchedShapes) {
  Mlp net(3, {4}, 2, OutputActivation::kIdentity, 0);
  EXPECT_THROW(net.forward(Eigen::MatrixXf::Zero(4, 2)), std::invalid_argument);
  net.forward(Eigen::MatrixXf::Zero(3, 2));
  EXPECT_THROW(net.backward(Eigen::MatrixXf::Zero(2, 3), nullptr), std::invalid_argument);
  EXPECT_THROW(Mlp(3, {0}, 2, OutputActivation::kIdentity, 0), std::invalid_argument);
}

// Precision::kBf16: each product's operands rounded to bfloat16 (round to nearest even), summed in
// fp32. A net without hidden layers is one product each way, so its results can be checked
// against that definition, computed in double: forward W x (k = 27, odd: a zero pair partner),
// the weight gradient delta x^T (k = the batch, 33) and the input gradient W^T delta (k = 20).
Eigen::MatrixXd rounded_to_bf16(const Eigen::MatrixXf& m) {
  return m.unaryExpr([](float v) { return static_cast<double>(static_cast<float>(Eigen::bfloat16(v))); });
}

void expect_near_fp32_sum(const Eigen::MatrixXf& actual, const Eigen::MatrixXd& a, const Eigen::MatrixXd& b,
                          const Eigen::VectorXd& add, const char* what) {
  const Eigen::MatrixXd expected = (a * b).colwise() + add;
  const Eigen::MatrixXd scale = a.cwiseAbs() * b.cwiseAbs();  // what fp32 rounding can be relative to
  ASSERT_EQ(actual.rows(), expected.rows());
  ASSERT_EQ(actual.cols(), expected.cols());
  for (Eigen::Index j = 0; j < expected.cols(); ++j) {
    for (Eigen::Index i = 0; i < expected.rows(); ++i) {
      ASSERT_NEAR(actual(i, j), expected(i, j), 1e-6 * scale(i, j) + 1e-7) << what << " (" << i << ", " << j << ")";
    }
  }
}

TEST(MlpBf16Test, ProductsAreFp32SumsOfOperandsRoundedToBf16) {
  if (!bf16_supported()) GTEST_SKIP() << "no bf16 products here (libxsmm build on an AVX-512 CPU)";
  Mlp net(27, {}, 20, OutputActivation::kIdentity, 3);
  net.set_parameters(uniform(static_cast<std::size_t>(net.num_parameters()), -0.8f, 0.8f, 4));
  net.set_precision(Precision::kBf16);
  const Mlp::LayerParameters layer = net.layer_parameters().front();
  const Eigen::MatrixXf w = Eigen::Map<const Eigen::MatrixXf>(layer.weights.data(), 20, 27);
  const Eigen::VectorXd b = Eigen::Map<const Eigen::VectorXf>(layer.bias.data(), 20).cast<double>();
  const Eigen::MatrixXf x = uniform_matrix(27, 33, 1.5f, 5);
  const Eigen::MatrixXf delta = uniform_matrix(20, 33, 1.0f, 6);

  expect_near_fp32_sum(net.forward(x), rounded_to_bf16(w), rounded_to_bf16(x), b, "forward");
  Eigen::MatrixXf grad_in;
  net.backward(delta, &grad_in, Mlp::Gradients::kReplace);
  expect_near_fp32_sum(grad_in, rounded_to_bf16(w).transpose(), rounded_to_bf16(delta), Eigen::VectorXd::Zero(27),
                       "input gradient");
  const Eigen::MatrixXf grad_w = Eigen::Map<const Eigen::MatrixXf>(net.gradients().data(), 20, 27);
  expect_near_fp32_sum(grad_w, rounded_to_bf16(delta), rounded_to_bf16(x).transpose(), Eigen::VectorXd::Zero(20),
                       "weight gradient");
  // kAdd sums into the gradients already there (beta = 1 in the bf16 kernel).
  net.forward(x);
  net.backward(delta, nullptr, Mlp::Gradients::kAdd);
  const Eigen::MatrixXf twice = Eigen::Map<const Eigen::MatrixXf>(net.gradients().data(), 20, 27);
  EXPECT_TRUE(twice.isApprox(2 * grad_w, 1e-6f));
}

// Through 3 hidden ReLU layers of 256, bf16 products keep the outputs within about 2^-8 of the fp32
// net's, and they are not the fp32 results. The gradients move further: a unit whose
// pre-activation the rounding carries across 0 (about 0.25 % of them) switches its ReLU off or
// on, which moves the input gradient by about 2.5 % per layer (measured: 0.2 % without hidden
// layers, 2.7 %, 4.8 %, 7.4 % with 1, 2, 3).
TEST(MlpBf16Test, ADeepNetStaysCloseToItsFp32Self) {
  if (!bf16_supported()) GTEST_SKIP() << "no bf16 products here (libxsmm build on an AVX-512 CPU)";
  Mlp fp32(32, {256, 256, 256}, 4, OutputActivation::kTanh, 8);
  Mlp bf16 = fp32;
  bf16.set_precision(Precision::kBf16);
  const Eigen::MatrixXf x = uniform_matrix(32, 128, 1.0f, 9);
  const Eigen::MatrixXf grad_out = uniform_matrix(4, 128, 1.0f, 10);
  const Eigen::MatrixXf y32 = fp32.forward(x), y16 = bf16.forward(x);
  EXPECT_LT((y16 - y32).norm() / y32.norm(), 2e-2);
  EXPECT_GT((y16 - y32).norm(), 0.0f);
  Eigen::MatrixXf in32, in16;
  fp32.backward(grad_out, &in32, Mlp::Gradients::kReplace);
  bf16.backward(grad_out, &in16, Mlp::Gradients::kReplace);
  EXPECT_LT((in16 - in32).norm() / in32.norm(), 0.12);
  const Eigen::Map<const Eigen::VectorXf> g32(fp32.gradients().data(), fp32.num_parameters());
  const Eigen::Map<const Eigen::VectorXf> g16(bf16.gradients().data(), bf16.num_parameters());
  EXPECT_LT((g16 - g32).norm() / g32.norm(), 0.08);
  EXPECT_EQ(bf16.precision(), Precision::kBf16);
  EXPECT_EQ(Mlp(bf16).precision(), Precision::kBf16);  // a copy keeps it
}

// Everything a forward and a full backward of `net` give, for exact comparisons.
struct Passes {
  Eigen::MatrixXf output, grad_in;
  std::vector<float> gradients;
};
Passes passes(Mlp& net, const Eigen::MatrixXf& x, const Eigen::MatrixXf& grad_out) {
  Passes p;
  p.output = net.forward(x);
  net.backward(grad_out, &p.grad_in, Mlp::Gradients::kReplace);
  p.gradients.assign(net.gradients().begin(), net.gradients().end());
  return p;
}
void expect_same_bits(const Passes& a, const Passes& b, const char* what) {
  EXPECT_TRUE(a.output.cwiseEqual(b.output).all()) << what << ": output";
  EXPECT_TRUE(a.grad_in.cwiseEqual(b.grad_in).all()) << what << ": input gradient";
  EXPECT_EQ(a.gradients, b.gradients) << what << ": parameter gradients";
}

// Kept rounded weights (Ddpg's target nets) are the products' own roundings of the weights as
// they are: when first used, on later uses, and after a change through parameters() (rounded again
// at the next use). Odd widths give pair partners and the scalar tails, 64 and 96 the vector loops.
TEST(MlpBf16Test, KeptRoundedWeightsGiveTheBitsOfWeightsRoundedByEachProduct) {
  if (!bf16_supported()) GTEST_SKIP() << "no bf16 products here (libxsmm build on an AVX-512 CPU)";
  Mlp plain(27, {64, 33, 96}, 5, OutputActivation::kTanh, 3);
  plain.set_precision(Precision::kBf16);
  Mlp kept = plain;
  kept.keep_rounded_weights(true);
  const Eigen::MatrixXf x = uniform_matrix(27, 40, 1.0f, 5), grad_out = uniform_matrix(5, 40, 1.0f, 6);
  expect_same_bits(passes(kept, x, grad_out), passes(plain, x, grad_out), "as built");
  expect_same_bits(passes(kept, x, grad_out), passes(plain, x, grad_out), "used again");

  for (float& v : kept.parameters()) v *= 0.5f;
  for (float& v : plain.parameters()) v *= 0.5f;
  expect_same_bits(passes(kept, x, grad_out), passes(plain, x, grad_out), "changed through parameters()");
}

// forward_through computes with another net's parameters in this net's buffers: the other net's
// own results, bit for bit, and that net left as it was.
TEST(MlpTest, ANetComputesThroughAnotherNetsParametersAsThatNetDoes) {
  for (const bool bf16 : {false, true}) {
    if (bf16 && !bf16_supported()) continue;
    Mlp source(27, {64, 33}, 1, OutputActivation::kIdentity, 3, HiddenNorm::kLayerNorm);
    source.set_parameters(uniform(static_cast<std::size_t>(source.num_parameters()), -0.5f, 0.5f, 4));
    Mlp worker(27, {64, 33}, 1, OutputActivation::kIdentity, 9, HiddenNorm::kLayerNorm);
    if (bf16) source.set_precision(Precision::kBf16), worker.set_precision(Precision::kBf16);
    const std::vector<float> before(source.parameters().begin(), source.parameters().end());
    const Eigen::MatrixXf x = uniform_matrix(27, 40, 1.0f, 5), grad_out = uniform_matrix(1, 40, 1.0f, 6);
    const Eigen::MatrixXf through = worker.forward_through(source, x);
    Eigen::MatrixXf through_in;
    worker.backward_input_through(source, grad_out, through_in);
    Eigen::MatrixXf own_in;
    EXPECT_TRUE(source.forward(x).cwiseEqual(through).all()) << "bf16 " << bf16;
    source.backward_input(grad_out, own_in);
    EXPECT_TRUE(own_in.cwiseEqual(through_in).all()) << "bf16 " << bf16;
    EXPECT_EQ(std::vector<float>(source.parameters().begin(), source.parameters().end()), before);
  }
  Mlp worker(27, {64, 33}, 1, OutputActivation::kIdentity, 9);
  const Mlp other(27, {64, 32}, 1, OutputActivation::kIdentity, 9);
  EXPECT_THROW(worker.forward_through(other, Eigen::MatrixXf::Zero(27, 4)), std::invalid_argument);
}

TEST(MlpBf16Test, WithoutBf16ProductsSettingItSaysWhatItNeeds) {
  if (bf16_supported()) GTEST_SKIP() << "this build and CPU have bf16 products";
  Mlp net(4, {8}, 2, OutputActivation::kIdentity, 1);
  try {
    net.set_precision(Precision::kBf16);
    FAIL() << "set_precision(kBf16) did not throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("AVX-512"), std::string::npos) << e.what();
  }
  EXPECT_EQ(net.precision(), Precision::kFp32);
}

// libxsmm's initialisation sets OMP_PROC_BIND=TRUE in the environment where it is unset, which
// every process started from ours would inherit (a distributed run's nodes got their OpenMP
// threads bound to one core). /proc/self/environ holds the environment as the process started.
TEST(MlpBf16Test, TheMatrixProductsLeaveTheEnvironmentAsItStarted) {
  std::ifstream start_env("/proc/self/environ");
  std::string entry, at_start;
  bool set_at_start = false;
  while (std::getline(start_env, entry, '\0')) {
    if (entry.rfind("OMP_PROC_BIND=", 0) == 0) set_at_start = true, at_start = entry.substr(14);
  }
  Mlp net(32, {64}, 4, OutputActivation::kTanh, 1);
  const Eigen::MatrixXf x = uniform_matrix(32, 16, 1.0f, 2);
  net.forward(x);
  if (bf16_supported()) {
    net.set_precision(Precision::kBf16);
    net.forward(x);
  }
  const char* now = std::getenv("OMP_PROC_BIND");
  EXPECT_EQ(now != nullptr, set_at_start) << (now ? now : "(unset)");
  if (now != nullptr && set_at_start) {
    EXPECT_EQ(std::string(now), at_start);
  }
}

TEST(PrecisionTest, TheConfigsNamesAreKnownAndAnUnknownNameIsRefused) {
  EXPECT_EQ(precision_from_name("fp32"), Precision::kFp32);
  EXPECT_EQ(precision_from_name("bf16"), Precision::kBf16);
  EXPECT_THROW(precision_from_name("fp16"), std::invalid_argument);
}

}  // namespace
}  // namespace tdaher::learner
