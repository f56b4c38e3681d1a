// FlyTo: a straight leg to the waypoint at the commanded speed (rate-limited vertically).
// stopover: the speed profile brakes to rest at the waypoint; done inside the acceptance radius
//   below the stop speed, once the reference has arrived.
// passby into a known next leg (set_next: FlyTo, MoveTo, Hover): the corner is a planned turn
//   (flight/corner.h): the leg slows to the turn's speed by its entry point, the arc is flown
//   tangent to both legs, and the reference runs on along the next leg. Done once the reference
//   has finished the turn and the vehicle is within the pass radius of its end or past the plane
//   through it; the next mode starts from the reference there (handover), on its own line.
//   Into a BankToTurn the leg runs straight through the waypoint at the turn's speed and hands
//   over there. Into anything else (nothing known yet, Land, TakeoffTo) the reference runs on
//   through the waypoint; done inside the pass radius or past the plane through the waypoint,
//   and the next mode blends out the velocity it inherits (StraightLeg).
// autoheading faces the horizontal direction of the leg (on the turn, the next leg's);
// heading= turns to and holds a heading; either turns at the profile's yaw rate.
#include <algorithm>
#include <memory>
#include <optional>

#include "flight/corner.h"
#include "flight/leg.h"
#include "flight/mode_common.h"
#include "flight/modes.h"

namespace fms::flight {
namespace {

bool same_instruction(const bytecode::Instruction& a, const bytecode::Instruction& b) {
  return a.op == b.op && a.frame == b.frame && a.transit == b.transit && a.x == b.x && a.y == b.y &&
         a.z == b.z && a.vel == b.vel && a.turn == b.turn && a.radius == b.radius;
}

class FlyTo final : public Mode {
 public:
  FlyTo(const bytecode::Instruction& ins, const profile::VehicleProfile& p) : ins_(ins), p_(p) {}
  const char* name() const override { return "FlyTo"; }

  void start_after(const Handover& from, double t) override {
    origin_ = from.rel_origin;
    start(from.state, t);
  }

  void start(const Kinematics& now, double t) override {
    if (!started_) {
      goal_ = detail::resolve_target(ins_, origin_ ? *origin_ : now.position);
      leg_origin_ = origin_ ? *origin_ : now.position;
    }
    started_ = true;
    plan(now, t);
  }

  void set_next(const bytecode::Instruction* next, double t) override {
    if (!pass_by() || !started_) return;
    if (next && next_ && same_instruction(*next, *next_)) return;
    if (!next && !next_) return;
    if (corner_ && t - t0_ >= arc_start_s_) return;  // the turn has begun: finish it
    if (next) {
      next_ = *next;
    } else {
      next_.reset();
    }
    const Setpoint r = reference(t);
    plan({r.position, r.velocity, r.heading}, t);
  }

  std::optional<Handover> handover(double t) const override {
    if (!corner_) return std::nullopt;
    const Setpoint r = reference(t);
    return Handover{{r.position, r.velocity, r.heading}, goal_};
  }

  Setpoint reference(double t) const override {
    const double tau = t - t0_;
    Eigen::Vector3d p = leg_.position(tau), v = leg_.velocity(tau);
    double heading = slew_.at(tau);
    if (corner_) {
      const double s = leg_.speed().distance(tau) - leg_.length();
      if (s > 0) {
        // Past the entry: the turn, then on along the next leg, instead of straight on.
        const Eigen::Vector3d straight = leg_.from() + leg_.direction() * (leg_.length() + s);
        p += corner_->point(s) - straight;
        v += (corner_->tangent(s) - leg_.direction()) * leg_.speed().speed(tau);
      }
      if (tau > arc_start_s_) heading = turn_slew_.at(tau - arc_start_s_);
    }
    return {p, v, heading};
  }

  ModeStatus check(const Kinematics& now, double t) override {
    if (!detail::finite(now)) return ModeStatus::kFailed;
    if (corner_) {
      if (t - t0_ < handover_s_) return ModeStatus::kRunning;
      const Eigen::Vector3d off = now.position - corner_->exit;
      return off.norm() <= p_.pass_radius_m || off.dot(corner_->d_out) >= 0 ? ModeStatus::kDone
                                                                            : ModeStatus::kRunning;
    }
    if (pass_by()) {
      const Eigen::Vector3d off = now.position - goal_;
      const bool passed = leg_.length() > 1e-9 && off.dot(leg_.direction()) >= 0;
      return off.norm() <= p_.pass_radius_m || passed ? ModeStatus::kDone : ModeStatus::kRunning;
    }
    const bool arrived = t - t0_ >= leg_.duration();
    return arrived && detail::stopped_at(now, goal_, p_) ? ModeStatus::kDone : ModeStatus::kRunning;
  }

