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

// Samples that tie within a nanometre: the earliest is the worst (or closest), whatever the
// last bits of the distances.
TEST(TrackMetrics, TiesGoToTheEarliestSample) {
  const std::vector<TrackSample> track = {
      {0, {0, 0, 0}}, {1, {5, 1, 0}}, {2, {6, 1 + 1e-12, 0}}, {3, {10, 1e-12, 0}}, {4, {10, 0, 0}}};
  const std::vector<TrackWaypoint> wps = {{{10, 0, 0}, 0, 4, true}};
  const TrackMetrics m = track_metrics(track, wps);
  EXPECT_TRUE(m.cross_track_measured);
  EXPECT_NEAR(m.max_cross_track_m, 1, 1e-9);
  EXPECT_EQ(m.max_cross_track_t, 1);
  EXPECT_EQ(m.waypoints[0].t, 3);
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
  EXPECT_EQ(m.max_cross_track_m, 0);     // the 5 m bulge is an arc, not a cross-track error
  EXPECT_FALSE(m.cross_track_measured);  // and nothing else was measured
  EXPECT_EQ(m.waypoints[1].closest_m, std::numeric_limits<double>::infinity());
  EXPECT_TRUE(track_metrics({}, wps).waypoints.size() == 2);
}

TEST(TrackMetrics, TheWorstCrossTrackSampleIsLocatedAndAttributedToItsMode) {
  // (0,0) -> (30,0) -> (30,8) with the overshoot to (34, 0): the worst sample is there, in the
  // first mode (the second starts at 6.95 s).
  std::vector<TrackSample> track;
  double t = 0;
  for (double x = 0; x <= 34; x += 0.5) track.push_back({t += 0.1, {x, 0, -10}});
  for (double y = 0.5; y <= 8; y += 0.5) track.push_back({t += 0.1, {34 - y / 2, y, -10}});
  const std::vector<TrackWaypoint> wps = {{{30, 0, -10}, 0, 6.95, true},
                                          {{30, 8, -10}, 6.95, t, true}};
  const TrackMetrics m = track_metrics(track, wps);
  EXPECT_NEAR(m.max_cross_track_m, 4, 1e-9);
  EXPECT_NEAR(m.max_cross_track_at.x(), 34, 1e-9);
  EXPECT_NEAR(m.max_cross_track_at.y(), 0, 1e-9);
  EXPECT_EQ(m.max_cross_track_mode, 0u);
  EXPECT_TRUE(m.cross_track_measured);
  // Moved into the second mode's time, the same overshoot is attributed to it.
  const std::vector<TrackWaypoint> later = {{{30, 0, -10}, 0, 6.0, true},
                                            {{30, 8, -10}, 6.0, t, true}};
  EXPECT_EQ(track_metrics(track, later).max_cross_track_mode, 1u);
}

// judge_track on metrics given directly: the verdict is a pure function of the figures and the
// profile's two tolerances.
TrackMetrics metrics_of(std::vector<double> closest, double cross_m, std::size_t cross_mode = 0) {
  TrackMetrics m;
  for (double d : closest) m.waypoints.push_back({d, 0});
  m.max_cross_track_m = cross_m;
  m.max_cross_track_mode = cross_mode;
  return m;
}

std::vector<TrackWaypoint> waypoints(std::size_t n) {
  return std::vector<TrackWaypoint>(n);
}

TEST(TrackVerdict, WithinBothTolerancesIsNotDeviated) {
  const profile::VehicleProfile p;  // pass radius 3 m, cross-track 5 m
  const TrackVerdict v = judge_track(metrics_of({0.2, 1.8, 0.3}, 1.2), waypoints(3), p);
  EXPECT_FALSE(v.deviated());
  EXPECT_FALSE(v.waypoint_missed);
  EXPECT_FALSE(v.off_track);
  ASSERT_TRUE(v.worst_waypoint.has_value());
  EXPECT_EQ(*v.worst_waypoint, 1u);
  EXPECT_DOUBLE_EQ(v.worst_miss_m, 1.8);
  EXPECT_DOUBLE_EQ(v.waypoint_tolerance_m, 3.0);
  EXPECT_DOUBLE_EQ(v.cross_track_tolerance_m, 5.0);
}

