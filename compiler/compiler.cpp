// Semantic checks and code generation: AST -> verified bytecode. Names are resolved and
// constant expressions folded, operands converted to SI, then every flight instruction is
// flown on paper against the vehicle profile (altitude band, geofence on legs and arcs, speed,
// turn radius) and the mission structure (TakeoffTo first, nothing but TakeoffTo after Land).
#include "compiler.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>
#include <sstream>
#include <unordered_map>

#include "ast.h"
#include "frontend.h"

namespace fms::compiler {
namespace {

using bytecode::Frame;
using bytecode::HeadingMode;
using bytecode::Instruction;
using bytecode::Opcode;
using bytecode::Transit;

constexpr double kPi = std::numbers::pi;
constexpr std::uint32_t kMaxRepeatCount = 1'000'000;
constexpr std::uint64_t kSimulationBudget = 20'000'000;  // instructions flown on paper

std::string num(double v) {
  std::ostringstream os;
  os.precision(6);
  os << (std::fabs(v) < 5e-7 ? 0.0 : v);
  return os.str();
}

double wrap_angle(double a) {
  a = std::remainder(a, 2 * kPi);  // [-pi, pi]
  return a <= -kPi ? a + 2 * kPi : a;
}

enum class Dimension { kVelocity, kAngle, kDuration, kLength };

Dimension dimension_of(Unit u) {
  switch (u) {
    case Unit::kMps:
    case Unit::kKmph:
    case Unit::kFps:
    case Unit::kKnots:
    case Unit::kMph:
      return Dimension::kVelocity;
    case Unit::kDeg:
    case Unit::kRad:
      return Dimension::kAngle;
    case Unit::kSec:
    case Unit::kMin:
      return Dimension::kDuration;
    case Unit::kM:
    case Unit::kFt:
      return Dimension::kLength;
  }
  return Dimension::kLength;
}

double si_factor(Unit u) {
  switch (u) {
    case Unit::kMps:
      return 1.0;
    case Unit::kKmph:
      return 1000.0 / 3600.0;
    case Unit::kFps:
      return 0.3048;
    case Unit::kKnots:
      return 1852.0 / 3600.0;
    case Unit::kMph:
      return 1609.344 / 3600.0;
    case Unit::kDeg:
      return kPi / 180.0;
    case Unit::kRad:
      return 1.0;
    case Unit::kSec:
      return 1.0;
    case Unit::kMin:
      return 60.0;
    case Unit::kM:
      return 1.0;
    case Unit::kFt:
      return 0.3048;
  }
  return 1.0;
}

struct Vec3 {
  double x = 0, y = 0, z = 0;
  Vec3 operator+(const Vec3& o) const { return {x + o.x, y + o.y, z + o.z}; }
  Vec3 operator-(const Vec3& o) const { return {x - o.x, y - o.y, z - o.z}; }
  Vec3 operator*(double k) const { return {x * k, y * k, z * k}; }
  double dot(const Vec3& o) const { return x * o.x + y * o.y + z * o.z; }
  double norm() const { return std::sqrt(dot(*this)); }
  double horizontal_norm() const { return std::hypot(x, y); }
  bool operator==(const Vec3& o) const { return x == o.x && y == o.y && z == o.z; }
};

std::string point(const Vec3& p) {
  return "(" + num(p.x) + ", " + num(p.y) + ", " + num(p.z) + ")";
}

struct Symbol {
  enum class Kind { kConst, kWaypoint } kind = Kind::kConst;
  double value = 0;
  Vec3 at;
  Span span;
};

// Where the vehicle is, on paper, between two instructions.
struct FlightState {
  Vec3 pos;
  double heading = 0;
  bool airborne = false;
  bool has_landed = false;  // a Land has been flown
  bool position_known = false;
  bool uncertain = false;  // after a syntax error: position and phase unknown
  // The velocity the next mode starts from: zero after a command that stops at its target,
  // the leg's or the arc's velocity after a pass-by or a turn (m/s, NED).
  Vec3 velocity;
  bool operator==(const FlightState& o) const {
    return pos == o.pos && heading == o.heading && airborne == o.airborne &&
           has_landed == o.has_landed && velocity == o.velocity;
  }
};

class Checker {
 public:
  Checker(const CompileOptions& options, CompileResult& result)
      : opt_(options), profile_(options.profile), result_(result) {
    state_.airborne = options.start.airborne;
    state_.pos = {options.start.x, options.start.y, options.start.z};
    state_.heading = options.start.heading;
    if (options.start.airborne)
      state_.velocity = {options.start.vx, options.start.vy, options.start.vz};
    state_.position_known = options.start.position_given || options.start.airborne;
    // Airborne somewhere unknown: rel targets cannot be checked until an abs command.
    state_.uncertain = options.start.airborne && !options.start.position_given;
  }

