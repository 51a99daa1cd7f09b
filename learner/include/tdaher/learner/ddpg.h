// The DDPG + HER learner of baselines (her/ddpg.py): actor pi(o, g) = max_u * tanh(net),
// critic Q(o, g, u / max_u), polyak-averaged target nets, inputs clipped to ±clip_obs and then
// normalised by running statistics. One instance per learner; with config.threads > 1 an update
// splits its batch into that many slices whose passes run at once on OpenMP threads (update()).
#pragma once

#include <cstdint>
#include <functional>
#include <istream>
#include <ostream>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "tdaher/learner/adam.h"
#include "tdaher/learner/ddpg_config.h"
#include "tdaher/learner/mlp.h"
#include "tdaher/learner/normalizer.h"

namespace tdaher::learner {

// Row-major: o and o2 are size x obs_dim, g size x goal_dim, u size x action_dim, r size.
// Actions are as the policy emits them, in [-max_u, max_u].
struct TransitionBatch {
  int size = 0;
  std::vector<float> o, g, u, o2, r;
};

struct UpdateStats {
  float critic_loss;          // mean((y - Q(o, g, u))^2)
  float actor_loss;           // -mean(Q(o, g, pi)) + action_l2 * mean((pi / max_u)^2); 0 if !actor_stepped
  float q_mean;               // mean Q(o, g, u) over the batch, before the step
  bool skipped = false;       // a loss or a gradient was not finite: nothing was changed
  bool actor_stepped = true;  // false on the critics-only updates of config.actor_every > 1
};

class Ddpg {
 public:
  // Throws std::invalid_argument if the config does not validate().
  explicit Ddpg(const DdpgConfig& config);

  const DdpgConfig& config() const { return config_; }

  // Deterministic policy: u (n x action_dim) = pi(o, g) for n rows of o and g. It shares the
  // actor's activation buffers with update(), so alternating batch sizes reallocates them.
  void act(const float* o, const float* g, int n, float* u);

  // Clips n rows of o and g to ±clip_obs, adds them to the statistics and recomputes mean/std.
  void update_normalizers(const float* o, const float* g, int n);
  Normalizer& obs_normalizer() { return obs_normalizer_; }
  const Normalizer& obs_normalizer() const { return obs_normalizer_; }
  Normalizer& goal_normalizer() { return goal_normalizer_; }
  const Normalizer& goal_normalizer() const { return goal_normalizer_; }

  // One critic and one actor Adam step, both from gradients taken at the current parameters
  // (baselines computes both before applying either):
  //   y = clip(r + gamma * Q_targ(o2, g, pi_targ(o2, g)), -clip_return, 0)
  //   critic loss = mean((y - Q(o, g, u))^2)
  // (with twin_critics, Q_targ = min(Q1_targ, Q2_targ) and both critics take that loss; with an
  // ensemble of config.critics = N, Q_targ is the min over target_critics_of(update) and every
  // critic takes that loss)
  //   actor loss  = -mean(Q(o, g, pi(o, g))) + action_l2 * mean((pi(o, g) / max_u)^2)
  // (Q: the first critic; with an ensemble, the mean of all N critics' values)
  // With config.actor_every = k > 1, the actor's loss is taken, and its step made, only on the
  // update that makes num_updates() a multiple of k; the others step the critics alone.
  // Then, with config.target_update_every > 0, update_target() after every that-many steps.
  // A step whose losses or gradients are not finite (NaN, Inf) is not taken: the nets, the Adams
  // and num_updates() stay as they were, and the stats say `skipped`.
  // With config.threads = T > 1 the batch's rows are cut into contiguous slices; slice 0 runs
  // through these nets on the calling thread and slice s > 0 through copies of them on a thread
  // of its own, and the slices' gradients and loss sums are added in slice order. An update
  // that steps the actor with an even T, on up to 512 rows per two threads, takes T / 2 slices,
  // each split by pass on two threads (the targets and the critics' gradients on one, the
  // actor's gradient through the critics, read only, on the other); any other update takes T
  // slices. So the step is the full batch's up to float rounding, the same T always gives the
  // same bits, and T = 2 gives T = 1's bits on such updates. The threads are OpenMP's pool (kept
  // between updates: a thread made per update cost more than it saved at batch 256).
  // Throws std::invalid_argument if the batch's arrays do not match its size and the config.
  // `beside`, if given, runs once during the update (unless the batch is refused), on one of its
  // threads while the others take the parameter-wise step (Adam, the targets), after the passes:
  // the caller's next batch is made there (the in-process trainer's), in about the time the step
  // takes. It must not touch this Ddpg or `batch`; what it throws is rethrown once the update
  // has ended (the update itself is complete then).
  UpdateStats update(const TransitionBatch& batch, const std::function<void()>& beside = {});
  // target = polyak * target + (1 - polyak) * main, for the actor and the critic(s).
  void update_target();
  std::int64_t num_updates() const { return num_updates_; }

