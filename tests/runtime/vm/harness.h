// A perfect-tracking test double: the vehicle is wherever the reference said it would be one
// tick later, except that the ground stops it as the simulator's does (never below kGroundZ,
// no motion into or along it, contact reported: what a Land waits for). With it the
// sequencer's logic is tested without a model or an optimiser.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "bytecode/bytecode.h"
#include "vm/sequencer.h"

namespace fms::vm::testing {

inline constexpr double kDt = 0.05;

// What Sequencer::load() or submit() answered, as text: "" when accepted, else why not (so that
// ASSERT_EQ(verdict(seq.load(p)), "") prints the complaint).
inline std::string verdict(const Result<>& r) {
  return r ? std::string() : r.error().text();
}

struct PerfectTracking {
  explicit PerfectTracking(Sequencer& s) : seq(s) {}
  Sequencer& seq;
  flight::Kinematics vehicle = on_ground_at_origin();
  double t = 0;
  std::vector<Event> events;

  // One control tick: the VM sees the state, the vehicle moves to the next reference point.
  void tick() {
    seq.tick(vehicle, t);
    std::array<flight::Setpoint, 2> horizon;
    seq.reference(t, kDt, horizon);
    vehicle = {horizon[1].position, horizon[1].velocity, horizon[1].heading};
    if (vehicle.position.z() >= flight::kGroundZ && vehicle.velocity.z() >= 0) {
      vehicle.position.z() = flight::kGroundZ;
      vehicle.velocity.setZero();
      vehicle.on_ground = true;
    }
    t += kDt;
    for (Event& e : seq.take_events()) events.push_back(std::move(e));
  }
  // Ticks until the sequencer has nothing left to run (or t_max).
  void run(double t_max = 600) {
    do tick();
    while (!seq.finished() && t < t_max);
  }
  void run_for(double seconds) {
    const double end = t + seconds;
    while (t < end) tick();
  }
  static flight::Kinematics on_ground_at_origin() {
    flight::Kinematics k;
    k.on_ground = true;
    return k;
  }
  std::vector<Event> of(EventKind kind) const {
    std::vector<Event> out;
    for (const Event& e : events)
      if (e.kind == kind) out.push_back(e);
    return out;
  }
};

// Hand-made programs, as the compiler would emit them.
struct ProgramBuilder {
  bytecode::Program p;
  std::uint32_t line = 1;

  explicit ProgramBuilder(std::string name = "test.vcl") { p.source_name = std::move(name); }
  bytecode::Instruction& add(bytecode::Opcode op) {
    bytecode::Instruction ins;
    ins.op = op;
    ins.line = line++;
    p.code.push_back(ins);
    return p.code.back();
  }
  ProgramBuilder& takeoff(double z) {
    add(bytecode::Opcode::kTakeoffTo).z = z;
    return *this;
  }
  ProgramBuilder& fly_to(double x, double y, double z, double vel = 5,
                         bytecode::Transit transit = bytecode::Transit::kStopover) {
    auto& i = add(bytecode::Opcode::kFlyTo);
    i.x = x;
    i.y = y;
    i.z = z;
    i.vel = vel;
    i.transit = transit;
    i.heading_mode = bytecode::HeadingMode::kAuto;
    return *this;
  }
  ProgramBuilder& hover(double seconds) {
    auto& i = add(bytecode::Opcode::kHover);
    i.frame = bytecode::Frame::kRel;
    i.duration = seconds;
    return *this;
  }
  ProgramBuilder& land() {
    add(bytecode::Opcode::kLand);
    return *this;
  }
  // repeat(n, [&]{ ... }) emits Repeat, the body, Next with the targets the verifier wants.
  template <typename Body>
  ProgramBuilder& repeat(std::uint32_t n, Body body) {
    const auto head = static_cast<std::uint32_t>(p.code.size());
    add(bytecode::Opcode::kRepeat).count = n;
    body();
    add(bytecode::Opcode::kNext).target = head + 1;
    p.code[head].target = static_cast<std::uint32_t>(p.code.size());
    return *this;
  }
  bytecode::Program build() const { return p; }
};

}  // namespace fms::vm::testing
