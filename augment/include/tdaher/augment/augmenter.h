// Transformed data augmentation of sampled transition batches: with probability
// p = eps m / (1 + eps m) (the sample-time form of the paper's m copies per transition at
// participation eps), a transition's o, o2, u, g and ag2 are moved by one random workspace
// transform and its reward recomputed. A transform that would push the action outside [-1, 1]
// is re-drawn up to max_resample times; if none fits, the transition stays as it was.
#pragma once

#include <cstdint>
#include <random>
#include <span>

#include "tdaher/augment/transform.h"
#include "tdaher/augment/transform_ranges.h"
#include "tdaher/replay/her_sampler.h"

namespace tdaher::augment {

// Draws mirror (with mirror_prob), then rotation, then translation: T = Tr o Rot o Mir.
Transform sample_transform(const TransformRanges& ranges, std::mt19937_64& rng);

struct AugmentCounts {
  std::int64_t sampled = 0;    // transitions offered
  std::int64_t augmented = 0;  // transitions transformed
  std::int64_t resampled = 0;  // transforms re-drawn because the action left the bounds
  std::int64_t rejected = 0;   // transitions left unaugmented after max_resample re-draws
};

class Augmenter {
 public:
  Augmenter(const envs::ObsLayout& layout, TransformRanges ranges, int copies, replay::RewardFn reward);

  // Augments `batch` (n transitions, as the HER sampler wrote it) in place at participation eps.
  void apply(double epsilon, const replay::BatchOut& batch, std::mt19937_64& rng);

  static double probability(double epsilon, int copies) { return epsilon * copies / (1.0 + epsilon * copies); }
  const AugmentCounts& counts() const { return counts_; }
  void reset_counts() { counts_ = {}; }

 private:
  const envs::ObsLayout& layout_;
  TransformRanges ranges_;
  int copies_;
  replay::RewardFn reward_;
  AugmentCounts counts_;
  std::vector<float> scratch_;
};

}  // namespace tdaher::augment
