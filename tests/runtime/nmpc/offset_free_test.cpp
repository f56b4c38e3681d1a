// Offset-free tracking in wind: the estimator in front of the NMPC removes the steady error a
// steady wind leaves on the plain NMPC (issue 15: under 0.05 m and 2 deg in 10 m/s).
// Flown on the vehicle host (host::fly_maneuver).
#include "nmpc/offset_free.h"

#include <cmath>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "host/maneuvers.h"
#include "report/report.h"
#include "sim/sim.h"

namespace fms::estimate {
namespace {

struct Steady {
  double horizontal_m = 0.0;  // mean over the last 5 s
  double heading_deg = 0.0;   // largest over the last 5 s
  double rms_m = 0.0;
  int hover_fallbacks = 0;
};

// Hover at 10 m for 30 s in a steady wind; the steady state is read from the telemetry.
// `make` builds the tracker; the host owns it.
Steady hover_in_wind(const std::function<std::unique_ptr<tracker::Tracker>()>& make,
                     const Eigen::Vector3d& wind, double gust) {
  sim::WorldConfig wc;
  host::Maneuver m = host::hover_in_gusts(wc.params, 30.0, gust);
  m.wind.steady_ned = wind;
  std::stringstream csv;
  report::TelemetryObserver tel(csv, report::TelemetryFormat::kCsv);
  const host::LoopResult r =
      host::fly_maneuver([&](std::size_t, std::size_t) { return make(); }, m, wc, {&tel});
  std::string line;
  std::getline(csv, line);  // header: t,vehicle,x,y,z,phi,theta,psi,...
  std::vector<std::vector<double>> rows;
  while (std::getline(csv, line)) {
    std::vector<double> v;
    std::stringstream ss(line);
    std::string cell;
    for (int i = 0; i < 8 && std::getline(ss, cell, ','); ++i) v.push_back(std::stod(cell));
    rows.push_back(v);
  }
  Steady s;
  s.rms_m = r.rms_m;
  s.hover_fallbacks = r.hover_fallbacks;
  int n = 0;
  for (const auto& v : rows) {
    if (v[0] < 25.0) continue;
    s.horizontal_m += std::hypot(v[2], v[3]);
    s.heading_deg = std::fmax(s.heading_deg, std::fabs(v[7]) * 180.0 / std::numbers::pi);
    ++n;
  }
  s.horizontal_m /= std::max(n, 1);
  return s;
}

nmpc::NmpcConfig deterministic() {
  nmpc::NmpcConfig c;
  c.enforce_deadline = false;  // the result must not depend on the machine's load
  return c;
}

TEST(OffsetFree, SteadyTenMetresPerSecondLeavesNoSteadyError) {
  OffsetFreeTracker* t = nullptr;
  const Steady s = hover_in_wind(
      [&] {
        auto made = std::make_unique<OffsetFreeTracker>(deterministic(), EstimatorConfig{});
        t = made.get();
        return made;
      },
      {10.0, 0.0, 0.0}, 0.0);
  EXPECT_LT(s.horizontal_m, 0.05);
  EXPECT_LT(s.heading_deg, 2.0);
  ASSERT_NE(t, nullptr);
  EXPECT_EQ(s.hover_fallbacks, 0);
  // The plain NMPC in the same wind keeps a steady offset (issue 15 measured 0.36 m).
  const Steady p = hover_in_wind(
      [] { return std::make_unique<nmpc::NmpcTracker>(deterministic()); }, {10.0, 0.0, 0.0}, 0.0);
  EXPECT_GT(p.horizontal_m, 0.15);
  std::printf("steady 10 m/s: offset-free %.4f m, %.3f deg; plain %.4f m, %.3f deg\n",
              s.horizontal_m, s.heading_deg, p.horizontal_m, p.heading_deg);
}

TEST(OffsetFree, CrossWindWithGustsStaysClose) {
  const Steady s = hover_in_wind(
      [] { return std::make_unique<OffsetFreeTracker>(deterministic(), EstimatorConfig{}); },
      {0.0, 10.0, 0.0}, 2.0);
  EXPECT_LT(s.horizontal_m, 0.3);
  EXPECT_LT(s.heading_deg, 5.0);
  std::printf("10 m/s east + 2 m/s gusts: offset-free mean %.4f m, rms %.4f m, %.3f deg\n",
              s.horizontal_m, s.rms_m, s.heading_deg);
}

// On the ground the skids hold the vehicle still whatever the rotor does: the model, which
// knows no ground, would read that reaction as wind. Here the reference is a metre below the
// ground (as a landing's may end), so the NMPC lowers the collective and the model predicts a
// descent that the ground stops. Told it stands on the ground, the tracker holds its wind
// estimate (here: zero) and tracks from the measured state; not told, the same measurements
// drag the estimate off.
TEST(OffsetFree, OnTheGroundTheWindEstimateIsHeld) {
  const nmpc::NmpcConfig c = deterministic();
  model::State x = model::trim_hover(c.params)->x;
  x[model::kZ] = 0.0;
  const std::vector<tracker::ReferencePoint> ref(static_cast<std::size_t>(c.horizon) + 1,
                                                 {0.0, 0.0, 1.0, 0.0});
  auto fly = [&](bool on_ground) {
    OffsetFreeTracker t(c, EstimatorConfig{});
    t.reset(x);
    double worst = 0.0;
    for (int k = 0; k < 40; ++k) {
      t.set_on_ground(on_ground);
      const tracker::TrackerOutput out = t.step(x, ref, {});  // the skids: no motion at all
      EXPECT_TRUE(out.disturbance_estimated);
      worst = std::fmax(worst, out.disturbance_ned.norm());
      if (on_ground) {
        EXPECT_LT((t.estimator().state() - x).norm(), 1e-12);
      }
    }
    return worst;
  };
  EXPECT_EQ(fly(true), 0.0);
  EXPECT_GT(fly(false), 0.3);
}

}  // namespace
}  // namespace fms::estimate