  void chunk(ChunkAst&& ast) {
    for (Diagnostic& d : ast.diagnostics) {
      if (d.severity == Severity::kError) ++errors_;
      result_.diagnostics.push_back(std::move(d));
    }
    for (const Statement& s : ast.statements) statement(s, 0);
  }

  void finish() {
    if (!opt_.fragment) {
      if (flight_count_ == 0 && errors_ == 0) {
        warning({1, 1}, "the mission has no flight commands");
      } else if (state_.airborne && errors_ == 0) {
        warning(last_flight_span_,
                "the mission never lands: the vehicle holds its last position "
                "until the operator commands it");
      }
    }
  }

 private:
  // ---- diagnostics ---------------------------------------------------------------------

  void error(Span at, std::string message) {
    ++errors_;
    result_.diagnostics.push_back(
        {opt_.file_name, at.line, at.col, Severity::kError, std::move(message)});
  }
  void warning(Span at, std::string message) {
    result_.diagnostics.push_back(
        {opt_.file_name, at.line, at.col, Severity::kWarning, std::move(message)});
  }

  // ---- names and values ----------------------------------------------------------------

  std::string suggest(const std::string& name) const {
    std::string best;
    std::size_t best_d = 3;
    for (const auto& [candidate, sym] : symbols_) {
      const std::size_t d = edit_distance(name, candidate);
      if (d < best_d && d <= candidate.size() / 2) {
        best_d = d;
        best = candidate;
      }
    }
    return best.empty() ? "" : " (did you mean '" + best + "'?)";
  }

  std::optional<double> eval(const Expr& e) {
    switch (e.kind) {
      case Expr::Kind::kNumber:
        return e.number;
      case Expr::Kind::kName: {
        auto it = symbols_.find(e.name);
        if (it == symbols_.end()) {
          error(e.span, "unknown name '" + e.name + "'" + suggest(e.name));
          return std::nullopt;
        }
        if (it->second.kind != Symbol::Kind::kConst) {
          error(e.span, "'" + e.name + "' is a waypoint, not a number");
          return std::nullopt;
        }
        return it->second.value;
      }
      case Expr::Kind::kNeg: {
        auto v = eval(e.operands[0]);
        if (!v) return std::nullopt;
        return -*v;
      }
      default:
        break;
    }
    auto a = eval(e.operands[0]);
    auto b = eval(e.operands[1]);
    if (!a || !b) return std::nullopt;
    double r = 0;
    switch (e.kind) {
      case Expr::Kind::kAdd:
        r = *a + *b;
        break;
      case Expr::Kind::kSub:
        r = *a - *b;
        break;
      case Expr::Kind::kMul:
        r = *a * *b;
        break;
      case Expr::Kind::kDiv:
        if (*b == 0) {
          error(e.operands[1].span, "division by zero");
          return std::nullopt;
        }
        r = *a / *b;
        break;
      default:
        break;
    }
    if (!std::isfinite(r)) {
      error(e.span, "the value is too large");
      return std::nullopt;
    }
    return r;
  }

  std::optional<Vec3> eval_coord(const Coord& c) {
    if (c.waypoint) {
      auto it = symbols_.find(*c.waypoint);
      if (it == symbols_.end()) {
        error(c.span, "unknown waypoint '" + *c.waypoint + "'" + suggest(*c.waypoint));
        return std::nullopt;
      }
      if (it->second.kind != Symbol::Kind::kWaypoint) {
        error(c.span, "'" + *c.waypoint + "' is a constant, not a waypoint; write (x, y, z)");
        return std::nullopt;
      }
      return it->second.at;
    }
    auto x = eval(c.x);
    auto y = eval(c.y);
    auto z = eval(c.z);
    if (!x || !y || !z) return std::nullopt;
    for (const auto& [v, e] : {std::pair{*x, &c.x}, std::pair{*y, &c.y}, std::pair{*z, &c.z}}) {
      if (std::fabs(v) > bytecode::kMaxCoordinateM) {
        error(e->span,
              "coordinate " + num(v) + " m is out of range (at most 1e6 m from the origin)");
        return std::nullopt;
      }
    }
    return Vec3{*x, *y, *z};
  }

