// TakeoffTo: climb vertically at the climb rate to the target's altitude, then translate to the
// target at cruise speed and hold there, heading kept. Done when the reference has arrived and
// the vehicle is inside the acceptance radius, slower than the stop speed.
#include <memory>
#include <optional>

#include "flight/leg.h"
#include "flight/mode_common.h"
#include "flight/modes.h"

namespace fms::flight {
namespace {

class TakeoffTo final : public Mode {
 public:
  TakeoffTo(const bytecode::Instruction& ins, const profile::VehicleProfile& p)
      : ins_(ins), p_(p) {}
  const char* name() const override { return "TakeoffTo"; }

  void start_after(const Handover& from, double t) override {
    origin_ = from.rel_origin;
    start(from.state, t);
  }

  void start(const Kinematics& now, double t) override {
    if (!started_) goal_ = detail::resolve_target(ins_, origin_ ? *origin_ : now.position);
    started_ = true;
    t0_ = t;
    heading_ = now.heading;
    const Eigen::Vector3d top(now.position.x(), now.position.y(), goal_.z());
    chain_.clear();
    chain_.add(StraightLeg(now.position, top, now.velocity, p_.max_climb_rate_mps, false, p_));
    chain_.add(StraightLeg(top, goal_, Eigen::Vector3d::Zero(), p_.cruise_speed_mps, false, p_));
  }

  Setpoint reference(double t) const override {
    return {chain_.position(t - t0_), chain_.velocity(t - t0_), heading_};
  }

  ModeStatus check(const Kinematics& now, double t) override {
    if (!detail::finite(now)) return ModeStatus::kFailed;
    const bool arrived = t - t0_ >= chain_.duration();
    return arrived && detail::stopped_at(now, goal_, p_) ? ModeStatus::kDone : ModeStatus::kRunning;
  }

  double nominal_duration_s() const override { return chain_.duration(); }
  double progress(double t) const override { return detail::fraction(t - t0_, chain_.duration()); }
  Eigen::Vector3d goal() const override { return goal_; }

 private:
  bytecode::Instruction ins_;
  profile::VehicleProfile p_;
  bool started_ = false;
  std::optional<Eigen::Vector3d> origin_;  // rel origin from a hand-over
  double t0_ = 0, heading_ = 0;
  Eigen::Vector3d goal_ = Eigen::Vector3d::Zero();
  LegChain chain_;
};

}  // namespace

std::unique_ptr<Mode> make_takeoff_to(const bytecode::Instruction& ins,
                                      const profile::VehicleProfile& p) {
  return std::make_unique<TakeoffTo>(ins, p);
}

}  // namespace fms::flight
