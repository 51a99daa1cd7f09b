#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "tdaher/augment/augmenter.h"
#include "tdaher/envs/fetch_env.h"
#include "tdaher/envs/rotations.h"

namespace tdaher::augment {
namespace {

const envs::TaskSpec& push() { return *envs::find_task("FetchPush"); }

// Real FetchPush observations along a random episode, as floats.
std::vector<std::vector<float>> push_observations(int steps) {
  envs::FetchEnv env(push());
  envs::Observation obs = env.make_observation();
  env.reset(4, &obs);
  std::mt19937_64 rng(8);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<std::vector<float>> out;
  for (int i = 0; i < steps; ++i) {
    const double a[4] = {u(rng), u(rng), u(rng) * 0.3, 0};
    env.step(a, &obs);
    out.emplace_back(obs.observation.begin(), obs.observation.end());
  }
  return out;
}

TransformRanges everything_on() {
  TransformRanges r;
  r.translate_z = 0.02;
  r.rotate_max_deg = 60;
  return r;
}

double max_abs_diff(const std::vector<float>& a, const std::vector<float>& b) {
  double m = 0;
  for (std::size_t i = 0; i < a.size(); ++i) m = std::max(m, static_cast<double>(std::abs(a[i] - b[i])));
  return m;
}

// Euler angles are compared through their rotation matrices (angles wrap).
void expect_same_orientation(const float* a, const float* b) {
  const double ea[3] = {a[0], a[1], a[2]}, eb[3] = {b[0], b[1], b[2]};
  double ma[9], mb[9];
  envs::euler2mat(ma, ea);
  envs::euler2mat(mb, eb);
  for (int i = 0; i < 9; ++i) EXPECT_NEAR(ma[i], mb[i], 1e-5);
}

TEST(TransformTest, ThenItsInverseIsTheIdentity) {
  const auto& L = push().layout;
  std::mt19937_64 rng(1);
  for (const auto& o : push_observations(30)) {
    const Transform T = sample_transform(everything_on(), rng);
    std::vector<float> moved(o.size()), back(o.size());
    apply_observation(T, L, o.data(), moved.data());
    apply_observation(inverse(T), L, moved.data(), back.data());
    for (std::size_t i = 0; i < o.size(); ++i) {
      if (i >= 11 && i < 14) continue;  // Euler angles: compared as rotations below
      EXPECT_NEAR(back[i], o[i], 2e-6) << "entry " << i;
    }
    expect_same_orientation(&back[11], &o[11]);
    const Transform I = compose(inverse(T), T);
    for (int i = 0; i < 9; ++i) EXPECT_NEAR(I.A[i], (i % 4 == 0) ? 1.0 : 0.0, 1e-12);
    for (double t : I.t) EXPECT_NEAR(t, 0.0, 1e-12);
  }
}

TEST(TransformTest, MirrorTwiceIsTheIdentityAndSwapsFingers) {
  const auto& L = push().layout;
  const Transform M = Transform::mirror_y(0.75);
  EXPECT_TRUE(M.mirrors());
  for (const auto& o : push_observations(10)) {
    std::vector<float> once(o.size()), twice(o.size());
    apply_observation(M, L, o.data(), once.data());
    apply_observation(M, L, once.data(), twice.data());
    EXPECT_LT(max_abs_diff(twice, o), 1e-6);
    EXPECT_EQ(once[9], o[10]);  // right <-> left finger
    EXPECT_EQ(once[10], o[9]);
    EXPECT_FLOAT_EQ(once[1], static_cast<float>(1.5 - o[1]));  // y' = 2 y0 - y
    EXPECT_EQ(once[0], o[0]);
  }
}

TEST(TransformTest, PreservesDistancesAndRelativePositions) {
  const auto& L = push().layout;
  std::mt19937_64 rng(2);
  for (const auto& o : push_observations(30)) {
    const Transform T = sample_transform(everything_on(), rng);
    std::vector<float> m(o.size());
    apply_observation(T, L, o.data(), m.data());
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(m[6 + i], m[3 + i] - m[i], 2e-6);  // rel = object - gripper
    const double d0 = std::hypot(o[3] - o[0], o[4] - o[1], o[5] - o[2]);
    const double d1 = std::hypot(m[3] - m[0], m[4] - m[1], m[5] - m[2]);
    EXPECT_NEAR(d0, d1, 2e-6);
    // velocities keep their length; angular velocity too
    EXPECT_NEAR(std::hypot(o[14], o[15], o[16]), std::hypot(m[14], m[15], m[16]), 1e-6);
    EXPECT_NEAR(std::hypot(o[17], o[18], o[19]), std::hypot(m[17], m[18], m[19]), 1e-6);
  }
}

TEST(TransformTest, RotationMovesPositionsAboutThePivot) {
  const Transform R = Transform::rotation_z(M_PI / 2, 1.3, 0.75);
  const float p[3] = {1.4f, 0.75f, 0.5f};
  float q[3];
  apply_position(R, p, q);
  EXPECT_NEAR(q[0], 1.3, 1e-6);
  EXPECT_NEAR(q[1], 0.85, 1e-6);
  EXPECT_NEAR(q[2], 0.5, 1e-6);
  const float a[4] = {1, 0, 0, -0.5f};
  float b[4];
  apply_action(R, a, b);
  EXPECT_NEAR(b[0], 0, 1e-6);
  EXPECT_NEAR(b[1], 1, 1e-6);
  EXPECT_EQ(b[3], -0.5f);  // gripper command is a scalar
}

TEST(TransformTest, OrientationsTransformAsRotationMatrices) {
  // an object yawed by 0.3 rad, rotated by 0.2 rad about z, is yawed by 0.5 rad
  const auto& L = push().layout;
  std::vector<float> o(25, 0.0f), m(25);
  o[13] = 0.3f;
  apply_observation(Transform::rotation_z(0.2, 1.3, 0.75), L, o.data(), m.data());
  EXPECT_NEAR(m[13], 0.5, 1e-6);
  EXPECT_NEAR(m[11], 0.0, 1e-6);
  // a mirror across y maps yaw to -yaw and roll to -roll, keeps pitch: M R M
  o[11] = 0.1f;
  o[12] = 0.2f;
  apply_observation(Transform::mirror_y(0.75), L, o.data(), m.data());
  EXPECT_NEAR(m[11], -0.1, 1e-6);
  EXPECT_NEAR(m[12], 0.2, 1e-6);
  EXPECT_NEAR(m[13], -0.3, 1e-6);
  // angular velocity is a pseudo-vector: w' = det(A) A w
  o[17] = 1, o[18] = 2, o[19] = 3;
  apply_observation(Transform::mirror_y(0.75), L, o.data(), m.data());
  EXPECT_FLOAT_EQ(m[17], -1);
  EXPECT_FLOAT_EQ(m[18], 2);
  EXPECT_FLOAT_EQ(m[19], -3);
}

}  // namespace
}  // namespace tdaher::augment
