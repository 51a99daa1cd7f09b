#include "tdaher/augment/augmenter.h"

#include <algorithm>
#include <cmath>

#include "tdaher/util/random.h"

namespace tdaher::augment {
namespace {

constexpr double kPi = 3.14159265358979323846;

bool within_bounds(const float u[4]) {
  return std::all_of(u, u + 4, [](float x) { return x >= -1.0f && x <= 1.0f; });
}

}  // namespace

Transform sample_transform(const TransformRanges& r, std::mt19937_64& rng) {
  Transform T = Transform::identity();
  // draw every uniform whether or not its part is on, so the streams do not depend on the config
  const bool mirror = uniform01(rng) < r.mirror_prob;
  const double angle = uniform(rng, -1.0, 1.0) * r.rotate_max_deg * kPi / 180.0;
  const double dx = uniform(rng, -1.0, 1.0) * r.translate_x;
  const double dy = uniform(rng, -1.0, 1.0) * r.translate_y;
  const double dz = uniform(rng, -1.0, 1.0) * r.translate_z;
  if (r.mirror && mirror) T = Transform::mirror_y(r.mirror_y);
  if (r.rotate) T = compose(Transform::rotation_z(angle, r.pivot_x, r.pivot_y), T);
  if (r.translate) T = compose(Transform::translation(dx, dy, dz), T);
  return T;
}

Augmenter::Augmenter(const envs::ObsLayout& layout, TransformRanges ranges, int copies, replay::RewardFn reward)
    : layout_(layout), ranges_(ranges), copies_(copies), reward_(std::move(reward)) {}

void Augmenter::apply(double epsilon, const replay::BatchOut& b, std::mt19937_64& rng) {
  const int obs = layout_.dim, goal = 3, act = 4;
  const auto n = b.r.size();
  const double p = probability(epsilon, copies_);
  scratch_.resize(static_cast<std::size_t>(obs));
  counts_.sampled += static_cast<std::int64_t>(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (!(uniform01(rng) < p)) continue;
    float* u = &b.u[i * act];
    float u_new[4];
    Transform T;
    bool fits = false;
    for (int attempt = 0; attempt <= ranges_.max_resample && !fits; ++attempt) {
      if (attempt > 0) ++counts_.resampled;
      T = sample_transform(ranges_, rng);
      apply_action(T, u, u_new);
      fits = within_bounds(u_new);
    }
    if (!fits) {
      ++counts_.rejected;
      continue;
    }
    std::copy_n(u_new, act, u);
    for (std::span<float> o : {b.o, b.o2}) {
      float* row = &o[i * obs];
      apply_observation(T, layout_, row, scratch_.data());
      std::copy(scratch_.begin(), scratch_.end(), row);
    }
    for (std::span<float> g : {b.g, b.ag2}) {
      float* row = &g[i * goal];
      float moved[3];
      apply_position(T, row, moved);
      std::copy_n(moved, goal, row);
    }
    ++counts_.augmented;
  }
  // isometries keep distances, so this changes a reward only by float rounding at the threshold
  reward_(b.ag2, b.g, b.r);
}

}  // namespace tdaher::augment
