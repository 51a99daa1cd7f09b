#include "tdaher/replay/episode_store.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace tdaher::replay {
namespace {

void check_array(const char* name, const std::vector<float>& v, std::size_t expected) {
  if (v.size() != expected) {
    throw std::invalid_argument(std::string("episode.") + name + " has " + std::to_string(v.size()) +
                                " values, expected " + std::to_string(expected));
  }
  const auto bad = std::find_if(v.begin(), v.end(), [](float x) { return !std::isfinite(x); });
  if (bad != v.end()) {
    throw std::invalid_argument(std::string("episode.") + name + "[" + std::to_string(bad - v.begin()) +
                                "] is not finite");
  }
}

}  // namespace

void validate_episode(const EpisodeShape& s, const Episode& ep) {
  const auto T = static_cast<std::size_t>(s.steps);
  check_array("o", ep.o, (T + 1) * s.obs_dim);
  check_array("ag", ep.ag, (T + 1) * s.goal_dim);
  check_array("g", ep.g, T * s.goal_dim);
  check_array("u", ep.u, T * s.action_dim);
}

EpisodeStore::EpisodeStore(EpisodeShape shape, std::int64_t capacity_transitions)
    : shape_(shape), capacity_(std::max<std::int64_t>(1, capacity_transitions / shape.steps)) {
  if (shape.obs_dim <= 0 || shape.goal_dim <= 0 || shape.action_dim <= 0 || shape.steps <= 0) {
    throw std::invalid_argument("EpisodeStore: dimensions must be positive");
  }
  const auto n = static_cast<std::size_t>(capacity_);
  o_.resize(n * (shape.steps + 1) * shape.obs_dim);
  ag_.resize(n * (shape.steps + 1) * shape.goal_dim);
  g_.resize(n * shape.steps * shape.goal_dim);
  u_.resize(n * shape.steps * shape.action_dim);
}

void EpisodeStore::insert(const Episode& ep) {
  validate_episode(shape_, ep);
  std::copy(ep.o.begin(), ep.o.end(), o_.begin() + static_cast<std::ptrdiff_t>(row(next_, 0, shape_.steps + 1) * shape_.obs_dim));
  std::copy(ep.ag.begin(), ep.ag.end(), ag_.begin() + static_cast<std::ptrdiff_t>(row(next_, 0, shape_.steps + 1) * shape_.goal_dim));
  std::copy(ep.g.begin(), ep.g.end(), g_.begin() + static_cast<std::ptrdiff_t>(row(next_, 0, shape_.steps) * shape_.goal_dim));
  std::copy(ep.u.begin(), ep.u.end(), u_.begin() + static_cast<std::ptrdiff_t>(row(next_, 0, shape_.steps) * shape_.action_dim));
  next_ = (next_ + 1) % capacity_;
  size_ = std::min(size_ + 1, capacity_);
  ++inserted_;
}

std::int64_t EpisodeStore::bytes() const {
  return static_cast<std::int64_t>((o_.size() + ag_.size() + g_.size() + u_.size()) * sizeof(float));
}

}  // namespace tdaher::replay
