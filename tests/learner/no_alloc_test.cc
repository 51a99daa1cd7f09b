// Built with EIGEN_RUNTIME_NO_MALLOC and assertions on: any Eigen heap allocation made while
// set_is_malloc_allowed(false) aborts this binary with "heap allocation is forbidden". The
// sizes stay small so that Eigen's GEMM packing space fits its stack-allocation limit.
#include <gtest/gtest.h>

#include <vector>

#include "tdaher/learner/ddpg.h"
#include "tdaher/learner/mlp.h"
#include "tdaher/learner/policy.h"
#include "test_data.h"

namespace tdaher::learner {
namespace {

// Forbids Eigen heap allocation for its lifetime.
class NoEigenMalloc {
 public:
  NoEigenMalloc() { Eigen::internal::set_is_malloc_allowed(false); }
  ~NoEigenMalloc() { Eigen::internal::set_is_malloc_allowed(true); }
};

void mlp_forward_and_backward_once_warm(HiddenNorm norm) {
  Mlp net(9, {32, 32}, 3, OutputActivation::kTanh, 1, norm);
  const Eigen::MatrixXf x = testing::uniform_matrix(9, 16, 1.0f, 1);
  const Eigen::MatrixXf grad_out = testing::uniform_matrix(3, 16, 1.0f, 2);
  Eigen::MatrixXf grad_in;
  net.forward(x);
  net.backward(grad_out, &grad_in);
  const NoEigenMalloc guard;
  net.zero_grad();
  net.forward(x);
  net.backward(grad_out, &grad_in);
  net.backward_input(grad_out, grad_in);
}

TEST(LearnerNoAllocTest, MlpForwardAndBackwardOnceWarm) {
  mlp_forward_and_backward_once_warm(HiddenNorm::kNone);
  SUCCEED();
}

TEST(LearnerNoAllocTest, LayerNormMlpForwardAndBackwardOnceWarm) {
  mlp_forward_and_backward_once_warm(HiddenNorm::kLayerNorm);
  SUCCEED();
}

void ddpg_update_and_policy_act_once_warm(int threads) {
  DdpgConfig c;
  c.obs_dim = 10, c.goal_dim = 3, c.action_dim = 4, c.hidden = 32, c.layers = 3, c.threads = threads;
  Ddpg ddpg(c);
  const TransitionBatch batch = testing::random_batch(c, 16, 3);
  ddpg.update_normalizers(batch.o.data(), batch.g.data(), batch.size);
  std::vector<float> u(static_cast<std::size_t>(batch.size * c.action_dim));
  ddpg.act(batch.o.data(), batch.g.data(), batch.size, u.data());
  ddpg.update(batch);
  Policy policy(c, ddpg.policy_parameters());
  policy.act(batch.o.data(), batch.g.data(), batch.size, u.data());
  const NoEigenMalloc guard;
  ddpg.update(batch);
  ddpg.update_target();
  policy.act(batch.o.data(), batch.g.data(), batch.size, u.data());
  // Ddpg::act shares the actor's buffers with the first slice of an update, which with more
  // than one thread has fewer rows than the batch: each switch resizes them.
  if (threads == 1) ddpg.act(batch.o.data(), batch.g.data(), batch.size, u.data());
}

TEST(LearnerNoAllocTest, DdpgUpdateAndPolicyActOnceWarm) {
  ddpg_update_and_policy_act_once_warm(1);
  SUCCEED();
}

// With learner threads each slice's nets and buffers are kept too (the slices' copies of the
// nets take the parameters in place).
TEST(LearnerNoAllocTest, DdpgUpdateWithThreeLearnerThreadsOnceWarm) {
  ddpg_update_and_policy_act_once_warm(3);
  SUCCEED();
}

// Two threads split the update by pass: the actor pass's copies of the critics are kept too.
TEST(LearnerNoAllocTest, DdpgUpdateWithTwoLearnerThreadsOnceWarm) {
  ddpg_update_and_policy_act_once_warm(2);
  SUCCEED();
}

void ensemble_with_a_delayed_actor_once_warm(int threads) {
  DdpgConfig c;
  c.obs_dim = 10, c.goal_dim = 3, c.action_dim = 4, c.hidden = 32, c.layers = 3;
  c.critics = 4, c.target_critics = 2, c.actor_every = 2;
  c.threads = threads;
  Ddpg ddpg(c);
  const TransitionBatch batch = testing::random_batch(c, 16, 3);
  ddpg.update_normalizers(batch.o.data(), batch.g.data(), batch.size);
  std::vector<int> drawn(4, 0);
  for (std::int64_t u = 1; u <= 10; ++u) {
    for (int k : ddpg.target_critics_of(u)) drawn[static_cast<std::size_t>(k)] = 1;
    ddpg.update(batch);
  }
  ASSERT_EQ(drawn, std::vector<int>(4, 1)) << "10 warm updates draw every target critic";
  const NoEigenMalloc guard;
  EXPECT_FALSE(ddpg.update(batch).actor_stepped);
  EXPECT_TRUE(ddpg.update(batch).actor_stepped);
  ddpg.update_target();
}

// An ensemble's updates (other targets drawn each time) and a delayed actor's critics-only and
// actor updates, once each kind has run and every target net has been drawn (a target net's
// first forward pass sizes its buffers). On one thread and on three: with an even thread count
// the actor's updates take half as many slices as the critics-only ones (Ddpg::update), so the
// slices' buffers are resized at each switch between the two kinds.
TEST(LearnerNoAllocTest, EnsembleWithADelayedActorOnceWarm) {
  for (const int threads : {1, 3}) {
    SCOPED_TRACE(std::to_string(threads) + " threads");
    ensemble_with_a_delayed_actor_once_warm(threads);
  }
}

}  // namespace
}  // namespace tdaher::learner
