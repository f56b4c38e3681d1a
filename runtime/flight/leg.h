// Building blocks shared by the translating modes: a straight leg flown with a SpeedProfile,
// entered smoothly from whatever velocity the vehicle has, and a rate-limited heading change.
#pragma once

#include <Eigen/Core>

#include "flight/speed_profile.h"
#include "profile/vehicle_profile.h"

namespace fms::flight {

// A straight line from `from` to `to`. The vehicle's velocity along the line is the profile's
// entry speed; the rest of its velocity (sideways, or backwards) is blended out by a cubic
// offset e(t) = e0 t (1 - t/T)^2 that starts with exactly that velocity and vanishes with zero
// slope at T. So the reference is continuous in position and velocity where a leg begins,
// which is what makes a pass-by corner smooth. The offset returns towards the line at up to
// e0/3, so through a corner the reference speed can exceed the cruise speed by up to 5.4 %.
class StraightLeg {
 public:
  StraightLeg() = default;
  // v_cruise is capped so that the vertical component respects the profile's climb and descent
  // rates. v_exit > 0 makes the leg run on past `to` at that speed (pass-by).
  StraightLeg(const Eigen::Vector3d& from, const Eigen::Vector3d& to,
              const Eigen::Vector3d& velocity_now, double v_cruise, bool pass_by,
              const profile::VehicleProfile& profile);
  // As above, but leaving `to` at v_exit (at most the cruise speed) and running on past it at
  // that speed: the leg into a planned pass-by corner, which slows to the corner's speed.
  static StraightLeg with_exit_speed(const Eigen::Vector3d& from, const Eigen::Vector3d& to,
                                     const Eigen::Vector3d& velocity_now, double v_cruise,
                                     double v_exit, const profile::VehicleProfile& profile);

  Eigen::Vector3d position(double t) const;  // t from the start of the leg
  Eigen::Vector3d velocity(double t) const;
  // When the reference has arrived (and, for a stop, come to rest with the blend gone).
  double duration() const;
  double length() const { return speed_.length(); }
  const Eigen::Vector3d& direction() const { return dir_; }
  const Eigen::Vector3d& to() const { return to_; }
  double cruise_speed() const { return v_cruise_; }
  const Eigen::Vector3d& from() const { return from_; }
  const SpeedProfile& speed() const { return speed_; }

 private:
  StraightLeg(const Eigen::Vector3d& from, const Eigen::Vector3d& to,
              const Eigen::Vector3d& velocity_now, double v_cruise, double v_exit,
              const profile::VehicleProfile& profile, int);

  Eigen::Vector3d from_ = Eigen::Vector3d::Zero(), to_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d dir_ = Eigen::Vector3d::UnitX();
  Eigen::Vector3d blend_velocity_ = Eigen::Vector3d::Zero();
  double blend_s_ = 0.0;
  double v_cruise_ = 0;
  SpeedProfile speed_;
};

// Straight legs flown one after the other (take-off: climb then translate; land: brake, descend,
// settle). Each leg starts where the previous one stops. Fixed capacity: no heap per mode.
class LegChain {
 public:
  static constexpr int kMaxLegs = 3;
  void clear() { count_ = 0; }
  void add(const StraightLeg& leg);
  Eigen::Vector3d position(double t) const;
  Eigen::Vector3d velocity(double t) const;
  double duration() const;
  int size() const { return count_; }

 private:
  // The leg active at t, and t made relative to that leg's start.
  const StraightLeg& leg_at(double* t) const;
  StraightLeg legs_[kMaxLegs];
  int count_ = 0;
};

// The speed along `dir` that keeps the vertical rate within the profile's climb/descent rates.
double rate_limited_speed(const Eigen::Vector3d& dir, double v, const profile::VehicleProfile& p);

// Heading that turns from `from` towards `to` the short way at the profile's yaw rate.
class HeadingSlew {
 public:
  HeadingSlew() = default;
  HeadingSlew(double from, double to, const profile::VehicleProfile& profile);
  double at(double t) const;  // t from the start
  double duration() const;

 private:
  double from_ = 0, delta_ = 0, rate_ = 1;
};

double wrap_angle(double a);  // to (-pi, pi]

// Brakes from `velocity` at the profile's acceleration: where a vehicle at `position` comes to
// rest, horizontally. Vertical speed is not carried into the stop point (holding altitude).
Eigen::Vector3d stopping_point(const Eigen::Vector3d& position, const Eigen::Vector3d& velocity,
                               const profile::VehicleProfile& profile);

}  // namespace fms::flight
