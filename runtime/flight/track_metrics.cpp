#include "flight/track_metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace fms::path {
namespace {

double horizontal_distance_to_segment(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                      const Eigen::Vector3d& b) {
  const Eigen::Vector2d ab = (b - a).head<2>(), ap = (p - a).head<2>();
  const double len2 = ab.squaredNorm();
  const double u = len2 > 1e-18 ? std::clamp(ap.dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (ap - u * ab).norm();
}

// Distances within a nanometre of each other are a tie, which the earliest sample wins: the
// worst point and its time do not depend on the last bits of a computation.
constexpr double kTieM = 1e-9;

}  // namespace

TrackMetrics track_metrics(const std::vector<TrackSample>& track,
                           const std::vector<TrackWaypoint>& waypoints) {
  TrackMetrics m;
  const double inf = std::numeric_limits<double>::infinity();
  m.waypoints.assign(waypoints.size(), {inf, 0});
  if (track.empty() || waypoints.empty()) return m;
  auto end_of = [&](std::size_t i) {
    return waypoints[i].t_end < waypoints[i].t_start ? inf : waypoints[i].t_end;
  };
  // Polyline vertex k: the track's first sample for k = 0, waypoint k - 1 after it.
  auto vertex = [&](std::size_t k) -> const Eigen::Vector3d& {
    return k == 0 ? track.front().position : waypoints[k - 1].at;
  };
  std::size_t mode = 0;
  for (const TrackSample& s : track) {
    while (mode + 1 < waypoints.size() && s.t >= waypoints[mode + 1].t_start) ++mode;
    if (s.t < waypoints[mode].t_start) continue;  // before the first mode started
    // Closest approach: to this mode's waypoint and, during it, to the previous one.
    for (std::size_t i : {mode, mode == 0 ? mode : mode - 1}) {
      const double d = (s.position - waypoints[i].at).norm();
      if (d < m.waypoints[i].closest_m - kTieM) m.waypoints[i] = {d, s.t};
    }
    if (!waypoints[mode].straight || s.t > end_of(mode)) continue;
    // Segment k + 1 runs from vertex k to vertex k + 1 (waypoint k): the leg of mode k.
    double d = inf;
    for (std::size_t k = mode == 0 ? 0 : mode - 1; k <= mode + 1 && k < waypoints.size(); ++k) {
      if (waypoints[k].straight) {
        d = std::min(d, horizontal_distance_to_segment(s.position, vertex(k), vertex(k + 1)));
      }
    }
    if (d < inf && (!m.cross_track_measured || d > m.max_cross_track_m + kTieM)) {
      m.cross_track_measured = true;
      m.max_cross_track_m = d;
      m.max_cross_track_t = s.t;
      m.max_cross_track_at = s.position;
      m.max_cross_track_mode = mode;
    }
  }
  return m;
}

TrackVerdict judge_track(const TrackMetrics& metrics, const std::vector<TrackWaypoint>& waypoints,
                         const profile::VehicleProfile& profile) {
  TrackVerdict v;
  v.waypoint_tolerance_m = profile.pass_radius_m;
  v.cross_track_tolerance_m = profile.cross_track_tolerance_m;
  for (std::size_t k = 0; k < waypoints.size() && k < metrics.waypoints.size(); ++k) {
    const double d = metrics.waypoints[k].closest_m;
    if (!waypoints[k].judged || !std::isfinite(d)) continue;
    if (!v.worst_waypoint || d > v.worst_miss_m) {
      v.worst_waypoint = k;
      v.worst_miss_m = d;
    }
  }
  v.waypoint_missed = v.worst_waypoint && v.worst_miss_m > v.waypoint_tolerance_m;
  v.off_track = metrics.max_cross_track_m > v.cross_track_tolerance_m;
  return v;
}

}  // namespace fms::path
