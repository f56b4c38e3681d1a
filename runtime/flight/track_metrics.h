// How closely a flown track followed its waypoints: per waypoint the closest approach, and the
// largest horizontal distance from the waypoint polyline (the cross-track error). A pure
// function of the track and the waypoint list, so any report (fms fly --json, a benchmark, a
// test) computes the same numbers.
#pragma once

#include <vector>

#include <Eigen/Core>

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
};

struct WaypointApproach {
  // 3-D distance at the closest approach; infinity when no sample fell in its window
  double closest_m = 0;
  double t = 0;  // when
};

struct TrackMetrics {
  // Per waypoint, the closest approach while its mode or the next one ran.
  std::vector<WaypointApproach> waypoints;
  // The largest horizontal distance of a sample from the polyline (the track's first sample,
  // then the waypoints), each sample measured against the legs into, out of and before its
  // mode's waypoint; 0 when no sample could be measured.
  double max_cross_track_m = 0;
  double max_cross_track_t = 0;
};

TrackMetrics track_metrics(const std::vector<TrackSample>& track,
                           const std::vector<TrackWaypoint>& waypoints);

}  // namespace fms::path
