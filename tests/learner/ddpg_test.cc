#include "tdaher/learner/ddpg.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "tdaher/learner/policy.h"
#include "tdaher/util/crc32.h"
#include "gradient_check.h"
#include "test_data.h"

namespace tdaher::learner {
namespace {

using testing::random_batch;
using testing::uniform;

DdpgConfig small_config() {
  DdpgConfig c;
  c.obs_dim = 5, c.goal_dim = 2, c.action_dim = 2, c.hidden = 32, c.layers = 2, c.seed = 3;
  return c;
}

std::vector<float> params(const Mlp& net) { return {net.parameters().begin(), net.parameters().end()}; }

Eigen::Map<const Eigen::MatrixXf> columns(const std::vector<float>& rows, int dim) {
  return {rows.data(), dim, static_cast<Eigen::Index>(rows.size()) / dim};
}

// Gives the normalisers statistics far from the identity (means 0.3, stddevs about 0.1), so
// that normalised batch values also reach the ±norm_clip bounds.
void feed_normalizers(Ddpg& ddpg) {
  const DdpgConfig& c = ddpg.config();
  std::vector<float> o = uniform(200 * static_cast<std::size_t>(c.obs_dim), 0.1f, 0.5f, 77);
  std::vector<float> g = uniform(200 * static_cast<std::size_t>(c.goal_dim), 0.1f, 0.5f, 78);
  ddpg.update_normalizers(o.data(), g.data(), 200);
}

// [o_norm; g_norm; room for the action] as the learner must build it: clip, then normalise.
Eigen::MatrixXf critic_input(const Ddpg& ddpg, const std::vector<float>& o, const std::vector<float>& g) {
  const DdpgConfig& c = ddpg.config();
  const Eigen::Index n = static_cast<Eigen::Index>(g.size()) / c.goal_dim;
  Eigen::MatrixXf x(c.obs_dim + c.goal_dim + c.action_dim, n);
  x.topRows(c.obs_dim) = columns(o, c.obs_dim).cwiseMax(-c.clip_obs).cwiseMin(c.clip_obs);
  x.middleRows(c.obs_dim, c.goal_dim) = columns(g, c.goal_dim).cwiseMax(-c.clip_obs).cwiseMin(c.clip_obs);
  ddpg.obs_normalizer().normalize(x.topRows(c.obs_dim));
  ddpg.goal_normalizer().normalize(x.middleRows(c.obs_dim, c.goal_dim));
  return x;
}

// The baselines HER losses, evaluated on copies of the nets from before the update.
struct Reference {
  const DdpgConfig& c;
  Eigen::MatrixXf x;        // critic input at (o, g); the action rows are filled per loss
  Eigen::MatrixXf actions;  // u / max_u
  Eigen::RowVectorXf y;     // clipped TD targets

