// How closely a flown track followed its waypoints: per waypoint the closest approach, and the
// largest horizontal distance from the waypoint polyline (the cross-track error). A pure
// function of the track and the waypoint list, so any report (fms fly --json, a benchmark, a
// test) computes the same numbers; and the verdict on those numbers against the vehicle
// profile's tolerances (judge_track), which every report and the console share.
#pragma once

#include <cstddef>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "profile/vehicle_profile.h"

namespace fms::path {

struct TrackSample {
  double t = 0;                                        // s
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // NED m, as flown
};

// One waypoint: the goal of one flight mode, in the order flown, with the time the mode ran.
struct TrackWaypoint {
  Eigen::Vector3d at = Eigen::Vector3d::Zero();
  double t_start = 0, t_end = 0;  // s; t_end < t_start: still running when the track ended
  // The leg into this waypoint is a straight line (false for a BankToTurn's arc: its samples
  // and the chord into its end are left out of the cross-track error).
  bool straight = true;
  // Judged by the verdict: false for a waypoint the mission dropped rather than missed (its
  // mode was cut short by a replace-the-rest command or an abort).
  bool judged = true;
};

struct WaypointApproach {
  // 3-D distance at the closest approach; infinity when no sample fell in its window
  double closest_m = 0;
  double t = 0;  // when
};

struct TrackMetrics {
  // Per waypoint, the closest approach while its mode or the next one ran (the earliest of
  // the samples within a nanometre of it).
  std::vector<WaypointApproach> waypoints;
  // The largest horizontal distance of a sample from the polyline (the track's first sample,
  // then the waypoints), each sample measured against the legs into, out of and before its
  // mode's waypoint; 0 when no sample could be measured.
  double max_cross_track_m = 0;
  double max_cross_track_t = 0;
  // The worst sample (the earliest of those within a nanometre of the largest): where it was
  // and whose mode was running then; set when any sample was measured.
  bool cross_track_measured = false;
  Eigen::Vector3d max_cross_track_at = Eigen::Vector3d::Zero();  // NED m
  std::size_t max_cross_track_mode = 0;                          // index into the waypoints
};

TrackMetrics track_metrics(const std::vector<TrackSample>& track,
                           const std::vector<TrackWaypoint>& waypoints);

// The verdict on a flight that completed its mission: did it fly the plan?
// - Every judged waypoint must be passed within the profile's pass_radius_m (its closest
//   approach). A pass-by's planned turn passes within pass_radius_m - 0.5 m of it, a stop-over's
//   completion test holds it to acceptance_radius_m, smaller still (a stop-over that cannot
//   reach it times out: a failsafe, not a deviation), so one tolerance serves both.
// - The cross-track error must stay within cross_track_tolerance_m.
// Equal to a tolerance is within it. A waypoint never approached (no sample in its window) is
// not judged.
struct TrackVerdict {
  std::optional<std::size_t> worst_waypoint;  // the judged waypoint missed by most, if any
  double worst_miss_m = 0;                    // its closest approach
  double waypoint_tolerance_m = 0;            // profile.pass_radius_m
  double cross_track_tolerance_m = 0;         // profile.cross_track_tolerance_m
  bool waypoint_missed = false;               // worst_miss_m > waypoint_tolerance_m
  bool off_track = false;                     // metrics.max_cross_track_m > cross_track_tolerance_m
  bool deviated() const { return waypoint_missed || off_track; }
};

TrackVerdict judge_track(const TrackMetrics& metrics, const std::vector<TrackWaypoint>& waypoints,
                         const profile::VehicleProfile& profile);

}  // namespace fms::path
