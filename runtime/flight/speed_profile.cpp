#include "flight/speed_profile.h"

#include <algorithm>
#include <cmath>

namespace fms::flight {

SpeedProfile SpeedProfile::plan(double length, double v_entry, double v_cruise, double v_exit,
                                double accel) {
  SpeedProfile p;
  const double L = std::max(length, 0.0);
  const double v0 = std::max(v_entry, 0.0);
  const double vc = std::max(v_cruise, 1e-6);
  const double vf = std::clamp(v_exit, 0.0, vc);
  const double a = std::max(accel, 1e-6);
  p.length_ = L;
  p.v_entry_ = v0;
  if (L < 1e-9) {
    p.v_peak_ = p.v_exit_ = vf;
    return p;
  }
  auto set_phases = [&](double a1, double t1, double vp, double t2, double t3, double vend) {
    p.a1_ = a1;
    p.t1_ = t1;
    p.v_peak_ = vp;
    p.t2_ = t2;
    p.t3_ = t3;
    p.v_exit_ = vend;
    p.a3_ = t3 > 0 ? (vp - vend) / t3 : 0.0;
    p.s1_ = v0 * t1 + 0.5 * a1 * t1 * t1;
    p.s2_ = p.s1_ + vp * t2;
  };

  const double v_reach = std::sqrt(v0 * v0 + 2 * a * L);
  const double v_apex = std::sqrt(a * L + 0.5 * (v0 * v0 + vf * vf));
  if (vf > v0 && v_reach < vf) {
    // Too short to reach the exit speed: accelerate all the way.
    set_phases(a, (v_reach - v0) / a, v_reach, 0, 0, v_reach);
  } else if (v0 <= vc && v_apex >= v0) {
    // Accelerate to the peak (cruise if the length allows), then brake to the exit speed.
    const double vp = std::min(vc, v_apex);
    const double d1 = (vp * vp - v0 * v0) / (2 * a);
    const double d3 = (vp * vp - vf * vf) / (2 * a);
    set_phases(a, (vp - v0) / a, vp, std::max(0.0, L - d1 - d3) / vp, (vp - vf) / a, vf);
  } else if (v0 > vc && (v0 * v0 - vf * vf) / (2 * a) <= L) {
    // Entering too fast: brake to cruise, cruise, brake to the exit speed.
    const double d1 = (v0 * v0 - vc * vc) / (2 * a);
    const double d3 = (vc * vc - vf * vf) / (2 * a);
    set_phases(-a, (v0 - vc) / a, vc, std::max(0.0, L - d1 - d3) / vc, (vc - vf) / a, vf);
  } else {
    // Cannot brake in time at the nominal rate: brake harder rather than overshoot.
    const double a_brake = (v0 * v0 - vf * vf) / (2 * L);
    set_phases(-a_brake, (v0 - vf) / a_brake, vf, 0, 0, vf);
  }
  return p;
}

double SpeedProfile::distance(double t) const {
  if (t <= 0) return 0;
  if (t < t1_) return v_entry_ * t + 0.5 * a1_ * t * t;
  t -= t1_;
  if (t < t2_) return s1_ + v_peak_ * t;
  t -= t2_;
  if (t < t3_) return s2_ + v_peak_ * t - 0.5 * a3_ * t * t;
  return length_ + v_exit_ * (t - t3_);
}

double SpeedProfile::speed(double t) const {
  if (t <= 0) return v_entry_;
  if (t < t1_) return v_entry_ + a1_ * t;
  t -= t1_;
  if (t < t2_) return v_peak_;
  t -= t2_;
  if (t < t3_) return v_peak_ - a3_ * t;
  return v_exit_;
}

}  // namespace fms::flight
