// The geodetic frame: metres to degrees and back, against figures worked out by hand.
#include <gtest/gtest.h>

#include <cmath>

#include "compiler/exchange/geodetic.h"

namespace {

using fms::exchange::GeodeticFrame;

TEST(Geodetic, RoundTripsToTheMicrometreAcrossTheFence) {
  const GeodeticFrame g(fms::profile::Home{47.397742, 8.545594, 488});
  for (double x : {-5000.0, -500.0, 0.0, 12.5, 500.0, 5000.0}) {
    for (double y : {-5000.0, -37.0, 0.0, 500.0, 5000.0}) {
      const auto ll = g.to_geodetic(x, y);
      double bx = 0, by = 0;
      g.to_local(ll.lat_deg, ll.lon_deg, bx, by);
      EXPECT_NEAR(bx, x, 1e-6);
      EXPECT_NEAR(by, y, 1e-6);
    }
  }
}

TEST(Geodetic, DistancesMatchTheEllipsoid) {
  // At 47.4 deg north a degree of latitude is about 111.2 km and one of longitude
  // 111.32 km * cos(47.4 deg) = 75.4 km (WGS84 meridian and parallel arcs).
  const GeodeticFrame g(fms::profile::Home{47.4, 8.5, 400});
  double x = 0, y = 0;
  g.to_local(47.401, 8.5, x, y);
  EXPECT_NEAR(x, 111.2, 0.3);
  EXPECT_NEAR(y, 0, 1e-6);
  g.to_local(47.4, 8.501, x, y);
  EXPECT_NEAR(y, 75.4, 0.3);
  // The home itself is the origin.
  g.to_local(47.4, 8.5, x, y);
  EXPECT_NEAR(x, 0, 1e-9);
  EXPECT_NEAR(y, 0, 1e-9);
  // South and west are negative.
  const auto ll = g.to_geodetic(-100, -100);
  EXPECT_LT(ll.lat_deg, 47.4);
  EXPECT_LT(ll.lon_deg, 8.5);
}

}  // namespace
