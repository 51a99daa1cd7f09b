// Isometries of the workspace, x' = A x + t, with A a rotation about the vertical axis, possibly
// composed with the mirror across a vertical plane y = y0 (det A = -1 then). They act on whole
// transitions through the task's observation layout (Gymnasium-Robotics' fetch.py _get_obs; docs/results/tda.md):
//   positions p' = A p + t;  vectors v' = A v;  angular velocities w' = det(A) A w;
//   orientations R' = A R (det +1) or A R M (det -1, M the mirror's matrix, which keeps R'
//   a proper rotation: valid for bodies symmetric under M, as the block and the puck are);
//   finger pairs swap under a mirror; scalars are unchanged.
#pragma once

#include <array>

#include "tdaher/envs/obs_layout.h"

namespace tdaher::augment {

struct Transform {
  std::array<double, 9> A = {1, 0, 0, 0, 1, 0, 0, 0, 1};  // row-major
  std::array<double, 3> t = {0, 0, 0};

  bool mirrors() const;  // det A < 0

  static Transform identity() { return {}; }
  static Transform translation(double dx, double dy, double dz);
  // Rotation by `angle` (rad, counter-clockwise seen from above) about the vertical line (px, py).
  static Transform rotation_z(double angle, double px, double py);
  // Reflection across the vertical plane y = y0.
  static Transform mirror_y(double y0);
};

// (a * b)(x) = a(b(x)): b first.
Transform compose(const Transform& a, const Transform& b);
Transform inverse(const Transform& T);

// out = T applied to an observation laid out as `layout` says (in and out may not alias).
void apply_observation(const Transform& T, const envs::ObsLayout& layout, const float* in, float* out);
// Goals are positions.
void apply_position(const Transform& T, const float in[3], float out[3]);
// The action's displacement part (first 3 entries) is a vector; the gripper command is a scalar.
void apply_action(const Transform& T, const float in[4], float out[4]);

}  // namespace tdaher::augment
