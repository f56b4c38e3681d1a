// track_metrics: the closest approach per waypoint and the cross-track error from the waypoint
// polyline, on hand-made tracks with known answers.
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "flight/track_metrics.h"

namespace fms::path {
namespace {

using Eigen::Vector3d;

TEST(TrackMetrics, OvershootPastACornerIsTheCrossTrackError) {
  // (0,0) -> (30,0) -> (30,8): the track overshoots to x = 34 before turning.
  std::vector<TrackSample> track;
  double t = 0;
  for (double x = 0; x <= 34; x += 0.5) track.push_back({t += 0.1, {x, 0, -10}});
  for (double y = 0; y <= 8; y += 0.5) track.push_back({t += 0.1, {34 - y / 2, y, -10}});
  const std::vector<TrackWaypoint> wps = {{{30, 0, -10}, 0, 6.95, true},
                                          {{30, 8, -10}, 6.95, t, true}};
  const TrackMetrics m = track_metrics(track, wps);
  ASSERT_EQ(m.waypoints.size(), 2u);
  EXPECT_NEAR(m.waypoints[0].closest_m, 0, 1e-9);  // it flew through (30, 0)
  EXPECT_NEAR(m.waypoints[1].closest_m, 0, 1e-9);  // and ended at (30, 8)
  EXPECT_NEAR(m.max_cross_track_m, 4, 1e-9);       // (34, 0) is 4 m from both legs
  EXPECT_NEAR(m.max_cross_track_t, 6.9, 1e-9);     // first there at sample 69
}

TEST(TrackMetrics, CuttingACornerShowsInTheClosestApproach) {
  std::vector<TrackSample> track = {
      {0, {0, 0, 0}}, {1, {9, 0, 0}}, {2, {10, 1, 0}}, {3, {10, 10, 0}}};
  const std::vector<TrackWaypoint> wps = {{{10, 0, 0}, 0, 1.5, true}, {{10, 10, 0}, 1.5, 3, true}};
  const TrackMetrics m = track_metrics(track, wps);
  EXPECT_NEAR(m.waypoints[0].closest_m, 1, 1e-9);
  EXPECT_NEAR(m.max_cross_track_m, 0, 1e-9);  // every sample lies on a leg
}

TEST(TrackMetrics, ArcsAreLeftOutAndUnreachedWaypointsAreInfinite) {
  std::vector<TrackSample> track = {{0, {0, 0, 0}}, {1, {5, 5, 0}}, {2, {10, 0, 0}}};
  const std::vector<TrackWaypoint> wps = {{{10, 0, 0}, 0, 2, false}, {{50, 0, 0}, 5, -1, true}};
  const TrackMetrics m = track_metrics(track, wps);
  EXPECT_EQ(m.max_cross_track_m, 0);  // the 5 m bulge is an arc, not a cross-track error
  EXPECT_EQ(m.waypoints[1].closest_m, std::numeric_limits<double>::infinity());
  EXPECT_TRUE(track_metrics({}, wps).waypoints.size() == 2);
}

}  // namespace
}  // namespace fms::path
