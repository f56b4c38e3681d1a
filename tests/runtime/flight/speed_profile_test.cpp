#include "flight/speed_profile.h"

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

namespace fms::flight {
namespace {

// Walks the profile finely and checks what every profile must satisfy.
struct Walk {
  double max_speed = 0, max_accel = 0, min_speed = 1e9;
};

Walk walk(const SpeedProfile& p) {
  Walk w;
  const double dt = 1e-3;
  for (double t = 0; t < p.duration() + 1; t += dt) {
    const double v = p.speed(t);
    w.max_speed = std::max(w.max_speed, v);
    w.min_speed = std::min(w.min_speed, v);
    w.max_accel = std::max(w.max_accel, std::abs(p.speed(t + dt) - v) / dt);
    // distance is the integral of speed (exact within a phase, a*dt/4 across a kink)
    EXPECT_NEAR((p.distance(t + dt) - p.distance(t)) / dt, 0.5 * (v + p.speed(t + dt)), 1e-3);
  }
  return w;
}

TEST(SpeedProfile, TrapezoidFromRestToRest) {
  const auto p = SpeedProfile::plan(100, 0, 5, 0, 1.5);
  EXPECT_NEAR(p.distance(p.duration()), 100, 1e-9);
  EXPECT_NEAR(p.speed(p.duration()), 0, 1e-12);
  // 5/1.5 s up, 5/1.5 s down, the rest at 5 m/s.
  const double ramp = 5 / 1.5;
  EXPECT_NEAR(p.duration(), 2 * ramp + (100 - 5 * ramp) / 5, 1e-9);
  const Walk w = walk(p);
  EXPECT_NEAR(w.max_speed, 5, 1e-9);
  EXPECT_LE(w.max_accel, 1.5 + 1e-6);
  EXPECT_DOUBLE_EQ(p.distance(p.duration() + 10), 100);  // a stop stays stopped
}

TEST(SpeedProfile, ShortLegIsTriangular) {
  const auto p = SpeedProfile::plan(2, 0, 5, 0, 1.0);
  // Peak sqrt(a L) = sqrt(2) < 5.
  const Walk w = walk(p);
  EXPECT_NEAR(w.max_speed, std::sqrt(2.0), 1e-3);
  EXPECT_NEAR(p.duration(), 2 * std::sqrt(2.0), 1e-9);
  EXPECT_NEAR(p.distance(p.duration()), 2, 1e-9);
}

TEST(SpeedProfile, PassByKeepsGoingAtExitSpeed) {
  const auto p = SpeedProfile::plan(50, 2, 6, 6, 1.5);
  EXPECT_DOUBLE_EQ(p.exit_speed(), 6);
  EXPECT_NEAR(p.distance(p.duration()), 50, 1e-9);
  EXPECT_NEAR(p.distance(p.duration() + 2), 62, 1e-9);
  EXPECT_NEAR(walk(p).max_speed, 6, 1e-9);
}

TEST(SpeedProfile, TooShortToReachExitSpeedAcceleratesThroughout) {
  const auto p = SpeedProfile::plan(1, 0, 6, 6, 2);
  EXPECT_NEAR(p.exit_speed(), 2, 1e-9);  // sqrt(2 a L)
  EXPECT_NEAR(p.distance(p.duration()), 1, 1e-9);
}

TEST(SpeedProfile, EnteringFasterThanCruiseBrakesToCruise) {
  const auto p = SpeedProfile::plan(100, 8, 4, 0, 1);
  EXPECT_DOUBLE_EQ(p.speed(0), 8);
  EXPECT_NEAR(p.speed(4), 4, 1e-9);
  EXPECT_LE(walk(p).max_accel, 1 + 1e-6);
  EXPECT_NEAR(p.distance(p.duration()), 100, 1e-9);
}

TEST(SpeedProfile, TooFastToStopBrakesHarderWithoutOvershoot) {
  const auto p = SpeedProfile::plan(2, 6, 6, 0, 1);  // needs 18 m at 1 m/s^2
  EXPECT_NEAR(p.distance(p.duration()), 2, 1e-9);
  EXPECT_NEAR(p.speed(p.duration()), 0, 1e-12);
  for (double t = 0; t < p.duration() + 1; t += 0.01) EXPECT_LE(p.distance(t), 2 + 1e-9);
}

TEST(SpeedProfile, ZeroLength) {
  const auto p = SpeedProfile::plan(0, 0, 5, 0, 1);
  EXPECT_DOUBLE_EQ(p.duration(), 0);
  EXPECT_DOUBLE_EQ(p.distance(3), 0);
}

}  // namespace
}  // namespace fms::flight
