#include "compiler/envelope.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

#include "path/corner.h"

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
  const auto& g = profile_.geofence;
  if (x < g.x_min_m - 1e-9 || x > g.x_max_m + 1e-9) {
    return "x = " + num(x) + " m is outside [" + num(g.x_min_m) + ", " + num(g.x_max_m) + "]";
  }
  if (y < g.y_min_m - 1e-9 || y > g.y_max_m + 1e-9) {
    return "y = " + num(y) + " m is outside [" + num(g.y_min_m) + ", " + num(g.y_max_m) + "]";
  }
  return {};
}

// The fence is a box, so a straight leg stays inside iff both ends do.
bool Envelope::check_leg(const Vec3& from, const Vec3& to, std::vector<std::string>& errors) const {
  std::string why = fence_violation(to.x, to.y);
  if (why.empty()) why = fence_violation(from.x, from.y);
  if (why.empty()) return true;
  errors.push_back("the leg from " + point(from) + " to " + point(to) +
                   " leaves the geofence: " + why + note_);
  return false;
}

// The speed a leg along `dir` is flown at, within the climb and descent rates (as the flight
// modes do, runtime/flight/leg.cpp).
double Envelope::rate_limited(const Vec3& dir, double v) const {
  return profile_.leg_speed_mps(dir.z, v);
}

// A straight-leg mode that starts while the vehicle still moves (after a pass-by or a turn)
// keeps the velocity's part along the new leg and blends the rest, e0, out over
// T = profile.entry_blend_s(|e0|) (runtime/flight/leg.cpp): its reference swings out from the
// leg by e0 t (1 - t/T)^2, at most e0 4T/27, while covering at most the leg's first
// v T metres. That swing lies in the parallelogram those two span from the leg's start; the
// fence is a box, so the reference stays inside iff the parallelogram's far corners do.
// The start is taken at the waypoint itself (the mode actually starts up to the pass radius
// short of it), which also covers the tracking lag.
void Envelope::check_entry_swing(const Vec3& from, const Vec3& to, double v_cruise,
                                 std::vector<std::string>& errors) const {
  const Vec3& v = state_.velocity;
  const double length = (to - from).norm();
  if (length < 1e-9) return;
  const Vec3 dir = (to - from) * (1 / length);
  const double v_entry = std::max(0.0, v.dot(dir));
  const Vec3 e0 = v - dir * v_entry;
  if (e0.norm() < 1e-9) return;
  const double blend_s = profile_.entry_blend_s(e0.norm());
  const Vec3 swing = e0 * (4 * blend_s / 27);
  const double along = std::min(length, std::max(v_entry, rate_limited(dir, v_cruise)) * blend_s);
  for (const double s : {0.0, along}) {
    const Vec3 corner = from + dir * s + swing;
    if (std::string why = fence_violation(corner.x, corner.y); !why.empty()) {
      errors.push_back("turning onto the leg to " + point(to) + " from " + num(v.norm()) +
                       " m/s, the vehicle swings out to about (" + num(corner.x) + ", " +
                       num(corner.y) + "), outside the geofence: " + why +
                       " (fly the previous leg slower, stop over instead of passing by, or move "
                       "the waypoint inward)" +
                       note_);
      return;
    }
  }
}

namespace {
Eigen::Vector3d eigen(const Vec3& v) {
  return {v.x, v.y, v.z};
}
Vec3 vec3(const Eigen::Vector3d& v) {
  return {v.x(), v.y(), v.z()};
}
}  // namespace

// A pass-by into FlyTo, MoveTo or Hover is flown as the planned turn of path/corner.h, the same
// geometry the flight modes fly (runtime/flight/fly_to.cpp), so the check is exact: the arc's
// bounding box (its ends included) must lie inside the fence; the waypoint itself is cut. Into
// anything else the reference runs on through the waypoint: the leg's end is checked.
Vec3 Envelope::pass_corner(const Instruction& next, std::vector<std::string>& errors) {
  state_.corner_pending = false;
  const Vec3 w = state_.pos;
  const Vec3 from = state_.corner_from;
  auto check_waypoint = [&] {
    if (std::string why = fence_violation(w.x, w.y); !why.empty()) {
      errors.push_back("the leg from " + point(from) + " to " + point(w) +
                       " leaves the geofence: " + why + note_);
    }
  };
  if (next.op == Opcode::kBankToTurn) {
    // It flies straight through the waypoint at the turn's speed, the arc starts there.
    state_.velocity = state_.velocity * (std::min(state_.velocity.norm(), next.vel) /
                                         std::max(state_.velocity.norm(), 1e-9));
    check_waypoint();
    return w;
  }
  if (next.op != Opcode::kFlyTo && next.op != Opcode::kMoveTo && next.op != Opcode::kHover) {
    check_waypoint();
    return w;
  }
  path::CornerLegs legs;
  legs.from = eigen(from);
  legs.waypoint = eigen(w);
  legs.to = eigen(target_of(next));
  legs.v_in = state_.velocity.norm();
  const double v = next.op == Opcode::kHover ? profile_.cruise_speed_mps : next.vel;
  const Eigen::Vector3d out = legs.to - legs.waypoint;
  legs.v_out = out.norm() > 1e-9 ? profile_.leg_speed_mps(out.normalized().z(), v) : v;
  legs.stop_at_end = !(next.op == Opcode::kFlyTo && next.transit == Transit::kPassby);
  const path::Corner c = path::plan_corner(legs, path::corner_limits(profile_));
  for (const auto& [x, y] : {std::pair{c.min_x(), c.min_y()}, std::pair{c.max_x(), c.max_y()}}) {
    if (std::string why = fence_violation(x, y); !why.empty()) {
      errors.push_back("the turn at the pass-by waypoint " + point(w) + " onto the leg to " +
                       point(target_of(next)) + " leaves the geofence: " + why +
                       " (move the waypoint inward)" + note_);
      state_.velocity = vec3(c.d_out * c.speed);
      return target_of(next);  // reported once: the leg is checked at its end only
    }
  }
  // The next leg starts on its own line, moving along it: no swing to check.
  state_.velocity = vec3(c.d_out * c.speed);
  return vec3(c.exit);
}

