// The four Fetch tasks as data: every number that differs between them (Gymnasium-Robotics'
// fetch/{reach,push,slide,pick_and_place}.py).
#pragma once

#include <array>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "tdaher/envs/obs_layout.h"

namespace tdaher::envs {

inline constexpr int kActionDim = 4;
inline constexpr int kSubsteps = 20;          // mj_step calls per env step (0.002 s each)
inline constexpr int kMaxEpisodeSteps = 50;   // TimeLimit of every Fetch task
inline constexpr double kActionScale = 0.05;  // metres of mocap displacement per unit action
inline constexpr int kSettleEnvSteps = 10;    // 10 x 20 substeps at setup

struct TaskSpec {
  std::string_view name;      // "FetchReach", ...
  std::string_view xml_file;  // relative to the asset directory
  bool has_object;
  bool block_gripper;
  double gripper_extra_height;
  bool target_in_the_air;
  std::array<double, 3> target_offset;
  double obj_range;
  double target_range;
  double distance_threshold;
  std::array<double, 3> initial_base_slides;  // robot0:slide0..2
  std::array<double, 7> initial_object_qpos;  // x, y, z, qw, qx, qy, qz (object tasks)
  ObsLayout layout;

  int obs_dim() const { return layout.dim; }
};

// All four tasks in a fixed order: Reach, Push, Slide, PickAndPlace.
std::span<const TaskSpec> all_tasks();

// The task called `name` ("FetchPush"; "Push" and "FetchPush-v4" are accepted too), or nullopt.
const TaskSpec* find_task(std::string_view name);

// Comma-separated task names, for error messages and --help.
std::string task_names();

}  // namespace tdaher::envs
