// The simulator: trim holds, seeds reproduce, gusts have the configured size, noise reaches only
// the observed state, inputs are clamped, telemetry is well-formed.
#include "sim/sim.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace fms::sim {
namespace {

using model::Input;
using model::State;

TEST(World, TrimHoldsWithoutDisturbance) {
  WorldConfig cfg;
  World w(cfg);
  const model::Trim t = model::trim_hover(cfg.params, 0.5).value();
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
    const model::Trim t = model::trim_hover(cfg.params).value();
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
  const model::Trim t = model::trim_hover(cfg.params).value();
  State x0 = t.x;
  x0[model::kZ] = -50.0;  // well clear of the ground
  w.add_vehicle(x0, t.u);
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
  EXPECT_GT((model::position_ned(w.true_state(0)) - model::position_ned(x0)).norm(), 0.5);
}

TEST(World, NoiseOnlyOnObservedState) {
  WorldConfig cfg;
  cfg.noise.position_m = 0.1;
  cfg.noise.rate_radps = 0.01;
  World w(cfg);
  const model::Trim t = model::trim_hover(cfg.params).value();
  w.add_vehicle(t.x, t.u);
  w.step(0.1);
  EXPECT_LT((w.true_state(0) - t.x).lpNorm<Eigen::Infinity>(), 1e-6);
  EXPECT_GT((w.observed_state(0) - w.true_state(0)).head<3>().norm(), 1e-4);
}

TEST(World, SeveralVehiclesAndClampedInputs) {
  WorldConfig cfg;
  World w(cfg);
  const model::Trim t = model::trim_hover(cfg.params).value();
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

// The ground is solid: commanded into it, a vehicle stops at it as a crash; it never goes below.
TEST(Ground, CommandedIntoTheGroundStopsThereAsACrash) {
  WorldConfig cfg;
  World w(cfg);
  const model::Trim t = model::trim_hover(cfg.params).value();
  State x0 = t.x;
  x0[model::kX] = 3.0;
  x0[model::kZ] = -10.0;  // 10 m up
  const int id = w.add_vehicle(x0, t.u);
  Input dive = t.u;
  dive[model::kUthetaM] = cfg.params.input_min[model::kUthetaM];  // full negative collective
  w.set_input(id, dive);
  for (int i = 0; i < 400; ++i) {
    w.step(cfg.dt_s);
    ASSERT_LE(w.true_state(id)[model::kZ], cfg.ground.ground_z_m) << "below the ground at " << i;
  }
  EXPECT_TRUE(w.crashed(id));
  EXPECT_TRUE(w.on_ground(id));
  ASSERT_EQ(w.crashes().size(), 1u);
  const Crash& c = w.crashes().front();
  EXPECT_EQ(c.vehicle, id);
  EXPECT_GT(c.speed_mps, cfg.ground.landing_speed_mps);
  EXPECT_GT(c.t_s, 0.5);
  EXPECT_LT(c.t_s, 2.0);
  EXPECT_NEAR(c.position_ned.z(), 0.0, 0.0);
  EXPECT_NEAR(c.position_ned.x(), 3.0, 1.0);
  // A crashed vehicle stays where it hit, whatever it is commanded.
  Input climb = t.u;
  climb[model::kUthetaM] = cfg.params.input_max[model::kUthetaM];
  w.set_input(id, climb);
  w.step(1.0);
  EXPECT_EQ(model::position_ned(w.true_state(id)), c.position_ned);
  EXPECT_EQ(w.crashes().size(), 1u);
}

TEST(Ground, GentleTouchdownRestsOnTheGroundAndCanLiftOff) {
  WorldConfig cfg;
  World w(cfg);
  const model::Trim t = model::trim_hover(cfg.params).value();
  State x0 = t.x;
  x0[model::kZ] = -0.3;
  x0[model::kW] = 0.5;  // descending at 0.5 m/s, under the landing speed
  const int id = w.add_vehicle(x0, t.u);
  Input settle = t.u;
  settle[model::kUthetaM] -= 0.01;  // a little under hover thrust: it stays down once there
  w.set_input(id, settle);
  for (int i = 0; i < 400; ++i) {
    w.step(cfg.dt_s);
    ASSERT_LE(w.true_state(id)[model::kZ], 0.0);
  }
  EXPECT_TRUE(w.on_ground(id));
  EXPECT_FALSE(w.crashed(id));
  EXPECT_TRUE(w.crashes().empty());
  EXPECT_EQ(w.true_state(id)[model::kZ], 0.0);
  EXPECT_LT(model::velocity_ned(w.true_state(id)).norm(), 1e-9);  // at rest, no sliding
  // More collective than hover lifts it off again.
  Input climb = t.u;
  climb[model::kUthetaM] += 0.05;
  w.set_input(id, climb);
  w.step(1.0);
  EXPECT_LT(w.true_state(id)[model::kZ], -0.3);
  EXPECT_FALSE(w.on_ground(id));
}

// Standing on the ground with the collective down and the tail rotor at its pedal of hover
// (what a landed vehicle's tracker commands), the skids hold the airframe: heading, roll,
// pitch and position do not move in a minute (before the contact held them inside the
// integration step, the tail rotor's torque turned it 12 degrees in that minute, it rolled
// 8 degrees and slid 1.7 cm). Then more collective than hover still lifts it off.
TEST(Ground, RestingOnItsSkidsItKeepsItsHeadingAttitudeAndPlace) {
  WorldConfig cfg;
  World w(cfg);
  const model::Trim t = model::trim_hover(cfg.params, 0.3).value();
  State x0 = t.x;
  x0[model::kX] = 2.0;
  x0[model::kZ] = 0.0;  // standing on the ground
  Input parked = t.u;
  parked[model::kUthetaM] = 0.012;  // collective down, the weight on the skids
  parked[model::kUrref] = 0.195;    // pedal of hover: the tail rotor's torque yaws the nose
  const int id = w.add_vehicle(x0, parked);
  ASSERT_TRUE(w.on_ground(id));
  for (int i = 0; i < 1200; ++i) {
    w.step(0.05);
    ASSERT_TRUE(w.on_ground(id)) << i;
  }
  const State& x = w.true_state(id);
  EXPECT_FALSE(w.crashed(id));
  EXPECT_EQ(x[model::kPsi], x0[model::kPsi]);
  EXPECT_EQ(x[model::kPhi], x0[model::kPhi]);
  EXPECT_EQ(x[model::kTheta], x0[model::kTheta]);
  EXPECT_EQ(model::position_ned(x), model::position_ned(x0));
  EXPECT_EQ(model::velocity_ned(x).norm(), 0.0);
  EXPECT_EQ(x[model::kR], 0.0);
  // The gyro and the rotor run on: the gyro state has followed the pedal.
  EXPECT_NEAR(x[model::kRfb], 0.195, 1e-6);
  Input climb = t.u;
  climb[model::kUthetaM] += 0.05;
  w.set_input(id, climb);
  w.step(1.0);
  EXPECT_LT(w.true_state(id)[model::kZ], -0.3);
  EXPECT_FALSE(w.on_ground(id));
  EXPECT_TRUE(w.crashes().empty());
}

// The skids' friction holds a yaw torque up to skid_friction * N * skid_half_length_m: a full
// pedal turns a vehicle that is light on its skids (thrust near its weight) and not one that
// stands on them with the collective down; without friction even that one turns. Once the
// torque falls under the limit again, friction stops the turn.
TEST(Ground, SkidFrictionHoldsTheYawTorqueUpToItsLimit) {
  struct Turn {
    double turned_rad = 0.0;     // heading change in 2 s of full pedal
    double rate_radps = 0.0;     // yaw rate at the end of them
    double stopped_radps = 1.0;  // yaw rate 2 s after the pedal and collective are back
  };
  auto turn = [](double collective, double friction) {
    WorldConfig cfg;
    cfg.ground.skid_friction = friction;
    World w(cfg);
    const model::Trim t = model::trim_hover(cfg.params).value();
    State x0 = t.x;
    x0[model::kZ] = 0.0;
    Input u = t.u;
    u[model::kUthetaM] = collective;
    u[model::kUrref] = cfg.params.input_max[model::kUrref];  // full right pedal
    const int id = w.add_vehicle(x0, u);
    Turn r;
    for (int i = 0; i < 40; ++i) {
      const double psi = w.true_state(id)[model::kPsi];
      w.step(0.05);
      r.turned_rad += model::wrap_angle(w.true_state(id)[model::kPsi] - psi);
    }
    r.rate_radps = w.true_state(id)[model::kR];
    EXPECT_TRUE(w.on_ground(id));
    EXPECT_FALSE(w.crashed(id));
    EXPECT_EQ(model::position_ned(w.true_state(id)), model::position_ned(x0));
    // Collective down and the pedal of hover: the torque is inside the limit, the turn stops.
    u[model::kUthetaM] = 0.0;
    u[model::kUrref] = t.u[model::kUrref];
    w.set_input(id, u);
    w.step(2.0);
    r.stopped_radps = w.true_state(id)[model::kR];
    return r;
  };
  const double light = 0.95 * model::trim_hover({})->u[model::kUthetaM];  // 95 % of the weight
  const Turn light_turn = turn(light, 0.5);  // light on its skids: the pedal turns it right
  EXPECT_GT(light_turn.turned_rad, 0.05);
  EXPECT_GT(light_turn.rate_radps, 0.05);
  EXPECT_EQ(light_turn.stopped_radps, 0.0);
  const Turn standing = turn(0.0, 0.5);  // the weight on the skids holds it
  EXPECT_EQ(standing.turned_rad, 0.0);
  EXPECT_EQ(standing.rate_radps, 0.0);
  const Turn ice = turn(0.0, 0.0);  // without friction the same pedal turns it
  EXPECT_GT(ice.turned_rad, 0.5);
  EXPECT_GT(ice.rate_radps, 0.5);
}

TEST(Ground, ConfiguredGroundHeightAndStartsBelowItAreRefused) {
  WorldConfig cfg;
  cfg.ground.ground_z_m = -5.0;  // ground 5 m above the NED origin
  World w(cfg);
  const model::Trim t = model::trim_hover(cfg.params).value();
  State x0 = t.x;
  x0[model::kZ] = -6.0;
  x0[model::kW] = 0.8;
  const int id = w.add_vehicle(x0, t.u);
  Input settle = t.u;
  settle[model::kUthetaM] -= 0.01;
  w.set_input(id, settle);
  w.step(4.0);
  EXPECT_EQ(w.true_state(id)[model::kZ], -5.0);
  EXPECT_FALSE(w.crashed(id));
  State below = t.x;
  below[model::kZ] = -4.0;
  EXPECT_THROW(w.add_vehicle(below, t.u), std::invalid_argument);
  // Without a solid ground the same start is accepted and falls through.
  cfg.ground.solid = false;
  World open(cfg);
  EXPECT_NO_THROW(open.add_vehicle(below, t.u));
}

TEST(Ground, FastHorizontalImpactIsACrashToo) {
  WorldConfig cfg;
  World w(cfg);
  const model::Trim t = model::trim_hover(cfg.params).value();
  State x0 = t.x;
  x0[model::kZ] = -0.05;
  x0[model::kU] = 5.0;  // skimming forward at 5 m/s
  x0[model::kW] = 0.3;
  const int id = w.add_vehicle(x0, t.u);
  Input sink = t.u;
  sink[model::kUthetaM] -= 0.05;
  w.set_input(id, sink);
  w.step(1.0);
  EXPECT_TRUE(w.crashed(id));
  ASSERT_EQ(w.crashes().size(), 1u);
  EXPECT_GT(w.crashes()[0].speed_mps, 4.0);
}

}  // namespace
}  // namespace fms::sim