  // The quantity in SI units, with its unit's dimension checked.
  std::optional<double> eval_quantity(const Quantity& q, Dimension want) {
    auto v = eval(q.value);
    if (!v) return std::nullopt;
    if (dimension_of(q.unit) != want) return std::nullopt;  // the grammar prevents this
    return *v * si_factor(q.unit);
  }

  std::optional<double> positive(const Quantity& q, Dimension want, const char* what,
                                 double max_si) {
    auto v = eval_quantity(q, want);
    if (!v) return std::nullopt;
    if (*v <= 0) {
      error(q.span, std::string(what) + " must be positive, got " + num(*v / si_factor(q.unit)));
      return std::nullopt;
    }
    if (*v > max_si) {
      error(q.span, std::string(what) + " " + num(*v / si_factor(q.unit)) + " is too large");
      return std::nullopt;
    }
    return v;
  }

  std::optional<double> speed(const std::optional<Quantity>& q) {
    if (!q) return profile_.cruise_speed_mps;
    auto v = positive(*q, Dimension::kVelocity, "the velocity", bytecode::kMaxSpeedMps);
    if (!v) return std::nullopt;
    if (*v > profile_.max_speed_mps + 1e-9) {
      error(q->span, "velocity " + num(*v) + " m/s exceeds the vehicle's maximum speed of " +
                         num(profile_.max_speed_mps) + " m/s");
      return std::nullopt;
    }
    return v;
  }

  // ---- statements ----------------------------------------------------------------------

  void statement(const Statement& s, std::size_t depth) {
    switch (s.kind) {
      case Statement::Kind::kConst:
      case Statement::Kind::kWaypoint:
        declaration(s, depth);
        break;
      case Statement::Kind::kRepeat:
        repeat(s, depth);
        break;
      case Statement::Kind::kCommand:
        command(s.command, s.span);
        break;
      case Statement::Kind::kInvalid:
        // A command we could not read may have taken off, landed or moved: stop checking what
        // depends on where the vehicle is until an abs command says so again.
        state_.airborne = true;
        state_.uncertain = true;
        break;
    }
  }

  void declaration(const Statement& s, std::size_t depth) {
    if (depth > 0) {
      error(s.span, std::string(s.kind == Statement::Kind::kConst ? "const" : "waypoint") +
                        " declarations belong at the top level, not inside repeat");
      return;
    }
    if (auto it = symbols_.find(s.name); it != symbols_.end()) {
      error(s.name_span, "'" + s.name + "' is already defined (at line " +
                             std::to_string(it->second.span.line) + ")");
      return;
    }
    Symbol sym;
    sym.span = s.name_span;
    if (s.kind == Statement::Kind::kConst) {
      auto v = eval(s.value);
      if (!v) return;
      sym.kind = Symbol::Kind::kConst;
      sym.value = *v;
    } else {
      auto at = eval_coord(s.coord);
      if (!at) return;
      sym.kind = Symbol::Kind::kWaypoint;
      sym.at = *at;
    }
    symbols_.emplace(s.name, sym);
  }

