// A vehicle standing on the simulator's ground keeps its heading, flown through the host with
// its default tracker (the estimator in front of the NMPC): the skids' static friction holds
// the airframe against the tail rotor's torque (docs/nmpc.md, "The ground is solid"; issue 26).
#include <cmath>
#include <cstdio>
#include <string>

#include <gtest/gtest.h>

#include "compiler/compiler.h"
#include "host/host.h"

namespace fms::host {
namespace {

constexpr double kRadToDeg = 180.0 / M_PI;

bytecode::Program compile(const std::string& source) {
  compiler::CompileOptions o;
  o.file_name = "parked.vcl";
  compiler::CompileResult r = compiler::compile(source, o);
  EXPECT_TRUE(r.ok);
  for (const auto& d : r.diagnostics) ADD_FAILURE() << compiler::format_diagnostic(d, source);
  return r.program;
}

// Ticks the host for `seconds` of simulated time; returns the largest heading change (deg) and
// the largest horizontal displacement (m) from where the vehicle stood at the start, and
// whether it stayed on the ground throughout.
struct Parked {
  double max_heading_change_deg = 0.0;
  double max_displacement_m = 0.0;
  bool stayed_on_ground = true;
};
Parked stand(VehicleHost* host, double seconds) {
  const model::State x0 = host->true_state(0);
  Parked p;
  const double end_s = host->time_s() + seconds;
  while (host->time_s() < end_s - 1e-9) {
    host->step();
    const model::State& x = host->true_state(0);
    p.max_heading_change_deg =
        std::fmax(p.max_heading_change_deg,
                  std::fabs(model::wrap_angle(x[model::kPsi] - x0[model::kPsi])) * kRadToDeg);
    p.max_displacement_m = std::fmax(p.max_displacement_m, (x.head<2>() - x0.head<2>()).norm());
    p.stayed_on_ground = p.stayed_on_ground && host->on_ground(0);
  }
  return p;
}

// Spawned on the ground with nothing to fly, the vehicle idles on its skids (the Hold mode's
// reference 0.3 m below the ground, heading frozen) for a minute.
TEST(Parked, ASpawnedVehicleKeepsItsHeadingForAMinute) {
  VehicleHost host;
  VehicleSpec s;
  s.name = "parked";
  host.add_vehicle(std::move(s)).value();
  host.step();  // joins
  ASSERT_TRUE(host.on_ground(0));
  const Parked p = stand(&host, 60.0);
  EXPECT_TRUE(p.stayed_on_ground);
  EXPECT_FALSE(host.crashed(0));
  EXPECT_LT(p.max_heading_change_deg, 0.5);
  EXPECT_LT(p.max_displacement_m, 0.01);
  std::printf("spawned: heading change %.4f deg, displacement %.5f m in 60 s\n",
              p.max_heading_change_deg, p.max_displacement_m);
}

// A short flight, then a minute on the ground after its Land: the landed vehicle holds.
TEST(Parked, ALandedVehicleKeepsItsHeadingForAMinute) {
  VehicleHost host;
  VehicleSpec s;
  s.name = "hop";
  s.program = compile("TakeoffTo (0, 0, -3) abs\nLand\n");
  host.add_vehicle(std::move(s)).value();
  RunOptions ro;
  ro.max_time_s = 60.0;
  ASSERT_EQ(host.run(ro), RunEnd::kDone);
  ASSERT_TRUE(host.sequencer(0)->completed());
  ASSERT_TRUE(host.on_ground(0));
  ASSERT_FALSE(host.crashed(0));
  const Parked p = stand(&host, 60.0);
  EXPECT_TRUE(p.stayed_on_ground);
  EXPECT_FALSE(host.crashed(0));
  EXPECT_LT(p.max_heading_change_deg, 0.5);
  EXPECT_LT(p.max_displacement_m, 0.01);
  std::printf("landed: heading change %.4f deg, displacement %.5f m in 60 s\n",
              p.max_heading_change_deg, p.max_displacement_m);
}

}  // namespace
}  // namespace fms::host
