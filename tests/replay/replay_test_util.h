// Episodes whose entries encode where they came from: o[t] = (id, t, ...), ag[t] = (id, t, 0.5),
// g[t] = (-1, -1, -1), u[t] = (id, t, 0, 0); so a sampled transition tells its episode and steps.
#pragma once

#include "tdaher/replay/episode_store.h"

namespace tdaher::replay {

inline EpisodeShape test_shape() { return {/*obs_dim=*/5, /*goal_dim=*/3, /*action_dim=*/4, /*steps=*/50}; }

inline Episode marked_episode(const EpisodeShape& s, float id) {
  Episode ep;
  for (int t = 0; t <= s.steps; ++t) {
    for (int i = 0; i < s.obs_dim; ++i) ep.o.push_back(i == 0 ? id : i == 1 ? static_cast<float>(t) : 0.25f);
    ep.ag.insert(ep.ag.end(), {id, static_cast<float>(t), 0.5f});
    if (t == s.steps) break;
    ep.g.insert(ep.g.end(), {-1.0f, -1.0f, -1.0f});
    ep.u.insert(ep.u.end(), {id, static_cast<float>(t), 0.0f, 0.0f});
  }
  return ep;
}

}  // namespace tdaher::replay
