#include "tdaher/experiment/eval_rounds.h"

#include <algorithm>
#include <cmath>

namespace tdaher::experiment {

int eval_actors(const NodeSchedule& schedule, int actors) {
  return schedule.lockstep ? schedule.actors : std::min(actors, schedule.actors);
}

bool EvalRounds::plausible(const RoundResult& r, std::uint32_t newest_version) const {
  return r.actor_id < static_cast<std::uint32_t>(expected_) && r.policy_version <= newest_version &&
         r.success_rate >= 0.0f && r.success_rate <= 1.0f && std::isfinite(r.mean_return) && r.episodes <= 100000;
}

bool EvalRounds::add(const RoundResult& r, std::uint32_t newest_version) {
  if (!plausible(r, newest_version)) return false;
  const int k = clock_.rounds_by(r.policy_version);
  if (k < next_ || r.episodes == 0) return true;
  auto& seen = seen_[k];
  if (std::find(seen.begin(), seen.end(), r.actor_id) != seen.end()) return true;  // a restarted actor's repeat
  seen.push_back(r.actor_id);
  Round& round = pending_[k];
  if (round.actors == 0) {
    round.round = k;
    round.policy_version = r.policy_version;
  }
  round.policy_version = std::min(round.policy_version, r.policy_version);
  round.actors += 1;
  round.episodes += static_cast<int>(r.episodes);
  // A count of successes: rounded, so a round's rate is exactly the in-process trainer's.
  round.success_sum += std::round(static_cast<double>(r.success_rate) * r.episodes);
  round.return_sum += static_cast<double>(r.mean_return) * r.episodes;
  return true;
}

void EvalRounds::skip_before(int round) {
  next_ = std::max(next_, round);
  pending_.erase(pending_.begin(), pending_.lower_bound(next_));
  seen_.erase(seen_.begin(), seen_.lower_bound(next_));
}

std::vector<EvalRounds::Round> EvalRounds::take_complete(bool flush) {
  std::vector<Round> out;
  while (!pending_.empty()) {
    auto it = pending_.begin();
    const bool later_started = pending_.size() > 1;
    if (!(flush || it->second.actors >= expected_ || later_started)) break;
    out.push_back(it->second);
    next_ = it->first + 1;
    seen_.erase(it->first);
    pending_.erase(it);
  }
  return out;
}

}  // namespace tdaher::experiment
