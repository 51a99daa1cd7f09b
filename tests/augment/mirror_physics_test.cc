// Is the mirror a true symmetry of our FetchPush physics? Mirror a real mid-push state across a
// vertical plane y = y0, put the simulator in it, apply the mirrored action, and compare the next
// observation with the mirrored next observation of the original.
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <cmath>
#include <string>

#include "tdaher/augment/transform.h"
#include "tdaher/envs/scripted.h"

namespace tdaher::augment {
namespace {

// How each joint's coordinates change under y -> 2 y0 - y (the mirror of augment/transform.h applied to joint space):
// a hinge about x or z and a slide along y flip sign, a hinge about y and slides along x or z keep
// theirs; the two fingers swap; the base's y slide is an offset from y = 0.2641.
void mirror_state(const mjModel* m, const mjData* in, mjData* out, double y0) {
  for (int j = 0; j < m->njnt; ++j) {
    const std::string name = mj_id2name(m, mjOBJ_JOINT, j);
    const int q = m->jnt_qposadr[j], v = m->jnt_dofadr[j];
    const mjtNum* axis = m->jnt_axis + 3 * j;
    if (m->jnt_type[j] == mjJNT_FREE) {
      out->qpos[q] = in->qpos[q];
      out->qpos[q + 1] = 2 * y0 - in->qpos[q + 1];
      out->qpos[q + 2] = in->qpos[q + 2];
      // orientation M R M: quaternion (w, -x, y, -z); local angular velocity -M w
      out->qpos[q + 3] = in->qpos[q + 3];
      out->qpos[q + 4] = -in->qpos[q + 4];
      out->qpos[q + 5] = in->qpos[q + 5];
      out->qpos[q + 6] = -in->qpos[q + 6];
      out->qvel[v] = in->qvel[v];
      out->qvel[v + 1] = -in->qvel[v + 1];
      out->qvel[v + 2] = in->qvel[v + 2];
      out->qvel[v + 3] = -in->qvel[v + 3];
      out->qvel[v + 4] = in->qvel[v + 4];
      out->qvel[v + 5] = -in->qvel[v + 5];
      continue;
    }
    if (name == "robot0:r_gripper_finger_joint" || name == "robot0:l_gripper_finger_joint") {
      const char* other = name[7] == 'r' ? "robot0:l_gripper_finger_joint" : "robot0:r_gripper_finger_joint";
      const int k = mj_name2id(m, mjOBJ_JOINT, other);
      out->qpos[q] = in->qpos[m->jnt_qposadr[k]];
      out->qvel[v] = in->qvel[m->jnt_dofadr[k]];
      continue;
    }
    const bool along_y = std::abs(axis[1]) > 0.5;
    const bool flips = m->jnt_type[j] == mjJNT_HINGE ? !along_y : along_y;
    if (name == "robot0:slide1") {
      out->qpos[q] = 2 * y0 - 2 * 0.2641 - in->qpos[q];
    } else {
      out->qpos[q] = flips ? -in->qpos[q] : in->qpos[q];
    }
    out->qvel[v] = flips ? -in->qvel[v] : in->qvel[v];
  }
}

// Largest difference between the mirrored next observation and the mirrored system's one.
double mirror_error_after_one_step(double y0, int pushing_steps) {
  const envs::TaskSpec& task = *envs::find_task("FetchPush");
  envs::FetchEnv a(task), b(task);
  envs::Observation oa = a.make_observation(), ob = b.make_observation();
  auto policy = envs::make_scripted_policy(task);
  a.reset(12, &oa);
  b.reset(12, &ob);
  for (int i = 0; i < pushing_steps; ++i) a.step(policy->act(oa), &oa);  // block in contact, arm moving

  mirror_state(a.model(), a.data(), b.data(), y0);
  // neither system carries solver warm start or time into the compared step
  mju_zero(a.data()->qacc_warmstart, a.model()->nv);
  mju_zero(b.data()->qacc_warmstart, b.model()->nv);
  b.data()->time = a.data()->time;
  a.sync_observation(&oa);
  b.sync_observation(&ob);

  const auto action = policy->act(oa);
  const double mirrored_action[4] = {action[0], -action[1], action[2], action[3]};
  a.step(action, &oa);
  b.step(mirrored_action, &ob);

  const Transform M = Transform::mirror_y(y0);
  std::vector<float> fa(oa.observation.begin(), oa.observation.end()), expected(fa.size());
  apply_observation(M, task.layout, fa.data(), expected.data());
  double worst = 0;
  for (std::size_t i = 0; i < expected.size(); ++i) {
    if (i >= 11 && i < 14) continue;  // Euler angles near +-pi wrap; positions carry the pose
    worst = std::max(worst, std::abs(static_cast<double>(expected[i]) - ob.observation[i]));
  }
  return worst;
}

TEST(MirrorPhysicsTest, MirrorAcrossTheRobotsOwnPlaneIsASymmetry) {
  // base_link y = 0.2641 + 0.48 = 0.7441: our arm's inertias are symmetric about this plane
  for (int steps : {8, 15, 25}) {
    const double err = mirror_error_after_one_step(0.7441, steps);
    EXPECT_LT(err, 1e-4) << "after " << steps << " pushing steps";
    RecordProperty("max_error_robot_plane_" + std::to_string(steps), std::to_string(err));
  }
}

TEST(MirrorPhysicsTest, OtherPlanesAreSymmetriesOnlyWithTheBaseMoved) {
  // Mirrored across y = 0.75, the scene is symmetric too, but only because mirror_state also
  // moves the base to 2 * 0.75 - 0.7441: a robot 11.8 mm to the side of ours, which the
  // observation cannot show. Transitions mirrored across 0.75 therefore describe a slightly
  // different robot; the default plane (TransformRanges::mirror_y) is the robot's own, 0.7441.
  const double err = mirror_error_after_one_step(0.75, 15);
  EXPECT_LT(err, 1e-4);
  const envs::TaskSpec& task = *envs::find_task("FetchPush");
  envs::FetchEnv a(task), b(task);
  mirror_state(a.model(), a.data(), b.data(), 0.75);
  const int slide1 = a.model()->jnt_qposadr[mj_name2id(a.model(), mjOBJ_JOINT, "robot0:slide1")];
  EXPECT_NEAR(b.data()->qpos[slide1] - a.data()->qpos[slide1], 2 * (0.75 - 0.7441), 1e-9);
}

}  // namespace
}  // namespace tdaher::augment
