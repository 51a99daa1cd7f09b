// Observation layouts as data: what each entry of a task's observation vector is, declared once
// per task (tasks.cc). The augmenter transforms observations through these declarations alone.
#pragma once

#include <span>
#include <string_view>

namespace tdaher::envs {

// How an observation entry transforms under a rigid motion / mirror of the workspace.
enum class EntryKind {
  kPosition,         // absolute world point (3): p' = R p + t
  kVector,           // displacement or linear velocity (3): v' = R v
  kAngularVelocity,  // pseudo-vector (3): w' = det(R) R w
  kEulerXYZ,         // object orientation, MuJoCo 'xyz' Euler angles (3), see rotations.h
  kFingerPair,       // (right finger, left finger) scalars (2): a mirror swaps them
  kScalar,           // unchanged by any transform (1 or more)
};

struct ObsEntry {
  std::string_view name;
  int offset;  // first index in the observation vector
  int size;    // number of entries
  EntryKind kind;
};

// Which part of the observation the achieved goal copies (Reach: grip_pos, others: object_pos).
struct ObsLayout {
  std::span<const ObsEntry> entries;  // in order, contiguous, covering [0, dim)
  int dim;
  int achieved_goal_offset;  // achieved_goal == observation[offset .. offset+3)

  // The entry named `name`, or nullptr.
  const ObsEntry* find(std::string_view name) const;
};

std::string_view to_string(EntryKind kind);

}  // namespace tdaher::envs