void Envelope::finish(std::vector<std::string>& errors) {
  if (!state_.corner_pending || state_.uncertain) return;
  Instruction none;  // Land: nothing is turned into
  none.op = Opcode::kLand;
  pass_corner(none, errors);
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

void Envelope::fly(const Instruction& ins, std::vector<std::string>& errors) {
  const char* name = bytecode::info(ins.op).name;
  if (state_.uncertain) state_.corner_pending = false;
  if (state_.uncertain) {
    // Only absolute targets can be checked; they make the position known again.
    if (ins.op == Opcode::kLand || ins.op == Opcode::kBankToTurn || ins.frame == Frame::kRel)
      return;
    state_.uncertain = false;
    const Vec3 to{ins.x, ins.y, ins.z};
    check_altitude(to, errors);
    if (std::string why = fence_violation(to.x, to.y); !why.empty()) {
      errors.push_back("the target " + point(to) + " is outside the geofence: " + why);
    }
    state_.pos = to;
    state_.velocity = {};
    state_.airborne = true;
    return;
  }
  if (!state_.airborne && ins.op != Opcode::kTakeoffTo) {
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
    return;
  }
  // Where this instruction's leg starts: after a planned pass-by turn, on the turn's exit.
  const Vec3 leg_start = state_.corner_pending ? pass_corner(ins, errors) : state_.pos;
  switch (ins.op) {
    case Opcode::kTakeoffTo: {
      if (!state_.airborne && !state_.position_known) {
        // The vehicle stands below its first takeoff target (origin for a rel one).
        if (ins.frame == Frame::kAbs) state_.pos = {ins.x, ins.y, 0};
        state_.position_known = true;
      }
      const Vec3 to = target_of(ins);
      if (check_altitude(to, errors) && check_leg(state_.pos, to, errors) && state_.airborne) {
        // In the air it climbs straight up first (runtime/flight/takeoff_to.cpp).
        check_entry_swing(state_.pos, {state_.pos.x, state_.pos.y, to.z},
                          profile_.max_climb_rate_mps, errors);
      }
      state_.pos = to;
      state_.velocity = {};
      state_.airborne = true;
      break;
    }
    case Opcode::kHover:
    case Opcode::kFlyTo:
    case Opcode::kMoveTo: {
      const Vec3 to = target_of(ins);
      // Hover flies to its point at the cruise speed (runtime/flight/hover.cpp).
      const double v_cruise = ins.op == Opcode::kHover ? profile_.cruise_speed_mps : ins.vel;
      const bool pass_by = ins.op == Opcode::kFlyTo && ins.transit == Transit::kPassby &&
                           (to - state_.pos).norm() > 1e-9;
      // A pass-by's own waypoint is checked with its turn, once the next instruction is known;
      // its leg's start was checked already.
      if (check_altitude(to, errors) && (pass_by || check_leg(leg_start, to, errors)))
        check_entry_swing(state_.pos, to, v_cruise, errors);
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
      bank_to_turn(ins, errors);
      break;
    case Opcode::kLand: {
      Vec3 stop = stopping_point();
      if (std::string why = fence_violation(stop.x, stop.y);
          !why.empty() && fence_violation(state_.pos.x, state_.pos.y).empty()) {
        errors.push_back("braking from " + num(state_.velocity.horizontal_norm()) +
                         " m/s to land, the vehicle stops at (" + num(stop.x) + ", " + num(stop.y) +
                         "), outside the geofence: " + why + note_);
        stop = state_.pos;  // reported once; later legs are checked from inside
      }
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
void Envelope::bank_to_turn(const Instruction& ins, std::vector<std::string>& errors) {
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
  // The arc's extremes in x and y are its ends and the axis crossings it sweeps through.
  std::vector<double> probes = {0.0, sweep};
  for (int k = -8; k <= 8; ++k) {
    const double axis = k * kPi / 2;
    const double s = side * (axis - phi0);
    if (s > 0 && s < sweep) probes.push_back(s);
  }
  for (double s : probes) {
    const auto [x, y] = on_arc(s);
    if (std::string why = fence_violation(x, y); !why.empty()) {
      errors.push_back("the turn's arc (radius " + num(ins.radius) + " m around (" + num(cx) +
                       ", " + num(cy) + ")) leaves the geofence: " + why + note_);
      break;
    }
  }
  const auto [ex, ey] = on_arc(sweep);
  state_.pos.x = ex;
  state_.pos.y = ey;
  state_.heading = wrap_angle(psi + ins.turn);
  // Past the arc the reference runs straight on at speed: the next mode starts moving.
  state_.velocity = {ins.vel * std::cos(state_.heading), ins.vel * std::sin(state_.heading), 0};
}

}  // namespace fms::compiler
