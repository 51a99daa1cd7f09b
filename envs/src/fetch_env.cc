#include "tdaher/envs/fetch_env.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "tdaher/util/random.h"
#include "tdaher/envs/rotations.h"
#include "tdaher/paths/install_dir.h"

namespace tdaher::envs {
namespace {

// Offset of the mocap target from the grip site at setup (Gymnasium-Robotics' fetch.py _env_setup).
constexpr double kSetupMocapOffset[3] = {-0.498, 0.005, -0.431};
// The fixed gripper orientation command, added element-wise to the re-anchored quaternion (§2).
constexpr double kGripperQuatCommand[4] = {1.0, 0.0, 1.0, 0.0};
// Object xy is re-drawn while closer than this to the gripper in xy (§6.2).
constexpr double kMinObjectGripperDistance = 0.1;

int require_id(const mjModel* m, mjtObj type, const char* name, const std::string& path) {
  const int id = mj_name2id(m, type, name);
  if (id < 0) throw EnvError("MJCF '" + path + "' has no " + mju_type2Str(type) + " '" + name + "'");
  return id;
}

int offset_of(const ObsLayout& layout, std::string_view name) {
  const ObsEntry* e = layout.find(name);
  return e ? e->offset : -1;
}

// MuJoCo's own warning handler prints to stdout and appends to MUJOCO_LOG.TXT in the working
// directory, which litters the user's folder (and once our repository). Each env counts its
// warnings itself (count_warnings); this keeps MuJoCo's text on stderr and writes no file.
void warn_on_stderr(const char* message) { std::fprintf(stderr, "MuJoCo warning: %s\n", message); }

void install_warning_handler() {
  static const bool installed = [] {
    mju_user_warning = warn_on_stderr;
    return true;
  }();
  (void)installed;
}

}  // namespace

std::string default_asset_dir() {
  if (const char* dir = std::getenv("TDAHER_ASSETS"); dir && *dir) return dir;
  if (std::string dir = paths::installed_data_dir("assets/fetch"); !dir.empty()) return dir;
  return TDAHER_SOURCE_ASSET_DIR;
}

FetchEnv::FetchEnv(const TaskSpec& spec, RewardType reward_type, const std::string& asset_dir)
    : spec_(spec), reward_type_(reward_type) {
  install_warning_handler();
  const std::string path = (std::filesystem::path(asset_dir) / spec.xml_file).string();
  if (!std::filesystem::exists(path)) {
    throw EnvError("MJCF file not found: '" + path + "' (set TDAHER_ASSETS to the asset folder)");
  }
  char error[1024] = "";
  model_ = mj_loadXML(path.c_str(), nullptr, error, sizeof(error));
  if (!model_) throw EnvError("cannot load MJCF '" + path + "': " + error);
  data_ = mj_makeData(model_);
  warnings_seen_.assign(mjNWARNING, 0);

  try {
    grip_site_ = require_id(model_, mjOBJ_SITE, "robot0:grip", path);
    gripper_body_ = require_id(model_, mjOBJ_BODY, "robot0:gripper_link", path);
    mocap_id_ = model_->body_mocapid[require_id(model_, mjOBJ_BODY, "robot0:mocap", path)];
    if (mocap_id_ < 0) throw EnvError("MJCF '" + path + "': body 'robot0:mocap' is not a mocap body");
    const int r = require_id(model_, mjOBJ_JOINT, "robot0:r_gripper_finger_joint", path);
    const int l = require_id(model_, mjOBJ_JOINT, "robot0:l_gripper_finger_joint", path);
    r_finger_qpos_ = model_->jnt_qposadr[r];
    l_finger_qpos_ = model_->jnt_qposadr[l];
    r_finger_dof_ = model_->jnt_dofadr[r];
    l_finger_dof_ = model_->jnt_dofadr[l];
    if (spec.has_object) {
      object_site_ = require_id(model_, mjOBJ_SITE, "object0", path);
      object_qpos_ = model_->jnt_qposadr[require_id(model_, mjOBJ_JOINT, "object0:joint", path)];
    }
  } catch (...) {
    mj_deleteData(data_);
    mj_deleteModel(model_);
    throw;
  }
  jacp_.resize(3 * model_->nv);
  jacr_.resize(3 * model_->nv);
  one_time_setup();
}

FetchEnv::~FetchEnv() {
  mj_deleteData(data_);
  mj_deleteModel(model_);
}

// Gymnasium-Robotics' fetch.py _env_setup: initial qpos, identity weld, mocap target, 200 settle substeps, save state.
void FetchEnv::one_time_setup() {
  mj_resetData(model_, data_);
  const char* slides[3] = {"robot0:slide0", "robot0:slide1", "robot0:slide2"};
  for (int i = 0; i < 3; ++i) {
    const int j = mj_name2id(model_, mjOBJ_JOINT, slides[i]);
    if (j >= 0) data_->qpos[model_->jnt_qposadr[j]] = spec_.initial_base_slides[i];
  }
  if (spec_.has_object) {
    std::copy_n(spec_.initial_object_qpos.begin(), 7, data_->qpos + object_qpos_);
  }
  // weld data (2.2.2 layout): anchor(3) relpos(3) relquat(4) torquescale(1)
  for (int e = 0; e < model_->neq; ++e) {
    if (model_->eq_type[e] != mjEQ_WELD) continue;
    mjtNum* w = model_->eq_data + e * mjNEQDATA;
    std::fill_n(w, 6, 0.0);
    w[6] = 1.0;
    w[7] = w[8] = w[9] = 0.0;
  }
  mj_forward(model_, data_);

  const mjtNum* grip = data_->site_xpos + 3 * grip_site_;
  mjtNum* mocap_pos = data_->mocap_pos + 3 * mocap_id_;
  for (int i = 0; i < 3; ++i) mocap_pos[i] = grip[i] + kSetupMocapOffset[i];
  mocap_pos[2] += spec_.gripper_extra_height;
  std::copy_n(kGripperQuatCommand, 4, data_->mocap_quat + 4 * mocap_id_);
  for (int i = 0; i < kSettleEnvSteps * kSubsteps; ++i) mj_step(model_, data_);

  std::copy_n(data_->site_xpos + 3 * grip_site_, 3, initial_gripper_xpos_);
  if (spec_.has_object) height_offset_ = data_->site_xpos[3 * object_site_ + 2];
  reset_time_ = data_->time;
  reset_qpos_.assign(data_->qpos, data_->qpos + model_->nq);
  reset_qvel_.assign(data_->qvel, data_->qvel + model_->nv);
}

void FetchEnv::reset(std::uint64_t seed, Observation* obs) {
  rng_.seed(seed);
  reset(obs);
}

// Gymnasium-Robotics' fetch.py _reset_sim and _sample_goal: restore the saved state, sample
// object then goal (in that RNG order).
void FetchEnv::reset(Observation* obs) {
  mj_resetData(model_, data_);
  data_->time = reset_time_;
  std::copy(reset_qpos_.begin(), reset_qpos_.end(), data_->qpos);
  std::copy(reset_qvel_.begin(), reset_qvel_.end(), data_->qvel);
  if (spec_.has_object) sample_object();
  mj_forward(model_, data_);
  sample_goal();
  episode_step_ = 0;
  std::fill(warnings_seen_.begin(), warnings_seen_.end(), 0);  // mj_resetData cleared MuJoCo's counts
  write_observation(obs);
}

// MuJoCo counts each warning kind in d->warning[] until a reset; an unstable state (a bad qpos,
// qvel or qacc) is also reset by MuJoCo itself, which clears the counts and then counts that one
// warning. A kind's new warnings since the last look are what its count has grown by (all of it
// after such a reset); the latest text is that of a kind that grew in this step.
void FetchEnv::count_warnings() {
  for (int i = 0; i < mjNWARNING; ++i) {
    const int n = data_->warning[i].number, seen = warnings_seen_[static_cast<std::size_t>(i)];
    const int added = n >= seen ? n - seen : n;
    if (added > 0) {
      sim_warnings_ += added;
      last_warning_ = mju_warningText(i, data_->warning[i].lastinfo);
    }
    warnings_seen_[static_cast<std::size_t>(i)] = n;
  }
}

void FetchEnv::sample_object() {
  const double* g = initial_gripper_xpos_;
  double x, y;
  do {
    x = g[0] + tdaher::uniform(rng_, -spec_.obj_range, spec_.obj_range);
    y = g[1] + tdaher::uniform(rng_, -spec_.obj_range, spec_.obj_range);
  } while (std::hypot(x - g[0], y - g[1]) < kMinObjectGripperDistance);
  data_->qpos[object_qpos_] = x;
  data_->qpos[object_qpos_ + 1] = y;
}

void FetchEnv::sample_goal() {
  for (int i = 0; i < 3; ++i) {
    goal_[i] = initial_gripper_xpos_[i] + tdaher::uniform(rng_, -spec_.target_range, spec_.target_range) +
               spec_.target_offset[i];
  }
  if (!spec_.has_object) return;
  goal_[2] = height_offset_;
  if (spec_.target_in_the_air && uniform01(rng_) < 0.5) goal_[2] += tdaher::uniform(rng_, 0, 0.45);
}

StepResult FetchEnv::step(std::span<const double> action, Observation* obs) {
  if (action.size() != static_cast<std::size_t>(kActionDim)) {
    throw EnvError(std::string(spec_.name) + ": action has " + std::to_string(action.size()) + " entries, expected " +
                   std::to_string(kActionDim));
  }
  double a[kActionDim];
  for (int i = 0; i < kActionDim; ++i) {
    if (!std::isfinite(action[i])) {
      throw EnvError(std::string(spec_.name) + ": action[" + std::to_string(i) + "] is not finite (" +
                     std::to_string(action[i]) + ")");
    }
    a[i] = std::clamp(action[i], -1.0, 1.0);
  }
  set_action(a);
  for (int i = 0; i < kSubsteps; ++i) mj_step(model_, data_);
  count_warnings();
  if (spec_.block_gripper) {
    // fingers are pinned shut; qvel is left alone, as in the original
    data_->qpos[r_finger_qpos_] = 0.0;
    data_->qpos[l_finger_qpos_] = 0.0;
    mj_forward(model_, data_);
  }
  ++episode_step_;
  write_observation(obs);
  const double d = goal_distance(obs->achieved_goal.data(), goal_);
  const double reward = reward_type_ == RewardType::kSparse ? (d > spec_.distance_threshold ? -1.0 : 0.0) : -d;
  return {reward, d < spec_.distance_threshold};
}

// Gymnasium-Robotics' fetch.py _set_action: gripper servos relative to the current finger position; mocap re-anchored on
// gripper_link, displaced by 0.05 a, and its quaternion summed with (1, 0, 1, 0).
void FetchEnv::set_action(const double* a) {
  const double grip_cmd = spec_.block_gripper ? 0.0 : a[3];
  for (int i = 0; i < model_->nu; ++i) {
    if (model_->actuator_biastype[i] == mjBIAS_NONE) {
      data_->ctrl[i] = grip_cmd;
    } else {
      const int joint = model_->actuator_trnid[2 * i];
      data_->ctrl[i] = data_->qpos[model_->jnt_qposadr[joint]] + grip_cmd;
    }
  }
  mjtNum* mocap_pos = data_->mocap_pos + 3 * mocap_id_;
  mjtNum* mocap_quat = data_->mocap_quat + 4 * mocap_id_;
  for (int i = 0; i < 3; ++i) mocap_pos[i] = data_->xpos[3 * gripper_body_ + i] + kActionScale * a[i];
  for (int i = 0; i < 4; ++i) mocap_quat[i] = data_->xquat[4 * gripper_body_ + i] + kGripperQuatCommand[i];
}

Observation FetchEnv::make_observation() const {
  return {std::vector<double>(spec_.obs_dim()), std::vector<double>(kGoalDim), std::vector<double>(kGoalDim)};
}

void FetchEnv::sync_observation(Observation* obs) {
  mj_forward(model_, data_);
  write_observation(obs);
}

// Gymnasium-Robotics' fetch.py _get_obs: world-frame positions; velocities from site Jacobians, scaled by dt.
void FetchEnv::write_observation(Observation* obs) {
  const ObsLayout& L = spec_.layout;
  if (obs->observation.size() != static_cast<std::size_t>(L.dim)) *obs = make_observation();
  double* o = obs->observation.data();
  const int nv = model_->nv;
  const double dt = model_->opt.timestep * kSubsteps;

  const mjtNum* grip_pos = data_->site_xpos + 3 * grip_site_;
  double grip_velp[3];
  mj_jacSite(model_, data_, jacp_.data(), nullptr, grip_site_);
  mju_mulMatVec(grip_velp, jacp_.data(), data_->qvel, 3, nv);
  for (double& v : grip_velp) v *= dt;

  std::copy_n(grip_pos, 3, o + offset_of(L, "grip_pos"));
  std::copy_n(grip_velp, 3, o + offset_of(L, "grip_velp"));
  double* gs = o + offset_of(L, "gripper_state");
  gs[0] = data_->qpos[r_finger_qpos_];
  gs[1] = data_->qpos[l_finger_qpos_];
  double* gv = o + offset_of(L, "gripper_vel");
  gv[0] = data_->qvel[r_finger_dof_] * dt;
  gv[1] = data_->qvel[l_finger_dof_] * dt;

  if (spec_.has_object) {
    const mjtNum* obj_pos = data_->site_xpos + 3 * object_site_;
    double velp[3], velr[3];
    mj_jacSite(model_, data_, jacp_.data(), jacr_.data(), object_site_);
    mju_mulMatVec(velp, jacp_.data(), data_->qvel, 3, nv);
    mju_mulMatVec(velr, jacr_.data(), data_->qvel, 3, nv);
    double* op = o + offset_of(L, "object_pos");
    double* rel = o + offset_of(L, "object_rel_pos");
    double* vp = o + offset_of(L, "object_velp");
    double* vr = o + offset_of(L, "object_velr");
    for (int i = 0; i < 3; ++i) {
      op[i] = obj_pos[i];
      rel[i] = obj_pos[i] - grip_pos[i];
      vp[i] = velp[i] * dt - grip_velp[i];
      vr[i] = velr[i] * dt;
    }
    mat2euler(o + offset_of(L, "object_rot"), data_->site_xmat + 9 * object_site_);
  }
  std::copy_n(o + L.achieved_goal_offset, 3, obs->achieved_goal.data());
  std::copy_n(goal_, 3, obs->desired_goal.data());
}

void FetchEnv::compute_reward(std::span<const double> achieved, std::span<const double> desired,
                              std::span<double> rewards) const {
  envs::compute_reward(achieved, desired, rewards, reward_type_, spec_.distance_threshold);
}

}  // namespace tdaher::envs
