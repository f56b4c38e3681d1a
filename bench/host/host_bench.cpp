// The host's overhead per tick and vehicle (target: under 5 us). A tick with a tracker double
// (constant input, no solve) is timed with and without the flight recorder attached; the
// simulator's integration for the same tick is timed alone and reported as "sim_us", so the
// host's own share is host_us - sim_us. Run: host_bench [--benchmark_format=json].
#include <benchmark/benchmark.h>

#include "host/host.h"
#include "report/report.h"
#include "support/tracker_doubles.h"

namespace {

using namespace fms;

// A long hover, airborne, so that the sequencer runs a real mode every tick.
bytecode::Program hover() {
  bytecode::Program p;
  p.source_name = "bench.vcl";
  bytecode::Instruction h;
  h.op = bytecode::Opcode::kHover;
  h.frame = bytecode::Frame::kRel;
  h.duration = 1e6;
  h.line = 1;
  p.code.push_back(h);
  return p;
}

void host_tick(benchmark::State& state) {
  const auto vehicles = static_cast<std::size_t>(state.range(0));
  const bool record = state.range(1) != 0;
  host::HostConfig hc;
  hc.make_tracker = [](std::size_t, std::size_t) {
    return std::make_unique<test::TrimTracker>(20);
  };
  host::VehicleHost host(hc);
  for (std::size_t i = 0; i < vehicles; ++i) {
    host::VehicleSpec s;
    s.name = "v" + std::to_string(i);
    model::State x = model::trim_hover({}, 0.0)->x;
    x[model::kX] = 10.0 * static_cast<double>(i);
    x[model::kZ] = -10.0;
    s.initial = x;
    s.program = hover();
    host.add_vehicle(std::move(s)).value();
  }
  report::FlightRecorder recorder;
  if (record) host.add_observer(&recorder);
  host.step();
  for (auto _ : state) host.step();
  state.counters["per_vehicle"] = benchmark::Counter(
      static_cast<double>(vehicles),
      benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK(host_tick)->ArgsProduct({{1, 2, 4}, {0, 1}})->ArgNames({"vehicles", "recorder"});

// The simulator alone, one tick of the same world (its integration is not the host's).
void sim_tick(benchmark::State& state) {
  const auto vehicles = static_cast<int>(state.range(0));
  sim::WorldConfig wc;
  sim::World w(wc);
  const model::Trim t = model::trim_hover({}, 0.0).value();
  for (int i = 0; i < vehicles; ++i) {
    model::State x = t.x;
    x[model::kX] = 10.0 * i;
    x[model::kZ] = -10.0;
    w.add_vehicle(x, t.u);
  }
  for (auto _ : state) w.step(0.05);
  state.counters["per_vehicle"] = benchmark::Counter(
      static_cast<double>(vehicles),
      benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK(sim_tick)->Arg(1)->Arg(2)->Arg(4)->ArgName("vehicles");

}  // namespace

BENCHMARK_MAIN();
