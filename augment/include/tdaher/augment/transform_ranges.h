// The ranges TDA draws its random transforms from, as the run config's tda block holds them (its
// defaults are the run's): no dependencies, so that config/ can embed it.
#pragma once

namespace tdaher::augment {

struct TransformRanges {
  bool translate = true;
  double translate_x = 0.05, translate_y = 0.05, translate_z = 0.0;  // uniform in +-range (m)
  bool rotate = true;
  double rotate_max_deg = 15.0;  // uniform angle in +-range about the vertical through the pivot
  double pivot_x = 1.3, pivot_y = 0.75;
  bool mirror = true;
  double mirror_y = 0.7441;  // the robot's own sagittal plane (base_link y, Gymnasium-Robotics' fetch.py _env_setup)
  double mirror_prob = 0.5;
  int max_resample = 10;
};

}  // namespace tdaher::augment
