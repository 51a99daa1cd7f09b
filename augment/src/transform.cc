#include "tdaher/augment/transform.h"

#include <cmath>

#include "tdaher/envs/rotations.h"

namespace tdaher::augment {
namespace {

using Mat = std::array<double, 9>;

Mat multiply(const Mat& a, const Mat& b) {
  Mat c{};
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      for (int k = 0; k < 3; ++k) c[3 * i + j] += a[3 * i + k] * b[3 * k + j];
    }
  }
  return c;
}

double determinant(const Mat& a) {
  return a[0] * (a[4] * a[8] - a[5] * a[7]) - a[1] * (a[3] * a[8] - a[5] * a[6]) + a[2] * (a[3] * a[7] - a[4] * a[6]);
}

void linear(const Mat& A, const float* in, float* out, double scale = 1.0) {
  const double x = in[0], y = in[1], z = in[2];
  for (int i = 0; i < 3; ++i) out[i] = static_cast<float>(scale * (A[3 * i] * x + A[3 * i + 1] * y + A[3 * i + 2] * z));
}

constexpr Mat kMirrorY = {1, 0, 0, 0, -1, 0, 0, 0, 1};

}  // namespace

bool Transform::mirrors() const { return determinant(A) < 0; }

Transform Transform::translation(double dx, double dy, double dz) {
  return {{1, 0, 0, 0, 1, 0, 0, 0, 1}, {dx, dy, dz}};
}

Transform Transform::rotation_z(double angle, double px, double py) {
  const double c = std::cos(angle), s = std::sin(angle);
  // x' = R (x - p) + p
  return {{c, -s, 0, s, c, 0, 0, 0, 1}, {px - (c * px - s * py), py - (s * px + c * py), 0}};
}

Transform Transform::mirror_y(double y0) { return {kMirrorY, {0, 2 * y0, 0}}; }

Transform compose(const Transform& a, const Transform& b) {
  Transform c;
  c.A = multiply(a.A, b.A);
  for (int i = 0; i < 3; ++i) {
    c.t[i] = a.t[i] + a.A[3 * i] * b.t[0] + a.A[3 * i + 1] * b.t[1] + a.A[3 * i + 2] * b.t[2];
  }
  return c;
}

Transform inverse(const Transform& T) {
  Transform inv;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) inv.A[3 * i + j] = T.A[3 * j + i];  // orthogonal: inverse = transpose
  }
  for (int i = 0; i < 3; ++i) {
    inv.t[i] = -(inv.A[3 * i] * T.t[0] + inv.A[3 * i + 1] * T.t[1] + inv.A[3 * i + 2] * T.t[2]);
  }
  return inv;
}

void apply_position(const Transform& T, const float in[3], float out[3]) {
  linear(T.A, in, out);
  for (int i = 0; i < 3; ++i) out[i] = static_cast<float>(out[i] + T.t[i]);
}

void apply_action(const Transform& T, const float in[4], float out[4]) {
  linear(T.A, in, out);
  out[3] = in[3];
}

void apply_observation(const Transform& T, const envs::ObsLayout& layout, const float* in, float* out) {
  const bool mirror = T.mirrors();
  for (const envs::ObsEntry& e : layout.entries) {
    const float* x = in + e.offset;
    float* y = out + e.offset;
    switch (e.kind) {
      case envs::EntryKind::kPosition: apply_position(T, x, y); break;
      case envs::EntryKind::kVector: linear(T.A, x, y); break;
      case envs::EntryKind::kAngularVelocity: linear(T.A, x, y, mirror ? -1.0 : 1.0); break;
      case envs::EntryKind::kEulerXYZ: {
        const double euler[3] = {x[0], x[1], x[2]};
        Mat R;
        envs::euler2mat(R.data(), euler);
        Mat R2 = multiply(T.A, R);
        if (mirror) R2 = multiply(R2, kMirrorY);
        double e2[3];
        envs::mat2euler(e2, R2.data());
        for (int i = 0; i < 3; ++i) y[i] = static_cast<float>(e2[i]);
        break;
      }
      case envs::EntryKind::kFingerPair:
        y[0] = mirror ? x[1] : x[0];
        y[1] = mirror ? x[0] : x[1];
        break;
      case envs::EntryKind::kScalar:
        for (int i = 0; i < e.size; ++i) y[i] = x[i];
        break;
    }
  }
}

}  // namespace tdaher::augment
