// A pass-by corner flown as a planned turn: a circular fillet tangent to the leg into the
// waypoint and the leg out of it, with its radius from the speed and the lateral limit
// g tan(max bank), made tighter (and flown slower) where it would pass farther than
// kCornerPassM(profile) from the waypoint or would not fit on the legs. The flight modes fly this
// geometry and the compiler checks it against the geofence, so the two cannot disagree
// (docs/flight-modes.md, "Pass-by corners").
#pragma once

#include <limits>

#include <Eigen/Core>

#include "profile/vehicle_profile.h"

namespace fms::path {

// The tracker's share of the pass radius: the planned turn passes at most pass_radius_m minus
// this from the waypoint, so the flown one stays inside pass_radius_m.
inline constexpr double kTrackingMarginM = 0.5;
// A leg shorter than this has no direction: a corner into it is a stop at the waypoint.
inline constexpr double kMinLegM = 0.05;

// The two legs meeting at a pass-by waypoint.
struct CornerLegs {
  Eigen::Vector3d from = Eigen::Vector3d::Zero();      // start of the leg into the waypoint
  Eigen::Vector3d waypoint = Eigen::Vector3d::Zero();  // the pass-by waypoint
  Eigen::Vector3d to = Eigen::Vector3d::Zero();        // end of the leg out of it
  double v_in = 0, v_out = 0;  // the legs' cruise speeds, already within the climb/descent rates
  bool stop_at_end = false;    // the leg out comes to rest at `to` (stop-over, MoveTo, Hover)
  // The leg out ends in another pass-by corner. What that one turns into is not known yet, and
  // it may reverse (a U-turn, speed 0) as early as the leg's middle, so this corner leaves at a
  // speed the vehicle can brake from to rest on the first half of the leg out.
  bool corner_at_end = false;
  // The turn starts at most this far before the waypoint: where the vehicle is when the turn is
  // planned (a hand-over a tick past the previous corner, a resume), so it never lies behind.
  double max_tangent_m = std::numeric_limits<double>::infinity();
  // Turn angle below which the legs count as one straight line (no arc, no slowing).
  double straight_rad = 1e-6;
};

struct Corner {
  Eigen::Vector3d d_in = Eigen::Vector3d::UnitX();   // unit direction of the leg in
  Eigen::Vector3d d_out = Eigen::Vector3d::UnitX();  // ... and out
  Eigen::Vector3d entry = Eigen::Vector3d::Zero();   // tangent point on the leg in
  Eigen::Vector3d exit = Eigen::Vector3d::Zero();    // tangent point on the leg out
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  // of the arc
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();  // unit, from entry towards the center
  double angle = 0;                                  // heading change, 0..pi (rad)
  double radius = 0;     // 0: no arc (straight on, a stop, or a U-turn reversing in place)
  double speed = 0;      // along the arc; the leg in brakes to it by `entry`
  double tangent_m = 0;  // |entry - waypoint| = |exit - waypoint|
  double length() const { return radius * angle; }
  // The point and unit tangent at arc length s from the entry; before 0 on the leg in, past
  // the arc on along the leg out (so a reference can run on past the corner).
  Eigen::Vector3d point(double s) const;
  Eigen::Vector3d tangent(double s) const;
  // Largest distance of the arc from the waypoint (at its middle).
  double pass_distance() const;
  // The arc's horizontal extent (it lies in the box of these; ends included).
  double min_x() const { return extent(0, -1); }
  double max_x() const { return extent(0, 1); }
  double min_y() const { return extent(1, -1); }
  double max_y() const { return extent(1, 1); }

 private:
  double extent(int axis, double sign) const;
};

// The limits the turn is planned within, from the profile.
struct CornerLimits {
  double lateral_accel_mps2 = 0;  // g tan(max bank)
  double accel_mps2 = 0;          // braking after the corner into a stop
  double pass_m = 0;              // pass_radius_m - kTrackingMarginM
  double climb_rate_mps = 0, descent_rate_mps = 0;
};
CornerLimits corner_limits(const profile::VehicleProfile& profile);

// The fillet: it starts at most half of each leg from the waypoint (the other half belongs to
// the corner at the leg's other end) and at most legs.max_tangent_m, passes at most
// limits.pass_m from it, is flown at min(v_in, v_out, sqrt(a_lat R)) and slower where the
// vertical rate along the arc, braking to a stop on the leg out, or braking to rest on the first
// half of a leg out that ends in another corner demands; where the lateral limit and a braking
// limit meet, the fillet is made as tight as gives the most speed. A U-turn reverses at pass_m
// short of the waypoint; a zero-length leg out stops at the waypoint.
Corner plan_corner(const CornerLegs& legs, const CornerLimits& limits);

}  // namespace fms::path