  double critic_loss(Mlp& critic) {
    x.bottomRows(c.action_dim) = actions;
    return (critic.forward(x).row(0) - y).cast<double>().squaredNorm() / double(y.size());
  }
  double actor_loss(Mlp& actor, Mlp& critic) {
    const Eigen::MatrixXf pi = actor.forward(x.topRows(c.obs_dim + c.goal_dim));
    x.bottomRows(c.action_dim) = pi;
    return -critic.forward(x).cast<double>().mean() + c.action_l2 * pi.cast<double>().squaredNorm() / double(pi.size());
  }
};

// Central-difference check of a net's applied gradients; float rounding in the forward passes
// puts an absolute error floor on the differences that grows with the gradient's overall size.
template <class Loss> void expect_gradient_matches(const Mlp& trained, Mlp& net, Loss loss, const char* what) {
  const std::span<const float> analytic = trained.gradients();
  float scale = 0;
  for (float g : analytic) scale = std::max(scale, std::abs(g));
  testing::expect_gradient_matches(analytic, net.parameters(), loss, 2e-3 * scale, 1e-2, what);
}

std::vector<float> act(Ddpg& ddpg, const std::vector<float>& o, const std::vector<float>& g) {
  std::vector<float> u(g.size() / static_cast<std::size_t>(ddpg.config().goal_dim) *
                       static_cast<std::size_t>(ddpg.config().action_dim));
  ddpg.act(o.data(), g.data(), static_cast<int>(g.size()) / ddpg.config().goal_dim, u.data());
  return u;
}

std::string checkpoint(const Ddpg& ddpg) {
  std::ostringstream out;
  ddpg.save(out);
  return out.str();
}

// A Ddpg of config c that starts from `start`'s checkpoint.
std::unique_ptr<Ddpg> loaded_copy(const Ddpg& start, const DdpgConfig& c) {
  auto d = std::make_unique<Ddpg>(c);
  std::istringstream in(checkpoint(start));
  d->load(in);
  return d;
}

// The message load() throws for `bytes`, or "" if it does not throw.
std::string load_error(Ddpg& ddpg, const std::string& bytes) {
  std::istringstream in(bytes);
  try {
    ddpg.load(in);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

TEST(DdpgTest, UpdateFollowsBaselinesLossesAndGradientsWithClippedTargets) {
  const DdpgConfig c = small_config();
  Ddpg ddpg(c);
  feed_normalizers(ddpg);
  const int n = 60;
  TransitionBatch batch = random_batch(c, n, 1);
  // Rewards that push targets above 0, below -clip_return, and keep them inside.
  for (int i = 0; i < n; ++i) batch.r[i] = i < 20 ? 10.0f : (i < 40 ? -100.0f : -2.0f);
  Mlp actor = ddpg.actor(), critic = ddpg.critic();
  Mlp target_actor = ddpg.target_actor(), target_critic = ddpg.target_critic();

  Eigen::MatrixXf next = critic_input(ddpg, batch.o2, batch.g);
  next.bottomRows(c.action_dim) = target_actor.forward(next.topRows(c.obs_dim + c.goal_dim));
  const Eigen::RowVectorXf unclipped = columns(batch.r, 1).row(0) + c.gamma * target_critic.forward(next).row(0);
  Reference ref{c, critic_input(ddpg, batch.o, batch.g), columns(batch.u, c.action_dim) / c.max_u,
                unclipped.cwiseMax(-c.clip_return).cwiseMin(0.0f)};
  ASSERT_TRUE((ref.y.head(20).array() == 0.0f).all());
  ASSERT_TRUE((ref.y.segment(20, 20).array() == -c.clip_return).all());
  ASSERT_TRUE((ref.y.tail(20).array() < 0.0f && ref.y.tail(20).array() > -c.clip_return).all());
  const double critic_loss = ref.critic_loss(critic);
  const double q_mean = critic.forward(ref.x).cast<double>().mean();
  const double actor_loss = ref.actor_loss(actor, critic);

  const UpdateStats stats = ddpg.update(batch);
  EXPECT_NEAR(stats.critic_loss, critic_loss, 1e-5 * critic_loss);
  EXPECT_NEAR(stats.actor_loss, actor_loss, 1e-5 * (1 + std::abs(actor_loss)));
  EXPECT_NEAR(stats.q_mean, q_mean, 1e-5 * (1 + std::abs(q_mean)));

  // The gradients the update applied are those of the losses at the pre-update parameters.
  expect_gradient_matches(
      ddpg.critic(), critic, [&] { return ref.critic_loss(critic); }, "critic parameter");
  expect_gradient_matches(
      ddpg.actor(), actor, [&] { return ref.actor_loss(actor, critic); }, "actor parameter");
}

// Clipped double Q: the target takes the smaller of the two target critics' values; each critic
// steps on its own loss against that target; the actor's loss is through the first critic.
TEST(DdpgTest, TwinCriticsLearnFromTheSmallerTargetValue) {
  DdpgConfig c = small_config();
  c.twin_critics = true;
  Ddpg ddpg(c);
  feed_normalizers(ddpg);
  ASSERT_NE(ddpg.critic2(), nullptr);
  EXPECT_NE(params(*ddpg.critic2()), params(ddpg.critic()));  // initialised apart
  const TransitionBatch batch = random_batch(c, 60, 1);
  Mlp actor = ddpg.actor(), critic = ddpg.critic(), critic2 = *ddpg.critic2();
  Mlp target_actor = ddpg.target_actor(), target1 = ddpg.target_critic(), target2 = critic2;  // targets start as copies

  Eigen::MatrixXf next = critic_input(ddpg, batch.o2, batch.g);
  next.bottomRows(c.action_dim) = target_actor.forward(next.topRows(c.obs_dim + c.goal_dim));
  const Eigen::RowVectorXf q1 = target1.forward(next).row(0), q2 = target2.forward(next).row(0);
  ASSERT_TRUE((q1.array() < q2.array()).any() && (q2.array() < q1.array()).any());  // the min picks from both
  const Eigen::RowVectorXf unclipped = columns(batch.r, 1).row(0) + c.gamma * q1.cwiseMin(q2);
  Reference ref{c, critic_input(ddpg, batch.o, batch.g), columns(batch.u, c.action_dim) / c.max_u,
                unclipped.cwiseMax(-c.clip_return).cwiseMin(0.0f)};
  const double critic_loss = ref.critic_loss(critic);
  const double actor_loss = ref.actor_loss(actor, critic);

  const UpdateStats stats = ddpg.update(batch);
  EXPECT_NEAR(stats.critic_loss, critic_loss, 1e-5 * critic_loss);
  EXPECT_NEAR(stats.actor_loss, actor_loss, 1e-5 * (1 + std::abs(actor_loss)));
  expect_gradient_matches(
      ddpg.critic(), critic, [&] { return ref.critic_loss(critic); }, "critic parameter");
  expect_gradient_matches(
      *ddpg.critic2(), critic2, [&] { return ref.critic_loss(critic2); }, "second critic parameter");
  expect_gradient_matches(
      ddpg.actor(), actor, [&] { return ref.actor_loss(actor, critic); }, "actor parameter");

  // The second critic and its Adam survive a checkpoint: the next update is the same.
  Ddpg restored(c);
  std::istringstream in(checkpoint(ddpg));
  restored.load(in);
  EXPECT_EQ(checkpoint(restored), checkpoint(ddpg));
  const TransitionBatch next_batch = random_batch(c, 60, 5);
  EXPECT_EQ(restored.update(next_batch).critic_loss, ddpg.update(next_batch).critic_loss);
  EXPECT_EQ(params(*restored.critic2()), params(*ddpg.critic2()));
  EXPECT_NE(load_error(restored, checkpoint(Ddpg(small_config())))
                .find("this Ddpg is obs 5, goal 2, action 2, 2 x 32 hidden, twin critics"),
            std::string::npos);
}

// REDQ's ensemble: every update draws target_critics of the N critics (from the seed and the
// update's number alone); the target takes the smallest of their target nets' values; every
// critic steps on its own loss against it; the actor's loss is through the mean of all N.
TEST(DdpgTest, AnEnsembleLearnsFromItsDrawnTargetsAndItsActorFollowsTheMean) {
  DdpgConfig c = small_config();
  c.critics = 4;
  c.target_critics = 2;
  Ddpg ddpg(c);
  feed_normalizers(ddpg);
  ASSERT_EQ(ddpg.num_critics(), 4);
  for (int k = 1; k < 4; ++k) EXPECT_NE(params(ddpg.critic(k)), params(ddpg.critic(k - 1)));  // initialised apart

  // The draws: two distinct critics, ascending; each critic and several pairs turn up; the same
  // seed draws the same, another seed other pairs.
  std::vector<int> seen(4, 0);
  std::vector<std::vector<int>> draws;
  DdpgConfig other_seed = c;
  other_seed.seed = 4;
  const Ddpg reseeded(other_seed);
  int differ = 0;
  for (std::int64_t u = 1; u <= 200; ++u) {
    const std::vector<int> d = ddpg.target_critics_of(u);
    ASSERT_EQ(d.size(), 2u);
    EXPECT_LT(d[0], d[1]);
    EXPECT_GE(d[0], 0);
    EXPECT_LT(d[1], 4);
    for (int k : d) ++seen[static_cast<std::size_t>(k)];
    if (std::find(draws.begin(), draws.end(), d) == draws.end()) draws.push_back(d);
    EXPECT_EQ(d, Ddpg(c).target_critics_of(u));
    differ += d != reseeded.target_critics_of(u) ? 1 : 0;
  }
  for (int k = 0; k < 4; ++k) EXPECT_GT(seen[static_cast<std::size_t>(k)], 60) << "critic " << k;
  EXPECT_EQ(draws.size(), 6u) << "all 6 pairs of 4 critics";
  EXPECT_GT(differ, 100);

  // Few rows: a central difference in the actor's parameters moves all four critics' ReLUs, and
  // one that straddles kinks on both sides of its step (more likely with more rows) is no check.
  const TransitionBatch batch = random_batch(c, 12, 2);
  Mlp actor = ddpg.actor(), target_actor = ddpg.target_actor();
  std::vector<Mlp> critics, targets;
  for (int k = 0; k < 4; ++k) critics.push_back(ddpg.critic(k));
  targets = critics;  // the targets start as copies
  const std::vector<int> drawn = ddpg.target_critics_of(1);
  Eigen::MatrixXf next = critic_input(ddpg, batch.o2, batch.g);
  next.bottomRows(c.action_dim) = target_actor.forward(next.topRows(c.obs_dim + c.goal_dim));
  Eigen::RowVectorXf q_min = targets[static_cast<std::size_t>(drawn[0])].forward(next).row(0);
  const Eigen::RowVectorXf q_other = targets[static_cast<std::size_t>(drawn[1])].forward(next).row(0);
  ASSERT_TRUE((q_min.array() < q_other.array()).any() && (q_other.array() < q_min.array()).any());
  q_min = q_min.cwiseMin(q_other);
  const Eigen::RowVectorXf unclipped = columns(batch.r, 1).row(0) + c.gamma * q_min;
  Reference ref{c, critic_input(ddpg, batch.o, batch.g), columns(batch.u, c.action_dim) / c.max_u,
                unclipped.cwiseMax(-c.clip_return).cwiseMin(0.0f)};
  const auto mean_actor_loss = [&] {
    double sum = 0;
    for (Mlp& critic : critics) sum += ref.actor_loss(actor, critic);
    return sum / static_cast<double>(critics.size());
  };
  const double critic_loss = ref.critic_loss(critics[0]);
  const double actor_loss = mean_actor_loss();

  const UpdateStats stats = ddpg.update(batch);
  EXPECT_NEAR(stats.critic_loss, critic_loss, 1e-5 * critic_loss);
  EXPECT_NEAR(stats.actor_loss, actor_loss, 1e-5 * (1 + std::abs(actor_loss)));
  for (int k = 0; k < 4; ++k) {
    Mlp& critic = critics[static_cast<std::size_t>(k)];
    const std::string what = "critic " + std::to_string(k) + " parameter";
    expect_gradient_matches(
        ddpg.critic(k), critic, [&] { return ref.critic_loss(critic); }, what.c_str());
  }
  expect_gradient_matches(ddpg.actor(), actor, mean_actor_loss, "actor parameter");

  // Every critic, target and Adam survives a checkpoint: the next updates (other draws) are the
  // same; two threads take the same step up to rounding.
  Ddpg restored(c);
  std::istringstream in(checkpoint(ddpg));
  restored.load(in);
  EXPECT_EQ(checkpoint(restored), checkpoint(ddpg));
  DdpgConfig two_threads = c;
  two_threads.threads = 2;
  Ddpg split(two_threads);
  std::istringstream in_split(checkpoint(ddpg));
  split.load(in_split);
  for (int step = 0; step < 4; ++step) {
    const TransitionBatch next_batch = random_batch(c, 60, 5 + static_cast<std::uint64_t>(step));
    const UpdateStats a = ddpg.update(next_batch), b = split.update(next_batch);
    EXPECT_EQ(restored.update(next_batch).critic_loss, a.critic_loss);
    EXPECT_NEAR(b.critic_loss, a.critic_loss, 1e-4 * (1 + std::abs(a.critic_loss)));
    EXPECT_NEAR(b.actor_loss, a.actor_loss, 1e-4 * (1 + std::abs(a.actor_loss)));
  }
  EXPECT_EQ(checkpoint(restored), checkpoint(ddpg));
  const std::string error = load_error(restored, checkpoint(Ddpg(small_config())));
  EXPECT_NE(error.find("checkpoint is for obs 5, goal 2, action 2, 2 x 32 hidden, this Ddpg is obs 5, goal 2, "
                       "action 2, 2 x 32 hidden, 4 critics"),
            std::string::npos)
      << error;

  // Ensembles of all critics (target_critics 0) take the min of all; the config is checked.
  DdpgConfig all = c;
  all.target_critics = 0;
  EXPECT_EQ(Ddpg(all).target_critics_of(7), (std::vector<int>{0, 1, 2, 3}));
  DdpgConfig bad = c;
  bad.target_critics = 5;
  EXPECT_THROW(Ddpg{bad}, std::invalid_argument);
  bad = c;
  bad.twin_critics = true;
  EXPECT_THROW(Ddpg{bad}, std::invalid_argument);
  bad = c;
  bad.critics = 17;
  EXPECT_THROW(Ddpg{bad}, std::invalid_argument);
}

// TD3's policy delay: with actor_every 3 the actor steps on updates 3, 6, ... only; the critic's
// steps are those of a learner whose actor steps every time, until the actor first differs.
TEST(DdpgTest, ADelayedActorStepsOnEveryKthUpdateOnly) {
  DdpgConfig every = small_config(), delayed = small_config();
  delayed.actor_every = 3;
  Ddpg a(every), d(delayed);
  feed_normalizers(a);
  feed_normalizers(d);
  const std::vector<float> actor_before = params(d.actor());
  for (int u = 1; u <= 6; ++u) {
    SCOPED_TRACE("update " + std::to_string(u));
    const TransitionBatch batch = random_batch(every, 32, 40 + static_cast<std::uint64_t>(u));
    const std::vector<float> actor_was = params(d.actor()), critic_was = params(d.critic());
    const UpdateStats sa = a.update(batch), sd = d.update(batch);
    EXPECT_EQ(sd.actor_stepped, u % 3 == 0);
    EXPECT_TRUE(sa.actor_stepped);
    EXPECT_NE(params(d.critic()), critic_was);
    if (u % 3 == 0) {
      EXPECT_NE(params(d.actor()), actor_was);
      EXPECT_NE(sd.actor_loss, 0.0f);
    } else {
      EXPECT_EQ(params(d.actor()), actor_was);
      EXPECT_EQ(sd.actor_loss, 0.0f);
    }
    if (u <= 3) {  // the critics' targets use the target actor, unchanged by then in both
      EXPECT_EQ(sd.critic_loss, sa.critic_loss);
      EXPECT_EQ(params(d.critic()), params(a.critic()));
    }
  }
  EXPECT_NE(params(d.actor()), actor_before);
  EXPECT_EQ(d.num_updates(), 6);
  delayed.actor_every = 0;
  EXPECT_THROW(Ddpg{delayed}, std::invalid_argument);
}

// A step whose loss is not finite (here: a NaN action in the batch) is not taken: nothing of the
// learner changes; the next good batch steps as if the bad one had never come.
TEST(DdpgTest, ANonFiniteStepIsSkippedAndChangesNothing) {
  const DdpgConfig c = small_config();
  Ddpg ddpg(c), reference(c);
  TransitionBatch bad = random_batch(c, 16, 8);
  bad.u[3] = std::nanf("");
  const std::string before = checkpoint(ddpg);
  const UpdateStats s = ddpg.update(bad);
  EXPECT_TRUE(s.skipped);
  EXPECT_FALSE(std::isfinite(s.critic_loss));
  EXPECT_EQ(ddpg.num_updates(), 0);
  EXPECT_EQ(checkpoint(ddpg), before);
  const TransitionBatch good = random_batch(c, 16, 9);
  EXPECT_FALSE(ddpg.update(good).skipped);
  reference.update(good);
  EXPECT_EQ(checkpoint(ddpg), checkpoint(reference));
}

// With T threads an update cuts its batch into slices (an even T: T / 2, each split by pass) and
// adds up their gradients: the same step as one thread's up to float rounding (twin critics and
// layer norm included, and a batch with fewer rows than threads), the same bits for the same T
// every time, and a checkpoint does not depend on T.
TEST(DdpgTest, ThreadsSplitTheBatchIntoSlicesAndTakeTheWholeBatchsStep) {
  for (const bool twin : {false, true}) {
    DdpgConfig one = small_config();
    one.twin_critics = twin;
    one.layer_norm = twin;
    Ddpg serial(one);
    feed_normalizers(serial);
    for (const int threads : {2, 3, 4, 6, 7}) {
      SCOPED_TRACE("twin critics and layer norm " + std::to_string(twin) + ", " + std::to_string(threads) + " threads");
      DdpgConfig many = one;
      many.threads = threads;
      Ddpg split(many), again(many);
      std::istringstream start(checkpoint(serial)), start_again(checkpoint(serial));
      split.load(start);
      again.load(start_again);
      Ddpg reference(one);
      std::istringstream start_reference(checkpoint(serial));
      reference.load(start_reference);
      for (int step = 0; step < 6; ++step) {
        const TransitionBatch batch = random_batch(one, step == 5 ? 2 : 61, 100 + static_cast<std::uint64_t>(step));
        const UpdateStats a = reference.update(batch), b = split.update(batch);
        EXPECT_NEAR(b.critic_loss, a.critic_loss, 1e-4 * (1 + std::abs(a.critic_loss)));
        EXPECT_NEAR(b.actor_loss, a.actor_loss, 1e-4 * (1 + std::abs(a.actor_loss)));
        EXPECT_NEAR(b.q_mean, a.q_mean, 1e-4 * (1 + std::abs(a.q_mean)));
        again.update(batch);
      }
      EXPECT_EQ(split.num_updates(), 6);
      EXPECT_EQ(checkpoint(split), checkpoint(again));  // the same T: the same bits
      const auto close = [](const Mlp& x, const Mlp& y) {
        const std::vector<float> a = params(x), b = params(y);
        float worst = 0;
        for (std::size_t i = 0; i < a.size(); ++i) worst = std::max(worst, std::abs(a[i] - b[i]));
        return worst;
      };
      EXPECT_LT(close(split.actor(), reference.actor()), 1e-4f);
      EXPECT_LT(close(split.critic(), reference.critic()), 1e-4f);
      EXPECT_LT(close(split.target_critic(), reference.target_critic()), 1e-4f);
      if (twin) {
        EXPECT_LT(close(*split.critic2(), *reference.critic2()), 1e-4f);
      }
      EXPECT_GT(close(split.actor(), serial.actor()), 1e-3f);  // and it did learn
      Ddpg loaded(one);                                        // a checkpoint written with T threads loads with one
      std::istringstream in(checkpoint(split));
      loaded.load(in);
      EXPECT_EQ(checkpoint(loaded), checkpoint(split));
    }
  }
}

// An even thread count splits an update that steps the actor by pass as well as by rows (the
// targets and the critics' gradients on one thread, the actor's gradient through copies of the
// critics on another), so two threads take one thread's step bit for bit: for one critic, twin
// critics with layer norm, and an ensemble, a batch of one row included. A delayed actor's
// critics-only updates are sliced by rows (two threads: close to one thread's, and the same bits
// every time), and four and six threads (above) are two and three slices split by pass.
TEST(DdpgTest, AnEvenThreadCountSplitsTheActorsUpdateByPass) {
  struct Case {
    const char* name;
    bool twin, layer_norm;
    int critics, target_critics, actor_every;
  };
  for (const Case& k :
       {Case{"one critic", false, false, 1, 0, 1}, Case{"twin critics, layer norm", true, true, 1, 0, 1},
        Case{"ensemble", false, false, 4, 2, 1}, Case{"ensemble, delayed actor", false, true, 3, 2, 2}}) {
    SCOPED_TRACE(k.name);
    DdpgConfig one = small_config();
    one.twin_critics = k.twin;
    one.layer_norm = k.layer_norm;
    one.critics = k.critics;
    one.target_critics = k.target_critics;
    one.actor_every = k.actor_every;
    Ddpg start(one);
    feed_normalizers(start);
    DdpgConfig two = one;
    two.threads = 2;
    const auto from_start = [&](const DdpgConfig& c) { return loaded_copy(start, c); };
    auto serial = from_start(one), split = from_start(two), again = from_start(two);
    for (int step = 0; step < 6; ++step) {
      const TransitionBatch batch = random_batch(one, step == 5 ? 1 : 61, 300 + static_cast<std::uint64_t>(step));
      const UpdateStats a = serial->update(batch), b = split->update(batch);
      again->update(batch);
      ASSERT_EQ(a.actor_stepped, b.actor_stepped);
      if (k.actor_every == 1) {
        EXPECT_EQ(b.critic_loss, a.critic_loss);
        EXPECT_EQ(b.actor_loss, a.actor_loss);
        EXPECT_EQ(b.q_mean, a.q_mean);
        EXPECT_EQ(checkpoint(*split), checkpoint(*serial)) << "after update " << step + 1;
      } else {
        EXPECT_NEAR(b.critic_loss, a.critic_loss, 1e-4 * (1 + std::abs(a.critic_loss)));
        EXPECT_NEAR(b.actor_loss, a.actor_loss, 1e-4 * (1 + std::abs(a.actor_loss)));
      }
    }
    EXPECT_EQ(checkpoint(*split), checkpoint(*again));
    if (k.actor_every > 1) {
      EXPECT_NE(checkpoint(*split), checkpoint(*serial));  // the sliced critics' rounding
    }
    EXPECT_NE(params(split->actor()), params(start.actor()));
  }

  // Up to 512 rows per two threads: a larger batch is sliced by rows (learner_bench: faster so).
  DdpgConfig one = small_config(), two = small_config();
  two.threads = 2;
  for (const int rows : {512, 513}) {
    Ddpg serial(one), split(two);
    feed_normalizers(serial);
    feed_normalizers(split);
    const TransitionBatch batch = random_batch(one, rows, 400);
    serial.update(batch);
    split.update(batch);
    EXPECT_EQ(checkpoint(split) == checkpoint(serial), rows == 512) << rows << " rows";
  }
}

// `beside` (the in-process trainer's next batch) runs once per update, on one of its threads, and
// leaves the update's bits alone: with 1, 2 or 3 threads, through updates that step the targets
// and one the finite check skips; what it throws comes out once the update is complete.
TEST(DdpgTest, WorkBesideAnUpdateRunsOnceAndLeavesItsBitsAlone) {
  for (const int threads : {1, 2, 3}) {
    SCOPED_TRACE(std::to_string(threads) + " threads");
    DdpgConfig c = small_config();
    c.threads = threads;
    c.target_update_every = 2;
    Ddpg plain(c), with(c);
    feed_normalizers(plain);
    feed_normalizers(with);
    int calls = 0;
    for (int step = 0; step < 5; ++step) {
      TransitionBatch batch = random_batch(c, 64, 500 + static_cast<std::uint64_t>(step));
      if (step == 3) batch.u[3] = std::numeric_limits<float>::quiet_NaN();  // skipped
      const UpdateStats a = plain.update(batch);
      const UpdateStats b = with.update(batch, [&] { ++calls; });
      EXPECT_EQ(calls, step + 1);
      EXPECT_EQ(a.skipped, step == 3);
      EXPECT_EQ(b.skipped, a.skipped);
      if (!a.skipped) {
        EXPECT_EQ(b.critic_loss, a.critic_loss);
      }
      EXPECT_EQ(checkpoint(with), checkpoint(plain)) << "after update " << step + 1;
    }
    EXPECT_EQ(with.num_updates(), 4);
    EXPECT_NE(params(with.target_critic()), params(Ddpg(c).target_critic()));

    const TransitionBatch batch = random_batch(c, 64, 600);
    plain.update(batch);
    EXPECT_THROW(with.update(batch, [] { throw std::runtime_error("the next batch failed"); }), std::runtime_error);
    EXPECT_EQ(checkpoint(with), checkpoint(plain)) << "the update completed before the throw came out";
  }
}

// ddpg.precision bf16: the same run from the same checkpoint gives the same bits again (per thread
// count, as fp32), and its losses and nets stay within bf16 rounding of the fp32 update's.
TEST(DdpgTest, Bf16UpdatesRepeatBitForBitAndTrackTheFp32Update) {
  if (!bf16_supported()) GTEST_SKIP() << "no bf16 products here (libxsmm build on an AVX-512 CPU)";
  DdpgConfig fp32 = small_config();
  fp32.hidden = 64;
  fp32.threads = 2;
  DdpgConfig bf16 = fp32;
  bf16.precision = Precision::kBf16;
  Ddpg start(fp32);
  feed_normalizers(start);
  const auto from_start = [&](const DdpgConfig& c) { return loaded_copy(start, c); };
  auto reference = from_start(fp32), a = from_start(bf16), b = from_start(bf16);
  for (int step = 0; step < 5; ++step) {
    const TransitionBatch batch = random_batch(fp32, 64, 200 + static_cast<std::uint64_t>(step));
    const UpdateStats r = reference->update(batch), x = a->update(batch);
    EXPECT_NEAR(x.critic_loss, r.critic_loss, 2e-2 * (1 + std::abs(r.critic_loss)));
    EXPECT_NEAR(x.actor_loss, r.actor_loss, 2e-2 * (1 + std::abs(r.actor_loss)));
    b->update(batch);
  }
  EXPECT_EQ(checkpoint(*a), checkpoint(*b));
  EXPECT_NE(checkpoint(*a), checkpoint(*reference));
  const std::vector<float> p16 = params(a->actor()), p32 = params(reference->actor()), p0 = params(start.actor());
  double moved = 0, apart = 0;
  for (std::size_t i = 0; i < p32.size(); ++i) {
    moved += std::abs(p32[i] - p0[i]);
    apart += std::abs(p16[i] - p32[i]);
  }
  EXPECT_LT(apart, 0.1 * moved);  // the bf16 steps went where the fp32 steps went
}

TEST(DdpgTest, Bf16IsRefusedWhereThereAreNoBf16Products) {
  if (bf16_supported()) GTEST_SKIP() << "this build and CPU have bf16 products";
  DdpgConfig c = small_config();
  c.precision = Precision::kBf16;
  EXPECT_THROW(Ddpg{c}, std::invalid_argument);
}

TEST(DdpgTest, CriticLossFallsOnAFixedBatch) {
  Ddpg ddpg(small_config());
  const TransitionBatch batch = random_batch(ddpg.config(), 64, 2);
  const float first = ddpg.update(batch).critic_loss;
  float last = first;
  for (int i = 0; i < 300; ++i) last = ddpg.update(batch).critic_loss;
  EXPECT_LT(last, 0.1f * first);
  EXPECT_EQ(ddpg.num_updates(), 301);
}

TEST(DdpgTest, TargetsStartAsCopiesAndMoveOnlyByPolyakAveraging) {
  const DdpgConfig c = small_config();
  Ddpg ddpg(c);
  EXPECT_EQ(params(ddpg.target_actor()), params(ddpg.actor()));
  EXPECT_EQ(params(ddpg.target_critic()), params(ddpg.critic()));
  const std::vector<float> actor_target = params(ddpg.target_actor());
  const std::vector<float> critic_target = params(ddpg.target_critic());
  ddpg.update(random_batch(c, 32, 3));
  EXPECT_EQ(params(ddpg.target_actor()), actor_target);
  EXPECT_EQ(params(ddpg.target_critic()), critic_target);
  EXPECT_NE(params(ddpg.actor()), actor_target);

  const std::vector<float> actor = params(ddpg.actor()), critic = params(ddpg.critic());
  ddpg.update_target();
  for (std::size_t i = 0; i < actor.size(); ++i) {
    EXPECT_NEAR(ddpg.target_actor().parameters()[i], c.polyak * actor_target[i] + (1 - c.polyak) * actor[i], 1e-6);
  }
  for (std::size_t i = 0; i < critic.size(); ++i) {
    EXPECT_NEAR(ddpg.target_critic().parameters()[i], c.polyak * critic_target[i] + (1 - c.polyak) * critic[i], 1e-6);
  }
}

TEST(DdpgTest, UpdateMovesTheTargetsAfterEveryTargetUpdateEveryThStep) {
  DdpgConfig c = small_config();
  c.target_update_every = 2;
  Ddpg ddpg(c);
  const std::vector<float> actor_target = params(ddpg.target_actor());
  ddpg.update(random_batch(c, 32, 3));
  EXPECT_EQ(params(ddpg.target_actor()), actor_target);  // step 1: not yet
  ddpg.update(random_batch(c, 32, 4));
  const std::vector<float> actor = params(ddpg.actor());
  for (std::size_t i = 0; i < actor.size(); ++i) {  // step 2: one polyak average
    EXPECT_NEAR(ddpg.target_actor().parameters()[i], c.polyak * actor_target[i] + (1 - c.polyak) * actor[i], 1e-6);
  }
  c.target_update_every = -1;
  EXPECT_THROW(Ddpg{c}, std::invalid_argument);
}

TEST(DdpgTest, ActionsAreMaxUTimesTheActorsTanhOutput) {
  DdpgConfig c = small_config();
  c.max_u = 2.5f;
  Ddpg ddpg(c);
  feed_normalizers(ddpg);
  const std::vector<float> o = uniform(10 * 5, -300.0f, 300.0f, 4);  // beyond clip_obs too
  const std::vector<float> g = uniform(10 * 2, -1.0f, 1.0f, 5);
  Mlp actor = ddpg.actor();
  const Eigen::MatrixXf x = critic_input(ddpg, o, g).topRows(c.obs_dim + c.goal_dim);
  const Eigen::MatrixXf expected = c.max_u * actor.forward(x);
  const std::vector<float> u = act(ddpg, o, g);
  for (std::size_t i = 0; i < u.size(); ++i) {
    EXPECT_FLOAT_EQ(u[i], expected(static_cast<Eigen::Index>(i)));
    EXPECT_LE(std::abs(u[i]), c.max_u);
  }
}

TEST(DdpgTest, NormalizerStatisticsSeeObservationsClippedToClipObs) {
  const DdpgConfig c = small_config();  // clip_obs 200
  Ddpg ddpg(c);
  std::vector<float> o(3 * 5, 0.0f), g(3 * 2, 0.0f);
  for (int i = 0; i < 3; ++i) {
    o[static_cast<std::size_t>(5 * i)] = 1000.0f;
    g[static_cast<std::size_t>(2 * i + 1)] = -1000.0f;
  }
  ddpg.update_normalizers(o.data(), g.data(), 3);
  EXPECT_FLOAT_EQ(ddpg.obs_normalizer().mean()[0], 200.0f);
  EXPECT_FLOAT_EQ(ddpg.goal_normalizer().mean()[1], -200.0f);
  EXPECT_EQ(ddpg.obs_normalizer().stats().count, 3);
}

TEST(DdpgTest, PolicyFromTheFlatVectorActsExactlyLikeDdpg) {
  const DdpgConfig c = small_config();
  Ddpg ddpg(c);
  feed_normalizers(ddpg);
  for (int i = 0; i < 3; ++i) ddpg.update(random_batch(c, 32, 10 + i));
  const std::vector<float> flat = ddpg.policy_parameters();
  ASSERT_EQ(flat.size(), static_cast<std::size_t>(Policy::num_parameters(c)));
  Policy policy(c, flat);
  const std::vector<float> o = uniform(9 * 5, -300.0f, 300.0f, 6);
  const std::vector<float> g = uniform(9 * 2, -1.0f, 1.0f, 7);
  std::vector<float> u(9 * 2);
  policy.act(o.data(), g.data(), 9, u.data());
  EXPECT_EQ(u, act(ddpg, o, g));

  ddpg.update(random_batch(c, 32, 20));
  policy.act(o.data(), g.data(), 9, u.data());
  EXPECT_NE(u, act(ddpg, o, g));  // stale until the next broadcast
  policy.set_parameters(ddpg.policy_parameters());
  policy.act(o.data(), g.data(), 9, u.data());
  EXPECT_EQ(u, act(ddpg, o, g));

  EXPECT_THROW(Policy(c, std::vector<float>(flat.size() - 1)), std::invalid_argument);
}

// Weights an actor must never act on (a forged or broken broadcast): each is named, and the
// policy keeps acting exactly as before it was offered them.
TEST(DdpgTest, UnusablePolicyParametersAreRefusedAndLeaveThePolicyAsItWas) {
  const DdpgConfig c = small_config();
  Ddpg ddpg(c);
  feed_normalizers(ddpg);
  const std::vector<float> flat = ddpg.policy_parameters();
  EXPECT_EQ(policy_parameters_problem(c, flat), "");
  Policy policy(c, flat);
  const std::vector<float> o = uniform(9 * 5, -3.0f, 3.0f, 6);
  const std::vector<float> g = uniform(9 * 2, -1.0f, 1.0f, 7);
  std::vector<float> before(9 * 2), after(9 * 2);
  policy.act(o.data(), g.data(), 9, before.data());

  const auto obs_stddev =
      flat.size() - 2 * static_cast<std::size_t>(c.obs_dim + c.goal_dim) + static_cast<std::size_t>(c.obs_dim);
  const auto goal_stddev = flat.size() - static_cast<std::size_t>(c.goal_dim);
  struct Bad {
    std::vector<float> params;
    std::string problem;
  };
  std::vector<Bad> bad;
  bad.push_back({flat, "parameter 3 is not finite"});
  bad.back().params[3] = std::nanf("");
  bad.push_back({flat, "parameter " + std::to_string(flat.size() - 1) + " is not finite"});
  bad.back().params.back() = INFINITY;
  // Finite but huge (the fuzzer's find: 1e38 overflowed the forward pass into NaN actions).
  bad.push_back(
      {flat, "actor parameter 5 is " + std::to_string(1e18f) + ", beyond +-10000 (a diverged or forged policy)"});
  bad.back().params[5] = 1e18f;
  bad.push_back({flat, "normaliser stddev (parameter " + std::to_string(obs_stddev) + ") is not positive"});
  bad.back().params[obs_stddev] = 0.0f;
  bad.push_back({flat, "normaliser stddev (parameter " + std::to_string(goal_stddev) + ") is not positive"});
  bad.back().params[goal_stddev] = -1.0f;
  bad.push_back({std::vector<float>(flat.size(), 0.0f),
                 "normaliser stddev (parameter " + std::to_string(obs_stddev) + ") is not positive"});
  bad.push_back(
      {std::vector<float>(flat.size() + 1, 0.5f),
       "got " + std::to_string(flat.size() + 1) + " parameters, this config needs " + std::to_string(flat.size())});
  for (const Bad& b : bad) {
    EXPECT_EQ(policy_parameters_problem(c, b.params), b.problem);
    try {
      policy.set_parameters(b.params);
      ADD_FAILURE() << "accepted: " << b.problem;
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()), "Policy: " + b.problem);
    }
    policy.act(o.data(), g.data(), 9, after.data());
    EXPECT_EQ(after, before) << "the policy changed on refused parameters: " << b.problem;
  }
}

TEST(DdpgTest, SaveLoadRoundTripReproducesActionsAndTheNextUpdate) {
  const DdpgConfig c = small_config();
  Ddpg trained(c);
  feed_normalizers(trained);
  for (int i = 0; i < 5; ++i) trained.update(random_batch(c, 32, 30 + i));
  trained.update_target();
  DdpgConfig other_seed = c;
  other_seed.seed = 99;
  Ddpg restored(other_seed);
  ASSERT_EQ(load_error(restored, checkpoint(trained)), "");
  EXPECT_EQ(restored.num_updates(), 5);

  const std::vector<float> o = uniform(7 * 5, -1.0f, 1.0f, 8);
  const std::vector<float> g = uniform(7 * 2, -1.0f, 1.0f, 9);
  EXPECT_EQ(act(restored, o, g), act(trained, o, g));
  const TransitionBatch next = random_batch(c, 32, 40);
  const UpdateStats a = trained.update(next), b = restored.update(next);
  EXPECT_EQ(a.critic_loss, b.critic_loss);
  EXPECT_EQ(a.actor_loss, b.actor_loss);
  EXPECT_EQ(a.q_mean, b.q_mean);
  // Identical bytes: nets, targets, both Adams, normalisers and the update count all agree.
  EXPECT_EQ(checkpoint(restored), checkpoint(trained));
}

TEST(DdpgTest, LoadRejectsTruncatedCheckpointsAndKeepsItsState) {
  const DdpgConfig c = small_config();
  Ddpg trained(c);
  trained.update(random_batch(c, 16, 50));
  const std::string bytes = checkpoint(trained);
  DdpgConfig other_seed = c;
  other_seed.seed = 99;
  Ddpg target(other_seed);
  const std::string untouched = checkpoint(target);
  std::vector<std::size_t> cuts;
  for (std::size_t cut = 0; cut < 64; ++cut) cuts.push_back(cut);  // header and first lengths
  for (std::size_t cut = 64; cut < bytes.size(); cut += bytes.size() / 97) cuts.push_back(cut);
  cuts.push_back(bytes.size() - 1);
  for (std::size_t cut : cuts) {
    const std::string error = load_error(target, bytes.substr(0, cut));
    EXPECT_NE(error.find("truncated"), std::string::npos) << "cut at " << cut << ": " << error;
  }
  EXPECT_EQ(checkpoint(target), untouched);
}

// A byte changed anywhere in a checkpoint (here: in the actor's weights, the Adam state and the
// update count, where every value still parses) is refused by its checksum, and so is anything
// appended; the live state stays as it was.
TEST(DdpgTest, LoadRejectsChangedBytesByTheirChecksum) {
  const DdpgConfig c = small_config();
  Ddpg trained(c);
  trained.update(random_batch(c, 16, 50));
  const std::string bytes = checkpoint(trained);
  Ddpg target(c);
  const std::string untouched = checkpoint(target);
  for (const std::size_t at : {std::size_t{100}, std::size_t{3000}, bytes.size() - 12, bytes.size() - 2}) {
    std::string flipped = bytes;
    flipped[at] = static_cast<char>(flipped[at] ^ 0x10);
    const std::string error = load_error(target, flipped);
    EXPECT_NE(error.find("checksum mismatch: the file was changed or damaged"), std::string::npos)
        << "byte " << at << ": " << error;
  }
  EXPECT_NE(load_error(target, bytes + "x").find("1 bytes after the checksum"), std::string::npos);
  EXPECT_EQ(checkpoint(target), untouched);
  EXPECT_EQ(load_error(target, bytes), "");
}

TEST(DdpgTest, LoadRejectsForeignAndMismatchedCheckpoints) {
  const DdpgConfig c = small_config();
  Ddpg ddpg(c);
  const std::string bytes = checkpoint(ddpg);

  std::string foreign = bytes;
  foreign[0] = 'X';
  EXPECT_NE(load_error(ddpg, foreign).find("bad magic"), std::string::npos);
  std::string future = bytes;
  future[8] = 6;  // the little-endian version follows the 8-byte magic
  EXPECT_NE(load_error(ddpg, future).find("version 6, this build reads versions 1 to 5"), std::string::npos)
      << load_error(ddpg, future);
  // Version 4 is version 5 without the critics entry after the 7 architecture ints (added in 5,
  // with ensembles); it still loads.
  std::string v4 = bytes;
  v4[8] = 4;
  v4.erase(12 + 7 * 4, 4);
  v4.resize(v4.size() - 4);  // the checksum is over the bytes before it: made again
  const std::uint32_t crc = util::crc32_of(v4);
  v4.append(reinterpret_cast<const char*>(&crc), sizeof crc);
  EXPECT_EQ(load_error(ddpg, v4), "");
  // Version 2 is version 4 without the checksum (added in 3) and the twin_critics entry after the
  // 6 architecture ints (added in 4); it still loads.
  std::string v2 = v4.substr(0, v4.size() - 4);
  v2[8] = 2;
  v2.erase(12 + 6 * 4, 4);
  EXPECT_EQ(load_error(ddpg, v2), "");
  // Version 1 had no layer_norm entry after the 5 architecture ints either; it still loads.
  std::string v1 = v2;
  v1[8] = 1;
  v1.erase(12 + 5 * 4, 4);
  EXPECT_EQ(load_error(ddpg, v1), "");
  EXPECT_EQ(checkpoint(ddpg), bytes);

  DdpgConfig normed = c;
  normed.layer_norm = true;
  Ddpg with_norm(normed);
  EXPECT_NE(load_error(with_norm, bytes).find("this Ddpg is obs 5, goal 2, action 2, 2 x 32 hidden with layer norm"),
            std::string::npos)
      << load_error(with_norm, bytes);

  DdpgConfig narrower = c;
  narrower.hidden = 16;
  Ddpg other(narrower);
  const std::string error = load_error(other, bytes);
  EXPECT_NE(error.find("checkpoint is for obs 5, goal 2, action 2, 2 x 32 hidden"), std::string::npos) << error;
}

TEST(DdpgTest, RejectsBadConfigsAndMalformedBatches) {
  DdpgConfig bad = small_config();
  bad.goal_dim = 0;
  EXPECT_THROW(Ddpg{bad}, std::invalid_argument);
  bad = small_config();
  bad.polyak = 1.5f;
  EXPECT_THROW(Ddpg{bad}, std::invalid_argument);
  bad = small_config();
  bad.threads = 0;
  EXPECT_THROW(Ddpg{bad}, std::invalid_argument);

  Ddpg ddpg(small_config());
  TransitionBatch batch = random_batch(ddpg.config(), 8, 60);
  batch.r.pop_back();
  EXPECT_THROW(ddpg.update(batch), std::invalid_argument);
  EXPECT_EQ(ddpg.num_updates(), 0);
}

}  // namespace
}  // namespace tdaher::learner
