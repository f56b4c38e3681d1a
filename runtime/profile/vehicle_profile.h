// The vehicle profile: the flight envelope the compiler checks missions against and the
// flight modes shape their references with. docs/vehicle-profile.md documents the JSON form.
#pragma once

#include <string>

#include "result/result.h"

namespace fms::profile {

// A horizontal box in the local NED frame, metres; altitude limits are floor/ceiling.
struct Geofence {
  double x_min_m = -500, x_max_m = 500;  // north
  double y_min_m = -500, y_max_m = 500;  // east
};

// Where the local NED origin lies on the Earth: WGS84 latitude and longitude, altitude above
// mean sea level. Mission exchange (.plan / QGC WPL, docs/mission-exchange.md) anchors the
// local frame here; the default is PX4's simulation home, so that exported files open near it.
struct Home {
  double lat_deg = 47.397742;
  double lon_deg = 8.545594;
  double alt_m = 488.0;  // AMSL
};

struct VehicleProfile {
  std::string name = "default: small helicopter, X-Cell .60 class";
  double cruise_speed_mps = 5.0;  // FlyTo / MoveTo / BankToTurn speed when none is given
  double max_speed_mps = 10.0;
  double max_climb_rate_mps = 1.5;
  double max_descent_rate_mps = 1.0;
  double max_accel_mps2 = 1.5;
  double max_bank_deg = 30.0;
  double max_yaw_rate_deg_s = 45.0;
  double floor_m = 2.0;              // lowest altitude (-z) allowed in flight
  double ceiling_m = 120.0;          // highest altitude allowed
  double acceptance_radius_m = 0.5;  // stop-over reached within this distance ...
  double stop_speed_mps = 0.3;       // ... and below this speed
  double pass_radius_m = 3.0;        // pass-by switches to the next leg within this distance
  // The verdict's limit on the cross-track error, the horizontal distance of the flown track
  // from the waypoint polyline (report: a completed flight beyond it "deviated"). The planned
  // reference stays within pass_radius_m of the polyline (a pass-by's turn passes within
  // pass_radius_m - 0.5 m of its waypoint, nearer still to its legs), and the tracker adds its
  // error: under 0.5 m in calm air, 0.23-0.33 m on every mission in 10 m/s with 2 m/s gusts,
  // at most 0.68 m in a completed flight beyond the wind limit (12 + 3 m/s; docs/nmpc.md,
  // "Flying in wind, measured"). So the default is pass_radius_m plus kCrossTrackAllowanceM,
  // 2 m (three times the worst tracking error measured): 5 m; a profile file that sets
  // pass_radius_m alone gets its pass radius plus 2 m. It flags a plan that is broken (a
  // reference tens of metres off), not the tracker's ordinary error in gusts.
  double cross_track_tolerance_m = 5.0;
  double default_turn_radius_m = 15.0;
  // Strongest wind (steady plus gusts, m/s) the vehicle is flown in: 10 m/s (about 20 kn),
  // the usual limit for a small helicopter of this class (REFERENCES.md, unverified) and the
  // wind the tracker is tested in (issue 15).
  double max_wind_mps = 10.0;
  Geofence geofence;
  Home home;

  double max_bank_rad() const;
  // The tightest coordinated-turn radius at speed v: v^2 / (g tan(max bank)).
  double min_turn_radius_m(double speed_mps) const;
  // BankToTurn's radius when the mission gives none: the default, or 1.25x the minimum at v.
  double default_radius_m(double speed_mps) const;
  // The flight modes' kinematics, which the compiler's checks follow too:
  // the speed of a straight leg whose unit direction has NED z component dir_z, within the
  // climb and descent rates;
  double leg_speed_mps(double dir_z, double speed_mps) const;
  // how long a mode that starts while the vehicle moves takes to blend out the part e0 of the
  // velocity not along its leg, max(1 s, 4 |e0| / (0.8 a)): 0.8 a is the blend's share of the
  // acceleration budget, the leg's speed profile keeps 0.6 a;
  double entry_blend_s(double e0_mps) const;
};

// Parses a profile from JSON text; every key is optional and defaults as above (but
// cross_track_tolerance_m follows the file's pass_radius_m). Unknown keys, wrong types and
// inconsistent limits are errors.
// A refusal's text is "<file>: <what is wrong>" ("<file>:<line>:<col>: invalid JSON"); a file
// that cannot be read is an I/O error (ErrorKind::kIo, "cannot read PATH: REASON").
Result<VehicleProfile> parse_profile(const std::string& json_text, const std::string& file_label);
Result<VehicleProfile> load_profile(const std::string& path);

inline constexpr double kGravityMps2 = 9.80665;
// cross_track_tolerance_m when a profile file does not give it: pass_radius_m plus this.
inline constexpr double kCrossTrackAllowanceM = 2.0;

}  // namespace fms::profile