  double nominal_duration_s() const override { return corner_ ? handover_s_ : leg_.duration(); }
  double progress(double t) const override {
    return detail::fraction(t - t0_, nominal_duration_s());
  }
  Eigen::Vector3d goal() const override { return goal_; }

 private:
  bool pass_by() const { return ins_.transit == bytecode::Transit::kPassby; }

  double bearing(const Eigen::Vector3d& from, const Eigen::Vector3d& to, double fallback) const {
    return ins_.heading_mode == bytecode::HeadingMode::kFixed
               ? ins_.heading
               : detail::bearing_or(from, to, fallback);
  }

  // The corner into the next instruction, when it is one a pass-by turns into.
  std::optional<path::Corner> plan_corner(const Kinematics& now) const {
    if (!pass_by() || !next_) return std::nullopt;
    const bytecode::Instruction& n = *next_;
    path::CornerLegs legs;
    legs.from = leg_origin_;
    legs.waypoint = goal_;
    const Eigen::Vector3d in = goal_ - leg_origin_;
    if (in.norm() < path::kMinLegM) return std::nullopt;
    legs.v_in = p_.leg_speed_mps(in.normalized().z(), ins_.vel);
    switch (n.op) {
      case bytecode::Opcode::kFlyTo:
      case bytecode::Opcode::kMoveTo:
      case bytecode::Opcode::kHover: {
        legs.to = detail::resolve_target(n, goal_);
        const Eigen::Vector3d out = legs.to - goal_;
        const double v = n.op == bytecode::Opcode::kHover ? p_.cruise_speed_mps : n.vel;
        legs.v_out = out.norm() > 1e-9 ? p_.leg_speed_mps(out.normalized().z(), v) : v;
        legs.corner_at_end =
            n.op == bytecode::Opcode::kFlyTo && n.transit == bytecode::Transit::kPassby;
        legs.stop_at_end = !legs.corner_at_end;
        break;
      }
      case bytecode::Opcode::kBankToTurn:
        // The arc starts tangent to the course: straight through the waypoint at its speed.
        legs.to = goal_ + in.normalized();
        legs.v_out = n.vel;
        break;
      default:
        return std::nullopt;  // Land brakes from the pass-by speed; TakeoffTo climbs first
    }
    // The turn starts where the vehicle is at the earliest (a hand-over a tick past the previous
    // corner, a next leg learnt late, a resume); with the waypoint itself behind it, none.
    legs.max_tangent_m = (goal_ - now.position).dot(in.normalized());
    if (legs.max_tangent_m <= 0) return std::nullopt;
    return path::plan_corner(legs, path::corner_limits(p_));
  }

  void plan(const Kinematics& now, double t) {
    t0_ = t;
    corner_ = plan_corner(now);
    if (corner_) {
      leg_ = StraightLeg::with_exit_speed(now.position, corner_->entry, now.velocity, ins_.vel,
                                          corner_->speed, p_);
      arc_start_s_ = leg_.speed().duration();
      const double v_arc = leg_.speed().exit_speed();  // below the plan if the leg is short
      handover_s_ = arc_start_s_ + (v_arc > 1e-6 ? corner_->length() / v_arc : 0);
      handover_s_ = std::max(handover_s_, leg_.duration());
    } else {
      leg_ = StraightLeg(now.position, goal_, now.velocity, ins_.vel, pass_by(), p_);
      arc_start_s_ = handover_s_ = leg_.duration();
    }
    slew_ = HeadingSlew(now.heading, bearing(now.position, goal_, now.heading), p_);
    if (corner_) {
      const double at_arc = slew_.at(arc_start_s_);
      turn_slew_ = HeadingSlew(
          at_arc, bearing(corner_->exit, corner_->exit + corner_->d_out * 10, at_arc), p_);
    }
  }

  bytecode::Instruction ins_;
  profile::VehicleProfile p_;
  bool started_ = false;
  double t0_ = 0, arc_start_s_ = 0, handover_s_ = 0;
  Eigen::Vector3d goal_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d leg_origin_ = Eigen::Vector3d::Zero();  // the leg's nominal start
  std::optional<Eigen::Vector3d> origin_;                 // rel origin from a hand-over
  std::optional<bytecode::Instruction> next_;
  std::optional<path::Corner> corner_;
  StraightLeg leg_;
  HeadingSlew slew_, turn_slew_;
};

}  // namespace

std::unique_ptr<Mode> make_fly_to(const bytecode::Instruction& ins,
                                  const profile::VehicleProfile& p) {
  return std::make_unique<FlyTo>(ins, p);
}

}  // namespace fms::flight
