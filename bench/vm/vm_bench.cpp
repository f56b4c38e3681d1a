// The sequencer's overhead per control tick, next to the tracker's milliseconds: tick() (queued
// commands, failsafe checks, the mode's completion test, status snapshot) and reference() over
// the NMPC's horizon (N + 1 = 21 points), on a mission that loops forever-ish so every
// iteration is a steady-state tick, with mode changes at their natural rate.
//
// Target (issue 4): under 1 us per tick. Run: build/bench/vm/vm_bench
// For the speed of a whole flight with the NMPC, see bench/vm/fly_speed.sh (fms fly --json).
#include <array>
#include <cstdint>

#include <benchmark/benchmark.h>

#include "bytecode/bytecode.h"
#include "vm/sequencer.h"

namespace {

using fms::bytecode::Instruction;
using fms::bytecode::Opcode;

constexpr double kDt = 0.05;

// Takeoff, then a long patrol loop of pass-by and stop-over legs, a hover and a turn.
fms::bytecode::Program patrol() {
  fms::bytecode::Program p;
  p.source_name = "bench";
  auto add = [&](Opcode op) -> Instruction& {
    Instruction i;
    i.op = op;
    i.line = static_cast<std::uint32_t>(p.code.size() + 1);
    p.code.push_back(i);
    return p.code.back();
  };
  add(Opcode::kTakeoffTo).z = -10;
  Instruction& rep = add(Opcode::kRepeat);
  rep.count = 1000000;
  auto& a = add(Opcode::kFlyTo);
  a.x = 30, a.z = -10, a.vel = 5, a.heading_mode = fms::bytecode::HeadingMode::kAuto;
  a.transit = fms::bytecode::Transit::kPassby;
  auto& b = add(Opcode::kBankToTurn);
  b.turn = 3.14159, b.radius = 10, b.vel = 5;
  auto& c = add(Opcode::kFlyTo);
  c.x = 0, c.y = 20, c.z = -10, c.vel = 5, c.heading_mode = fms::bytecode::HeadingMode::kAuto;
  auto& h = add(Opcode::kHover);
  h.frame = fms::bytecode::Frame::kRel, h.duration = 2;
  auto& m = add(Opcode::kMoveTo);
  m.z = -10, m.vel = 3;
  add(Opcode::kNext).target = 2;
  p.code[1].target = static_cast<std::uint32_t>(p.code.size());
  return p;
}

struct Flight {
  fms::vm::Sequencer seq;
  fms::flight::Kinematics vehicle;
  double t = 0;
  std::array<fms::flight::Setpoint, 21> horizon;
  Flight() {
    if (!seq.load(patrol())) std::abort();
  }
  void tick() {
    seq.tick(vehicle, t);
    seq.reference(t, kDt, horizon);
    // Perfect tracking, one step late: the next state is the reference one step ahead.
    vehicle = {horizon[1].position, horizon[1].velocity, horizon[1].heading};
    t += kDt;
  }
};

// One whole control tick as fms fly does it: tick + the horizon + draining events.
void BM_TickWithHorizon(benchmark::State& state) {
  Flight f;
  for (int i = 0; i < 2000; ++i) f.tick();  // airborne, in the loop
  for (auto _ : state) {
    f.tick();
    auto events = f.seq.take_events();
    benchmark::DoNotOptimize(events);
    benchmark::DoNotOptimize(f.horizon);
  }
  state.counters["sim_s"] = f.t;
}
BENCHMARK(BM_TickWithHorizon);

// tick() alone: everything but the horizon.
void BM_TickOnly(benchmark::State& state) {
  Flight f;
  for (int i = 0; i < 2000; ++i) f.tick();
  std::array<fms::flight::Setpoint, 2> next;
  for (auto _ : state) {
    f.seq.tick(f.vehicle, f.t);
    f.seq.reference(f.t + kDt, kDt, next);
    f.vehicle = {next[0].position, next[0].velocity, next[0].heading};
    f.t += kDt;
    benchmark::DoNotOptimize(f.vehicle);
  }
}
BENCHMARK(BM_TickOnly);

// A status snapshot, as another thread takes it.
void BM_Status(benchmark::State& state) {
  Flight f;
  for (int i = 0; i < 100; ++i) f.tick();
  for (auto _ : state) {
    auto s = f.seq.status();
    benchmark::DoNotOptimize(s);
  }
}
BENCHMARK(BM_Status);

}  // namespace

BENCHMARK_MAIN();