  const Mlp& actor() const { return actor_; }
  const Mlp& critic() const { return critic_; }
  const Mlp& target_actor() const { return target_actor_; }
  const Mlp& target_critic() const { return target_critic_; }
  // The second critic of twin_critics or of an ensemble (nullptr with one critic).
  const Mlp* critic2() const { return extra_critics_.empty() ? nullptr : &extra_critics_[0]; }
  // Critic k of num_critics() (0: critic()).
  int num_critics() const { return 1 + static_cast<int>(extra_critics_.size()); }
  const Mlp& critic(int k) const { return k == 0 ? critic_ : extra_critics_.at(static_cast<std::size_t>(k - 1)); }
  // The critics whose target nets make the target of the update that makes num_updates() equal
  // to `update` (1, 2, ...), ascending: all of them, or an ensemble's target_critics drawn from
  // the config's seed and that number alone, so that a resumed run draws what it would have.
  std::vector<int> target_critics_of(std::int64_t update) const;

  // What actors need to act: see Policy (policy.h) for the layout.
  std::vector<float> policy_parameters() const;

  // All state: main and target nets, both Adams, both normalisers, the update count. Binary,
  // host byte order, behind a magic and a version. load() throws std::runtime_error naming the
  // problem on a truncated, foreign or mismatched stream and then leaves *this unchanged.
  void save(std::ostream& out) const;
  void load(std::istream& in);

 private:
  DdpgConfig config_;
  Mlp actor_, critic_, target_actor_, target_critic_;
  Adam actor_adam_, critic_adam_;
  Normalizer obs_normalizer_, goal_normalizer_;
  std::int64_t num_updates_ = 0;
  // Critics 2..N (twin critics: one), their targets and their Adams, index for index.
  std::vector<Mlp> extra_critics_, extra_targets_;
  std::vector<Adam> extra_adams_;

  // Buffers of one slice's passes, reused across calls, so an update allocates nothing once the
  // batch size is steady (with one thread; OpenMP's own bookkeeping aside).
  struct SliceBuffers {
    Eigen::MatrixXf inputs;             // (obs + goal + action) x rows: [o_norm; g_norm; u / max_u]
    Eigen::MatrixXf targets;            // 1 x rows, y
    Eigen::MatrixXf q_min;              // 1 x rows, min of the target critics
    Eigen::MatrixXf q_grad;             // 1 x rows, d loss / d Q
    Eigen::MatrixXf critic_input_grad;  // d actor loss / d critic input
    Eigen::MatrixXf actor_output_grad;  // d actor loss / d tanh output
  };
  // The nets a slice runs through (extra_critics and extra_targets: critics 2..N and theirs).
  struct SliceNets {
    Mlp &actor, &critic, &target_actor, &target_critic;  // NOLINT: a view, made per slice
    std::span<Mlp> extra_critics, extra_targets;
    Mlp& critic_at(int k) const { return k == 0 ? critic : extra_critics[static_cast<std::size_t>(k - 1)]; }
    Mlp& target_at(int k) const { return k == 0 ? target_critic : extra_targets[static_cast<std::size_t>(k - 1)]; }
  };
  // Sums over a slice's rows, to be divided by the whole batch's size.
  struct SliceSums {
    float q_pi = 0, pi_squared = 0, q = 0, squared_error = 0;
  };
  // Copies of the nets and the buffers for slice s > 0 (replicas_[s - 1]), then for the actor
  // passes of an update split by pass (Ddpg::update).
  struct Replica {
    Mlp actor, critic, target_actor, target_critic;
    std::vector<Mlp> extra_critics, extra_targets;
    SliceBuffers buffers;
  };

  // Rows [begin, end) of a batch, and the batch's size, by which every row's loss is divided.
  struct SliceRows {
    int n;
    const float *o, *o2, *g, *u, *r;
    float batch_size;
  };

  SliceNets own_nets();
  SliceRows slice_rows(const TransitionBatch& batch, int begin, int end) const;
  // Sets every critic's gradients (zeroed first) to those of the slice's rows, with the target
  // made by critics `targets`; returns the slice's q and squared_error sums.
  SliceSums critic_gradients(SliceNets nets, SliceBuffers& buffers, const SliceRows& rows,
                             const std::vector<int>& targets) const;
  // Sets the actor's gradients (zeroed first) to those of the slice's rows, through the critics'
  // input gradients (their parameter gradients untouched); returns the q_pi and pi_squared sums.
  // critics_of: the nets whose critics' parameters nets' critics compute with (Mlp::forward_through),
  // or nullptr for their own.
  SliceSums actor_gradients(SliceNets nets, SliceBuffers& buffers, const SliceRows& rows,
                            const SliceNets* critics_of = nullptr) const;

  // A replica's nets, as a slice runs through them.
  static SliceNets replica_nets(Replica& replica);
  SliceBuffers buffers_;           // slice 0's
  std::vector<Replica> replicas_;  // config.threads - 1: slices' and actor passes'
  Eigen::MatrixXf act_inputs_;     // (obs + goal) x n, for act()
};

}  // namespace tdaher::learner
