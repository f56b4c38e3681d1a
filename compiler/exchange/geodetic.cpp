#include "compiler/exchange/geodetic.h"

#include <cmath>

namespace fms::exchange {

GeodeticFrame::GeodeticFrame(const profile::Home& home)
    : home_(home), frame_(home.lat_deg, home.lon_deg, home.alt_m) {}

void GeodeticFrame::to_local(double lat_deg, double lon_deg, double& x_north,
                             double& y_east) const {
  double up = 0;
  frame_.Forward(lat_deg, lon_deg, home_.alt_m, y_east, x_north, up);
}

LatLon GeodeticFrame::to_geodetic(double x_north, double y_east) const {
  // Find the tangent-plane height u at which the point (y, x, u) lies at home's height above the
  // ellipsoid; then its latitude/longitude is what to_local inverts. dh/du is ~1, so a few
  // corrections converge (the error shrinks by about distance / Earth radius each time).
  LatLon out;
  double u = 0;
  for (int i = 0; i < 8; ++i) {
    double h = 0;
    frame_.Reverse(y_east, x_north, u, out.lat_deg, out.lon_deg, h);
    const double dh = h - home_.alt_m;
    if (std::fabs(dh) < 1e-9) break;
    u -= dh;
  }
  return out;
}

}  // namespace fms::exchange
