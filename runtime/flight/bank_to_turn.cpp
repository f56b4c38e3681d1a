// BankToTurn: a coordinated, level turn. The arc starts where the vehicle is, tangent to its
// course (its horizontal velocity, or its heading when it is nearly still), curves right for a
// positive turn (heading increases) and left for a negative one, with the given radius, at the
// commanded speed; the heading follows the tangent. Past the arc the reference runs straight on
// at speed along the new course, like a pass-by, so the next leg can take over smoothly. Done
// once the reference has finished the arc and the vehicle is inside the pass radius of the arc's
// end or has crossed the plane through it normal to the new course.
#include <algorithm>
#include <cmath>
#include <memory>

#include "flight/leg.h"
#include "flight/mode_common.h"
#include "flight/modes.h"

namespace fms::flight {
namespace {

class BankToTurn final : public Mode {
 public:
  BankToTurn(const bytecode::Instruction& ins, const profile::VehicleProfile& p)
      : ins_(ins), p_(p), turn_left_(ins.turn) {}
  const char* name() const override { return "BankToTurn"; }

  void start(const Kinematics& now, double t) override {
    if (started_) turn_left_ -= sign_ * turned(last_check_t_);
    started_ = true;
    t0_ = last_check_t_ = t;
    sign_ = turn_left_ >= 0 ? 1.0 : -1.0;
    const Eigen::Vector2d v = now.velocity.head<2>();
    course0_ = v.norm() > 0.5 ? std::atan2(v.y(), v.x()) : now.heading;
    const Eigen::Vector2d right(-std::sin(course0_), std::cos(course0_));
    center_ = now.position.head<2>() + sign_ * ins_.radius * right;
    radial0_ = std::atan2(-sign_ * right.y(), -sign_ * right.x());
    z_ = now.position.z();
    speed_ = SpeedProfile::plan(std::abs(turn_left_) * ins_.radius, v.norm(), ins_.vel, v_exit_,
                                p_.max_accel_mps2);
  }

  // Lookahead: into a leg that stops (FlyTo stopover, MoveTo, Hover), the arc slows so that the
  // leg can brake to its target at the profile's acceleration, instead of braking harder than
  // the vehicle can follow when the target lies at (or behind) the arc's end.
  void set_next(const bytecode::Instruction* next, double t) override {
    const double v_exit = exit_speed(next);
    if (std::abs(v_exit - v_exit_) < 1e-9 || !started_) return;
    if (t - t0_ >= speed_.duration()) return;  // the arc is flown
    v_exit_ = v_exit;
    const Setpoint r = reference(t);
    last_check_t_ = t;
    start({r.position, r.velocity, r.heading}, t);
  }

  Setpoint reference(double t) const override {
    const double tau = t - t0_;
    const double s = speed_.distance(tau);
    const double arc = speed_.length();
    const double along_arc = std::min(s, arc);
    const double a = radial0_ + sign_ * along_arc / ins_.radius;
    const double course = course0_ + sign_ * along_arc / ins_.radius;
    const Eigen::Vector2d tangent(std::cos(course), std::sin(course));
    const Eigen::Vector2d p = center_ + ins_.radius * Eigen::Vector2d(std::cos(a), std::sin(a)) +
                              tangent * std::max(0.0, s - arc);
    const Eigen::Vector2d v = tangent * speed_.speed(tau);
    return {{p.x(), p.y(), z_}, {v.x(), v.y(), 0.0}, wrap_angle(course)};
  }

  ModeStatus check(const Kinematics& now, double t) override {
    if (!detail::finite(now)) return ModeStatus::kFailed;
    last_check_t_ = t;
    if (t - t0_ < speed_.duration()) return ModeStatus::kRunning;
    const Setpoint end = reference(t0_ + speed_.duration());
    const Eigen::Vector3d off = now.position - end.position;
    const Eigen::Vector3d course(std::cos(end.heading), std::sin(end.heading), 0);
    return off.norm() <= p_.pass_radius_m || off.dot(course) >= 0 ? ModeStatus::kDone
                                                                  : ModeStatus::kRunning;
  }

  double nominal_duration_s() const override { return speed_.duration(); }
  double progress(double t) const override { return detail::fraction(t - t0_, speed_.duration()); }
  Eigen::Vector3d goal() const override { return reference(t0_ + speed_.duration()).position; }

 private:
  // Heading change flown by t (unsigned).
  double turned(double t) const {
    return std::min(speed_.distance(t - t0_), speed_.length()) / ins_.radius;
  }

  double exit_speed(const bytecode::Instruction* next) const {
    using bytecode::Opcode;
    if (!next) return ins_.vel;
    const bool stops =
        next->op == Opcode::kMoveTo || next->op == Opcode::kHover ||
        (next->op == Opcode::kFlyTo && next->transit == bytecode::Transit::kStopover);
    if (!stops) return ins_.vel;
    const Setpoint end = reference(t0_ + speed_.duration());
    const Eigen::Vector3d offset(next->x, next->y, next->z);
    const Eigen::Vector3d target =
        next->frame == bytecode::Frame::kRel ? Eigen::Vector3d(end.position + offset) : offset;
    const Eigen::Vector3d course(std::cos(end.heading), std::sin(end.heading), 0);
    const double room = std::max(0.0, (target - end.position).dot(course));
    return std::min(ins_.vel, std::sqrt(2 * p_.max_accel_mps2 * room));
  }

  bytecode::Instruction ins_;
  profile::VehicleProfile p_;
  bool started_ = false;
  double v_exit_ = ins_.vel;  // slower into a stop (set_next)
  double turn_left_ = 0, sign_ = 1, t0_ = 0, last_check_t_ = 0;
  double course0_ = 0, radial0_ = 0, z_ = 0;
  Eigen::Vector2d center_ = Eigen::Vector2d::Zero();
  SpeedProfile speed_;
};

}  // namespace

std::unique_ptr<Mode> make_bank_to_turn(const bytecode::Instruction& ins,
                                        const profile::VehicleProfile& p) {
  return std::make_unique<BankToTurn>(ins, p);
}

}  // namespace fms::flight