  void repeat(const Statement& s, std::size_t depth) {
    if (depth + 1 > bytecode::kMaxLoopDepth) {
      error(s.span, "repeat blocks nested deeper than " + std::to_string(bytecode::kMaxLoopDepth));
      return;
    }
    auto count_value = eval(s.value);
    std::uint32_t count = 1;
    bool count_ok = false;
    if (count_value) {
      const double c = *count_value;
      if (c != std::floor(c) || c < 1) {
        error(s.value.span, "a repeat count must be a positive integer, got " + num(c));
      } else if (c > kMaxRepeatCount) {
        error(s.value.span, "a repeat count of " + num(c) + " exceeds the limit of 1000000");
      } else {
        count = static_cast<std::uint32_t>(c);
        count_ok = true;
      }
    }
    auto& code = result_.program.code;
    const std::size_t head = code.size();
    Instruction rep;
    rep.op = Opcode::kRepeat;
    rep.count = count;
    rep.line = s.span.line;
    push(rep, s.span);
    const FlightState before = state_;
    const std::size_t errors_before_body = errors_;
    for (const Statement& inner : s.body) statement(inner, depth + 1);
    if (size_error_ || head >= code.size()) return;  // the mission outgrew the format
    if (code.size() == head + 1) {
      // Nothing to repeat: drop the Repeat again rather than emit an empty loop.
      code.pop_back();
      cols_.pop_back();
      warning(s.span, "the repeat block has no flight commands");
      return;
    }
    Instruction next;
    next.op = Opcode::kNext;
    next.target = static_cast<std::uint32_t>(head + 1);
    next.line = s.span.line;
    push(next, s.span);
    code[head].target = static_cast<std::uint32_t>(code.size());
    if (!count_ok || errors_ > errors_before_body || state_.uncertain) return;
    // Fly the remaining iterations on paper: a rel-frame pattern may drift out of the fence on
    // a later lap. Identical start states mean identical laps, so stop at a fixed point.
    FlightState lap_start = before;
    for (std::uint32_t lap = 1; lap < count; ++lap) {
      if (state_ == lap_start) break;
      lap_start = state_;
      if (!simulate_range(head + 1, code.size() - 1, lap + 1, s.span)) break;
    }
  }

  // Re-flies already emitted instructions [begin, end) for a later lap of a loop. Returns false
  // when a check failed or the budget ran out.
  bool simulate_range(std::size_t begin, std::size_t end, std::uint32_t lap, Span repeat_span) {
    const auto& code = result_.program.code;
    std::vector<std::uint32_t> counters;
    const std::size_t errors_before = errors_;
    for (std::size_t pc = begin; pc < end;) {
      if (++simulated_ > kSimulationBudget) {
        if (!budget_warned_) {
          budget_warned_ = true;
          warning(repeat_span, "the repeat blocks fly more than " +
                                   std::to_string(kSimulationBudget) +
                                   " commands; later laps are not checked against the envelope");
        }
        return false;
      }
      const Instruction& ins = code[pc];
      if (ins.op == Opcode::kRepeat) {
        counters.push_back(ins.count);
        ++pc;
      } else if (ins.op == Opcode::kNext) {
        if (--counters.back() > 0) {
          pc = ins.target;
        } else {
          counters.pop_back();
          ++pc;
        }
      } else {
        lap_note_ = " (on lap " + std::to_string(lap) + " of the repeat at line " +
                    std::to_string(repeat_span.line) + ")";
        fly(ins, Span{ins.line, cols_[pc]});
        lap_note_.clear();
        if (errors_ > errors_before) return false;
        ++pc;
      }
    }
    return true;
  }

  void push(const Instruction& ins, Span at) {
    if (result_.program.code.size() >= bytecode::kMaxInstructions) {
      if (!size_error_) error(at, "the mission is too long (more than 16777216 instructions)");
      size_error_ = true;
      return;
    }
    result_.program.code.push_back(ins);
    cols_.push_back(at.col);
  }

