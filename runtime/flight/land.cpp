// Land: brake to a stop (horizontally, at the profile's acceleration), descend vertically at
// the descent rate to kFlareHeightM above the ground, then settle onto the ground at
// kTouchdownSpeedMps. Heading kept. Touchdown is detected, and the mode done, when the vehicle
// has been within kTouchdownHeightM of the ground, with a vertical speed below
// kTouchdownVzMps, for kTouchdownHoldS; the reference then stays on the ground.
#include <algorithm>
#include <cmath>
#include <memory>

#include "flight/leg.h"
#include "flight/mode_common.h"
#include "flight/modes.h"

namespace fms::flight {
namespace {

constexpr double kFlareHeightM = 1.5;
constexpr double kTouchdownSpeedMps = 0.4;
constexpr double kTouchdownHeightM = 0.15;
constexpr double kTouchdownVzMps = 0.25;
constexpr double kTouchdownHoldS = 0.5;

class Land final : public Mode {
 public:
  explicit Land(const profile::VehicleProfile& p) : p_(p) {}
  const char* name() const override { return "Land"; }

  void start(const Kinematics& now, double t) override {
    t0_ = t;
    down_since_ = -1;
    const Eigen::Vector3d stop = stopping_point(now.position, now.velocity, p_);
    Eigen::Vector3d horizontal = now.velocity;
    horizontal.z() = 0;
    // Already below the flare height (or on the ground): no descent leg, settle from here.
    const Eigen::Vector3d above(stop.x(), stop.y(),
                                std::max(now.position.z(), kGroundZ - kFlareHeightM));
    const Eigen::Vector3d ground(stop.x(), stop.y(), kGroundZ);
    goal_ = ground;
    heading_ = now.heading;
    chain_.clear();
    chain_.add(StraightLeg(now.position, {stop.x(), stop.y(), now.position.z()}, now.velocity,
                           std::max(horizontal.norm(), p_.stop_speed_mps), false, p_));
    chain_.add(StraightLeg({stop.x(), stop.y(), now.position.z()}, above, Eigen::Vector3d::Zero(),
                           p_.max_descent_rate_mps, false, p_));
    chain_.add(StraightLeg(above, ground, Eigen::Vector3d::Zero(),
                           std::min(kTouchdownSpeedMps, p_.max_descent_rate_mps), false, p_));
  }

  Setpoint reference(double t) const override {
    return {chain_.position(t - t0_), chain_.velocity(t - t0_), heading_};
  }

  ModeStatus check(const Kinematics& now, double t) override {
    if (!detail::finite(now)) return ModeStatus::kFailed;
    const bool down = kGroundZ - now.position.z() <= kTouchdownHeightM &&
                      std::abs(now.velocity.z()) <= kTouchdownVzMps;
    if (!down) {
      down_since_ = -1;
      return ModeStatus::kRunning;
    }
    if (down_since_ < 0) down_since_ = t;
    return t - down_since_ >= kTouchdownHoldS ? ModeStatus::kDone : ModeStatus::kRunning;
  }

  double nominal_duration_s() const override { return chain_.duration() + kTouchdownHoldS; }
  double progress(double t) const override { return detail::fraction(t - t0_, chain_.duration()); }
  Eigen::Vector3d goal() const override { return goal_; }

 private:
  profile::VehicleProfile p_;
  double t0_ = 0, heading_ = 0, down_since_ = -1;
  Eigen::Vector3d goal_ = Eigen::Vector3d::Zero();
  LegChain chain_;
};

}  // namespace

std::unique_ptr<Mode> make_land(const bytecode::Instruction&, const profile::VehicleProfile& p) {
  return std::make_unique<Land>(p);
}

}  // namespace fms::flight
