// Hold: brake to rest and stay there with the heading frozen, indefinitely (never done). What
// the sequencer flies while paused, after an abort or failsafe, and once a mission is over; on
// the ground it keeps the vehicle on the ground.
#include <limits>
#include <memory>

#include "flight/leg.h"
#include "flight/mode_common.h"

namespace fms::flight {
namespace {

class Hold final : public Mode {
 public:
  Hold(const profile::VehicleProfile& p, const Eigen::Vector3d* point) : p_(p) {
    if (point) {
      point_ = *point;
      fixed_point_ = true;
    }
  }
  const char* name() const override { return "Hold"; }

  void start(const Kinematics& now, double t) override {
    t0_ = t;
    heading_ = now.heading;
    if (!fixed_point_) {
      point_ = stopping_point(now.position, now.velocity, p_);
      point_.z() = now.position.z();
    }
    const double v = std::max(now.velocity.norm(), p_.cruise_speed_mps);
    leg_ = StraightLeg(now.position, point_, now.velocity, v, false, p_);
  }

  Setpoint reference(double t) const override {
    return {leg_.position(t - t0_), leg_.velocity(t - t0_), heading_};
  }

  ModeStatus check(const Kinematics& now, double) override {
    return detail::finite(now) ? ModeStatus::kRunning : ModeStatus::kFailed;
  }

  double nominal_duration_s() const override { return std::numeric_limits<double>::infinity(); }
  double progress(double) const override { return 0.0; }
  Eigen::Vector3d goal() const override { return point_; }

 private:
  profile::VehicleProfile p_;
  bool fixed_point_ = false;
  double t0_ = 0, heading_ = 0;
  Eigen::Vector3d point_ = Eigen::Vector3d::Zero();
  StraightLeg leg_;
};

}  // namespace

std::unique_ptr<Mode> make_hold(const profile::VehicleProfile& p) {
  return std::make_unique<Hold>(p, nullptr);
}

std::unique_ptr<Mode> make_hold_at(const profile::VehicleProfile& p, const Eigen::Vector3d& point) {
  return std::make_unique<Hold>(p, &point);
}

}  // namespace fms::flight
