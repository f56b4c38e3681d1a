#include "compiler/reference_check.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>

#include "compiler/envelope.h"
#include "vm/reference_flight.h"

namespace fms::compiler {
namespace {

using bytecode::Opcode;

// Where the vehicle stands or flies when the program starts: given, or default_start's rule.
std::optional<flight::Kinematics> start_kinematics(const bytecode::Program& program,
                                                   const StartState& start) {
  flight::Kinematics k;
  k.heading = start.heading;
  if (start.airborne) {
    if (!start.position_given) return std::nullopt;
    k.position = {start.x, start.y, start.z};
    k.velocity = {start.vx, start.vy, start.vz};
    return k;
  }
  const StartState s = start.position_given ? start : default_start(program);
  k.position = {s.x, s.y, 0};
  k.on_ground = true;
  return k;
}

std::string at(const Eigen::Vector3d& p) {
  return point({p.x(), p.y(), p.z()});
}

constexpr std::size_t kMaxFindings = 50;

// How far outside the envelope a breach of this kind is (to report its worst point).
double depth(vm::Failsafe kind, const flight::Kinematics& k, const profile::VehicleProfile& p) {
  const Eigen::Vector3d& x = k.position;
  const auto& g = p.geofence;
  switch (kind) {
    case vm::Failsafe::kGeofence:
      return std::max({x.x() - g.x_max_m, g.x_min_m - x.x(), x.y() - g.y_max_m, g.y_min_m - x.y(),
                       -x.z() - p.ceiling_m});
    case vm::Failsafe::kAltitudeFloor:
      return x.z();
    case vm::Failsafe::kOverspeed:
      return k.velocity.norm();
    default:
      return 0;
  }
}

// " (on lap 3 of the repeat at line 7)" for the n-th start of the instruction at pc, naming the
// innermost enclosing loop whose lap is not its first (each loop runs all its laps per lap of
// the one around it), or "" on the first time through.
std::string lap_note(const bytecode::Program& program, std::size_t pc, std::uint64_t n) {
  if (n <= 1) return {};
  struct Loop {
    std::uint32_t count, line;
  };
  std::vector<Loop> enclosing;  // innermost first
  for (std::size_t r = pc; r-- > 0;) {
    const bytecode::Instruction& ins = program.code[r];
    if (ins.op == Opcode::kRepeat && ins.target > pc + 1)
      enclosing.push_back({ins.count, ins.line});
  }
  std::uint64_t k = n - 1;
  for (const Loop& loop : enclosing) {
    const std::uint64_t lap = k % loop.count + 1;
    if (lap > 1) {
      return " (on lap " + std::to_string(lap) + " of the repeat at line " +
             std::to_string(loop.line) + ")";
    }
    k /= loop.count;
  }
  return {};
}

}  // namespace

std::string reference_cut_short_message() {
  return "the mission flies longer than " + num(kReferenceBudgetS / 3600) +
         " h: its path was checked against the envelope for the first " +
         num(kReferenceBudgetS / 3600) + " h only, the rest point by point";
}

namespace {

std::string breach_message(vm::Failsafe kind, const flight::Kinematics& k,
                           const bytecode::Instruction& ins, const profile::VehicleProfile& profile,
                           const std::string& detail, const std::string& lap = {}) {
  const Opcode op = ins.op;
  const Eigen::Vector3d& p = k.position;
  // A pass-by's waypoint may lie outside the fence when its turn cuts back inside; when the
  // turn leaves the fence too, the waypoint outside is the mistake, and is named as the envelope
  // names a target outside (the same words as a stop-over's), with where the path leaves.
  if (kind == vm::Failsafe::kGeofence && op == Opcode::kFlyTo &&
      ins.transit == bytecode::Transit::kPassby && ins.frame == bytecode::Frame::kAbs) {
    if (std::string why = fence_violation(profile, ins.x, ins.y); !why.empty()) {
      return "the target " + point({ins.x, ins.y, ins.z}) + " is outside the geofence: " + why +
             lap + "; its pass-by turn leaves the fence at " + at(p) +
             " (move the waypoint inward)";
    }
  }
  const std::string prefix =
      "flown on the path its flight modes plan (turns, swings and braking included), the "
      "vehicle ";
  const std::string during = " during this " + std::string(bytecode::info(op).name) + lap;
  switch (kind) {
    case vm::Failsafe::kGeofence:
      if (std::string why = fence_violation(profile, p.x(), p.y()); !why.empty()) {
        const char* hint = op == Opcode::kBankToTurn
                               ? " (turn on a smaller radius, or start the turn farther inside)"
                           : op == Opcode::kLand
                               ? " (stop over before landing, or land farther inside)"
                               : " (move the waypoint inward, or fly the legs around it slower)";
        return prefix + "leaves the geofence at " + at(p) + during + ": " + why + hint;
      }
      return prefix + "climbs to " + num(-p.z()) + " m at " + at(p) + during +
             ", above the ceiling of " + num(profile.ceiling_m) + " m";
    case vm::Failsafe::kAltitudeFloor:
      return prefix + "descends to " + num(-p.z()) + " m at " + at(p) + during +
             ", below the floor of " + num(profile.floor_m) + " m";
    case vm::Failsafe::kOverspeed:
      return prefix + "flies at " + num(k.velocity.norm()) + " m/s at " + at(p) + during +
             ", above the maximum speed of " + num(profile.max_speed_mps) + " m/s";
    default:
      // The modes' own reference always ends them; one that does not is the planner's bug,
      // and flying it would end in the same failsafe.
      return prefix + "would trigger the " + std::string(vm::to_string(kind)) + " failsafe" +
             during + ": " + detail;
  }
}

}  // namespace

ReferenceCheck check_reference(const bytecode::Program& program,
                               const profile::VehicleProfile& profile, const StartState& start) {
  ReferenceCheck out;
  const std::optional<flight::Kinematics> from = start_kinematics(program, start);
  if (!from) return out;
  out.checked = true;
  vm::ReferenceOptions options;
  options.profile = profile;
  options.max_time_s = kReferenceBudgetS;
  options.stop_at_envelope_breach = false;
  std::size_t in_charge = 0;
  std::vector<std::uint64_t> starts(program.code.size(), 0);  // times each instruction began
  std::vector<bool> reported(program.code.size(), false);
  // The breach under way: reported at its end, at its farthest point outside.
  struct Breach {
    std::size_t pc = 0;
    vm::Failsafe kind = vm::Failsafe::kNone;
    flight::Kinematics worst;
    double depth = -1;
    std::string lap;           // which time through its loops the instruction was, when it began
    bool consequence = false;  // goes on from a breach of the instruction before: not reported
  };
  std::optional<Breach> open;
  bool carried = false;  // a breach was open when the next instruction began
  const auto close = [&] {
    if (!open) return;
    if (!open->consequence && !reported[open->pc] && out.errors.size() < kMaxFindings) {
      reported[open->pc] = true;
      out.errors.push_back(
          {open->pc, breach_message(open->kind, open->worst, program.code[open->pc], profile, {},
                                    open->lap)});
    }
    open.reset();
  };
  flight::Kinematics last;  // what the last tick saw: at a failsafe, where it struck
  const vm::ReferenceResult r = vm::fly_reference(
      program, *from, options,
      [&](const vm::ReferenceSample& s) {
        last = s.vehicle;
        // At a breach the status still names the mode that flew into it.
        if (s.in_mission) in_charge = s.pc;
        if (s.breach == vm::Failsafe::kNone) {
          carried = false;
          return close();
        }
        if (open && open->kind != s.breach) close();
        const double d = depth(s.breach, s.vehicle, profile);
        if (!open) {
          open = Breach{
              in_charge, s.breach, s.vehicle, d, lap_note(program, in_charge, starts[in_charge]),
              carried};
        }
        if (d > open->depth) {
          open->depth = d;
          open->worst = s.vehicle;
        }
      },
      [&](const vm::Event& e) {
        if (e.kind != vm::EventKind::kModeStarted || e.pc >= starts.size()) return;
        ++starts[e.pc];
        // A breach is the instruction's that flew into it, at its worst point while that one
        // flew; what goes on outside after it is its consequence.
        if (open) {
          close();
          carried = true;
        }
      });
  close();
  out.flight_s = r.duration_s;
  out.cut_short = r.cut_short;
  if (r.failsafe != vm::Failsafe::kNone) {
    out.errors.push_back({in_charge, breach_message(r.failsafe, last, program.code[in_charge],
                                                    profile, r.failsafe_message)});
  }
  return out;
}

}  // namespace fms::compiler