TEST(TrackVerdict, AMissedWaypointDeviatesAndTheWorstIsNamed) {
  const profile::VehicleProfile p;
  const TrackVerdict v = judge_track(metrics_of({0.2, 7.4, 3.5, 0.1}, 2.0), waypoints(4), p);
  EXPECT_TRUE(v.deviated());
  EXPECT_TRUE(v.waypoint_missed);
  EXPECT_FALSE(v.off_track);
  EXPECT_EQ(*v.worst_waypoint, 1u);  // 7.4 m, not the first one beyond the tolerance (3.5)
  EXPECT_DOUBLE_EQ(v.worst_miss_m, 7.4);
}

TEST(TrackVerdict, TheCrossTrackToleranceComesFromTheProfile) {
  profile::VehicleProfile p;
  const TrackMetrics m = metrics_of({0.2, 0.4}, 6.0);
  TrackVerdict v = judge_track(m, waypoints(2), p);
  EXPECT_TRUE(v.deviated());
  EXPECT_TRUE(v.off_track);
  EXPECT_FALSE(v.waypoint_missed);
  p.cross_track_tolerance_m = 6.5;
  v = judge_track(m, waypoints(2), p);
  EXPECT_FALSE(v.deviated());
  EXPECT_DOUBLE_EQ(v.cross_track_tolerance_m, 6.5);
  // And the waypoint tolerance is the pass radius.
  p.pass_radius_m = 0.3;
  v = judge_track(m, waypoints(2), p);
  EXPECT_TRUE(v.waypoint_missed);
  EXPECT_EQ(*v.worst_waypoint, 1u);
  EXPECT_DOUBLE_EQ(v.waypoint_tolerance_m, 0.3);
}

TEST(TrackVerdict, EqualToAToleranceIsWithinIt) {
  const profile::VehicleProfile p;
  const TrackVerdict at = judge_track(metrics_of({3.0}, 5.0), waypoints(1), p);
  EXPECT_FALSE(at.waypoint_missed);
  EXPECT_FALSE(at.off_track);
  EXPECT_FALSE(at.deviated());
  const TrackVerdict past = judge_track(
      metrics_of({std::nextafter(3.0, 4.0)}, std::nextafter(5.0, 6.0)), waypoints(1), p);
  EXPECT_TRUE(past.waypoint_missed);
  EXPECT_TRUE(past.off_track);
}

TEST(TrackVerdict, DroppedAndUnapproachedWaypointsAreNotJudged) {
  const profile::VehicleProfile p;
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<TrackWaypoint> wps = waypoints(3);
  wps[1].judged = false;  // cut short by a replace-the-rest: dropped, not missed
  const TrackVerdict v = judge_track(metrics_of({0.5, 40.0, inf}, 1.0), wps, p);
  EXPECT_FALSE(v.deviated());
  EXPECT_EQ(*v.worst_waypoint, 0u);
  EXPECT_DOUBLE_EQ(v.worst_miss_m, 0.5);
  // Nothing judged: no worst waypoint, and only the cross-track can deviate.
  const TrackVerdict none = judge_track(metrics_of({inf}, 9.0), waypoints(1), p);
  EXPECT_FALSE(none.worst_waypoint.has_value());
  EXPECT_FALSE(none.waypoint_missed);
  EXPECT_TRUE(none.off_track);
}

// From a flown track to the verdict: a corner cut 4 m short, part of the leg after it 6 m off.
TEST(TrackVerdict, AFlownTrackJudgedEndToEnd) {
  std::vector<TrackSample> track;
  double t = 0;
  for (double x = 0; x <= 26; x += 0.5) track.push_back({t += 0.1, {x, 0, -10}});
  const double corner_t = t;
  for (double y = 4; y <= 30; y += 0.5)
    track.push_back({t += 0.1, {y > 12 && y < 24 ? 36.0 : 30.0, y, -10}});
  const std::vector<TrackWaypoint> wps = {{{30, 0, -10}, 0, corner_t, true},
                                          {{30, 30, -10}, corner_t, t, true}};
  const TrackMetrics m = track_metrics(track, wps);
  const TrackVerdict v = judge_track(m, wps, profile::VehicleProfile{});
  EXPECT_TRUE(v.waypoint_missed);
  EXPECT_EQ(*v.worst_waypoint, 0u);
  EXPECT_NEAR(v.worst_miss_m, 4, 1e-9);  // (26, 0) and (30, 4) are both 4 m from (30, 0)
  EXPECT_NEAR(m.waypoints[1].closest_m, 0, 1e-9);
  EXPECT_TRUE(v.off_track);
  EXPECT_NEAR(m.max_cross_track_m, 6, 1e-9);
  EXPECT_EQ(m.max_cross_track_mode, 1u);
}

}  // namespace
}  // namespace fms::path
