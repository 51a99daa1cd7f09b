#include "tdaher/replay/episode_store.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <istream>
#include <ostream>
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

constexpr std::array<char, 8> kMagic{'T', 'D', 'A', 'H', 'E', 'P', 'S', 'T'};
constexpr std::int64_t kVersion = 1;

template <class T> void put(std::ostream& out, const T* data, std::size_t n) {
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(n * sizeof(T)));
}
template <class T> void get(std::istream& in, T* data, std::size_t n, const char* what) {
  in.read(reinterpret_cast<char*>(data), static_cast<std::streamsize>(n * sizeof(T)));
  if (!in) throw std::runtime_error(std::string("episode store checkpoint: cut short in ") + what);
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
  std::copy(ep.o.begin(), ep.o.end(),
            o_.begin() + static_cast<std::ptrdiff_t>(row(next_, 0, shape_.steps + 1) * shape_.obs_dim));
  std::copy(ep.ag.begin(), ep.ag.end(),
            ag_.begin() + static_cast<std::ptrdiff_t>(row(next_, 0, shape_.steps + 1) * shape_.goal_dim));
  std::copy(ep.g.begin(), ep.g.end(),
            g_.begin() + static_cast<std::ptrdiff_t>(row(next_, 0, shape_.steps) * shape_.goal_dim));
  std::copy(ep.u.begin(), ep.u.end(),
            u_.begin() + static_cast<std::ptrdiff_t>(row(next_, 0, shape_.steps) * shape_.action_dim));
  next_ = (next_ + 1) % capacity_;
  size_ = std::min(size_ + 1, capacity_);
  ++inserted_;
}

std::int64_t EpisodeStore::bytes() const {
  return static_cast<std::int64_t>((o_.size() + ag_.size() + g_.size() + u_.size()) * sizeof(float));
}

// Layout: magic, version, shape (obs, goal, action, steps), capacity, size, next, inserted (i64
// each), then the o, ag, g, u rows of the first `size` slots.
void EpisodeStore::save(std::ostream& out) const {
  put(out, kMagic.data(), kMagic.size());
  const std::array<std::int64_t, 9> header{kVersion,  shape_.obs_dim, shape_.goal_dim, shape_.action_dim, shape_.steps,
                                           capacity_, size_,          next_,           inserted_};
  put(out, header.data(), header.size());
  const auto n = static_cast<std::size_t>(size_);
  put(out, o_.data(), n * (shape_.steps + 1) * shape_.obs_dim);
  put(out, ag_.data(), n * (shape_.steps + 1) * shape_.goal_dim);
  put(out, g_.data(), n * shape_.steps * shape_.goal_dim);
  put(out, u_.data(), n * shape_.steps * shape_.action_dim);
  if (!out) throw std::runtime_error("episode store checkpoint: write failed");
}

void EpisodeStore::load(std::istream& in) {
  std::array<char, 8> magic{};
  get(in, magic.data(), magic.size(), "the magic");
  if (magic != kMagic) throw std::runtime_error("not a TDAHER episode store checkpoint (bad magic)");
  std::array<std::int64_t, 9> h{};
  get(in, h.data(), h.size(), "the header");
  if (h[0] != kVersion)
    throw std::runtime_error("episode store checkpoint version " + std::to_string(h[0]) + ", expected 1");
  const std::array<std::int64_t, 5> want{shape_.obs_dim, shape_.goal_dim, shape_.action_dim, shape_.steps, capacity_};
  if (!std::equal(want.begin(), want.end(), h.begin() + 1)) {
    throw std::runtime_error("episode store checkpoint of another shape or capacity (obs " + std::to_string(h[1]) +
                             ", steps " + std::to_string(h[4]) + ", capacity " + std::to_string(h[5]) +
                             " episodes; this store: obs " + std::to_string(shape_.obs_dim) + ", capacity " +
                             std::to_string(capacity_) + ")");
  }
  const std::int64_t size = h[6], next = h[7], inserted = h[8];
  if (size < 0 || size > capacity_ || next < 0 || next >= capacity_ || inserted < size) {
    throw std::runtime_error("episode store checkpoint: inconsistent size / position / count");
  }
  // Into copies, so a short stream leaves this store as it was.
  std::vector<float> o(o_.size()), ag(ag_.size()), g(g_.size()), u(u_.size());
  const auto n = static_cast<std::size_t>(size);
  get(in, o.data(), n * (shape_.steps + 1) * shape_.obs_dim, "o");
  get(in, ag.data(), n * (shape_.steps + 1) * shape_.goal_dim, "ag");
  get(in, g.data(), n * shape_.steps * shape_.goal_dim, "g");
  get(in, u.data(), n * shape_.steps * shape_.action_dim, "u");
  o_.swap(o);
  ag_.swap(ag);
  g_.swap(g);
  u_.swap(u);
  size_ = size;
  next_ = next;
  inserted_ = inserted;
}

}  // namespace tdaher::replay
