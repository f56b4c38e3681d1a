#include "flight/leg.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace fms::flight {

double wrap_angle(double a) {
  a = std::remainder(a, 2 * std::numbers::pi);  // [-pi, pi]
  return a <= -std::numbers::pi ? a + 2 * std::numbers::pi : a;
}

double rate_limited_speed(const Eigen::Vector3d& dir, double v, const profile::VehicleProfile& p) {
  return p.leg_speed_mps(dir.z(), v);
}

StraightLeg::StraightLeg(const Eigen::Vector3d& from, const Eigen::Vector3d& to,
                         const Eigen::Vector3d& velocity_now, double v_cruise, bool pass_by,
                         const profile::VehicleProfile& profile)
    : StraightLeg(from, to, velocity_now, v_cruise, pass_by ? v_cruise : 0.0, profile, 0) {}

StraightLeg StraightLeg::with_exit_speed(const Eigen::Vector3d& from, const Eigen::Vector3d& to,
                                         const Eigen::Vector3d& velocity_now, double v_cruise,
                                         double v_exit, const profile::VehicleProfile& profile) {
  return StraightLeg(from, to, velocity_now, v_cruise, v_exit, profile, 0);
}

StraightLeg::StraightLeg(const Eigen::Vector3d& from, const Eigen::Vector3d& to,
                         const Eigen::Vector3d& velocity_now, double v_cruise, double v_exit,
                         const profile::VehicleProfile& profile, int)
    : from_(from), to_(to) {
  const Eigen::Vector3d d = to - from;
  const double length = d.norm();
  if (length > 1e-9) {
    dir_ = d / length;
  } else if (velocity_now.norm() > 1e-9) {
    dir_ = velocity_now.normalized();
  }
  v_cruise_ = rate_limited_speed(dir_, v_cruise, profile);
  const double along = velocity_now.dot(dir_);
  // Entering faster than the rate limits allow is braked by the profile, not blended.
  const double v_entry = std::max(0.0, along);
  blend_velocity_ = velocity_now - v_entry * dir_;
  const double a = profile.max_accel_mps2;
  // While blending, the along-track profile and the blend share the acceleration budget
  // (0.6^2 + 0.8^2 = 1), so the reference through a corner never asks for more than a.
  const bool blending = blend_velocity_.norm() > 1e-9;
  speed_ = SpeedProfile::plan(length, v_entry, v_cruise_, std::min(v_exit, v_cruise_),
                              blending ? 0.6 * a : a);
  // |e''| is largest at t = 0, 4 |e0| / T. The compiler bounds the swing this causes against
  // the geofence (compiler/compiler.cpp, check_entry_swing) with the same T and offset shape:
  // change the two together.
  blend_s_ = blending ? profile.entry_blend_s(blend_velocity_.norm()) : 0.0;
}

Eigen::Vector3d StraightLeg::position(double t) const {
  Eigen::Vector3d p = from_ + dir_ * speed_.distance(t);
  if (t > 0 && t < blend_s_) {
    const double r = 1 - t / blend_s_;
    p += blend_velocity_ * (t * r * r);
  }
  return p;
}

Eigen::Vector3d StraightLeg::velocity(double t) const {
  Eigen::Vector3d v = dir_ * speed_.speed(t);
  if (t >= 0 && t < blend_s_) {
    const double r = 1 - t / blend_s_;
    // d/dt [t (1 - t/T)^2] = (1 - t/T)^2 - 2 t/T (1 - t/T) = r (r - 2 t/T)
    v += blend_velocity_ * (r * (r - 2 * t / blend_s_));
  }
  return v;
}

double StraightLeg::duration() const {
  return std::max(speed_.duration(), blend_s_);
}

void LegChain::add(const StraightLeg& leg) {
  if (count_ < kMaxLegs) legs_[count_++] = leg;
}

const StraightLeg& LegChain::leg_at(double* t) const {
  for (int i = 0; i + 1 < count_; ++i) {
    const double d = legs_[i].duration();
    if (*t < d) return legs_[i];
    *t -= d;
  }
  return legs_[count_ - 1];
}

Eigen::Vector3d LegChain::position(double t) const {
  if (count_ == 0) return Eigen::Vector3d::Zero();
  const StraightLeg& leg = leg_at(&t);
  return leg.position(t);
}

Eigen::Vector3d LegChain::velocity(double t) const {
  if (count_ == 0) return Eigen::Vector3d::Zero();
  const StraightLeg& leg = leg_at(&t);
  return leg.velocity(t);
}

double LegChain::duration() const {
  double d = 0;
  for (int i = 0; i < count_; ++i) d += legs_[i].duration();
  return d;
}

HeadingSlew::HeadingSlew(double from, double to, const profile::VehicleProfile& profile)
    : from_(from),
      delta_(wrap_angle(to - from)),
      rate_(std::max(1e-6, profile.max_yaw_rate_deg_s * std::numbers::pi / 180.0)) {}

double HeadingSlew::at(double t) const {
  const double turned = std::clamp(delta_, -rate_ * std::max(t, 0.0), rate_ * std::max(t, 0.0));
  return wrap_angle(from_ + turned);
}

double HeadingSlew::duration() const {
  return std::abs(delta_) / rate_;
}

Eigen::Vector3d stopping_point(const Eigen::Vector3d& position, const Eigen::Vector3d& velocity,
                               const profile::VehicleProfile& profile) {
  Eigen::Vector3d v = velocity;
  v.z() = 0;
  Eigen::Vector3d stop = position + v * (v.norm() / (2 * profile.max_accel_mps2));
  return stop;
}

}  // namespace fms::flight
