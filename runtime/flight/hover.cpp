// Hover: go to the point (a stop-over leg at cruise speed; usually the vehicle is already
// there) and hold it for the duration, heading kept or turned to the fixed heading at the yaw
// rate. Done when the hold time has elapsed. The hold time counts from the reference's
// arrival, and only while the mode is active (a pause does not eat it).
#include <algorithm>
#include <memory>
#include <optional>

#include "flight/leg.h"
#include "flight/mode_common.h"
#include "flight/modes.h"

namespace fms::flight {
namespace {

class Hover final : public Mode {
 public:
  Hover(const bytecode::Instruction& ins, const profile::VehicleProfile& p)
      : ins_(ins), p_(p), hold_left_s_(ins.duration) {}
  const char* name() const override { return "Hover"; }

  void start_after(const Handover& from, double t) override {
    origin_ = from.rel_origin;
    start(from.state, t);
  }

  void start(const Kinematics& now, double t) override {
    if (!started_) {
      goal_ = detail::resolve_target(ins_, origin_ ? *origin_ : now.position);
      heading_goal_ =
          ins_.heading_mode == bytecode::HeadingMode::kFixed ? ins_.heading : now.heading;
    } else {
      hold_left_s_ -= std::max(0.0, last_check_t_ - t0_ - leg_.duration());
      hold_left_s_ = std::max(0.0, hold_left_s_);
    }
    started_ = true;
    t0_ = last_check_t_ = t;
    leg_ = StraightLeg(now.position, goal_, now.velocity, p_.cruise_speed_mps, false, p_);
    slew_ = HeadingSlew(now.heading, heading_goal_, p_);
  }

  Setpoint reference(double t) const override {
    return {leg_.position(t - t0_), leg_.velocity(t - t0_), slew_.at(t - t0_)};
  }

  ModeStatus check(const Kinematics& now, double t) override {
    if (!detail::finite(now)) return ModeStatus::kFailed;
    last_check_t_ = t;
    return t - t0_ >= nominal_duration_s() ? ModeStatus::kDone : ModeStatus::kRunning;
  }

  double nominal_duration_s() const override { return leg_.duration() + hold_left_s_; }
  double progress(double t) const override {
    const double done = ins_.duration - hold_left_s_ + std::max(0.0, t - t0_ - leg_.duration());
    return detail::fraction(done, ins_.duration);
  }
  Eigen::Vector3d goal() const override { return goal_; }

 private:
  bytecode::Instruction ins_;
  profile::VehicleProfile p_;
  bool started_ = false;
  std::optional<Eigen::Vector3d> origin_;  // rel origin from a hand-over
  double t0_ = 0, last_check_t_ = 0, hold_left_s_ = 0, heading_goal_ = 0;
  Eigen::Vector3d goal_ = Eigen::Vector3d::Zero();
  StraightLeg leg_;
  HeadingSlew slew_;
};

}  // namespace

std::unique_ptr<Mode> make_hover(const bytecode::Instruction& ins,
                                 const profile::VehicleProfile& p) {
  return std::make_unique<Hover>(ins, p);
}

}  // namespace fms::flight