  void command(const Command& c, Span at) {
    Instruction ins;
    ins.op = c.op;
    ins.line = at.line;
    ins.frame = c.frame;
    bool ok = true;
    const bool has_coord = c.op == Opcode::kTakeoffTo || c.op == Opcode::kHover ||
                           c.op == Opcode::kFlyTo || c.op == Opcode::kMoveTo;
    if (has_coord) {
      auto p = eval_coord(c.coord);
      if (p) {
        ins.x = p->x;
        ins.y = p->y;
        ins.z = p->z;
      } else {
        ok = false;
      }
    }
    if (c.heading) {
      auto h = eval_quantity(*c.heading, Dimension::kAngle);
      if (h) {
        ins.heading = wrap_angle(*h);
        ins.heading_mode = HeadingMode::kFixed;
      } else {
        ok = false;
      }
    } else if (c.op == Opcode::kFlyTo || (c.op == Opcode::kMoveTo && c.autoheading)) {
      ins.heading_mode = HeadingMode::kAuto;
    }
    switch (c.op) {
      case Opcode::kHover: {
        auto d =
            positive(*c.duration, Dimension::kDuration, "the duration", bytecode::kMaxDurationS);
        if (d) ins.duration = *d;
        ok = ok && d.has_value();
        break;
      }
      case Opcode::kFlyTo:
        ins.transit = c.transit.value_or(Transit::kStopover);
        [[fallthrough]];
      case Opcode::kMoveTo: {
        auto v = speed(c.vel);
        if (v) ins.vel = *v;
        ok = ok && v.has_value();
        break;
      }
      case Opcode::kBankToTurn: {
        auto turn = eval_quantity(*c.turn, Dimension::kAngle);
        auto v = speed(c.vel);
        if (turn && (*turn == 0 || std::fabs(*turn) > bytecode::kMaxTurnRad)) {
          error(c.turn->span, *turn == 0
                                  ? "a heading change of 0 turns nothing"
                                  : "a heading change of more than two full circles (720 deg)");
          turn.reset();
        }
        std::optional<double> radius;
        if (c.radius) {
          radius = positive(*c.radius, Dimension::kLength, "the radius", bytecode::kMaxRadiusM);
          if (radius && v) {
            const double r_min = profile_.min_turn_radius_m(*v);
            if (*radius < r_min - 1e-9) {
              const double v_max =
                  std::sqrt(*radius * kGravityMps2() * std::tan(profile_.max_bank_rad()));
              error(c.radius->span,
                    "radius " + num(*radius) + " m is tighter than the vehicle can turn at " +
                        num(*v) + " m/s: the minimum is v^2/(g tan " + num(profile_.max_bank_deg) +
                        " deg) = " + num(r_min) + " m (or fly at most " + num(v_max) + " m/s)");
              radius.reset();
            }
          }
        } else if (v) {
          radius = profile_.default_radius_m(*v);
        }
        if (turn && v && radius) {
          ins.turn = *turn;
          ins.vel = *v;
          ins.radius = *radius;
        } else {
          ok = false;
        }
        break;
      }
      default:
        break;
    }
    if (!ok) return;
    if (c.op == Opcode::kLand && last_flight_ && last_flight_->op == Opcode::kFlyTo &&
        last_flight_->transit == Transit::kPassby) {
      warning(last_flight_span_,
              "FlyTo passby followed by Land: the vehicle will not stop over the "
              "waypoint before descending; use stopover");
    }
    push(ins, at);
    fly(ins, at);
    ++flight_count_;
    last_flight_ = ins;
    last_flight_span_ = at;
  }

  static double kGravityMps2() { return profile::kGravityMps2; }

  // ---- the flight on paper -------------------------------------------------------------

  bool check_altitude(const Vec3& p, Span at) {
    const double alt = -p.z;
    if (alt < profile_.floor_m - 1e-9) {
      std::string m = "altitude " + num(alt) + " m (z = " + num(p.z) + ") is below the floor of " +
                      num(profile_.floor_m) + " m" + lap_note_;
      if (p.z > 0)
        m += "; z points down (NED): " + num(p.z) + " m above the ground is z = " + num(-p.z);
      error(at, m);
      return false;
    }
    if (alt > profile_.ceiling_m + 1e-9) {
      error(at, "altitude " + num(alt) + " m (z = " + num(p.z) + ") is above the ceiling of " +
                    num(profile_.ceiling_m) + " m" + lap_note_);
      return false;
    }
    return true;
  }

