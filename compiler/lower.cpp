// Lowering: AST -> verified bytecode. Names are resolved and constant expressions folded,
// operands converted to SI and checked against the vehicle (speed and turn radius, as the
// envelope defines them), and every flight instruction is flown on paper by the envelope
// (envelope.cpp) as it is emitted, with its messages placed at the source.
#include "compiler/lower.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>
#include <unordered_map>

#include "compiler/ast.h"
#include "compiler/envelope.h"
#include "compiler/frontend.h"
#include "compiler/reference_check.h"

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

struct Symbol {
  enum class Kind { kConst, kWaypoint } kind = Kind::kConst;
  double value = 0;
  Vec3 at;
  Span span;
};

class Lowering {
 public:
  Lowering(const CompileOptions& options, CompileResult& result)
      : opt_(options),
        profile_(options.profile),
        result_(result),
        envelope_(options.profile, options.start) {}

  void chunk(ChunkAst&& ast) {
    for (Diagnostic& d : ast.diagnostics) {
      if (d.severity == Severity::kError) ++errors_;
      result_.diagnostics.push_back(std::move(d));
    }
    for (const Statement& s : ast.statements) statement(s, 0);
  }

  void finish() {
    envelope_.finish();
    // The path, on the flight modes' own reference, once every point rule holds.
    if (errors_ == 0 && !result_.program.code.empty() &&
        bytecode::verify(result_.program).has_value()) {
      const ReferenceCheck check = check_reference(result_.program, profile_, opt_.start);
      for (const ReferenceFinding& f : check.errors) {
        error({result_.program.code[f.pc].line, f.pc < cols_.size() ? cols_[f.pc] : 1}, f.message);
      }
      if (check.errors.empty() && check.cut_short) {
        warning({1, 1}, reference_cut_short_message());
      }
    }
    if (!opt_.fragment) {
      if (flight_count_ == 0 && errors_ == 0) {
        warning({1, 1}, "the mission has no flight commands");
      } else if (envelope_.state().airborne && errors_ == 0) {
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
    if (std::string why = envelope_.speed_violation(*v); !why.empty()) {
      error(q->span, std::move(why));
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
        envelope_.mark_uncertain();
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
    const FlightState before = envelope_.state();
    const std::size_t errors_before_body = errors_;
    for (const Statement& inner : s.body) statement(inner, depth + 1);
    if (size_error_ || head >= code.size()) return;  // the mission outgrew the format
    if (code.size() == head + 1) {
      // Nothing to repeat: drop the Repeat again rather than emit an empty loop. A body emptied
      // by its own errors (a command rejected, a block nested too deep) is no second mistake.
      code.pop_back();
      cols_.pop_back();
      if (errors_ == errors_before_body) warning(s.span, "the repeat block has no flight commands");
      return;
    }
    Instruction next;
    next.op = Opcode::kNext;
    next.target = static_cast<std::uint32_t>(head + 1);
    next.line = s.span.line;
    push(next, s.span);
    code[head].target = static_cast<std::uint32_t>(code.size());
    // An unclosed block's end is unknown, so its laps are not flown: its body was checked once.
    if (!count_ok || s.unclosed || errors_ > errors_before_body || envelope_.state().uncertain)
      return;
    // Fly the remaining iterations on paper: a rel-frame pattern may drift out of the fence on
    // a later lap. Identical start states mean identical laps, so stop at a fixed point.
    FlightState lap_start = before;
    for (std::uint32_t lap = 1; lap < count; ++lap) {
      if (envelope_.state() == lap_start) break;
      lap_start = envelope_.state();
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
        envelope_.set_note(" (on lap " + std::to_string(lap) + " of the repeat at line " +
                           std::to_string(repeat_span.line) + ")");
        fly(ins, Span{ins.line, cols_[pc]});
        envelope_.set_note({});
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
        // A plain value and flag: GCC 12 misreads an optional reset here as a later
        // uninitialized read.
        double radius = 0;
        bool radius_ok = false;
        if (c.radius) {
          auto r = positive(*c.radius, Dimension::kLength, "the radius", bytecode::kMaxRadiusM);
          if (r) {
            radius = *r;
            radius_ok = true;
            if (v) {
              if (std::string why = envelope_.turn_radius_violation(radius, *v); !why.empty()) {
                error(c.radius->span, std::move(why));
                radius_ok = false;
              }
            }
          }
        } else if (v) {
          radius = profile_.default_radius_m(*v);
          radius_ok = true;
        }
        if (turn && v && radius_ok) {
          ins.turn = *turn;
          ins.vel = *v;
          ins.radius = radius;
        } else {
          ok = false;
        }
        break;
      }
      default:
        break;
    }
    if (!ok) {
      // Not emitted: where it would have taken the vehicle is unknown, and no later check may
      // start from a rejected value (one mistake, one diagnostic).
      envelope_.rejected(c.op, scratch_);
      for (std::string& m : scratch_) error(at, std::move(m));
      scratch_.clear();
      return;
    }
    if (last_flight_ && Envelope::passby_before_land(*last_flight_, ins))
      warning(last_flight_span_, Envelope::passby_before_land_message());
    push(ins, at);
    fly(ins, at);
    ++flight_count_;
    last_flight_ = ins;
    last_flight_span_ = at;
  }

  // The envelope's flight on paper, its messages placed at the command.
  void fly(const Instruction& ins, Span at) {
    envelope_.fly(ins, scratch_);
    for (std::string& m : scratch_) error(at, std::move(m));
    scratch_.clear();
  }

  const CompileOptions& opt_;
  const profile::VehicleProfile& profile_;
  CompileResult& result_;
  std::unordered_map<std::string, Symbol> symbols_;
  std::vector<std::uint32_t> cols_;  // column of each emitted instruction, for later-lap errors
  Envelope envelope_;
  std::vector<std::string> scratch_;
  std::size_t errors_ = 0;
  std::size_t flight_count_ = 0;
  std::optional<Instruction> last_flight_;
  Span last_flight_span_{1, 1};
  std::uint64_t simulated_ = 0;
  bool budget_warned_ = false;
  bool size_error_ = false;
};

}  // namespace

void lower(std::string_view source, const CompileOptions& options, CompileResult& result) {
  Lowering lowering(options, result);
  parse(source, options.file_name, options.threads,
        [&](ChunkAst&& chunk) { lowering.chunk(std::move(chunk)); });
  lowering.finish();
}

}  // namespace fms::compiler
