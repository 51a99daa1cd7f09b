#include <algorithm>
#include <string>

#include "tdaher/envs/task.h"

namespace tdaher::envs {
namespace {

// Gymnasium-Robotics' fetch.py _get_obs: observation = concat(grip_pos, object_pos, object_rel_pos, gripper_state,
// object_rot, object_velp, object_velr, grip_velp, gripper_vel); velocities are x dt.
constexpr ObsEntry kObjectEntries[] = {
    {"grip_pos", 0, 3, EntryKind::kPosition},
    {"object_pos", 3, 3, EntryKind::kPosition},
    {"object_rel_pos", 6, 3, EntryKind::kVector},
    {"gripper_state", 9, 2, EntryKind::kFingerPair},
    {"object_rot", 11, 3, EntryKind::kEulerXYZ},
    {"object_velp", 14, 3, EntryKind::kVector},  // relative to the gripper (GYM issue #1619)
    {"object_velr", 17, 3, EntryKind::kAngularVelocity},
    {"grip_velp", 20, 3, EntryKind::kVector},
    {"gripper_vel", 23, 2, EntryKind::kFingerPair},
};
constexpr ObsEntry kReachEntries[] = {
    {"grip_pos", 0, 3, EntryKind::kPosition},
    {"gripper_state", 3, 2, EntryKind::kFingerPair},
    {"grip_velp", 5, 3, EntryKind::kVector},
    {"gripper_vel", 8, 2, EntryKind::kFingerPair},
};
constexpr ObsLayout kObjectLayout{kObjectEntries, 25, /*achieved_goal_offset=*/3};
constexpr ObsLayout kReachLayout{kReachEntries, 10, /*achieved_goal_offset=*/0};

constexpr std::array<double, 7> kBlockQpos = {1.25, 0.53, 0.4, 1, 0, 0, 0};

// One task per row-group, as Gymnasium-Robotics declares them (laid out by hand: a table).
// clang-format off
const TaskSpec kTasks[] = {
    {.name = "FetchReach", .xml_file = "reach.xml", .has_object = false, .block_gripper = true,
     .gripper_extra_height = 0.2, .target_in_the_air = true, .target_offset = {0, 0, 0},
     .obj_range = 0.15, .target_range = 0.15, .distance_threshold = 0.05,
     .initial_base_slides = {0.4049, 0.48, 0.0}, .initial_object_qpos = {}, .layout = kReachLayout},
    {.name = "FetchPush", .xml_file = "push.xml", .has_object = true, .block_gripper = true,
     .gripper_extra_height = 0.0, .target_in_the_air = false, .target_offset = {0, 0, 0},
     .obj_range = 0.15, .target_range = 0.15, .distance_threshold = 0.05,
     .initial_base_slides = {0.405, 0.48, 0.0}, .initial_object_qpos = kBlockQpos,
     .layout = kObjectLayout},
    {.name = "FetchSlide", .xml_file = "slide.xml", .has_object = true, .block_gripper = true,
     .gripper_extra_height = -0.02, .target_in_the_air = false, .target_offset = {0.4, 0, 0},
     .obj_range = 0.1, .target_range = 0.3, .distance_threshold = 0.05,
     .initial_base_slides = {0.05, 0.48, 0.0}, .initial_object_qpos = {1.7, 1.1, 0.41, 1, 0, 0, 0},
     .layout = kObjectLayout},
    {.name = "FetchPickAndPlace", .xml_file = "pick_and_place.xml", .has_object = true,
     .block_gripper = false, .gripper_extra_height = 0.2, .target_in_the_air = true,
     .target_offset = {0, 0, 0}, .obj_range = 0.15, .target_range = 0.15,
     .distance_threshold = 0.05, .initial_base_slides = {0.405, 0.48, 0.0},
     .initial_object_qpos = kBlockQpos, .layout = kObjectLayout},
};
// clang-format on

}  // namespace

std::span<const TaskSpec> all_tasks() { return kTasks; }

const TaskSpec* find_task(std::string_view name) {
  // accept "FetchPush", "Push", "FetchPush-v4" (case-sensitive, as Gymnasium ids are)
  if (auto dash = name.find("-v"); dash != std::string_view::npos) name = name.substr(0, dash);
  for (const TaskSpec& t : kTasks) {
    if (t.name == name || t.name.substr(5) == name) return &t;
  }
  return nullptr;
}

std::string task_names() {
  std::string out;
  for (const TaskSpec& t : kTasks) {
    if (!out.empty()) out += ", ";
    out += t.name;
  }
  return out;
}

const ObsEntry* ObsLayout::find(std::string_view entry_name) const {
  auto it = std::find_if(entries.begin(), entries.end(), [&](const ObsEntry& e) { return e.name == entry_name; });
  return it == entries.end() ? nullptr : &*it;
}

std::string_view to_string(EntryKind kind) {
  switch (kind) {
    case EntryKind::kPosition: return "position";
    case EntryKind::kVector: return "vector";
    case EntryKind::kAngularVelocity: return "angular_velocity";
    case EntryKind::kEulerXYZ: return "euler_xyz";
    case EntryKind::kFingerPair: return "finger_pair";
    case EntryKind::kScalar: return "scalar";
  }
  return "?";
}

}  // namespace tdaher::envs