  std::string fence_violation(double x, double y) const {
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
  bool check_leg(const Vec3& from, const Vec3& to, Span at) {
    std::string why = fence_violation(to.x, to.y);
    if (why.empty()) why = fence_violation(from.x, from.y);
    if (why.empty()) return true;
    error(at, "the leg from " + point(from) + " to " + point(to) + " leaves the geofence: " + why +
                  lap_note_);
    return false;
  }

  // The speed a leg along `dir` is flown at, within the climb and descent rates (as the flight
  // modes do, runtime/flight/leg.cpp).
  double rate_limited(const Vec3& dir, double v) const { return profile_.leg_speed_mps(dir.z, v); }

  // A straight-leg mode that starts while the vehicle still moves (after a pass-by or a turn)
  // keeps the velocity's part along the new leg and blends the rest, e0, out over
  // T = profile.entry_blend_s(|e0|) (runtime/flight/leg.cpp): its reference swings out from the
  // leg by e0 t (1 - t/T)^2, at most e0 4T/27, while covering at most the leg's first
  // v T metres. That swing lies in the parallelogram those two span from the leg's start; the
  // fence is a box, so the reference stays inside iff the parallelogram's far corners do.
  // The start is taken at the waypoint itself (the mode actually starts up to the pass radius
  // short of it), which also covers the tracking lag.
  void check_entry_swing(const Vec3& from, const Vec3& to, double v_cruise, Span at) {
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
        error(at, "turning onto the leg to " + point(to) + " from " + num(v.norm()) +
                      " m/s, the vehicle swings out to about (" + num(corner.x) + ", " +
                      num(corner.y) + "), outside the geofence: " + why +
                      " (fly the previous leg slower, stop over instead of passing by, or move "
                      "the waypoint inward)" +
                      lap_note_);
        return;
      }
    }
  }

  // Land brakes to a stop first, at the profile's acceleration (runtime/flight/land.cpp).
  Vec3 stopping_point() const {
    Vec3 horizontal = state_.velocity;
    horizontal.z = 0;
    return state_.pos + horizontal * (horizontal.norm() / (2 * profile_.max_accel_mps2));
  }

  Vec3 target_of(const Instruction& ins) const {
    if (ins.frame == Frame::kRel)
      return {state_.pos.x + ins.x, state_.pos.y + ins.y, state_.pos.z + ins.z};
    return {ins.x, ins.y, ins.z};
  }

