// How a rollout worker explores, as the run config's explore block holds it (its defaults are the
// run's): no dependencies, so that config/ can embed it.
#pragma once

namespace tdaher::actor {

struct Exploration {
  double random_eps = 0.3;  // probability that an action is replaced by a uniform random one
  double noise_eps = 0.2;   // Gaussian std, as a fraction of max_u, added before clipping
  // Probability, at each exploring step while the gripper is more than kApproachRadius from the
  // object, that the step moves the gripper toward the object instead (a proportional move plus
  // the same Gaussian noise, never a random action): RHER's self-guided exploration, with a
  // scripted reach where RHER uses its learned one. 0: off. Needs a task with an object.
  double approach_p = 0;
  // With RHER's relay (learner/relay.h, her.relay: the policy's goal input is [reach goal | task
  // goal]): at each exploring step while the gripper is more than kApproachRadius from the object,
  // the probability that the policy acts on the reach goal (the object) instead, with the Gaussian
  // noise but never a random action. Test episodes act on the task.
  double relay_p = 0.5;
};

}  // namespace tdaher::actor
