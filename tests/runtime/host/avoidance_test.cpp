// Avoidance between vehicles that join the world at different times, flown with the host's
// default tracker (the estimator in front of the NMPC with its collision term): a vehicle that
// flew alone must still avoid one that joins later, as the console's first vehicle must avoid
// the pursuers spawned after it.
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "compiler/compiler.h"
#include "host/host.h"
#include "support/compile_at.h"

namespace fms::host {
namespace {

bytecode::Program compile(const std::string& source, const Eigen::Vector2d& start) {
  return testing::compile_at("avoid.vcl", source, start);
}

// How far vehicle 0 strays from its hover point while vehicle 1 is in the air.
struct Stray : Observer {
  Eigen::Vector3d hover_point{0.0, 0.0, -8.0};
  double max_stray_m = 0.0, min_separation_m = 1e9;
  void after_tick(const VehicleHost& host) override {
    if (host.vehicle_count() < 2 || host.on_ground(1)) return;
    const Eigen::Vector3d a = model::position_ned(host.true_state(0));
    const Eigen::Vector3d b = model::position_ned(host.true_state(1));
    max_stray_m = std::fmax(max_stray_m, (a - hover_point).norm());
    min_separation_m = std::fmin(min_separation_m, (a - b).norm());
  }
};

// Vehicle 0 takes off alone and hovers at (0, 0, -8); once it hovers, vehicle 1 joins and flies
// straight through that point. Vehicle 0's own collision term must move it out of the way (a
// vehicle without the term holds its point to centimetres while the other swerves alone).
TEST(HostAvoidance, AVehicleThatFlewAloneAvoidsOneThatJoinsLater) {
  VehicleHost host;
  VehicleSpec first;
  first.name = "first";
  first.program = compile("TakeoffTo (0, 0, -8) abs\nHover (0, 0, -8) abs 45 sec\nLand\n", {0, 0});
  host.add_vehicle(std::move(first)).value();
  Stray stray;
  host.add_observer(&stray);
  while (host.time_s() < 12.0) host.step();  // up and hovering, alone
  ASSERT_FALSE(host.on_ground(0));
  VehicleSpec second;
  second.name = "second";
  second.start = {-14.0, 0.0};
  second.program = compile(
      "TakeoffTo (-14, 0, -8) abs\nFlyTo (14, 0, -8) abs vel 2 mps stopover\nLand\n", second.start);
  host.add_vehicle(std::move(second)).value();
  RunOptions ro;
  ro.max_time_s = 120.0;
  EXPECT_EQ(host.run(ro), RunEnd::kDone);
  EXPECT_FALSE(host.crashed(0));
  EXPECT_FALSE(host.crashed(1));
  EXPECT_GT(stray.max_stray_m, 0.5) << "the first vehicle did not give way";
  EXPECT_GT(stray.min_separation_m, 2.0);
}

}  // namespace
}  // namespace fms::host
