// The checks every received wire message passes in the distributed nodes, on arbitrary bytes.
// The first byte picks the message:
//   0: an Episode through to_replay_episode (the replay's check: run, dims, shapes, finite and
//      plausible values, the return its own goals give), FetchPush's task and reward;
//   1: a Batch through batch_fits (the learner's check);
//   2: a stream of EvalResults through EvalRounds (the learner's and the replay's rounds).
// The rest fills the message: header fields from the next bytes, then floats (repeated from the
// start of the float area when the input runs short, so that full-size episodes are reached).
// Holds: an accepted message has the run's shapes and only values the check promises; rounds come
// out in order, once each, with rates in [0, 1] and finite returns.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <vector>

#include "fuzz_util.h"
#include "tdaher/envs/task.h"
#include "tdaher/experiment/builders.h"
#include "tdaher/experiment/eval_rounds.h"
#include "tdaher/nodes/wire_checks.h"

namespace {

namespace dds = tdaher::dds;
namespace envs = tdaher::envs;
namespace nodes = tdaher::nodes;

// Reads the input front to back; past its end, integers read 0 and floats repeat the float area.
class Input {
 public:
  Input(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}
  std::uint32_t byte() { return at_ < size_ ? data_[at_++] : 0u; }
  std::uint32_t u16() { return byte() | byte() << 8; }
  // A float from the input, or (with probability 3/4 per bit pattern) a small plausible one.
  float number() {
    if (floats_from_ == 0) floats_from_ = at_;
    if (size_ < floats_from_ + 4) return 0.0f;
    if (at_ + 4 > size_) at_ = floats_from_;
    std::uint32_t bits;
    std::memcpy(&bits, data_ + at_, 4);
    at_ += 4;
    if ((bits & 3u) != 0) return static_cast<float>(static_cast<std::int32_t>(bits >> 2) % 20000) / 10000.0f;
    float v;
    std::memcpy(&v, &bits, 4);
    return v;
  }
  // `right` unless the next byte says otherwise (1 in 8: a value from the input).
  std::uint32_t dim(std::uint32_t right) {
    const std::uint32_t b = byte();
    return (b & 7u) == 7u ? b >> 3 : right;
  }

