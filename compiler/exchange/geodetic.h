// The geodetic frame: local NED metres <-> WGS84 latitude/longitude, through GeographicLib's
// LocalCartesian tangent plane at the home position.
//
// x, y are the north and east tangent-plane coordinates of the point at the home's height above
// the ellipsoid (so a level leg stays level: the Earth's curvature goes into neither x nor y nor
// the altitude); z is minus the altitude above home. The geoid's separation is ignored: home's
// AMSL altitude is used as its ellipsoidal height, a scale error below 1e-5.
#pragma once

#include <GeographicLib/LocalCartesian.hpp>

#include "profile/vehicle_profile.h"

namespace fms::exchange {

struct LatLon {
  double lat_deg = 0, lon_deg = 0;
};

class GeodeticFrame {
 public:
  explicit GeodeticFrame(const profile::Home& home);
  // North and east metres of a latitude/longitude.
  void to_local(double lat_deg, double lon_deg, double& x_north, double& y_east) const;
  // The latitude/longitude whose to_local is (x, y), to better than a micrometre.
  LatLon to_geodetic(double x_north, double y_east) const;
  const profile::Home& home() const { return home_; }

 private:
  profile::Home home_;
  GeographicLib::LocalCartesian frame_;
};

}  // namespace fms::exchange
