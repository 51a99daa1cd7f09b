// Helpers for the DDS tests: unique run names, options on loopback, sample messages, and a
// check that nothing this process put in /dev/shm stays behind.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <set>
#include <string>

#include "tdaher/dds/dds.h"

namespace tdaher::dds::test {

using namespace std::chrono_literals;

// Bounded waits: discovery on loopback takes 5 ms to about 3 s (one announcement period).
// Time limits of the end-to-end tests are multiplied by $TDAHER_TEST_TIME_SCALE (default 1): the
// sanitizer suite (ctest preset debug) sets it, as everything runs several times slower there.
inline double test_time_scale() {
  const char* v = std::getenv("TDAHER_TEST_TIME_SCALE");
  const double x = v != nullptr ? std::strtod(v, nullptr) : 1.0;
  return x >= 1.0 ? x : 1.0;
}
template <class Rep, class Period> std::chrono::milliseconds scaled(std::chrono::duration<Rep, Period> d) {
  return std::chrono::milliseconds(
      static_cast<std::int64_t>(std::chrono::duration<double, std::milli>(d).count() * test_time_scale()));
}

inline constexpr auto kMatchTimeout = 8s;
inline constexpr auto kTakeTimeout = 5s;

// With a '-' on purpose: the default run names have one, and Cyclone DDS refuses it in a topic
// name as it is (dds::topic_prefix maps it), so every DDS test runs the mapping on its vendor.
inline std::string unique_run(const std::string& name) { return name + "-" + std::to_string(::getpid()); }

inline ParticipantOptions options(Vendor vendor, int domain, const std::string& run) {
  ParticipantOptions o;
  o.vendor = vendor;
  o.domain_id = domain;
  o.run = run;
  return o;
}

// Deterministic, distinct values so a reordered or truncated field shows up.
inline std::vector<float> ramp(std::size_t n, float start) {
  std::vector<float> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = start + 0.25f * static_cast<float>(i);
  return v;
}

inline Episode make_episode(const std::string& run, std::uint64_t seq) {
  Episode e;
  e.run = run;
  e.actor_id = 3;
  e.episode_seq = seq;
  e.policy_version = 17;
  e.obs_dim = 25;
  e.goal_dim = 3;
  e.action_dim = 4;
  e.steps = 50;
  const float base = static_cast<float>(seq);
  e.o = ramp(51 * 25, base);
  e.ag = ramp(51 * 3, base + 1);
  e.g = ramp(50 * 3, base + 2);
  e.u = ramp(50 * 4, base - 3);
  e.success = true;
  e.episode_return = -12.5f;
  return e;
}

inline PolicyWeights make_weights(const std::string& run, std::uint32_t version, std::size_t floats) {
  return PolicyWeights{run, 0, version, ramp(floats, static_cast<float>(version))};
}

// 1 MiB of parameters.
inline constexpr std::size_t kMegabyteFloats = (1u << 20) / sizeof(float);

// How many Fast DDS data-sharing writer pools process `pid` maps: a data-sharing writer maps its
// own, and a reader those of the writers it shares with. A pool is /dev/shm/fast_datasharing_
// <guid prefix>_<entity id>, the id's last number the entity kind: 3 for an unkeyed writer (a
// data-sharing reader maps a small segment of its own too, kind 4).
inline int mapped_writer_pools(pid_t pid) {
  std::ifstream maps("/proc/" + std::to_string(pid) + "/maps");
  std::set<std::string> files;
  for (std::string line; std::getline(maps, line);) {
    const auto at = line.find("/dev/shm/fast_datasharing_");
    if (at == std::string::npos) continue;
    std::string file = line.substr(at);
    if (const auto sp = file.find(' '); sp != std::string::npos) file.resize(sp);
    if (file.ends_with(".3")) files.insert(file);
  }
  return static_cast<int>(files.size());
}

// Each test owns its domain, so it may remove that domain's orphaned port files (dds.h).
using tdaher::dds::remove_leftover_shm;

}  // namespace tdaher::dds::test
