// Test oracle: the path a program flies, written independently of the exporter. Loops are
// unrolled as the VM runs them, rel targets resolved on paper, BankToTurn kept as an arc.
#pragma once

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "bytecode/bytecode.h"
#include "profile/vehicle_profile.h"

namespace oracle {

struct Step {
  enum class Kind { kTakeoff, kHover, kStop, kPass, kArc, kLand } kind = Kind::kStop;
  double x = 0, y = 0, z = 0;  // target (the arc's end)
  double vel = 0;              // m/s for legs and arcs
  double duration = 0;         // Hover
  bool fixed_heading = false;  // Hover / FlyTo / MoveTo with heading=
  double heading = 0;          // rad, when fixed
  bool move_to = false;
  // Arcs: centre, radius, start angle about the centre, signed sweep (positive turns right).
  double cx = 0, cy = 0, radius = 0, phi0 = 0, sweep = 0;
};

inline std::vector<Step> flatten(const fms::bytecode::Program& p,
                                 const fms::profile::VehicleProfile& profile) {
  using fms::bytecode::Opcode;
  std::vector<Step> out;
  double x = 0, y = 0, z = 0, heading = 0, vx = 0, vy = 0;
  bool started = false;
  std::vector<std::uint32_t> counters;
  for (std::size_t pc = 0; pc < p.code.size();) {
    const auto& ins = p.code[pc];
    if (ins.op == Opcode::kRepeat) {
      counters.push_back(ins.count);
      ++pc;
      continue;
    }
    if (ins.op == Opcode::kNext) {
      if (--counters.back() > 0) {
        pc = ins.target;
      } else {
        counters.pop_back();
        ++pc;
      }
      continue;
    }
    ++pc;
    const bool rel = ins.frame == fms::bytecode::Frame::kRel;
    if (ins.op == Opcode::kTakeoffTo && !started && !rel) {
      x = ins.x;
      y = ins.y;
    }
    started = true;
    Step s;
    s.x = rel ? x + ins.x : ins.x;
    s.y = rel ? y + ins.y : ins.y;
    s.z = rel ? z + ins.z : ins.z;
    s.vel = ins.vel;
    s.fixed_heading = ins.heading_mode == fms::bytecode::HeadingMode::kFixed;
    s.heading = ins.heading;
    const double dx = s.x - x, dy = s.y - y, dz = s.z - z;
    switch (ins.op) {
      case Opcode::kTakeoffTo:
        s.kind = Step::Kind::kTakeoff;
        vx = vy = 0;
        break;
      case Opcode::kHover:
        s.kind = Step::Kind::kHover;
        s.duration = ins.duration;
        if (s.fixed_heading) heading = ins.heading;
        vx = vy = 0;
        break;
      case Opcode::kFlyTo:
      case Opcode::kMoveTo: {
        const bool pass = ins.transit == fms::bytecode::Transit::kPassby;
        s.kind = pass ? Step::Kind::kPass : Step::Kind::kStop;
        s.move_to = ins.op == Opcode::kMoveTo;
        if (s.fixed_heading) {
          heading = ins.heading;
        } else if (ins.op == Opcode::kFlyTo && std::hypot(dx, dy) > 1e-6) {
          heading = std::atan2(dy, dx);
        } else if (ins.op == Opcode::kMoveTo &&
                   ins.heading_mode == fms::bytecode::HeadingMode::kAuto &&
                   std::hypot(dx, dy) > 1.0) {
          heading = std::atan2(dy, dx);
        }
        const double len = std::sqrt(dx * dx + dy * dy + dz * dz);
        vx = vy = 0;
        if (pass && len > 1e-9) {
          const double v = profile.leg_speed_mps(dz / len, ins.vel);
          vx = dx / len * v;
          vy = dy / len * v;
        }
        break;
      }
      case Opcode::kBankToTurn: {
        s.kind = Step::Kind::kArc;
        const double side = ins.turn > 0 ? 1 : -1;
        const double psi = std::hypot(vx, vy) > 0.5 ? std::atan2(vy, vx) : heading;
        s.radius = ins.radius;
        s.cx = x - side * ins.radius * std::sin(psi);
        s.cy = y + side * ins.radius * std::cos(psi);
        s.phi0 = std::atan2(y - s.cy, x - s.cx);
        s.sweep = ins.turn;
        s.x = s.cx + ins.radius * std::cos(s.phi0 + ins.turn);
        s.y = s.cy + ins.radius * std::sin(s.phi0 + ins.turn);
        s.z = z;
        heading = psi + ins.turn;
        vx = ins.vel * std::cos(heading);
        vy = ins.vel * std::sin(heading);
        break;
      }
      case Opcode::kLand:
        s.kind = Step::Kind::kLand;
        s.x = x;
        s.y = y;
        s.z = 0;
        vx = vy = 0;
        break;
      default:
        break;
    }
    x = s.x;
    y = s.y;
    z = s.z;
    out.push_back(s);
  }
  return out;
}

}  // namespace oracle
