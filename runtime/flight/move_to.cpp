// MoveTo: a stop-over leg, like FlyTo stopover, but the heading is chosen once when the mode
// starts and then held for the whole leg (keep: the current heading; autoheading: the bearing to
// the target from the start; heading=: that heading), reached at the profile's yaw rate. Done
// inside the acceptance radius, below the stop speed, once the reference has arrived.
#include <memory>
#include <optional>

#include "flight/leg.h"
#include "flight/mode_common.h"
#include "flight/modes.h"

namespace fms::flight {
namespace {

class MoveTo final : public Mode {
 public:
  MoveTo(const bytecode::Instruction& ins, const profile::VehicleProfile& p) : ins_(ins), p_(p) {}
  const char* name() const override { return "MoveTo"; }

  void start_after(const Handover& from, double t) override {
    origin_ = from.rel_origin;
    start(from.state, t);
  }

  void start(const Kinematics& now, double t) override {
    if (!started_) {
      goal_ = detail::resolve_target(ins_, origin_ ? *origin_ : now.position);
      switch (ins_.heading_mode) {
        case bytecode::HeadingMode::kKeep:
          heading_ = now.heading;
          break;
        case bytecode::HeadingMode::kAuto:
          heading_ = detail::bearing_or(now.position, goal_, now.heading);
          break;
        case bytecode::HeadingMode::kFixed:
          heading_ = ins_.heading;
          break;
      }
    }
    started_ = true;
    t0_ = t;
    leg_ = StraightLeg(now.position, goal_, now.velocity, ins_.vel, false, p_);
    slew_ = HeadingSlew(now.heading, heading_, p_);
  }

  Setpoint reference(double t) const override {
    return {leg_.position(t - t0_), leg_.velocity(t - t0_), slew_.at(t - t0_)};
  }

  ModeStatus check(const Kinematics& now, double t) override {
    if (!detail::finite(now)) return ModeStatus::kFailed;
    const bool arrived = t - t0_ >= leg_.duration();
    return arrived && detail::stopped_at(now, goal_, p_) ? ModeStatus::kDone : ModeStatus::kRunning;
  }

  double nominal_duration_s() const override { return leg_.duration(); }
  double progress(double t) const override { return detail::fraction(t - t0_, leg_.duration()); }
  Eigen::Vector3d goal() const override { return goal_; }

 private:
  bytecode::Instruction ins_;
  profile::VehicleProfile p_;
  bool started_ = false;
  std::optional<Eigen::Vector3d> origin_;  // rel origin from a hand-over
  double t0_ = 0, heading_ = 0;
  Eigen::Vector3d goal_ = Eigen::Vector3d::Zero();
  StraightLeg leg_;
  HeadingSlew slew_;
};

}  // namespace

std::unique_ptr<Mode> make_move_to(const bytecode::Instruction& ins,
                                   const profile::VehicleProfile& p) {
  return std::make_unique<MoveTo>(ins, p);
}

}  // namespace fms::flight
