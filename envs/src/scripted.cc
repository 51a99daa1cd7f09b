#include "tdaher/envs/scripted.h"

#include <algorithm>
#include <cmath>

namespace tdaher::envs {
namespace {

using Vec3 = std::array<double, 3>;
using Action = std::array<double, kActionDim>;

// Reads named 3-vectors out of an observation through the task's layout.
class ObsView {
 public:
  explicit ObsView(const ObsLayout& layout)
      : grip_(offset(layout, "grip_pos")),
        object_(offset(layout, "object_pos")),
        velp_(offset(layout, "object_velp")),
        grip_velp_(offset(layout, "grip_velp")) {}
  Vec3 grip(const Observation& o) const { return at(o, grip_); }
  Vec3 object(const Observation& o) const { return at(o, object_); }
  // object world velocity in m per env step (object_velp is relative to the gripper)
  Vec3 object_step_velocity(const Observation& o) const {
    Vec3 v = at(o, velp_), g = at(o, grip_velp_);
    return {v[0] + g[0], v[1] + g[1], v[2] + g[2]};
  }
  static Vec3 goal(const Observation& o) { return {o.desired_goal[0], o.desired_goal[1], o.desired_goal[2]}; }

 private:
  static int offset(const ObsLayout& layout, std::string_view name) {
    const ObsEntry* e = layout.find(name);
    return e ? e->offset : -1;
  }
  static Vec3 at(const Observation& o, int off) {
    if (off < 0) return {0, 0, 0};
    return {o.observation[off], o.observation[off + 1], o.observation[off + 2]};
  }
  int grip_, object_, velp_, grip_velp_;
};

// Proportional motion toward `target`, scaled as a whole (not clipped per axis) so that the
// direction is kept; the soft weld covers ~60 % of a command per step.
Action toward(const Vec3& target, const Vec3& grip, double gain, double gripper) {
  Action a{};
  double peak = 1.0;
  for (int i = 0; i < 3; ++i) {
    a[i] = gain * (target[i] - grip[i]) / kActionScale;
    peak = std::max(peak, std::abs(a[i]));
  }
  for (int i = 0; i < 3; ++i) a[i] /= peak;
  a[3] = gripper;
  return a;
}

// Fraction of a commanded displacement the gripper achieves in one step (measured on
// Gymnasium-Robotics' fetch.py _set_action: docs/results/envs.md).
constexpr double kWeldTracking = 0.6;

double norm_xy(double x, double y) { return std::hypot(x, y); }

class ReachPolicy : public ScriptedPolicy {
 public:
  explicit ReachPolicy(const TaskSpec& t) : view_(t.layout) {}
  Action act(const Observation& o) override { return toward(ObsView::goal(o), view_.grip(o), 1.5, 0.0); }

 private:
  ObsView view_;
};

// Shared by Push and Slide: stand behind the object on the object-goal line, then drive it.
class BehindObjectPolicy : public ScriptedPolicy {
 protected:
  explicit BehindObjectPolicy(const TaskSpec& t, double standoff, double hover)
      : view_(t.layout), standoff_(standoff), hover_(hover) {}
  void reset() override { driving_ = false; }

  struct Geometry {
    Vec3 grip, obj, goal;
    double ux, uy, dist;    // unit object->goal direction in xy and its length
    double along, lateral;  // gripper position relative to the object on that line
    Vec3 behind;            // the standoff point behind the object
  };
  Geometry geometry(const Observation& o) const {
    Geometry g{view_.grip(o), view_.object(o), ObsView::goal(o), 0, 0, 0, 0, 0, {}};
    const double dx = g.goal[0] - g.obj[0], dy = g.goal[1] - g.obj[1];
    g.dist = norm_xy(dx, dy);
    g.ux = g.dist > 1e-9 ? dx / g.dist : 1.0;
    g.uy = g.dist > 1e-9 ? dy / g.dist : 0.0;
    const double rx = g.grip[0] - g.obj[0], ry = g.grip[1] - g.obj[1];
    g.along = rx * g.ux + ry * g.uy;
    g.lateral = std::abs(-rx * g.uy + ry * g.ux);
    g.behind = {g.obj[0] - standoff_ * g.ux, g.obj[1] - standoff_ * g.uy, g.obj[2] + hover_};
    return g;
  }
  // Lift clear of the object, fly above the standoff point, descend onto it.
  Action approach(const Geometry& g) const {
    const double off = norm_xy(g.behind[0] - g.grip[0], g.behind[1] - g.grip[1]);
    if (off < 0.015) return toward(g.behind, g.grip, 1.2, 0.0);
    const double safe_z = g.obj[2] + 0.08;
    if (g.grip[2] < g.obj[2] + 0.05) return toward({g.grip[0], g.grip[1], safe_z}, g.grip, 1.5, 0.0);
    return toward({g.behind[0], g.behind[1], safe_z}, g.grip, 1.5, 0.0);
  }
  bool in_position(const Geometry& g) {
    const double lateral_limit = driving_ ? 0.025 : 0.012;
    driving_ = g.along < -0.035 && g.lateral < lateral_limit && g.grip[2] < g.obj[2] + hover_ + 0.02;
    return driving_;
  }

