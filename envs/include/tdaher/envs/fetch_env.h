// A Fetch task on the MuJoCo 2.2 C API, with the step, reset and observation semantics of the
// Gymnasium-Robotics v4 tasks (Gymnasium-Robotics fetch/). One env owns one mjModel and one mjData; a step
// allocates nothing. Not thread-safe; run one env per thread.
#pragma once

#include <cstdint>
#include <memory>
#include <random>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "tdaher/envs/reward.h"
#include "tdaher/envs/task.h"

struct mjModel_;
struct mjData_;

namespace tdaher::envs {

// Bad input to an env (unknown task, wrong action size, non-finite action, unloadable MJCF).
class EnvError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Observation {
  std::vector<double> observation;    // obs_dim, laid out as TaskSpec::layout says
  std::vector<double> achieved_goal;  // 3
  std::vector<double> desired_goal;   // 3
};

struct StepResult {
  double reward;
  bool is_success;
};

// Where the MJCF files live: $TDAHER_ASSETS if set, else PREFIX/share/tdaher/assets/fetch of an
// installed binary (PREFIX/bin/tdaher) if it exists, else the source tree's envs/assets/fetch.
std::string default_asset_dir();

class FetchEnv {
 public:
  // Loads `spec.xml_file` from `asset_dir` and runs the one-time setup (Gymnasium-Robotics' fetch.py _env_setup).
  // Throws EnvError naming the file and MuJoCo's message if the model cannot be loaded.
  explicit FetchEnv(const TaskSpec& spec, RewardType reward_type = RewardType::kSparse,
                    const std::string& asset_dir = default_asset_dir());
  ~FetchEnv();
  FetchEnv(const FetchEnv&) = delete;
  FetchEnv& operator=(const FetchEnv&) = delete;

  const TaskSpec& spec() const { return spec_; }
  RewardType reward_type() const { return reward_type_; }

  // Starts an episode. With a seed the episode is reproduced bit for bit; without, the env's
  // random stream continues.
  void reset(std::uint64_t seed, Observation* obs);
  void reset(Observation* obs);

  // One env step: clip the action to [-1, 1], re-anchor and move the mocap, 20 substeps.
  // Throws EnvError for an action of the wrong size or with a non-finite entry.
  StepResult step(std::span<const double> action, Observation* obs);

  // Vectorised reward of this task (HER relabelling calls it on whole batches).
  void compute_reward(std::span<const double> achieved, std::span<const double> desired,
                      std::span<double> rewards) const;

  int episode_step() const { return episode_step_; }
  // MuJoCo warnings raised by step() since construction (an unstable simulation: bad qacc or
  // qvel, too many contacts, ...), and the text of one raised by the latest step that raised any
  // ("" before any).
  std::int64_t sim_warnings() const { return sim_warnings_; }
  const std::string& last_sim_warning() const { return last_warning_; }
  const double* initial_gripper_xpos() const { return initial_gripper_xpos_; }
  double height_offset() const { return height_offset_; }

  // The simulator, for tests and tools that set or read raw state. Call sync_observation()
  // after writing qpos/qvel to recompute kinematics and the observation.
  const mjModel_* model() const { return model_; }
  mjData_* data() { return data_; }
  const mjData_* data() const { return data_; }
  void sync_observation(Observation* obs);

  Observation make_observation() const;

 private:
  void one_time_setup();
  void set_action(const double* action);
  void sample_object();
  void sample_goal();
  void write_observation(Observation* obs);
  void count_warnings();

  const TaskSpec& spec_;
  RewardType reward_type_;
  mjModel_* model_ = nullptr;
  mjData_* data_ = nullptr;
  std::mt19937_64 rng_;

  std::int64_t sim_warnings_ = 0;
  std::vector<int> warnings_seen_;  // per MuJoCo warning kind, as counted at the last look
  std::string last_warning_;

  // ids and addresses resolved once
  int grip_site_ = -1, object_site_ = -1, gripper_body_ = -1, mocap_id_ = -1;
  int object_qpos_ = -1;
  int r_finger_qpos_ = -1, l_finger_qpos_ = -1, r_finger_dof_ = -1, l_finger_dof_ = -1;

  // the saved reset state (time, qpos, qvel) and what setup measured
  double reset_time_ = 0;
  std::vector<double> reset_qpos_, reset_qvel_;
  double initial_gripper_xpos_[3] = {0, 0, 0};
  double height_offset_ = 0;

  double goal_[3] = {0, 0, 0};
  int episode_step_ = 0;
  std::vector<double> jacp_, jacr_;  // 3 x nv scratch for site velocities
};

}  // namespace tdaher::envs
