#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <random>

#include "tdaher/envs/fetch_env.h"
#include "tdaher/envs/rotations.h"

namespace tdaher::envs {
namespace {

int expected_size(EntryKind kind) {
  switch (kind) {
    case EntryKind::kFingerPair: return 2;
    case EntryKind::kScalar: return 1;
    default: return 3;
  }
}

TEST(LayoutTest, EntriesAreContiguousAndCoverTheObservation) {
  for (const TaskSpec& t : all_tasks()) {
    int next = 0;
    for (const ObsEntry& e : t.layout.entries) {
      EXPECT_EQ(e.offset, next) << t.name << " " << e.name;
      if (e.kind != EntryKind::kScalar) {
        EXPECT_EQ(e.size, expected_size(e.kind)) << e.name;
      }
      next += e.size;
    }
    EXPECT_EQ(next, t.obs_dim()) << t.name;
    ASSERT_NE(t.layout.find("grip_pos"), nullptr);
    EXPECT_EQ(t.layout.find("no_such_entry"), nullptr);
    const ObsEntry* ag = t.layout.find(t.has_object ? "object_pos" : "grip_pos");
    EXPECT_EQ(t.layout.achieved_goal_offset, ag->offset) << t.name;
  }
}

// Drives a task with random actions and checks each declared entry against the simulator.
class LayoutAgreesWithSimulator : public ::testing::TestWithParam<std::string_view> {};
INSTANTIATE_TEST_SUITE_P(Fetch, LayoutAgreesWithSimulator,
                         ::testing::Values("FetchReach", "FetchPush", "FetchSlide", "FetchPickAndPlace"));

TEST_P(LayoutAgreesWithSimulator, AlongARandomEpisode) {
  const TaskSpec& t = *find_task(GetParam());
  const ObsLayout& L = t.layout;
  FetchEnv env(t);
  const mjModel* m = env.model();
  Observation obs = env.make_observation();
  env.reset(3, &obs);
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(-1, 1);
  const int grip_site = mj_name2id(m, mjOBJ_SITE, "robot0:grip");
  const int r_joint = mj_name2id(m, mjOBJ_JOINT, "robot0:r_gripper_finger_joint");
  const int l_joint = mj_name2id(m, mjOBJ_JOINT, "robot0:l_gripper_finger_joint");
  for (int step = 0; step < 30; ++step) {
    const double a[4] = {u(rng), u(rng), u(rng), u(rng)};
    env.step(a, &obs);
    const double* o = obs.observation.data();
    const mjData* d = env.data();

    const double* grip = o + L.find("grip_pos")->offset;
    for (int i = 0; i < 3; ++i) EXPECT_EQ(grip[i], d->site_xpos[3 * grip_site + i]);
    // velocities are world-frame site velocities x dt (dt = 20 x 0.002 s)
    const double dt = 0.04;
    // PickAndPlace reads kinematics one substep stale (no mj_forward after the step, as in the
    // original, Gymnasium-Robotics' fetch.py _get_obs): its Jacobian and qvel are 2 ms apart, so compare loosely
    const double tol = t.block_gripper ? 1e-12 : 2e-3;
    double grip_vel[6];
    mj_objectVelocity(m, d, mjOBJ_SITE, grip_site, grip_vel, 0);
    const double* grip_velp = o + L.find("grip_velp")->offset;
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(grip_velp[i], grip_vel[3 + i] * dt, tol);
    // fingers are (right, left), in that order
    const double* fingers = o + L.find("gripper_state")->offset;
    EXPECT_EQ(fingers[0], d->qpos[m->jnt_qposadr[r_joint]]);
    EXPECT_EQ(fingers[1], d->qpos[m->jnt_qposadr[l_joint]]);
    for (int i = 0; i < 3; ++i) EXPECT_EQ(obs.achieved_goal[i], o[L.achieved_goal_offset + i]);
    if (!t.has_object) continue;

    const int obj_site = mj_name2id(m, mjOBJ_SITE, "object0");
    const double* obj = o + L.find("object_pos")->offset;
    const double* rel = o + L.find("object_rel_pos")->offset;
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(obj[i], d->site_xpos[3 * obj_site + i]);
      EXPECT_NEAR(rel[i], obj[i] - grip[i], 1e-15);
    }
    double obj_vel[6];
    mj_objectVelocity(m, d, mjOBJ_SITE, obj_site, obj_vel, 0);
    const double* velp = o + L.find("object_velp")->offset;
    const double* velr = o + L.find("object_velr")->offset;
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(velp[i], (obj_vel[3 + i] - grip_vel[3 + i]) * dt, tol);  // relative
      EXPECT_NEAR(velr[i], obj_vel[i] * dt, tol);
    }
    // Euler angles reproduce the object's rotation matrix
    double mat[9];
    euler2mat(mat, o + L.find("object_rot")->offset);
    for (int i = 0; i < 9; ++i) EXPECT_NEAR(mat[i], d->site_xmat[9 * obj_site + i], 1e-9);
  }
}

TEST(RotationsTest, EulerRoundTripsThroughRotationMatrices) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < 1000; ++i) {
    double q[4] = {u(rng), u(rng), u(rng), u(rng)};
    mju_normalize4(q);
    double mat[9], euler[3], back[9];
    mju_quat2Mat(mat, q);
    mat2euler(euler, mat);
    euler2mat(back, euler);
    for (int k = 0; k < 9; ++k) ASSERT_NEAR(back[k], mat[k], 1e-12) << "sample " << i;
  }
  // a pure rotation about x by 0.3 rad reads as (0.3, 0, 0)
  const double rx[9] = {1, 0, 0, 0, std::cos(0.3), -std::sin(0.3), 0, std::sin(0.3), std::cos(0.3)};
  double e[3];
  mat2euler(e, rx);
  EXPECT_NEAR(e[0], 0.3, 1e-12);
  EXPECT_NEAR(e[1], 0.0, 1e-12);
  EXPECT_NEAR(e[2], 0.0, 1e-12);
}

}  // namespace
}  // namespace tdaher::envs
