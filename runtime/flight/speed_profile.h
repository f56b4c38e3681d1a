// Speed along a path of known length: accelerate from the entry speed, cruise, brake to the exit
// speed, with a bounded acceleration. The shape every translating mode's reference is built on.
#pragma once

namespace fms::flight {

class SpeedProfile {
 public:
  SpeedProfile() = default;

  // Covers `length` m starting at v_entry, never faster than v_cruise (unless entering faster,
  // then it brakes to v_cruise first), leaving at v_exit <= v_cruise, |accel| <= accel where the
  // length allows it. When the length is too short to brake from v_entry, it brakes harder
  // rather than overshoot; when too short to reach v_exit, it leaves as fast as it got.
  static SpeedProfile plan(double length, double v_entry, double v_cruise, double v_exit,
                           double accel);

  double length() const { return length_; }
  double duration() const { return t1_ + t2_ + t3_; }
  double exit_speed() const { return v_exit_; }
  // Distance covered and speed at time t >= 0 from the start; past the end the profile keeps
  // going at the exit speed (so a pass-by reference runs on beyond its waypoint).
  double distance(double t) const;
  double speed(double t) const;

 private:
  double length_ = 0;
  double v_entry_ = 0, v_peak_ = 0, v_exit_ = 0;
  double a1_ = 0, a3_ = 0;  // signed acceleration of phase 1, braking magnitude of phase 3
  double t1_ = 0, t2_ = 0, t3_ = 0;
  double s1_ = 0, s2_ = 0;  // distance at the end of phases 1 and 2
};

}  // namespace fms::flight
