#include "tdaher/envs/rotations.h"

#include <cmath>
#include <limits>

namespace tdaher::envs {

// Gymnasium-Robotics utils/rotations.py mat2euler, on a row-major matrix.
void mat2euler(double euler[3], const double m[9]) {
  auto R = [m](int i, int j) { return m[3 * i + j]; };
  const double cy = std::sqrt(R(2, 2) * R(2, 2) + R(1, 2) * R(1, 2));
  const bool regular = cy > 4 * std::numeric_limits<double>::epsilon();
  euler[0] = regular ? -std::atan2(R(1, 2), R(2, 2)) : 0.0;
  euler[1] = -std::atan2(-R(0, 2), cy);
  euler[2] = regular ? -std::atan2(R(0, 1), R(0, 0)) : -std::atan2(-R(1, 0), R(1, 1));
}

// The matching euler2mat: the rotating-axes composition whose mat2euler is the identity.
void euler2mat(double m[9], const double euler[3]) {
  const double ai = -euler[2], aj = -euler[1], ak = -euler[0];
  const double si = std::sin(ai), sj = std::sin(aj), sk = std::sin(ak);
  const double ci = std::cos(ai), cj = std::cos(aj), ck = std::cos(ak);
  const double cc = ci * ck, cs = ci * sk, sc = si * ck, ss = si * sk;
  m[8] = cj * ck;
  m[7] = sj * sc - cs;
  m[6] = sj * cc + ss;
  m[5] = cj * sk;
  m[4] = sj * ss + cc;
  m[3] = sj * cs - sc;
  m[2] = -sj;
  m[1] = cj * si;
  m[0] = cj * ci;
}

}  // namespace tdaher::envs
