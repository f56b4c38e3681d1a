// FlyTo: a straight leg to the waypoint at the commanded speed (rate-limited vertically).
// stopover: the speed profile brakes to rest at the waypoint; done inside the acceptance radius
//   below the stop speed, once the reference has arrived.
// passby: no braking; the reference runs on through the waypoint at speed, and the mode is done
//   as soon as the vehicle is inside the pass radius or has crossed the plane through the
//   waypoint normal to the leg. The next mode starts from the vehicle's velocity (StraightLeg's
//   blend), which rounds the corner.
// autoheading faces the horizontal direction of the leg; heading= turns to and holds a heading;
// either turns at the profile's yaw rate.
#include <memory>

#include "leg.h"
#include "mode_common.h"
#include "modes.h"

namespace fms::flight {
namespace {

class FlyTo final : public Mode {
 public:
  FlyTo(const bytecode::Instruction& ins, const profile::VehicleProfile& p) : ins_(ins), p_(p) {}
  const char* name() const override { return "FlyTo"; }

  void start(const Kinematics& now, double t) override {
    if (!started_) goal_ = detail::resolve_target(ins_, now);
    started_ = true;
    t0_ = t;
    leg_ = StraightLeg(now.position, goal_, now.velocity, ins_.vel, pass_by(), p_);
    const double heading = ins_.heading_mode == bytecode::HeadingMode::kFixed
                               ? ins_.heading
                               : detail::bearing_or(now.position, goal_, now.heading);
    slew_ = HeadingSlew(now.heading, heading, p_);
  }

  Setpoint reference(double t) const override {
    return {leg_.position(t - t0_), leg_.velocity(t - t0_), slew_.at(t - t0_)};
  }

  ModeStatus check(const Kinematics& now, double t) override {
    if (!detail::finite(now)) return ModeStatus::kFailed;
    if (pass_by()) {
      const Eigen::Vector3d off = now.position - goal_;
      const bool passed = leg_.length() > 1e-9 && off.dot(leg_.direction()) >= 0;
      return off.norm() <= p_.pass_radius_m || passed ? ModeStatus::kDone : ModeStatus::kRunning;
    }
    const bool arrived = t - t0_ >= leg_.duration();
    return arrived && detail::stopped_at(now, goal_, p_) ? ModeStatus::kDone : ModeStatus::kRunning;
  }

  double nominal_duration_s() const override { return leg_.duration(); }
  double progress(double t) const override { return detail::fraction(t - t0_, leg_.duration()); }
  Eigen::Vector3d goal() const override { return goal_; }

 private:
  bool pass_by() const { return ins_.transit == bytecode::Transit::kPassby; }

  bytecode::Instruction ins_;
  profile::VehicleProfile p_;
  bool started_ = false;
  double t0_ = 0;
  Eigen::Vector3d goal_ = Eigen::Vector3d::Zero();
  StraightLeg leg_;
  HeadingSlew slew_;
};

}  // namespace

std::unique_ptr<Mode> make_fly_to(const bytecode::Instruction& ins,
                                  const profile::VehicleProfile& p) {
  return std::make_unique<FlyTo>(ins, p);
}

}  // namespace fms::flight