  ObsView view_;
  double standoff_, hover_;
  bool driving_ = false;
};

class PushPolicy : public BehindObjectPolicy {
 public:
  explicit PushPolicy(const TaskSpec& t) : BehindObjectPolicy(t, 0.05, 0.0) {}
  Action act(const Observation& o) override {
    const Geometry g = geometry(o);
    if (g.dist < 0.015) return toward({g.grip[0], g.grip[1], g.grip[2] + 0.02}, g.grip, 1.0, 0.0);
    if (!in_position(g)) return approach(g);
    // chase a point just ahead of the contact: the block moves until it reaches the goal
    const double lead = std::min(g.dist, 0.04);
    return toward({g.behind[0] + lead * g.ux, g.behind[1] + lead * g.uy, g.behind[2]}, g.grip, 1.2, 0.0);
  }
};

class SlidePolicy : public BehindObjectPolicy {
  static constexpr double kCoastDeceleration = 0.6;  // m/s^2

 public:
  explicit SlidePolicy(const TaskSpec& t) : BehindObjectPolicy(t, 0.05, 0.01), step_time_(kSubsteps * 0.002) {}
  void reset() override {
    BehindObjectPolicy::reset();
    released_ = false;
  }
  Action act(const Observation& o) override {
    const Geometry g = geometry(o);
    const Vec3 v = view_.object_step_velocity(o);
    const double speed = (v[0] * g.ux + v[1] * g.uy) / step_time_;  // m/s toward the goal
    // Coasting distance v^2 / (2 a). The nominal a = mu g = 0.98 m/s^2 (mu = 0.1); 0.6 m/s^2 is
    // what gave the best success over 50 seeds (the soft puck contact creeps at low speed).
    const double coast = speed > 0 ? speed * speed / (2 * kCoastDeceleration) : 0.0;
    if (released_ || (speed > 0.05 && coast >= g.dist)) {
      released_ = true;  // let it coast: back off and rise so the fingers stay clear
      return toward({g.grip[0] - 0.05 * g.ux, g.grip[1] - 0.05 * g.uy, g.obj[2] + 0.1}, g.grip, 1.0, 0.0);
    }
    if (!in_position(g)) return approach(g);
    // Speed up in small increments over the puck's own speed: a fast strike launches the puck at
    // ~1.4x the gripper speed, so gentle repeated pushes let the release above stop at the
    // right speed. Keep to the object-goal line.
    const double full_speed = std::sqrt(2 * kCoastDeceleration * g.dist);
    const double drive_speed = std::min(full_speed, std::max(speed, 0.0) + 0.05);
    const double step = drive_speed * step_time_ / kWeldTracking;
    const double ahead = g.along + step;  // gripper's own projection on the line, moved forward
    return toward({g.obj[0] + ahead * g.ux, g.obj[1] + ahead * g.uy, g.behind[2]}, g.grip, 1.0, 0.0);
  }

 private:
  double step_time_;
  bool released_ = false;
};

class PickAndPlacePolicy : public ScriptedPolicy {
 public:
  explicit PickAndPlacePolicy(const TaskSpec& t) : view_(t.layout) {}
  void reset() override {
    phase_ = Phase::kApproach;
    close_steps_ = 0;
  }
  Action act(const Observation& o) override {
    const Vec3 grip = view_.grip(o), obj = view_.object(o), goal = ObsView::goal(o);
    const double off_xy = norm_xy(obj[0] - grip[0], obj[1] - grip[1]);
    const double off = std::hypot(off_xy, obj[2] - grip[2]);
    if (phase_ == Phase::kCarry && off > 0.03) phase_ = Phase::kApproach;  // dropped it
    switch (phase_) {
      case Phase::kApproach:
        if (off_xy < 0.01 && grip[2] > obj[2]) phase_ = Phase::kDescend;
        if (grip[2] < obj[2] + 0.04 && off_xy > 0.02) return toward({grip[0], grip[1], obj[2] + 0.08}, grip, 1.5, 1.0);
        return toward({obj[0], obj[1], obj[2] + 0.06}, grip, 1.5, 1.0);
      case Phase::kDescend:
        if (off < 0.008) phase_ = Phase::kClose;
        if (off_xy > 0.02) phase_ = Phase::kApproach;
        return toward(obj, grip, 1.2, 1.0);
      case Phase::kClose:
        if (++close_steps_ >= 3) phase_ = Phase::kCarry;
        return toward(obj, grip, 1.0, -1.0);
      case Phase::kCarry: return toward(goal, grip, 1.2, -1.0);
    }
    return {};
  }

 private:
  enum class Phase { kApproach, kDescend, kClose, kCarry };
  ObsView view_;
  Phase phase_ = Phase::kApproach;
  int close_steps_ = 0;
};

}  // namespace

std::unique_ptr<ScriptedPolicy> make_scripted_policy(const TaskSpec& task) {
  if (task.name == "FetchReach") return std::make_unique<ReachPolicy>(task);
  if (task.name == "FetchPush") return std::make_unique<PushPolicy>(task);
  if (task.name == "FetchSlide") return std::make_unique<SlidePolicy>(task);
  return std::make_unique<PickAndPlacePolicy>(task);
}

}  // namespace tdaher::envs
