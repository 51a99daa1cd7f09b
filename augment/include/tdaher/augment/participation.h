// The participation factor eps: the share of training data that is augmented decays as the agent
// improves. RewardBased is the paper's Algorithm 1: start at eps = 1 and threshold R0; each time the
// metric exceeds the threshold, raise the threshold by (R_target - R0) / n_steps and lower eps by
// 1 / n_steps, so eps reaches 0 when the metric reaches R_target. Constant and Exponential exist
// for ablations.
#pragma once

#include <memory>
#include <string>

namespace tdaher::augment {

class ParticipationSchedule {
 public:
  virtual ~ParticipationSchedule() = default;
  virtual double epsilon() const = 0;
  // Called once per epoch with that epoch's metric (test success rate or mean test return).
  virtual void observe(double metric) = 0;
};

class RewardBasedSchedule : public ParticipationSchedule {
 public:
  RewardBasedSchedule(double r_target, double r_threshold, int n_steps);
  double epsilon() const override;
  void observe(double metric) override;
  double threshold() const { return r_threshold0_ + steps_taken_ * r_refresh_; }
  int steps_taken() const { return steps_taken_; }

 private:
  double r_threshold0_, r_refresh_;
  int n_steps_;
  int steps_taken_ = 0;  // eps = 1 - steps_taken / n_steps: exact, no drift from repeated subtraction
};

class ConstantSchedule : public ParticipationSchedule {
 public:
  explicit ConstantSchedule(double epsilon) : epsilon_(epsilon) {}
  double epsilon() const override { return epsilon_; }
  void observe(double) override {}

 private:
  double epsilon_;
};

// eps = eps0 * decay^epochs.
class ExponentialSchedule : public ParticipationSchedule {
 public:
  ExponentialSchedule(double epsilon0, double decay) : epsilon_(epsilon0), decay_(decay) {}
  double epsilon() const override { return epsilon_; }
  void observe(double) override { epsilon_ *= decay_; }

 private:
  double epsilon_, decay_;
};

}  // namespace tdaher::augment
