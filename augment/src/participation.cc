#include "tdaher/augment/participation.h"

#include <stdexcept>

namespace tdaher::augment {

RewardBasedSchedule::RewardBasedSchedule(double r_target, double r_threshold, int n_steps)
    : r_threshold0_(r_threshold), r_refresh_((r_target - r_threshold) / n_steps), n_steps_(n_steps) {
  if (n_steps <= 0) throw std::invalid_argument("participation schedule: n_steps must be positive");
}

double RewardBasedSchedule::epsilon() const { return 1.0 - static_cast<double>(steps_taken_) / n_steps_; }

void RewardBasedSchedule::observe(double metric) {
  if (steps_taken_ < n_steps_ && metric > threshold()) ++steps_taken_;
}

}  // namespace tdaher::augment
