// The host's failsafes in wind, flown with the real tracker (the estimator in front of the
// NMPC): a persistent tracker fallback (a forced solver failure) lands the vehicle under the
// fallback controller, and a wind that stays above the profile's limit lands it (issue 15).
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "compiler/compiler.h"
#include "host/host.h"
#include "nmpc/offset_free.h"

namespace fms::host {
namespace {

bytecode::Program compile(const std::string& source) {
  compiler::CompileOptions o;
  o.file_name = "wind.vcl";
  compiler::CompileResult r = compiler::compile(source, o);
  EXPECT_TRUE(r.ok);
  for (const auto& d : r.diagnostics) ADD_FAILURE() << compiler::format_diagnostic(d, source);
  return r.program;
}

// Records the failsafes and the tracker's status from the first failsafe on.
struct Watch : Observer {
  std::vector<vm::Event> failsafes;
  Eigen::Vector3d at_failsafe = Eigen::Vector3d::Zero();
  int solved_after = 0, fallbacks_after = 0, ticks_after = 0;
  double lowest_z_after = -1e9;  // NED: the highest z is the lowest point
  void on_event(const VehicleHost& host, std::size_t v, const vm::Event& e) override {
    if (e.kind != vm::EventKind::kFailsafe) return;
    if (failsafes.empty()) at_failsafe = model::position_ned(host.true_state(v));
    failsafes.push_back(e);
  }
  void on_tick(const TickSample& s) override {
    if (failsafes.empty()) return;
    ++ticks_after;
    solved_after += s.output->stats.status == tracker::SolveStatus::kSolved;
    fallbacks_after += s.output->stats.status != tracker::SolveStatus::kSolved;
    lowest_z_after = std::fmax(lowest_z_after, (*s.truth)[model::kZ]);
  }
};

constexpr const char* kHoverMission =
    "TakeoffTo (0, 0, -10) abs\nHover (0, 0, -10) abs 90 sec\nLand\n";

// Every solve from the 10th second on fails (the NLP reports an error): the tracker flies its
// last plan closed loop, then the LQR about hover in the estimated wind; after
// fallback_land_steps steps without a plan the host's failsafe lands it there, still under
// the LQR, in 10 m/s with 2 m/s gusts. It lands (no crash) near where the failsafe fired.
TEST(HostWind, PersistentFallbackLandsUnderTheLqrInWind) {
  HostConfig hc;
  hc.world.wind.steady_ned = {10.0, 0.0, 0.0};
  hc.world.wind.gust_stddev_mps = 2.0;
  const int fail_from = 200;  // 10 s at 20 Hz
  hc.make_tracker = [&](std::size_t, std::size_t) {
    nmpc::NmpcConfig nc;
    nc.params = hc.world.params;
    nc.enforce_deadline = false;
    nc.force_failure_every = 1;
    nc.force_from_solve = fail_from;
    return std::make_unique<estimate::OffsetFreeTracker>(nc, estimate::EstimatorConfig{});
  };
  VehicleHost host(hc);
  VehicleSpec s;
  s.name = "wind.vcl";
  s.program = compile(kHoverMission);
  host.add_vehicle(std::move(s)).value();
  Watch watch;
  host.add_observer(&watch);
  RunOptions ro;
  ro.max_time_s = 120;
  EXPECT_EQ(host.run(ro), RunEnd::kDone);
  ASSERT_FALSE(watch.failsafes.empty());
  const vm::Event& f = watch.failsafes.front();
  EXPECT_EQ(f.message.rfind("tracker_fallback:", 0), 0u) << f.message;
  // Solves fail from t = (fail_from - 1) * 0.05 s; the failsafe fires fallback_land_steps on.
  const double t_fail = (fail_from - 1) * host.step_s();
  EXPECT_NEAR(f.t, t_fail + (hc.fallback_land_steps - 1) * host.step_s(), 1e-6);
  EXPECT_EQ(watch.failsafes.size(), 1u) << watch.failsafes.back().message;  // no crash after
  EXPECT_EQ(watch.solved_after, 0);  // landed under the fallback, never a solved plan
  EXPECT_GT(watch.ticks_after, 100);
  EXPECT_FALSE(host.crashed(0));
  // Down: on the ground, or at Land's touchdown height (it completes there; settling onto the
  // skids is Land's business).
  EXPECT_GT(host.true_state(0)[model::kZ], -0.3);
  EXPECT_LE(watch.lowest_z_after, 0.0);  // never below the ground
  const Eigen::Vector3d p = model::position_ned(host.true_state(0));
  EXPECT_LT((p - watch.at_failsafe).head<2>().norm(), 2.0)
      << "landed at (" << p.x() << ", " << p.y() << ")";
  EXPECT_LT(model::velocity_ned(host.true_state(0)).norm(), 0.5);
  EXPECT_FALSE(host.sequencer(0)->completed());  // a failsafe ended the mission
}

// 14 m/s with 3 m/s gusts, above the default profile's 10 m/s: the averaged estimated wind
// rises past 1.15 x the limit and stays there; the host lands the vehicle, under control.
TEST(HostWind, WindAboveTheLimitLands) {
  HostConfig hc;
  hc.world.wind.steady_ned = {14.0, 3.0, 0.0};
  hc.world.wind.gust_stddev_mps = 3.0;
  VehicleHost host(hc);
  VehicleSpec s;
  s.name = "wind.vcl";
  s.program = compile(kHoverMission);
  host.add_vehicle(std::move(s)).value();
  Watch watch;
  host.add_observer(&watch);
  RunOptions ro;
  ro.max_time_s = 150;
  EXPECT_EQ(host.run(ro), RunEnd::kDone);
  ASSERT_FALSE(watch.failsafes.empty());
  const vm::Event& f = watch.failsafes.front();
  EXPECT_EQ(f.message.rfind("wind:", 0), 0u) << f.message;
  EXPECT_LT(f.t, 80.0);  // well before the 90 s hover would have ended
  EXPECT_GT(host.averaged_wind_mps(0), 1.15 * host.profile(0).max_wind_mps);
  EXPECT_EQ(watch.failsafes.size(), 1u) << watch.failsafes.back().message;
  EXPECT_FALSE(host.crashed(0));
  EXPECT_GT(host.true_state(0)[model::kZ], -0.3);
  EXPECT_LT(model::velocity_ned(host.true_state(0)).norm(), 0.5);
  EXPECT_LT((model::position_ned(host.true_state(0)) - watch.at_failsafe).head<2>().norm(), 2.0);
  EXPECT_FALSE(host.sequencer(0)->completed());
}

}  // namespace
}  // namespace fms::host
