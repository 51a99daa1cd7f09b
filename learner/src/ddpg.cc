#include "tdaher/learner/ddpg.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <stdexcept>
#include <string>
#include <utility>

#include <omp.h>

#include "actor_io.h"
#include "tdaher/util/finite.h"

namespace tdaher::learner {
namespace {

// Distinct initialisation streams for the actor and the critics from one config seed.
constexpr std::uint64_t kCriticSeedOffset = 0x9E3779B97F4A7C15ULL;
constexpr std::uint64_t kCritic2SeedOffset = 0xD1B54A32D192ED03ULL;
constexpr std::uint64_t kTargetDrawSeedOffset = 0x8CB92BA72F3D8DD7ULL;
constexpr int kMaxCritics = 16;
constexpr int kMaxThreads = 256;
// Ddpg::update on 2 threads, 3 x 256 nets, split by pass against by rows (learner_bench, one run):
// bf16 1.07 against 1.16 ms at batch 256, 2.05 against 2.11 at 512, but 4.41 against 4.19 at
// 1024 and 9.5 against 9.1 at 2048; fp32 the same at 256 and 512 (1.8, 3.5 ms), slower beyond
// (7.6 against 6.9 at 1024). A slice of more rows than this is split by rows only.
constexpr int kMaxPassSplitRows = 512;

// SplitMix64's output function: a well-mixed 64-bit value of x.
std::uint64_t mix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

// Critic k > 0's initialisation stream (k = 1: the twin's, as before ensembles; critic 0 has
// kCriticSeedOffset).
std::uint64_t critic_seed_offset(int k) {
  return k == 1 ? kCritic2SeedOffset : mix(kCritic2SeedOffset + static_cast<std::uint64_t>(k));
}

int critic_count(const DdpgConfig& c) { return c.twin_critics ? 2 : c.critics; }

Mlp make_critic(const DdpgConfig& config, std::uint64_t seed_offset = kCriticSeedOffset) {
  return Mlp(config.obs_dim + config.goal_dim + config.action_dim,
             std::vector<int>(static_cast<std::size_t>(config.layers), config.hidden), 1, OutputActivation::kIdentity,
             config.seed + seed_offset, detail::hidden_norm(config));
}

void check_batch(const TransitionBatch& batch, const DdpgConfig& config) {
  const auto n = static_cast<std::size_t>(batch.size);
  const auto obs = static_cast<std::size_t>(config.obs_dim);
  if (batch.size <= 0 || batch.o.size() != n * obs || batch.o2.size() != n * obs ||
      batch.g.size() != n * static_cast<std::size_t>(config.goal_dim) ||
      batch.u.size() != n * static_cast<std::size_t>(config.action_dim) || batch.r.size() != n) {
    throw std::invalid_argument("Ddpg::update: TransitionBatch of size " + std::to_string(batch.size) +
                                " does not have size x {obs, goal, action, obs, 1} values in "
                                "{o, g, u, o2, r}");
  }
}

detail::InputNormalization input_normalization(const Normalizer& obs, const Normalizer& goal) {
  return {obs.mean(), obs.stddev(), goal.mean(), goal.stddev()};
}

// Part k of `parts` of n values: [begin, end), cut at multiples of 16 floats (64 bytes, one
// AVX-512 register), so that each part's vectorised loop takes the values one loop over all of
// them would, with the same operations.
std::pair<std::size_t, std::size_t> part_of(std::size_t n, int k, int parts) {
  const auto cut = [&](int i) {
    return i == parts ? n : n * static_cast<std::size_t>(i) / static_cast<std::size_t>(parts) / 16 * 16;
  };
  return {cut(k), cut(k + 1)};
}

// The parameter-wise step's unit of work: 64 KiB of each array, a multiple of 16 values.
constexpr std::size_t kStepChunk = 16384;
int chunks_of(std::size_t values) { return static_cast<int>((values + kStepChunk - 1) / kStepChunk); }

void polyak_average(float polyak, std::span<const float> main, std::span<float> target) {
  const auto n = static_cast<Eigen::Index>(target.size());
  Eigen::Map<Eigen::ArrayXf> t(target.data(), n);
  t = polyak * t + (1.0f - polyak) * Eigen::Map<const Eigen::ArrayXf>(main.data(), n);
}

}  // namespace

void validate(const DdpgConfig& c) {
  auto require = [](bool ok, const char* what) {
    if (!ok) throw std::invalid_argument(std::string("DdpgConfig: ") + what);
  };
  require(c.obs_dim > 0 && c.goal_dim > 0 && c.action_dim > 0, "obs_dim, goal_dim and action_dim must be positive");
  require(c.hidden > 0 && c.layers >= 0, "hidden must be positive and layers non-negative");
  require(c.actor_lr > 0 && c.critic_lr > 0, "learning rates must be positive");
  require(c.polyak >= 0 && c.polyak <= 1, "polyak must lie in [0, 1]");
  require(c.target_update_every >= 0, "target_update_every must be non-negative");
  require(c.gamma >= 0 && c.gamma <= 1, "gamma must lie in [0, 1]");
  require(c.action_l2 >= 0, "action_l2 must be non-negative");
  require(c.max_u > 0 && c.clip_return > 0 && c.clip_obs > 0, "max_u, clip_return and clip_obs must be positive");
  require(c.norm_eps > 0 && c.norm_clip > 0, "norm_eps and norm_clip must be positive");
  require(c.threads >= 1 && c.threads <= kMaxThreads, "threads must lie in [1, 256]");
  require(c.critics >= 1 && c.critics <= kMaxCritics, "critics must lie in [1, 16]");
  require(c.target_critics >= 0 && c.target_critics <= c.critics,
          "target_critics must lie in [0, critics] (0: all critics)");
  require(c.actor_every >= 1, "actor_every must be positive");
  require(!(c.twin_critics && (c.critics > 1 || c.target_critics > 0)),
          "twin_critics and an ensemble of critics (critics, target_critics) exclude each other");
  require(c.precision == Precision::kFp32 || bf16_supported(),
          "precision bf16 needs the libxsmm build (TDAHER_GEMM=libxsmm) on an AVX-512 CPU, and this one has none: "
          "use fp32");
}

Ddpg::Ddpg(const DdpgConfig& config)
    : config_(config),
      actor_((validate(config), detail::make_actor(config, config.seed))),
      critic_(make_critic(config)),
      target_actor_(actor_),
      target_critic_(critic_),
      actor_adam_(actor_.num_parameters(), config.actor_lr),
      critic_adam_(critic_.num_parameters(), config.critic_lr),
      obs_normalizer_(config.obs_dim, config.norm_eps, config.norm_clip),
      goal_normalizer_(config.goal_dim, config.norm_eps, config.norm_clip) {
  for (int k = 1; k < critic_count(config); ++k) {
    extra_critics_.push_back(make_critic(config, critic_seed_offset(k)));
    extra_targets_.push_back(extra_critics_.back());
    extra_adams_.emplace_back(extra_critics_.back().num_parameters(), config.critic_lr);
  }
  for (Mlp* net : {&actor_, &critic_, &target_actor_, &target_critic_}) net->set_precision(config.precision);
  for (Mlp& net : extra_critics_) net.set_precision(config.precision);
  for (Mlp& net : extra_targets_) net.set_precision(config.precision);
  // A target net changes only every target_update_every updates (or by update_target()), and its
  // parameters are written only between updates: in bf16 its rounded weights are kept until then
  // (the actor and critics change every update, and each of their layouts is taken once an update).
  target_actor_.keep_rounded_weights(true);
  target_critic_.keep_rounded_weights(true);
  for (Mlp& net : extra_targets_) net.keep_rounded_weights(true);
  if (config.threads > 1) Eigen::initParallel();  // the replicas below copy the nets' precision
  for (int s = 1; s < config.threads; ++s) {
    replicas_.push_back(Replica{actor_, critic_, target_actor_, target_critic_, extra_critics_, extra_targets_, {}});
  }
}

std::vector<int> Ddpg::target_critics_of(std::int64_t update) const {
  const int n = num_critics();
  std::vector<int> all(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) all[static_cast<std::size_t>(k)] = k;
  const int m = config_.target_critics;
  if (m == 0 || m >= n) return all;
  // The first m of a Fisher-Yates shuffle driven by a hash of the seed and the update's number.
  std::uint64_t state = mix(config_.seed + kTargetDrawSeedOffset) ^ static_cast<std::uint64_t>(update);
  for (int i = 0; i < m; ++i) {
    state = mix(state);
    const int j = i + static_cast<int>(state % static_cast<std::uint64_t>(n - i));
    std::swap(all[static_cast<std::size_t>(i)], all[static_cast<std::size_t>(j)]);
  }
  all.resize(static_cast<std::size_t>(m));
  std::sort(all.begin(), all.end());
  return all;
}

void Ddpg::act(const float* o, const float* g, int n, float* u) {
  act_inputs_.resize(config_.obs_dim + config_.goal_dim, n);
  const detail::InputNormalization normalization = input_normalization(obs_normalizer_, goal_normalizer_);
  detail::write_actor_input(config_, normalization, o, g, n, act_inputs_);
  detail::write_actions(actor_.forward(act_inputs_), config_.max_u, u);
}

void Ddpg::update_normalizers(const float* o, const float* g, int n) {
  const float clip = config_.clip_obs;
  const Eigen::MatrixXf obs = Eigen::Map<const Eigen::MatrixXf>(o, config_.obs_dim, n).cwiseMax(-clip).cwiseMin(clip);
  const Eigen::MatrixXf goal = Eigen::Map<const Eigen::MatrixXf>(g, config_.goal_dim, n).cwiseMax(-clip).cwiseMin(clip);
  obs_normalizer_.update(obs.data(), n);
  goal_normalizer_.update(goal.data(), n);
  obs_normalizer_.recompute_stats();
  goal_normalizer_.recompute_stats();
}

Ddpg::SliceNets Ddpg::own_nets() {
  return {actor_, critic_, target_actor_, target_critic_, extra_critics_, extra_targets_};
}

Ddpg::SliceRows Ddpg::slice_rows(const TransitionBatch& batch, int begin, int end) const {
  const auto obs_offset = static_cast<std::size_t>(begin) * static_cast<std::size_t>(config_.obs_dim);
  return {end - begin,
          batch.o.data() + obs_offset,
          batch.o2.data() + obs_offset,
          batch.g.data() + static_cast<std::size_t>(begin) * static_cast<std::size_t>(config_.goal_dim),
          batch.u.data() + static_cast<std::size_t>(begin) * static_cast<std::size_t>(config_.action_dim),
          batch.r.data() + begin,
          static_cast<float>(batch.size)};
}

Ddpg::SliceSums Ddpg::critic_gradients(SliceNets nets, SliceBuffers& b, const SliceRows& rows,
                                       const std::vector<int>& targets) const {
  const int n = rows.n;
  const int obs_goal = config_.obs_dim + config_.goal_dim;
  b.inputs.resize(obs_goal + config_.action_dim, n);
  auto observed = b.inputs.topRows(obs_goal);
  auto action_rows = b.inputs.bottomRows(config_.action_dim);
  const detail::InputNormalization normalization = input_normalization(obs_normalizer_, goal_normalizer_);
  SliceSums sums;

  // TD targets from the target nets at o2 (the goal does not change within a transition).
  detail::write_actor_input(config_, normalization, rows.o2, rows.g, n, b.inputs);
  action_rows = nets.target_actor.forward(observed);  // tanh output = pi_targ / max_u
  const Eigen::MatrixXf& q_first = nets.target_at(targets.front()).forward(b.inputs);
  if (targets.size() > 1) {
    b.q_min = q_first;
    for (std::size_t i = 1; i < targets.size(); ++i)
      b.q_min = b.q_min.cwiseMin(nets.target_at(targets[i]).forward(b.inputs));
  }
  const Eigen::MatrixXf& q_next = targets.size() > 1 ? b.q_min : q_first;
  const Eigen::Map<const Eigen::RowVectorXf> rewards(rows.r, n);
  b.targets = (rewards.array() + config_.gamma * q_next.array()).max(-config_.clip_return).min(0.0f).matrix();

  // Every critic's gradient on the stored actions.
  detail::write_actor_input(config_, normalization, rows.o, rows.g, n, b.inputs);
  action_rows = Eigen::Map<const Eigen::MatrixXf>(rows.u, config_.action_dim, n) / config_.max_u;
  const Eigen::MatrixXf& q = nets.critic.forward(b.inputs);
  sums.q = q.sum();
  sums.squared_error = (q - b.targets).squaredNorm();
  b.q_grad = (2.0f / rows.batch_size) * (q - b.targets);
  nets.critic.backward(b.q_grad, nullptr, Mlp::Gradients::kReplace);
  for (Mlp& critic : nets.extra_critics) {
    const Eigen::MatrixXf& qk = critic.forward(b.inputs);
    b.q_grad = (2.0f / rows.batch_size) * (qk - b.targets);
    critic.backward(b.q_grad, nullptr, Mlp::Gradients::kReplace);
  }
  return sums;
}

Ddpg::SliceSums Ddpg::actor_gradients(SliceNets nets, SliceBuffers& b, const SliceRows& rows,
                                      const SliceNets* critics_of) const {
  const int n = rows.n;
  const int obs_goal = config_.obs_dim + config_.goal_dim;
  const auto actions = static_cast<float>(config_.action_dim);
  b.inputs.resize(obs_goal + config_.action_dim, n);
  auto action_rows = b.inputs.bottomRows(config_.action_dim);
  SliceSums sums;

  // The gradient through the critic(s) as they are now. A critic sees pi / max_u, which is the
  // actor net's tanh output itself, so d loss / d output needs no max_u factor. An ensemble's
  // actor follows the mean of its critics' values; twin critics' follows the first. Only the
  // critics' input gradients are taken: their parameters' gradients stay the critic pass's.
  detail::write_actor_input(config_, input_normalization(obs_normalizer_, goal_normalizer_), rows.o, rows.g, n,
                            b.inputs);
  const Eigen::MatrixXf& pi = nets.actor.forward(b.inputs.topRows(obs_goal));
  action_rows = pi;
  const int followed = config_.twin_critics ? 1 : 1 + static_cast<int>(nets.extra_critics.size());
  const float weight = 1.0f / static_cast<float>(followed);
  b.q_grad.setConstant(1, n, -weight / rows.batch_size);
  for (int k = 0; k < followed; ++k) {
    Mlp& critic = nets.critic_at(k);
    const Mlp& parameters = critics_of != nullptr ? critics_of->critic_at(k) : critic;
    sums.q_pi += weight * critic.forward_through(parameters, b.inputs).sum();
    critic.backward_input_through(parameters, b.q_grad, b.critic_input_grad);
    if (k == 0) {
      b.actor_output_grad = b.critic_input_grad.bottomRows(config_.action_dim) +
                            (2.0f * config_.action_l2 / (rows.batch_size * actions)) * pi;
    } else {
      b.actor_output_grad += b.critic_input_grad.bottomRows(config_.action_dim);
    }
  }
  sums.pi_squared = pi.squaredNorm();
  nets.actor.backward(b.actor_output_grad, nullptr, Mlp::Gradients::kReplace);
  return sums;
}

Ddpg::SliceNets Ddpg::replica_nets(Replica& r) {
  return {r.actor, r.critic, r.target_actor, r.target_critic, r.extra_critics, r.extra_targets};
}

UpdateStats Ddpg::update(const TransitionBatch& batch, const std::function<void()>& beside) {
  check_batch(batch, config_);
  const int n = batch.size;
  const bool actor_due = (num_updates_ + 1) % config_.actor_every == 0;
  // An even thread count splits an update with the actor's pass by pass as well as by rows, while
  // a slice has at most kMaxPassSplitRows rows: each slice's target + critic pass on one thread,
  // its actor pass (forward and input gradients through the critics) on another. The two take
  // about the same flops, for one critic or REDQ's ensemble, and each product runs on twice the
  // rows; T = 2 thus computes the T = 1 update itself. Otherwise (an odd T, a critics-only
  // update, larger slices) the rows alone are sliced, T ways.
  const bool by_pass = actor_due && config_.threads % 2 == 0 && n / (config_.threads / 2) <= kMaxPassSplitRows;
  const int slices = std::min(by_pass ? config_.threads / 2 : config_.threads, n);
  const int units = by_pass ? 2 * slices : slices;  // unit u < slices: slice u's critic pass
  const auto slice_begin = [&](int s) { return static_cast<int>(static_cast<std::int64_t>(n) * s / slices); };
  const SliceNets own = own_nets();
  std::vector<SliceSums> sums(static_cast<std::size_t>(units));
  std::vector<std::exception_ptr> errors(static_cast<std::size_t>(units));
  std::vector<char> finite(static_cast<std::size_t>(units), 1);
  std::atomic<bool> beside_taken{!beside};
  std::exception_ptr beside_error;
  // The parameter-wise step's work, decided in the single below: per net, its Adam step (none for
  // an actor not due) and its target's average (when due), as chunks first_chunk, first_chunk + 1, ...
  struct ParameterStep {
    Mlp* net;
    Adam* adam;
    float step_size;
    Mlp* target;
    int first_chunk;
  };
  std::vector<ParameterStep> steps;
  steps.reserve(static_cast<std::size_t>(2 + extra_adams_.size()));
  int step_chunks = 0;
  // Chunks are claimed from both ends of that list (claimed counts both): the critics' steps
  // first, taken from the front by the critic passes' threads, the actor's last, taken from the
  // back by the actor passes' threads, so that each thread steps the parameters whose gradients
  // it has just written (in its own core's cache) until the two meet.
  std::atomic<int> claimed{0}, from_front{0}, from_back{0};
  UpdateStats stats{};
  float actor_step = 0, critic_step = 0;
  std::vector<float> extra_steps(extra_adams_.size());
  bool target_due = false;
  const std::vector<int> targets = target_critics_of(num_updates_ + 1);
  stats.actor_stepped = actor_due;

  // Slice 0 of the batch runs through these nets, slice s through replica s - 1, on a team of
  // OpenMP threads (one thread: no team). Split by pass, slice s's actor pass runs through that
  // slice's actor and replica slices - 1 + s's critics (their buffers; with a thread per unit the
  // parameters of this Ddpg's critics, read only, else the replica's copies; their own parameter
  // gradients are not taken). The parameter-wise work around the units (the replicas' copies of the
  // parameters, the gradients' sum in slice order and the finite check before them; Adam and the
  // targets after, in chunks, below) is shared by the threads, so that no core waits for
  // another's serial part: it was 0.34 ms of a 3.4 ms update on 2 threads. Each value gets the
  // same operations in the same order however the work is cut.
#pragma omp parallel num_threads(units) if (units > 1)
  {
    const int t = omp_get_thread_num(), team = omp_get_num_threads();
    const auto part = [&](std::span<const float> v) { return part_of(v.size(), t, team); };
    const auto copy_part = [&](const Mlp& from, Mlp& to) {
      const auto [b, e] = part(from.parameters());
      std::copy(from.parameters().begin() + b, from.parameters().begin() + e, to.parameters().begin() + b);
    };
    // Split by pass with a thread per unit (thread t runs unit t), a thread keeps to the nets of
    // its side: an actor pass's thread computes through the critics (no copy of them), and sums,
    // checks and steps the actor; a critic pass's thread does so for the critic (see add_and_check
    // and the step). Each then finds what it reads next in its own core's cache.
    const bool sided = by_pass && team == units;
    const bool actor_side = sided && t >= slices;
    // The replicas this update uses: the slices' (all nets), then the actor passes' (critics).
    const std::span<Replica> used(replicas_.data(), static_cast<std::size_t>(units - 1));
    const std::span<Replica> slice_replicas = used.first(static_cast<std::size_t>(slices - 1));
    for (std::size_t i = 0; i < used.size(); ++i) {
      if (sided && i >= slice_replicas.size()) break;  // the actor passes read the critics themselves
      const SliceNets copy = replica_nets(used[i]);
      copy_part(own.critic, copy.critic);
      for (std::size_t k = 0; k < own.extra_critics.size(); ++k) copy_part(own.extra_critics[k], copy.extra_critics[k]);
      if (i >= slice_replicas.size()) continue;
      copy_part(own.actor, copy.actor);
      copy_part(own.target_actor, copy.target_actor);
      copy_part(own.target_critic, copy.target_critic);
      for (std::size_t k = 0; k < own.extra_critics.size(); ++k) copy_part(own.extra_targets[k], copy.extra_targets[k]);
    }
    if (!slice_replicas.empty() || !sided) {
#pragma omp barrier
    }
    for (int u = t; u < units; u += team) {
      const int s = u < slices ? u : u - slices;
      const SliceRows rows = slice_rows(batch, slice_begin(s), slice_begin(s + 1));
      const SliceNets slice = s == 0 ? own : replica_nets(replicas_[static_cast<std::size_t>(s - 1)]);
      SliceBuffers& buffers = s == 0 ? buffers_ : replicas_[static_cast<std::size_t>(s - 1)].buffers;
      try {
        if (u >= slices) {
          Replica& reader = replicas_[static_cast<std::size_t>(slices - 1 + s)];
          const SliceNets through{slice.actor,         reader.critic,        slice.target_actor,
                                  slice.target_critic, reader.extra_critics, slice.extra_targets};
          sums[static_cast<std::size_t>(u)] = actor_gradients(through, reader.buffers, rows, sided ? &own : nullptr);
        } else {
          SliceSums& out = sums[static_cast<std::size_t>(u)];
          out = critic_gradients(slice, buffers, rows, targets);
          if (actor_due && !by_pass) {
            const SliceSums actor = actor_gradients(slice, buffers, rows);
            out.q_pi = actor.q_pi;
            out.pi_squared = actor.pi_squared;
          }
        }
      } catch (...) {
        errors[static_cast<std::size_t>(u)] = std::current_exception();
      }
    }
#pragma omp barrier
    const bool failed = std::any_of(errors.begin(), errors.end(), [](const auto& e) { return e != nullptr; });
    // The slices' gradients added in slice order, and checked. Split by pass, the actor's by the
    // actor passes' threads and the first critic's by the critic passes', which have just written
    // them (the rest by all).
    enum class Side { kAll, kCritic, kActor };
    const auto part_on = [&](Side side, std::span<const float> v) -> std::pair<std::size_t, std::size_t> {
      if (side == Side::kAll || !sided) return part(v);
      if ((side == Side::kActor) != actor_side) return {0, 0};  // the other side's
      return part_of(v.size(), actor_side ? t - slices : t, slices);
    };
    const auto add_and_check = [&](Side side, Mlp& net, auto replica_net) {
      const auto [b, e] = part_on(side, net.gradients());
      const auto len = static_cast<Eigen::Index>(e - b);
      Eigen::Map<Eigen::ArrayXf> g(net.gradients().data() + b, len);
      for (Replica& r : slice_replicas)
        g += Eigen::Map<const Eigen::ArrayXf>(replica_net(r).gradients().data() + b, len);
      return util::all_finite({g.data(), e - b});
    };
    if (!failed) {
      bool ok = !actor_due || add_and_check(Side::kActor, own.actor, [](Replica& r) -> Mlp& { return r.actor; });
      ok = add_and_check(Side::kCritic, own.critic, [](Replica& r) -> Mlp& { return r.critic; }) && ok;
      for (std::size_t k = 0; k < own.extra_critics.size(); ++k) {
        ok = add_and_check(Side::kAll, own.extra_critics[k], [k](Replica& r) -> Mlp& { return r.extra_critics[k]; }) &&
             ok;
      }
      finite[static_cast<std::size_t>(t)] = ok ? 1 : 0;
    }
#pragma omp barrier
#pragma omp single
    {
      if (!failed) {
        SliceSums total = sums[0];
        for (std::size_t s = 1; s < sums.size(); ++s) {
          total.q_pi += sums[s].q_pi;
          total.pi_squared += sums[s].pi_squared;
          total.q += sums[s].q;
          total.squared_error += sums[s].squared_error;
        }
        const auto batch_size = static_cast<float>(n);
        stats.actor_loss = actor_due
                               ? -(total.q_pi / batch_size) + config_.action_l2 * total.pi_squared /
                                                                  (batch_size * static_cast<float>(config_.action_dim))
                               : 0.0f;
        stats.q_mean = total.q / batch_size;
        stats.critic_loss = total.squared_error / batch_size;
        stats.skipped = !std::isfinite(stats.critic_loss) || !std::isfinite(stats.actor_loss) ||
                        std::find(finite.begin(), finite.end(), 0) != finite.end();
        if (!stats.skipped) {
          if (actor_due) actor_step = actor_adam_.advance();
          critic_step = critic_adam_.advance();
          for (std::size_t k = 0; k < extra_adams_.size(); ++k) extra_steps[k] = extra_adams_[k].advance();
          ++num_updates_;
          target_due = config_.target_update_every > 0 && num_updates_ % config_.target_update_every == 0;
          const auto add_step = [&](Mlp& net, Adam* adam, float step_size, Mlp& target) {
            if (adam == nullptr && !target_due) return;
            steps.push_back({&net, adam, step_size, target_due ? &target : nullptr, step_chunks});
            step_chunks += chunks_of(net.parameters().size());
          };
          add_step(critic_, &critic_adam_, critic_step, target_critic_);
          for (std::size_t k = 0; k < extra_adams_.size(); ++k)
            add_step(extra_critics_[k], &extra_adams_[k], extra_steps[k], extra_targets_[k]);
          add_step(actor_, actor_due ? &actor_adam_ : nullptr, actor_step, target_actor_);
        }
      }
    }  // the single's barrier: every thread sees its results
    // The first thread here makes the caller's next batch (`beside`) while the others take the
    // parameter-wise step (Adam, then the targets' average, of each chunk), chunk by chunk as
    // each thread comes free (from its side's end of the list, split by pass), the beside thread
    // too once it is done: the step (about 70 us of an update at 3 x 256) balances the batch
    // (about as long). Chunks start at multiples of 16 values, so each value gets the same
    // operations whichever thread takes it.
    if (!beside_taken.exchange(true)) {
      try {
        beside();
      } catch (...) {
        beside_error = std::current_exception();
      }
    }
    while (claimed.fetch_add(1) < step_chunks) {
      const int c = actor_side ? step_chunks - 1 - from_back++ : from_front++;
      std::size_t i = 0;
      while (i + 1 < steps.size() && steps[i + 1].first_chunk <= c) ++i;
      const ParameterStep& step = steps[i];
      const std::size_t size = step.net->parameters().size();
      const std::size_t b = static_cast<std::size_t>(c - step.first_chunk) * kStepChunk;
      const std::size_t e = std::min(size, b + kStepChunk);
      if (step.adam != nullptr) step.adam->apply(step.net->parameters(), step.net->gradients(), b, e, step.step_size);
      if (step.target != nullptr) {
        polyak_average(config_.polyak, step.net->parameters().subspan(b, e - b),
                       step.target->parameters().subspan(b, e - b));
      }
    }
  }
  for (const std::exception_ptr& error : errors) {
    if (error) std::rethrow_exception(error);
  }
  if (beside_error) std::rethrow_exception(beside_error);
  return stats;
}

void Ddpg::update_target() {
  polyak_average(config_.polyak, actor_.parameters(), target_actor_.parameters());
  polyak_average(config_.polyak, critic_.parameters(), target_critic_.parameters());
  for (std::size_t k = 0; k < extra_critics_.size(); ++k)
    polyak_average(config_.polyak, extra_critics_[k].parameters(), extra_targets_[k].parameters());
}

std::vector<float> Ddpg::policy_parameters() const {
  std::vector<float> flat(actor_.parameters().begin(), actor_.parameters().end());
  const std::vector<float> normalization = detail::pack_normalization(obs_normalizer_, goal_normalizer_);
  flat.insert(flat.end(), normalization.begin(), normalization.end());
  return flat;
}

}  // namespace tdaher::learner
