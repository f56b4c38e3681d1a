#include "compiler/envelope.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

#include "flight/corner.h"

namespace fms::compiler {

using bytecode::Frame;
using bytecode::HeadingMode;
using bytecode::Instruction;
using bytecode::Opcode;
using bytecode::Transit;

namespace {

constexpr double kPi = std::numbers::pi;

double wrap_angle(double a) {
  a = std::remainder(a, 2 * kPi);  // [-pi, pi]
  return a <= -kPi ? a + 2 * kPi : a;
}

}  // namespace

std::string num(double v) {
  std::ostringstream os;
  os.precision(6);
  os << (std::fabs(v) < 5e-7 ? 0.0 : v);
  return os.str();
}

std::string point(const Vec3& p) {
  return "(" + num(p.x) + ", " + num(p.y) + ", " + num(p.z) + ")";
}

Envelope::Envelope(const profile::VehicleProfile& profile, const StartState& start)
    : profile_(profile) {
  state_.airborne = start.airborne;
  state_.pos = {start.x, start.y, start.z};
  state_.heading = start.heading;
  if (start.airborne) state_.velocity = {start.vx, start.vy, start.vz};
  state_.position_known = start.position_given || start.airborne;
  // Airborne somewhere unknown: rel targets cannot be checked until an abs command.
  state_.uncertain = start.airborne && !start.position_given;
}

// ---- operand rules ---------------------------------------------------------------------

std::string Envelope::speed_violation(double v) const {
  if (v <= profile_.max_speed_mps + 1e-9) return {};
  return "velocity " + num(v) + " m/s exceeds the vehicle's maximum speed of " +
         num(profile_.max_speed_mps) + " m/s";
}

std::string Envelope::turn_radius_violation(double radius, double v) const {
  const double r_min = profile_.min_turn_radius_m(v);
  if (radius >= r_min - 1e-9) return {};
  const double v_max =
      std::sqrt(radius * profile::kGravityMps2 * std::tan(profile_.max_bank_rad()));
  return "radius " + num(radius) + " m is tighter than the vehicle can turn at " + num(v) +
         " m/s: the minimum is v^2/(g tan " + num(profile_.max_bank_deg) + " deg) = " + num(r_min) +
         " m (or fly at most " + num(v_max) + " m/s)";
}

std::vector<std::string> Envelope::operand_violations(const Instruction& ins) const {
  std::vector<std::string> out;
  if (ins.op == Opcode::kFlyTo || ins.op == Opcode::kMoveTo || ins.op == Opcode::kBankToTurn) {
    if (std::string why = speed_violation(ins.vel); !why.empty()) {
      out.push_back(std::move(why));
    } else if (ins.op == Opcode::kBankToTurn) {
      if (std::string r = turn_radius_violation(ins.radius, ins.vel); !r.empty())
        out.push_back(std::move(r));
    }
  }
  return out;
}

bool Envelope::passby_before_land(const Instruction& previous, const Instruction& ins) {
  return ins.op == Opcode::kLand && previous.op == Opcode::kFlyTo &&
         previous.transit == Transit::kPassby;
}

const char* Envelope::passby_before_land_message() {
  return "FlyTo passby followed by Land: the vehicle will not stop over the waypoint before "
         "descending; use stopover";
}

// ---- the flight on paper ---------------------------------------------------------------

bool Envelope::check_altitude(const Vec3& p, std::vector<std::string>& errors) const {
  const double alt = -p.z;
  if (alt < profile_.floor_m - 1e-9) {
    std::string m = "altitude " + num(alt) + " m (z = " + num(p.z) + ") is below the floor of " +
                    num(profile_.floor_m) + " m" + note_;
    if (p.z > 0)
      m += "; z points down (NED): " + num(p.z) + " m above the ground is z = " + num(-p.z);
    errors.push_back(m);
    return false;
  }
  if (alt > profile_.ceiling_m + 1e-9) {
    errors.push_back("altitude " + num(alt) + " m (z = " + num(p.z) + ") is above the ceiling of " +
                     num(profile_.ceiling_m) + " m" + note_);
    return false;
  }
  return true;
}

std::string Envelope::fence_violation(double x, double y) const {
  return compiler::fence_violation(profile_, x, y);
}

std::string fence_violation(const profile::VehicleProfile& profile, double x, double y) {
  const auto& g = profile.geofence;
  if (x < g.x_min_m - 1e-9 || x > g.x_max_m + 1e-9) {
    return "x = " + num(x) + " m is outside [" + num(g.x_min_m) + ", " + num(g.x_max_m) + "]";
  }
  if (y < g.y_min_m - 1e-9 || y > g.y_max_m + 1e-9) {
    return "y = " + num(y) + " m is outside [" + num(g.y_min_m) + ", " + num(g.y_max_m) + "]";
  }
  return {};
}

// The point rules of the fence: where the vehicle starts, and every abs target it stops at.
// Paths (legs, pass-by turns, swings, arcs, braking) and rel targets are checked on the flight
// modes' own reference (reference_check.cpp), so no second model of them lives here.
void Envelope::check_start(std::vector<std::string>& errors) {
  if (start_checked_ || !state_.position_known) return;
  start_checked_ = true;
  if (std::string why = fence_violation(state_.pos.x, state_.pos.y); !why.empty()) {
    errors.push_back("the vehicle starts at " + point(state_.pos) +
                     ", outside the geofence: " + why);
    start_outside_ = true;
  }
}

void Envelope::check_target(const bytecode::Instruction& ins, const Vec3& to,
                            std::vector<std::string>& errors) const {
  if (ins.frame != Frame::kAbs || start_outside_) return;
  if (std::string why = fence_violation(to.x, to.y); !why.empty()) {
    errors.push_back("the target " + point(to) + " is outside the geofence: " + why + note_);
  }
}

// The speed a leg along `dir` is flown at, within the climb and descent rates (as the flight
// modes do, runtime/flight/leg.cpp).
double Envelope::rate_limited(const Vec3& dir, double v) const {
  return profile_.leg_speed_mps(dir.z, v);
}

namespace {
Eigen::Vector3d eigen(const Vec3& v) {
  return {v.x, v.y, v.z};
}
Vec3 vec3(const Eigen::Vector3d& v) {
  return {v.x(), v.y(), v.z()};
}
}  // namespace

// How fast the leg after a pass-by starts: a pass-by into FlyTo, MoveTo or Hover is
// flown as the planned turn of flight/corner.h (as runtime/flight/fly_to.cpp plans it), so the
// next leg starts on the turn's exit; into a BankToTurn it runs straight through the waypoint at
// the turn's speed; into anything else the reference runs on through the waypoint. The turn's
// path is checked on the reference.
void Envelope::pass_corner(const Instruction& next) {
  state_.corner_pending = false;
  const Vec3 w = state_.pos;
  if (next.op == Opcode::kBankToTurn) {
    state_.velocity = state_.velocity * (std::min(state_.velocity.norm(), next.vel) /
                                         std::max(state_.velocity.norm(), 1e-9));
    return;
  }
  if (next.op != Opcode::kFlyTo && next.op != Opcode::kMoveTo && next.op != Opcode::kHover) return;
  path::CornerLegs legs;
  legs.from = eigen(state_.corner_from);
  legs.waypoint = eigen(w);
  legs.to = eigen(target_of(next));
  legs.v_in = state_.velocity.norm();
  const double v = next.op == Opcode::kHover ? profile_.cruise_speed_mps : next.vel;
  const Eigen::Vector3d out = legs.to - legs.waypoint;
  legs.v_out = out.norm() > 1e-9 ? profile_.leg_speed_mps(out.normalized().z(), v) : v;
  legs.corner_at_end = next.op == Opcode::kFlyTo && next.transit == Transit::kPassby;
  legs.stop_at_end = !legs.corner_at_end;
  const path::Corner c = path::plan_corner(legs, path::corner_limits(profile_));
  state_.velocity = vec3(c.d_out * c.speed);
}

void Envelope::finish() {
  state_.corner_pending = false;
}

// Land brakes to a stop first, at the profile's acceleration (runtime/flight/land.cpp).
Vec3 Envelope::stopping_point() const {
  Vec3 horizontal = state_.velocity;
  horizontal.z = 0;
  return state_.pos + horizontal * (horizontal.norm() / (2 * profile_.max_accel_mps2));
}

Vec3 Envelope::target_of(const Instruction& ins) const {
  if (ins.frame == Frame::kRel)
    return {state_.pos.x + ins.x, state_.pos.y + ins.y, state_.pos.z + ins.z};
  return {ins.x, ins.y, ins.z};
}

bool Envelope::check_airborne(Opcode op, std::vector<std::string>& errors) {
  if (state_.airborne || op == Opcode::kTakeoffTo) return true;
  const char* name = bytecode::info(op).name;
  if (state_.has_landed) {
    errors.push_back(std::string(name) +
                     " after Land: the vehicle is on the ground; only TakeoffTo may follow Land" +
                     note_);
  } else {
    errors.push_back(std::string("the first flight command must be TakeoffTo, not ") + name +
                     " (compile with --airborne for a vehicle already in the air)");
  }
  // Carry on as if airborne, from wherever the next abs command puts the vehicle; this
  // command's own leg would only add a consequential error.
  state_.airborne = true;
  state_.uncertain = true;
  return false;
}

void Envelope::rejected(Opcode op, std::vector<std::string>& errors) {
  if (check_airborne(op, errors)) mark_uncertain();
}

void Envelope::fly(const Instruction& ins, std::vector<std::string>& errors) {
  if (!check_airborne(ins.op, errors)) return;
  if (state_.uncertain) {
    // Where the vehicle is is unknown (after a syntax error or a rejected command): only what
    // does not depend on it is checked, and an absolute target makes it known again.
    state_.corner_pending = false;
    state_.velocity = {};
    if (ins.op == Opcode::kLand) {
      state_.airborne = false;
      state_.has_landed = true;
      return;
    }
    state_.airborne = true;
    if (ins.op == Opcode::kBankToTurn || ins.frame == Frame::kRel) return;
    const Vec3 to{ins.x, ins.y, ins.z};
    const std::size_t before = errors.size();
    if (check_altitude(to, errors)) {
      if (std::string why = fence_violation(to.x, to.y); !why.empty())
        errors.push_back("the target " + point(to) + " is outside the geofence: " + why + note_);
    }
    state_.pos = to;
    state_.uncertain = errors.size() > before;
    return;
  }
  // The velocity this instruction's leg starts with, after a planned pass-by turn.
  if (state_.corner_pending) pass_corner(ins);
  check_start(errors);
  switch (ins.op) {
    case Opcode::kTakeoffTo: {
      if (!state_.airborne && !state_.position_known) {
        // The vehicle stands below its first takeoff target (origin for a rel one).
        if (ins.frame == Frame::kAbs) state_.pos = {ins.x, ins.y, 0};
        state_.position_known = true;
        start_checked_ = true;  // below its own target: the target's check says it
      }
      const Vec3 to = target_of(ins);
      const std::size_t before = errors.size();
      if (check_altitude(to, errors)) check_target(ins, to, errors);
      state_.pos = to;
      state_.velocity = {};
      state_.airborne = true;
      // A rejected target is no place to go on from: what follows is checked from the next abs
      // target, not from it (one mistake, one diagnostic).
      if (errors.size() > before) state_.uncertain = true;
      break;
    }
    case Opcode::kHover:
    case Opcode::kFlyTo:
    case Opcode::kMoveTo: {
      const Vec3 to = target_of(ins);
      const bool pass_by = ins.op == Opcode::kFlyTo && ins.transit == Transit::kPassby &&
                           (to - state_.pos).norm() > 1e-9;
      // A pass-by's waypoint may lie outside the fence if its turn cuts it: the reference says.
      const std::size_t before = errors.size();
      if (check_altitude(to, errors) && !pass_by) check_target(ins, to, errors);
      if (errors.size() > before) {
        state_.pos = to;
        state_.velocity = {};
        state_.corner_pending = false;
        state_.uncertain = true;  // as after TakeoffTo: a rejected target feeds no later check
        break;
      }
      const double dx = to.x - state_.pos.x, dy = to.y - state_.pos.y;
      if (ins.heading_mode == HeadingMode::kFixed) {
        state_.heading = ins.heading;
      } else if (ins.heading_mode == HeadingMode::kAuto && std::hypot(dx, dy) > 1e-6) {
        state_.heading = std::atan2(dy, dx);
      }
      state_.velocity = {};
      if (const double length = (to - state_.pos).norm();
          ins.op == Opcode::kFlyTo && ins.transit == Transit::kPassby && length > 1e-9) {
        const Vec3 dir = (to - state_.pos) * (1 / length);
        state_.velocity = dir * rate_limited(dir, ins.vel);
        state_.corner_pending = true;
        state_.corner_from = state_.pos;
      }
      state_.pos = to;
      break;
    }
    case Opcode::kBankToTurn:
      bank_to_turn(ins);
      break;
    case Opcode::kLand: {
      const Vec3 stop = stopping_point();
      state_.pos = {stop.x, stop.y, 0};
      state_.velocity = {};
      state_.airborne = false;
      state_.has_landed = true;
      break;
    }
    case Opcode::kRepeat:
    case Opcode::kNext:
      break;
  }
}

// An arc of the given radius, turning right for a positive turn (NED: heading increases).
void Envelope::bank_to_turn(const Instruction& ins) {
  const double side = ins.turn > 0 ? 1.0 : -1.0;
  // The arc is tangent to the vehicle's course when it moves, else to its heading
  // (runtime/flight/bank_to_turn.cpp).
  const double psi = state_.velocity.horizontal_norm() > 0.5
                         ? std::atan2(state_.velocity.y, state_.velocity.x)
                         : state_.heading;
  const double cx = state_.pos.x - side * ins.radius * std::sin(psi);
  const double cy = state_.pos.y + side * ins.radius * std::cos(psi);
  const double phi0 = std::atan2(state_.pos.y - cy, state_.pos.x - cx);
  auto on_arc = [&](double swept) {
    const double phi = phi0 + side * swept;
    return std::pair{cx + ins.radius * std::cos(phi), cy + ins.radius * std::sin(phi)};
  };
  const double sweep = std::fabs(ins.turn);
  const auto [ex, ey] = on_arc(sweep);
  state_.pos.x = ex;
  state_.pos.y = ey;
  state_.heading = wrap_angle(psi + ins.turn);
  // Past the arc the reference runs straight on at speed: the next mode starts moving.
  state_.velocity = {ins.vel * std::cos(state_.heading), ins.vel * std::sin(state_.heading), 0};
}

}  // namespace fms::compiler
