// The simulator: trim holds, seeds reproduce, gusts have the configured size, noise reaches only
// the observed state, inputs are clamped, telemetry is well-formed.
#include "sim/sim.h"

#include <cmath>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace fms::sim {
namespace {

using model::Input;
using model::State;

TEST(World, TrimHoldsWithoutDisturbance) {
  WorldConfig cfg;
  World w(cfg);
  const model::Trim t = model::trim_hover(cfg.params, 0.5);
  const int id = w.add_vehicle(t.x, t.u);
  w.step(1.0);
  EXPECT_NEAR(w.time_s(), 1.0, 1e-9);
  EXPECT_LT((w.true_state(id) - t.x).lpNorm<Eigen::Infinity>(), 1e-6);
}

TEST(World, SameSeedSameRunDifferentSeedDifferentRun) {
  auto run = [](std::uint64_t seed) {
    WorldConfig cfg;
    cfg.seed = seed;
    cfg.wind.gust_stddev_mps = 2.0;
    cfg.noise.position_m = 0.05;
    World w(cfg);
    const model::Trim t = model::trim_hover(cfg.params);
    w.add_vehicle(t.x, t.u);
    w.step(0.5);
    return w.observed_state(0);
  };
  EXPECT_EQ(run(11), run(11));
  EXPECT_GT((run(11) - run(12)).norm(), 1e-6);
}

TEST(World, GustsHaveConfiguredSpreadAndPushTheVehicle) {
  WorldConfig cfg;
  cfg.seed = 5;
  cfg.wind.gust_stddev_mps = 2.0;
  cfg.wind.gust_time_constant_s = 0.5;
  World w(cfg);
  const model::Trim t = model::trim_hover(cfg.params);
  w.add_vehicle(t.x, t.u);
  double sum2 = 0.0;
  int n = 0;
  for (int i = 0; i < 2000; ++i) {
    w.step(cfg.dt_s * 10);
    sum2 += w.wind_ned().squaredNorm() / 3.0;
    ++n;
  }
  const double rms = std::sqrt(sum2 / n);
  EXPECT_GT(rms, 1.4);
  EXPECT_LT(rms, 2.6);
  // Open loop, the air mass carries the vehicle away from its hover point.
  EXPECT_GT(model::position_ned(w.true_state(0)).norm(), 0.5);
}

TEST(World, NoiseOnlyOnObservedState) {
  WorldConfig cfg;
  cfg.noise.position_m = 0.1;
  cfg.noise.rate_radps = 0.01;
  World w(cfg);
  const model::Trim t = model::trim_hover(cfg.params);
  w.add_vehicle(t.x, t.u);
  w.step(0.1);
  EXPECT_LT((w.true_state(0) - t.x).lpNorm<Eigen::Infinity>(), 1e-6);
  EXPECT_GT((w.observed_state(0) - w.true_state(0)).head<3>().norm(), 1e-4);
}

TEST(World, SeveralVehiclesAndClampedInputs) {
  WorldConfig cfg;
  World w(cfg);
  const model::Trim t = model::trim_hover(cfg.params);
  State x1 = t.x;
  x1[model::kX] = 20.0;
  w.add_vehicle(t.x, t.u);
  w.add_vehicle(x1, t.u);
  ASSERT_EQ(w.num_vehicles(), 2);
  Input climb = t.u;
  climb[model::kUthetaM] = 10.0;  // far above the limit
  w.set_input(1, climb);
  EXPECT_EQ(w.input(1)[model::kUthetaM], cfg.params.input_max[model::kUthetaM]);
  Input bad = t.u;
  bad[model::kUa1s] = std::nan("");
  w.set_input(0, bad);
  EXPECT_TRUE(model::all_finite(w.input(0)));
  w.step(0.5);
  EXPECT_LT(w.true_state(1)[model::kZ], -0.5);  // climbing (NED z decreases)
  EXPECT_NEAR(w.true_state(1)[model::kX], 20.0, 0.5);
  EXPECT_TRUE(model::all_finite(w.true_state(0)));
}

}  // namespace
}  // namespace fms::sim
