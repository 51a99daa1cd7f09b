// The eval rounds of a distributed run, DDS-free: which actor workers report each round, and the
// results collected into rounds (the learner's progress.csv rows, the replay's schedule, the
// monitor's test success).
#pragma once

#include <cstdint>
#include <map>
#include <vector>

#include "tdaher/experiment/schedule.h"

namespace tdaher::experiment {

// One actor's result of an eval round as it arrives (the wire's EvalResult, less run and run id).
struct RoundResult {
  std::uint32_t actor_id = 0;
  std::uint32_t policy_version = 0;
  std::uint32_t episodes = 0;
  float success_rate = 0.0f;
  float mean_return = 0.0f;
};

// The actor workers that report each eval round: lockstep, train.n_actors; async, the first
// train.n_actors of the run's `actors` (experiment::ActorLoop::evaluates_rounds).
int eval_actors(const NodeSchedule& schedule, int actors);

// Collects EvalResults into rounds (the round a policy_version is in: the run clock's
// NodeSchedule::rounds_by), one result per actor per round. A round is complete when `expected`
// actors reported, or when a later round has started (actors that died in between do not hold it up).
class EvalRounds {
 public:
  struct Round {
    int round = 0;
    std::uint32_t policy_version = 0;  // the lowest version reported for it
    int actors = 0, episodes = 0;
    double success_sum = 0, return_sum = 0;  // weighted by episodes
    double success_rate() const { return episodes ? success_sum / episodes : 0.0; }
    double mean_return() const { return episodes ? return_sum / episodes : 0.0; }
  };
  EvalRounds(const NodeSchedule& clock, int expected) : clock_(clock), expected_(expected) {}
  // false, and nothing kept, for a result that cannot be the run's: an actor id outside
  // 0..expected-1, or a version above `newest_version` (the newest published, where known).
  // A repeat (a restarted actor's) or a result for a finished round is ignored (true).
  bool add(const RoundResult& result, std::uint32_t newest_version = UINT32_MAX);
  // Whether add() would keep or ignore `result` rather than refuse it (checked before its
  // sender is bound: nodes/sender_binding.h).
  bool plausible(const RoundResult& result, std::uint32_t newest_version = UINT32_MAX) const;
  // Rounds below `round` are over (a resumed learner's earlier ones): their results are ignored.
  void skip_before(int round);
  // Completed rounds not yet returned, in order. `flush`: every pending round counts as complete.
  std::vector<Round> take_complete(bool flush = false);

 private:
  NodeSchedule clock_;
  int expected_;
  int next_ = 1;  // the first round not yet returned
  std::map<int, Round> pending_;
  std::map<int, std::vector<std::uint32_t>> seen_;  // actor ids per round
};

}  // namespace tdaher::experiment