  void fly(const Instruction& ins, Span at) {
    const char* name = bytecode::info(ins.op).name;
    if (state_.uncertain) {
      // Only absolute targets can be checked; they make the position known again.
      if (ins.op == Opcode::kLand || ins.op == Opcode::kBankToTurn || ins.frame == Frame::kRel)
        return;
      state_.uncertain = false;
      const Vec3 to{ins.x, ins.y, ins.z};
      check_altitude(to, at);
      if (std::string why = fence_violation(to.x, to.y); !why.empty()) {
        error(at, "the target " + point(to) + " is outside the geofence: " + why);
      }
      state_.pos = to;
      state_.velocity = {};
      state_.airborne = true;
      return;
    }
    if (!state_.airborne && ins.op != Opcode::kTakeoffTo) {
      if (state_.has_landed) {
        error(at, std::string(name) +
                      " after Land: the vehicle is on the ground; only TakeoffTo may follow Land" +
                      lap_note_);
      } else {
        error(at, std::string("the first flight command must be TakeoffTo, not ") + name +
                      " (compile with --airborne for a vehicle already in the air)");
      }
      // Carry on as if airborne, from wherever the next abs command puts the vehicle; this
      // command's own leg would only add a consequential error.
      state_.airborne = true;
      state_.uncertain = true;
      return;
    }
    switch (ins.op) {
      case Opcode::kTakeoffTo: {
        if (!state_.airborne && !state_.position_known) {
          // The vehicle stands below its first takeoff target (origin for a rel one).
          if (ins.frame == Frame::kAbs) state_.pos = {ins.x, ins.y, 0};
          state_.position_known = true;
        }
        const Vec3 to = target_of(ins);
        if (check_altitude(to, at) && check_leg(state_.pos, to, at) && state_.airborne) {
          // In the air it climbs straight up first (runtime/flight/takeoff_to.cpp).
          check_entry_swing(state_.pos, {state_.pos.x, state_.pos.y, to.z},
                            profile_.max_climb_rate_mps, at);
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
        if (check_altitude(to, at) && check_leg(state_.pos, to, at))
          check_entry_swing(state_.pos, to, v_cruise, at);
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
        }
        state_.pos = to;
        break;
      }
      case Opcode::kBankToTurn:
        bank_to_turn(ins, at);
        break;
      case Opcode::kLand: {
        Vec3 stop = stopping_point();
        if (std::string why = fence_violation(stop.x, stop.y);
            !why.empty() && fence_violation(state_.pos.x, state_.pos.y).empty()) {
          error(at, "braking from " + num(state_.velocity.horizontal_norm()) +
                        " m/s to land, the vehicle stops at (" + num(stop.x) + ", " + num(stop.y) +
                        "), outside the geofence: " + why + lap_note_);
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
  void bank_to_turn(const Instruction& ins, Span at) {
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
        error(at, "the turn's arc (radius " + num(ins.radius) + " m around (" + num(cx) + ", " +
                      num(cy) + ")) leaves the geofence: " + why + lap_note_);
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

  const CompileOptions& opt_;
  const profile::VehicleProfile& profile_;
  CompileResult& result_;
  std::unordered_map<std::string, Symbol> symbols_;
  std::vector<std::uint32_t> cols_;  // column of each emitted instruction, for later-lap errors
  FlightState state_;
  std::size_t errors_ = 0;
  std::size_t flight_count_ = 0;
  std::optional<Instruction> last_flight_;
  Span last_flight_span_{1, 1};
  std::string lap_note_;
  std::uint64_t simulated_ = 0;
  bool budget_warned_ = false;
  bool size_error_ = false;
};

}  // namespace

const char* severity_name(Severity s) {
  switch (s) {
    case Severity::kError:
      return "error";
    case Severity::kWarning:
      return "warning";
    case Severity::kNote:
      return "note";
  }
  return "error";
}

std::size_t CompileResult::error_count() const {
  return static_cast<std::size_t>(
      std::count_if(diagnostics.begin(), diagnostics.end(),
                    [](const Diagnostic& d) { return d.severity == Severity::kError; }));
}

std::size_t CompileResult::warning_count() const {
  return static_cast<std::size_t>(
      std::count_if(diagnostics.begin(), diagnostics.end(),
                    [](const Diagnostic& d) { return d.severity == Severity::kWarning; }));
}

CompileResult compile(std::string_view source, const CompileOptions& options) {
  CompileResult result;
  result.program.source_name = options.file_name;
  Checker checker(options, result);
  parse(source, options.file_name, options.threads,
        [&](ChunkAst&& chunk) { checker.chunk(std::move(chunk)); });
  checker.finish();
  std::stable_sort(result.diagnostics.begin(), result.diagnostics.end(),
                   [](const Diagnostic& a, const Diagnostic& b) {
                     return a.line != b.line ? a.line < b.line : a.col < b.col;
                   });
  result.ok = result.error_count() == 0;
  if (result.ok) {
    // The verifier is the contract with the VM: the compiler must never emit what it rejects.
    if (std::string why = bytecode::verify(result.program); !why.empty()) {
      result.ok = false;
      result.diagnostics.push_back(
          {options.file_name, 1, 1, Severity::kError,
           "internal compiler error: emitted bytecode fails verification: " + why});
    }
  }
  if (!result.ok) result.program.code.clear();
  return result;
}

std::string format_diagnostic(const Diagnostic& d, std::string_view source) {
  std::string out = d.file + ":" + std::to_string(d.line) + ":" + std::to_string(d.col) + ": " +
                    severity_name(d.severity) + ": " + d.message + "\n";
  // The source line and a caret under the column (columns count characters, not bytes).
  std::size_t begin = 0;
  for (std::uint32_t l = 1; l < d.line; ++l) {
    const std::size_t nl = source.find('\n', begin);
    if (nl == std::string_view::npos) return out;
    begin = nl + 1;
  }
  if (begin > source.size()) return out;
  std::size_t end = source.find('\n', begin);
  if (end == std::string_view::npos) end = source.size();
  std::string_view text = source.substr(begin, end - begin);
  if (!text.empty() && text.back() == '\r') text.remove_suffix(1);
  if (text.size() > 200) return out;  // a caret under a 4 KB line helps nobody
  out += "    ";
  out += text;
  out += "\n    ";
  std::uint32_t col = 1;
  for (std::size_t i = 0; i < text.size() && col < d.col; ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    if ((c & 0xC0) == 0x80) continue;
    out += c == '\t' ? '\t' : ' ';
    ++col;
  }
  out += "^\n";
  return out;
}

}  // namespace fms::compiler
