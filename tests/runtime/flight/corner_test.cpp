// The pass-by corner geometry (flight/corner.h): a fillet tangent to both legs, radius from the
// speed and g tan(bank), tightened and slowed to pass within the pass distance, fitted on the
// legs; the degenerate corners (straight on, a stop, a U-turn); its extent for the geofence.
#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "flight/corner.h"

namespace fms::path {
namespace {

using Eigen::Vector3d;
constexpr double kPi = std::numbers::pi;

const profile::VehicleProfile kProfile;
const CornerLimits kLimits = corner_limits(kProfile);

CornerLegs legs(Vector3d from, Vector3d w, Vector3d to, double v = 5, bool stop = false) {
  CornerLegs l;
  l.from = from;
  l.waypoint = w;
  l.to = to;
  l.v_in = l.v_out = v;
  l.stop_at_end = stop;
  return l;
}

// The arc, sampled: on its circle, tangent to both legs at its ends, continuous.
void expect_fillet(const Corner& c) {
  EXPECT_NEAR((c.point(0) - c.entry).norm(), 0, 1e-9);
  EXPECT_NEAR((c.point(c.length()) - c.exit).norm(), 0, 1e-9);
  EXPECT_NEAR((c.tangent(0) - c.d_in).norm(), 0, 1e-9);
  EXPECT_NEAR((c.tangent(c.length()) - c.d_out).norm(), 0, 1e-9);
  for (int k = 0; k <= 100; ++k) {
    const double s = c.length() * k / 100;
    EXPECT_NEAR((c.point(s) - c.center).norm(), c.radius, 1e-9);
    EXPECT_NEAR(c.tangent(s).norm(), 1, 1e-9);
    EXPECT_NEAR(c.tangent(s).dot(c.point(s) - c.center), 0, 1e-9);  // tangent to the circle
  }
}

TEST(Corner, RightAngleAtCruiseSpeedUsesTheBankLimitedRadius) {
  const Corner c = plan_corner(legs({0, 0, -10}, {40, 0, -10}, {40, 40, -10}), kLimits);
  const double r = 25 / (profile::kGravityMps2 * std::tan(30 * kPi / 180));  // 4.41 m
  EXPECT_NEAR(c.radius, r, 1e-9);
  EXPECT_NEAR(c.angle, kPi / 2, 1e-12);
  EXPECT_NEAR(c.speed, 5, 1e-12);  // no slowing: it passes 1.83 m from the waypoint
  EXPECT_NEAR(c.tangent_m, r, 1e-9);
  EXPECT_NEAR((c.entry - Vector3d(40 - r, 0, -10)).norm(), 0, 1e-9);
  EXPECT_NEAR((c.exit - Vector3d(40, r, -10)).norm(), 0, 1e-9);
  EXPECT_NEAR(c.pass_distance(), r * (std::sqrt(2) - 1), 1e-9);
  expect_fillet(c);
  // Lateral acceleration v^2/R is exactly g tan(30 deg).
  EXPECT_NEAR(c.speed * c.speed / c.radius, kLimits.lateral_accel_mps2, 1e-9);
}

TEST(Corner, SharpCornerIsTightenedAndSlowedToPassWithinThePassDistance) {
  // 150 deg heading change: at 5 m/s the bank-limited turn would pass 12.6 m out.
  const double a = 150 * kPi / 180;
  const Vector3d w(40, 0, -10);
  const Vector3d to = w + 40 * Vector3d(std::cos(a), std::sin(a), 0);
  const Corner c = plan_corner(legs({0, 0, -10}, w, to), kLimits);
  EXPECT_NEAR(c.angle, a, 1e-9);
  EXPECT_NEAR(c.pass_distance(), kLimits.pass_m, 1e-9);
  EXPECT_NEAR(kLimits.pass_m, kProfile.pass_radius_m - kTrackingMarginM, 1e-12);
  EXPECT_LT(c.speed, 5);
  EXPECT_NEAR(c.speed, std::sqrt(kLimits.lateral_accel_mps2 * c.radius), 1e-9);
  expect_fillet(c);
  // Its middle is its closest approach to the waypoint.
  double closest = 1e9;
  for (int k = 0; k <= 1000; ++k)
    closest = std::min(closest, (c.point(c.length() * k / 1000) - w).norm());
  EXPECT_NEAR(closest, kLimits.pass_m, 1e-6);
}

TEST(Corner, UTurnReversesAtThePassDistanceShortOfTheWaypoint) {
  const Corner c = plan_corner(legs({0, 0, -10}, {40, 0, -10}, {0, 0, -10}), kLimits);
  EXPECT_NEAR(c.angle, kPi, 1e-9);
  EXPECT_EQ(c.radius, 0);
  EXPECT_EQ(c.speed, 0);
  EXPECT_NEAR((c.entry - Vector3d(40 - kLimits.pass_m, 0, -10)).norm(), 0, 1e-6);
  EXPECT_NEAR((c.exit - c.entry).norm(), 0, 1e-6);
  EXPECT_NEAR(c.max_x(), 40 - kLimits.pass_m, 1e-6);
}

TEST(Corner, StraightOnIsNoCornerAndAZeroLengthLegOutIsAStop) {
  const Corner s = plan_corner(legs({0, 0, -10}, {40, 0, -10}, {80, 0, -10}, 5), kLimits);
  EXPECT_EQ(s.radius, 0);
  EXPECT_EQ(s.speed, 5);
  EXPECT_EQ(s.entry, Vector3d(40, 0, -10));
  CornerLegs slower = legs({0, 0, -10}, {40, 0, -10}, {80, 0, -10}, 5);
  slower.v_out = 3;
  EXPECT_EQ(plan_corner(slower, kLimits).speed, 3);  // the slower leg sets the pace
  const Corner stop = plan_corner(legs({0, 0, -10}, {40, 0, -10}, {40, 0.01, -10}), kLimits);
  EXPECT_EQ(stop.speed, 0);
  EXPECT_EQ(stop.entry, Vector3d(40, 0, -10));
}

TEST(Corner, FitsOnHalfOfEachLeg) {
  // A 4 m leg out: the 90 deg turn at 5 m/s would need 4.4 m of it; it gets 2 m.
  const Corner c = plan_corner(legs({0, 0, -10}, {40, 0, -10}, {40, 4, -10}), kLimits);
  EXPECT_NEAR(c.tangent_m, 2, 1e-9);
  EXPECT_NEAR(c.radius, 2, 1e-9);
  EXPECT_NEAR(c.speed, std::sqrt(kLimits.lateral_accel_mps2 * 2), 1e-9);
  expect_fillet(c);
}

TEST(Corner, IntoAStopTheTurnIsSlowEnoughToBrakeOnTheLegOut) {
  const Corner c = plan_corner(legs({0, 0, -10}, {40, 0, -10}, {40, 6, -10}, 5, true), kLimits);
  EXPECT_LE(c.speed * c.speed, 2 * kProfile.max_accel_mps2 * (6 - c.tangent_m) + 1e-9);
}

TEST(Corner, ClimbingCornerKeepsTheVerticalRateAlongTheArc) {
  // Both legs climb at the climb-rate limit; the arc between them would climb faster.
  const Vector3d w(20, 0, -20);
  CornerLegs l = legs({0, 0, -10}, w, {20, 20, -30});
  const Vector3d d = Vector3d(20, 0, -10).normalized();
  l.v_in = l.v_out = kProfile.leg_speed_mps(d.z(), 5);
  const Corner c = plan_corner(l, kLimits);
  expect_fillet(c);
  for (int k = 0; k <= 100; ++k) {
    const double climb = -c.tangent(c.length() * k / 100).z() * c.speed;
    EXPECT_LE(climb, kProfile.max_climb_rate_mps + 1e-9);
  }
  EXPECT_LT(c.speed, l.v_in);
}

TEST(Corner, ExtentIsTheArcsBoundingBox) {
  for (double deg : {30.0, 90.0, 120.0, 170.0}) {
    const double a = deg * kPi / 180;
    const Vector3d w(10, -5, -10);
    const Vector3d to = w + 30 * Vector3d(std::cos(a), std::sin(a), 0);
    const Corner c = plan_corner(legs({-30, -5, -10}, w, to, 6), kLimits);
    double lo_x = 1e9, hi_x = -1e9, lo_y = 1e9, hi_y = -1e9;
    for (int k = 0; k <= 20000; ++k) {
      const Vector3d p = c.point(c.length() * k / 20000);
      lo_x = std::min(lo_x, p.x());
      hi_x = std::max(hi_x, p.x());
      lo_y = std::min(lo_y, p.y());
      hi_y = std::max(hi_y, p.y());
    }
    EXPECT_NEAR(c.min_x(), lo_x, 1e-6) << deg;
    EXPECT_NEAR(c.max_x(), hi_x, 1e-6) << deg;
    EXPECT_NEAR(c.min_y(), lo_y, 1e-6) << deg;
    EXPECT_NEAR(c.max_y(), hi_y, 1e-6) << deg;
  }
}

TEST(Corner, BeyondTheArcThePointRunsOnAlongTheLegOut) {
  const Corner c = plan_corner(legs({0, 0, -10}, {40, 0, -10}, {40, 40, -10}), kLimits);
  EXPECT_NEAR((c.point(c.length() + 3) - (c.exit + 3 * c.d_out)).norm(), 0, 1e-12);
  EXPECT_NEAR((c.point(-2) - (c.entry - 2 * c.d_in)).norm(), 0, 1e-12);
}

}  // namespace
}  // namespace fms::path
