// Local NED metres to WGS84 latitude, longitude and altitude, for the exports of the flown
// track. The same frame as mission exchange's (compiler/exchange/geodetic.h, private to that
// library): GeographicLib's LocalCartesian tangent plane at the origin, x and y the tangent-plane
// coordinates of the point at the origin's height (a level leg stays level), and the altitude the
// origin's plus the height above it. report_test checks that the two agree.
#pragma once

#include <cmath>

#include <Eigen/Core>
#include <GeographicLib/LocalCartesian.hpp>

#include "profile/vehicle_profile.h"

namespace fms::report {

struct GeoPoint {
  double lat_deg = 0, lon_deg = 0, alt_m = 0;
};

class GeoFrame {
 public:
  explicit GeoFrame(const profile::Home& origin)
      : origin_(origin), frame_(origin.lat_deg, origin.lon_deg, origin.alt_m) {}

  GeoPoint to_geodetic(const Eigen::Vector3d& ned) const {
    // The tangent-plane height u at which (east, north, u) lies at the origin's height above the
    // ellipsoid; a few corrections converge (dh/du is about 1).
    GeoPoint out;
    double u = 0;
    for (int i = 0; i < 8; ++i) {
      double h = 0;
      frame_.Reverse(ned.y(), ned.x(), u, out.lat_deg, out.lon_deg, h);
      const double dh = h - origin_.alt_m;
      if (std::abs(dh) < 1e-9) break;
      u -= dh;
    }
    out.alt_m = origin_.alt_m - ned.z();
    return out;
  }

 private:
  profile::Home origin_;
  GeographicLib::LocalCartesian frame_;
};

}  // namespace fms::report