 private:
  const std::uint8_t* data_;
  std::size_t size_, at_ = 0, floats_from_ = 0;
};

std::vector<float> numbers(Input& in, std::size_t n) {
  std::vector<float> v(n);
  for (float& x : v) x = in.number();
  return v;
}

const envs::TaskSpec& push() {
  static const envs::TaskSpec& task = *envs::find_task("FetchPush");
  return task;
}

void episode(Input& in) {
  const auto& task = push();
  static const auto reward = tdaher::experiment::reward_fn(task, envs::RewardType::kSparse);
  dds::Episode m;
  m.run = (in.byte() & 15u) == 15u ? "other" : "fuzz";
  m.obs_dim = in.dim(static_cast<std::uint32_t>(task.obs_dim()));
  m.goal_dim = in.dim(envs::kGoalDim);
  m.action_dim = in.dim(envs::kActionDim);
  m.steps = in.dim(envs::kMaxEpisodeSteps);
  const std::size_t T = in.dim(m.steps);
  m.o = numbers(in, (T + 1) * in.dim(m.obs_dim));
  m.ag = numbers(in, (T + 1) * in.dim(m.goal_dim));
  m.g = numbers(in, T * in.dim(m.goal_dim));
  m.u = numbers(in, T * in.dim(m.action_dim));
  m.episode_return = -static_cast<float>(in.byte() % 64) + in.number();
  tdaher::replay::Episode e;
  try {
    e = nodes::to_replay_episode(m, "fuzz", {task, 1.0f, reward});
  } catch (const std::invalid_argument&) {
    return;
  }
  const std::size_t steps = envs::kMaxEpisodeSteps, od = task.obs_dim(), gd = envs::kGoalDim;
  FUZZ_CHECK(m.run == "fuzz" && m.steps == steps);
  FUZZ_CHECK(e.o.size() == (steps + 1) * od && e.ag.size() == (steps + 1) * gd && e.g.size() == steps * gd &&
             e.u.size() == steps * envs::kActionDim);
  for (float x : e.o) FUZZ_CHECK(std::isfinite(x) && std::fabs(x) <= nodes::kMaxAbsObservation);
  for (float x : e.ag) FUZZ_CHECK(std::isfinite(x) && std::fabs(x) <= nodes::kMaxAbsPosition);
  for (float x : e.g) FUZZ_CHECK(std::isfinite(x) && std::fabs(x) <= nodes::kMaxAbsPosition);
  for (float x : e.u) FUZZ_CHECK(std::isfinite(x) && std::fabs(x) <= 1.0f + 1e-5f);
  // The return is the rewards' sum: in [-T, 0] for the sparse reward, up to the tolerance.
  FUZZ_CHECK(m.episode_return <= nodes::kReturnTolerance + 1e-3 &&
             m.episode_return >= -static_cast<double>(steps) * (1 + 1e-3) - nodes::kReturnTolerance);
}

void batch(Input& in) {
  const auto& task = push();
  const nodes::BatchShape shape{task.obs_dim(), envs::kGoalDim, envs::kActionDim, 8, envs::kMaxEpisodeSteps};
  dds::Batch b;
  b.kind = static_cast<dds::BatchKind>(in.byte() % 3);
  b.episodes = in.byte() % 4;
  b.successes = in.byte() % 5;
  const std::uint32_t rows = b.kind == dds::BatchKind::kNormalizer ? b.episodes * envs::kMaxEpisodeSteps : 8u;
  b.size = in.dim(rows);
  b.obs_dim = in.dim(static_cast<std::uint32_t>(shape.obs_dim));
  b.goal_dim = in.dim(envs::kGoalDim);
  b.action_dim = in.dim(envs::kActionDim);
  b.augmented = in.byte() % 12;
  const std::size_t n = b.size;
  b.o = numbers(in, n * in.dim(b.obs_dim));
  b.g = numbers(in, n * in.dim(b.goal_dim));
  b.u = numbers(in, n * in.dim(b.action_dim));
  b.o2 = numbers(in, n * in.dim(b.obs_dim));
  b.r = numbers(in, in.dim(b.size));
  b.epsilon = in.number();
  if (!nodes::batch_fits(b, shape)) return;
  FUZZ_CHECK(b.size > 0 && b.o.size() == n * shape.obs_dim && b.g.size() == n * shape.goal_dim &&
             b.u.size() == n * shape.action_dim && b.o2.size() == b.o.size() && b.r.size() == n);
  FUZZ_CHECK(b.kind == dds::BatchKind::kNormalizer
                 ? n == std::size_t{b.episodes} * envs::kMaxEpisodeSteps && b.successes <= b.episodes
                 : b.kind == dds::BatchKind::kTraining && n == 8 && b.augmented <= n);
  for (const auto* a : {&b.o, &b.g, &b.u, &b.o2, &b.r}) {
    for (float x : *a) FUZZ_CHECK(std::isfinite(x));
  }
}

void eval_rounds(Input& in) {
  const int per = 1 + static_cast<int>(in.byte() % 4), expected = 1 + static_cast<int>(in.byte() % 4);
  const std::uint32_t newest = in.u16();
  tdaher::experiment::NodeSchedule clock;
  clock.versions_per_eval = per;
  tdaher::experiment::EvalRounds rounds(clock, expected);
  int last = 0;
  const auto take = [&](bool flush) {
    for (const auto& r : rounds.take_complete(flush)) {
      FUZZ_CHECK(r.round > last);  // in order, each once
      last = r.round;
      FUZZ_CHECK(r.round >= 1 &&
                 r.policy_version / static_cast<std::uint32_t>(per) == static_cast<std::uint32_t>(r.round));
      FUZZ_CHECK(r.policy_version <= newest);
      FUZZ_CHECK(r.actors >= 1 && r.actors <= expected && r.episodes >= r.actors);
      FUZZ_CHECK(r.success_rate() >= 0.0 && r.success_rate() <= 1.0 && std::isfinite(r.mean_return()));
    }
  };
  for (int i = 0; i < 64; ++i) {
    dds::EvalResult r;
    r.actor_id = in.byte() % 8;
    r.policy_version = in.u16();
    r.episodes = in.byte();
    if (r.episodes == 255) r.episodes = 1u << 20;
    r.success_rate = in.number();
    r.mean_return = in.number();
    const bool plausible = r.actor_id < static_cast<std::uint32_t>(expected) && r.policy_version <= newest &&
                           r.success_rate >= 0.0f && r.success_rate <= 1.0f && std::isfinite(r.mean_return) &&
                           r.episodes <= 100000;
    FUZZ_CHECK(rounds.add(nodes::round_result(r), newest) == plausible);
    if (in.byte() % 4 == 0) take(false);
  }
  take(true);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  Input in(data + 1, size - 1);
  switch (data[0] % 3) {
    case 0: episode(in); break;
    case 1: batch(in); break;
    default: eval_rounds(in); break;
  }
  return 0;
}
