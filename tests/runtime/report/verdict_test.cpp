// The verdict of a flight against its plan (report::judge_path, describe_path, flight_outcome,
// and summarise's outcome): on hand-made records with known answers, and on real flights with
// the NMPC where a tracker that is pushed off its reference misses a waypoint and strays from
// the polyline, while the same mission flown as planned is completed.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "compiler/compiler.h"
#include "host/host.h"
#include "nmpc/offset_free.h"
#include "report/report.h"

namespace fms::report {
namespace {

using Eigen::Vector3d;

ModeRecord mode(std::uint32_t line, const char* command, Vector3d goal, double t0, double t1,
                const char* status = "done") {
  ModeRecord m;
  m.line = line;
  m.command = command;
  m.goal = goal;
  m.t_start = t0;
  m.t_end = t1;
  m.status = status;
  return m;
}

void fly(VehicleRecord& v, double& t, Vector3d from, Vector3d to, double step_m = 0.5) {
  const double n = std::ceil((to - from).norm() / step_m);
  for (int k = 0; k <= n; ++k) {
    const Vector3d p = from + (to - from) * (k / std::max(n, 1.0));
    v.track.push_back({t += 0.1, p, p});
  }
}

// Up at the origin, north 40 m but 6 m east of the leg from x = 20 on, round (40, 0) that far
// out, east to (40, 30), down: the waypoint (40, 0) is missed and the first leg strayed from.
VehicleRecord pushed_off() {
  VehicleRecord v;
  double t = 0;
  fly(v, t, {0, 0, 0}, {0, 0, -10});
  const double up = t;
  fly(v, t, {0, 0, -10}, {20, 0, -10});
  fly(v, t, {20, 0, -10}, {24, 6, -10});
  fly(v, t, {24, 6, -10}, {40, 6, -10});
  const double corner = t;
  fly(v, t, {40, 6, -10}, {40, 30, -10});
  const double there = t;
  fly(v, t, {40, 30, -10}, {40, 30, 0});
  v.modes = {mode(2, "TakeoffTo", {0, 0, -10}, 0, up), mode(3, "FlyTo", {40, 0, -10}, up, corner),
             mode(4, "FlyTo", {40, 30, -10}, corner, there),
             mode(5, "Land", {40, 30, 0}, there, t)};
  return v;
}

TEST(Verdict, APushedOffTrackNamesTheWorstWaypointAndTheWorstCrossTrack) {
  const nlohmann::json p = judge_path(pushed_off(), profile::VehicleProfile{});
  ASSERT_TRUE(p["deviated"].get<bool>()) << p.dump(2);
  const auto& w = p["worst_waypoint"];
  EXPECT_EQ(w["line"], 3);
  EXPECT_EQ(w["command"], "FlyTo");
  EXPECT_NEAR(w["miss_m"].get<double>(), 6.0, 1e-9);  // (40, 6) is the closest it came
  EXPECT_DOUBLE_EQ(w["tolerance_m"].get<double>(), 3.0);
  EXPECT_FALSE(w["within"].get<bool>());
  const auto& c = p["cross_track"];
  EXPECT_NEAR(c["max_m"].get<double>(), 6.0, 1e-9);
  EXPECT_EQ(c["line"], 3);  // during the first FlyTo
  EXPECT_DOUBLE_EQ(c["tolerance_m"].get<double>(), 5.0);
  EXPECT_FALSE(c["within"].get<bool>());
  EXPECT_NEAR(p["max_cross_track_m"].get<double>(), 6.0, 1e-9);
  EXPECT_EQ(p["deviation"],
            "waypoint (40, 0, -10) (line 3) missed by 6.0 m (tolerance 3 m); cross-track 6.0 m "
            "at (24.0, 6.0) during line 3 (tolerance 5 m)");
  EXPECT_EQ(describe_path(p),
            "worst waypoint miss 6.00 m at (40, 0, -10) (line 3), tolerance 3 m; worst "
            "cross-track 6.00 m at (24.0, 6.0) during line 3, tolerance 5 m");
}

// A mode's line is named as the per-mode lines name it (compiler::line_label): an imported
// mission's line table holds its items, a fragment's lines are its own. Before, the summary said
// "(line 3)" and "during line 3" for item 3 of a .plan and for line 1 of a fragment alike.
TEST(Verdict, ImportedItemsAndFragmentsAreNamedAsSuch) {
  VehicleRecord v = pushed_off();
  v.name = "survey.plan";
  for (ModeRecord& m : v.modes) m.source = "survey.plan";
  nlohmann::json p = judge_path(v, profile::VehicleProfile{});
  EXPECT_EQ(p["worst_waypoint"]["label"], "item 3");
  EXPECT_EQ(p["cross_track"]["label"], "item 3");
  EXPECT_EQ(p["waypoints"][0]["label"], "item 2");
  EXPECT_EQ(p["deviation"],
            "waypoint (40, 0, -10) (item 3) missed by 6.0 m (tolerance 3 m); cross-track 6.0 m "
            "at (24.0, 6.0) during item 3 (tolerance 5 m)");
  EXPECT_EQ(describe_path(p),
            "worst waypoint miss 6.00 m at (40, 0, -10) (item 3), tolerance 3 m; worst "
            "cross-track 6.00 m at (24.0, 6.0) during item 3, tolerance 5 m");

  v.name = "m.vcl";
  for (ModeRecord& m : v.modes) m.source = "m.vcl";
  v.modes[1].source = compiler::fragment_name(1, 3);
  v.modes[1].line = 1;
  p = judge_path(v, profile::VehicleProfile{});
  EXPECT_EQ(p["worst_waypoint"]["label"], "fragment 1 at t=3 s, line 1");
  EXPECT_EQ(p["waypoints"][0]["label"], "line 2");
  v.name = "uav1";  // a console's vehicle: its mission is the program it flew first
  EXPECT_EQ(judge_path(v, profile::VehicleProfile{})["waypoints"][0]["label"], "line 2");
  EXPECT_EQ(p["deviation"],
            "waypoint (40, 0, -10) (fragment 1 at t=3 s, line 1) missed by 6.0 m (tolerance 3 "
            "m); cross-track 6.0 m at (24.0, 6.0) during fragment 1 at t=3 s, line 1 (tolerance "
            "5 m)");
}

TEST(Verdict, EachToleranceAloneDecides) {
  profile::VehicleProfile p;
  p.pass_radius_m = 6.0;  // the waypoint miss is now within (equal is within)
  nlohmann::json j = judge_path(pushed_off(), p);
  EXPECT_TRUE(j["deviated"].get<bool>());
  EXPECT_TRUE(j["worst_waypoint"]["within"].get<bool>());
  EXPECT_EQ(j["deviation"], "cross-track 6.0 m at (24.0, 6.0) during line 3 (tolerance 5 m)");
  p.cross_track_tolerance_m = 6.5;
  j = judge_path(pushed_off(), p);
  EXPECT_FALSE(j["deviated"].get<bool>());
  EXPECT_TRUE(j["deviation"].is_null());
  p.pass_radius_m = 2.5;
  j = judge_path(pushed_off(), p);
  EXPECT_EQ(j["deviation"], "waypoint (40, 0, -10) (line 3) missed by 6.0 m (tolerance 2.5 m)");
}

// A mode cut short by a replace-the-rest command is not judged, and the path goes on from the
// reference where it was cut: a fragment that flies elsewhere from there has not deviated.
TEST(Verdict, AWaypointDroppedByAReplaceIsNotAMiss) {
  VehicleRecord v;
  double t = 0;
  fly(v, t, {0, 0, 0}, {0, 0, -10});
  const double up = t;
  fly(v, t, {0, 0, -10}, {15, 0, -10});  // towards (40, 0), cut at x = 15
  const double cut = t;
  fly(v, t, {15, 0, -10}, {15, 20, -10});  // the fragment: east to (15, 20)
  const double there = t;
  v.modes = {mode(2, "TakeoffTo", {0, 0, -10}, 0, up),
             mode(3, "FlyTo", {40, 0, -10}, up, cut, "preempted"),
             mode(1, "FlyTo", {15, 20, -10}, cut, there)};
  const nlohmann::json p = judge_path(v, profile::VehicleProfile{});
  EXPECT_FALSE(p["deviated"].get<bool>()) << p.dump(2);
  EXPECT_FALSE(p["waypoints"][1]["judged"].get<bool>());
  EXPECT_TRUE(p["waypoints"][2]["judged"].get<bool>());
  EXPECT_NEAR(p["max_cross_track_m"].get<double>(), 0.0, 1e-9);
  // Judged as if it had not been cut, the same record misses (40, 0) by 25 m and the
  // fragment's leg strays from the polyline through (40, 0).
  v.modes[1].status = "done";
  const nlohmann::json uncut = judge_path(v, profile::VehicleProfile{});
  EXPECT_TRUE(uncut["deviated"].get<bool>());
  EXPECT_NEAR(uncut["worst_waypoint"]["miss_m"].get<double>(), 25.0, 1e-9);
}

TEST(Verdict, NothingFlownIsNotAMiss) {
  const nlohmann::json p = judge_path(VehicleRecord{}, profile::VehicleProfile{});
  EXPECT_FALSE(p["deviated"].get<bool>());
  EXPECT_TRUE(p["worst_waypoint"].is_null());
  EXPECT_TRUE(p["cross_track"]["line"].is_null());
  EXPECT_EQ(describe_path(p), "no waypoint judged; worst cross-track 0.00 m, tolerance 5 m");
}

TEST(Verdict, AFailsafeStaysAFailsafeAndDeviatedNeedsACompletedMission) {
  EXPECT_STREQ(flight_outcome(true, true, false, false), "completed");
  EXPECT_STREQ(flight_outcome(true, true, false, true), "deviated");
  EXPECT_STREQ(flight_outcome(false, true, true, true), "failsafe");
  EXPECT_STREQ(flight_outcome(false, true, true, false), "failsafe");
  EXPECT_STREQ(flight_outcome(false, true, false, true), "aborted");
  EXPECT_STREQ(flight_outcome(false, false, false, true), "not finished");
}

// --- real flights: the vehicle host with the NMPC and the estimator -------------------------

bytecode::Program compile(const std::string& source) {
  compiler::CompileOptions o;
  o.file_name = "pushed.vcl";
  compiler::CompileResult r = compiler::compile(source, o);
  EXPECT_TRUE(r.ok);
  for (const auto& d : r.diagnostics) ADD_FAILURE() << compiler::format_diagnostic(d, source);
  return r.program;
}

// The host's tracker, handed a reference moved east by offset_m: ramped in between x = 10 and
// 20 m on the first leg, out between y = 5 and 15 m on the second (each gently enough that the
// moved reference still runs forward). The vehicle flies that, as a gusty wind or a tracking
// fault might push it, while the sequencer and the verdict judge it against the plan.
class PushedTracker : public tracker::Tracker {
 public:
  PushedTracker(const host::HostConfig& hc, double offset_m) : offset_m_(offset_m) {
    nmpc::NmpcConfig nc;
    nc.params = hc.world.params;
    nc.enforce_deadline = false;
    inner_ = std::make_unique<estimate::OffsetFreeTracker>(nc, estimate::EstimatorConfig{});
  }
  double step_s() const override { return inner_->step_s(); }
  int horizon() const override { return inner_->horizon(); }
  void reset(const model::State& x) override { inner_->reset(x); }
  void set_on_ground(bool on_ground) override { inner_->set_on_ground(on_ground); }
  tracker::TrackerOutput step(const model::State& x,
                              std::span<const tracker::ReferencePoint> reference,
                              std::span<const tracker::NeighbourPrediction> neighbours) override {
    moved_.assign(reference.begin(), reference.end());
    for (tracker::ReferencePoint& r : moved_) {
      const double in = std::clamp((r.x - 10.0) / 10.0, 0.0, 1.0);
      const double out = std::clamp((15.0 - r.y) / 10.0, 0.0, 1.0);
      r.y += offset_m_ * in * out;
    }
    return inner_->step(x, moved_, neighbours);
  }

 private:
  double offset_m_;
  std::unique_ptr<tracker::Tracker> inner_;
  std::vector<tracker::ReferencePoint> moved_;
};

nlohmann::json fly_pushed(double offset_m) {
  host::HostConfig hc;
  hc.make_tracker = [&hc, offset_m](std::size_t, std::size_t) {
    return std::make_unique<PushedTracker>(hc, offset_m);
  };
  host::VehicleHost host(hc);
  host::VehicleSpec s;
  s.name = "pushed.vcl";
  s.program = compile(
      "TakeoffTo (0, 0, -10) abs\n"
      "FlyTo (40, 0, -10) abs vel 4 mps passby\n"
      "FlyTo (40, 30, -10) abs vel 4 mps stopover\n"
      "Land\n");
  host.add_vehicle(std::move(s)).value();
  FlightRecorder recorder;
  host.add_observer(&recorder);
  host::RunOptions ro;
  ro.max_time_s = 300;
  EXPECT_EQ(host.run(ro), host::RunEnd::kDone);
  RunInfo run;
  run.max_time_s = ro.max_time_s;
  run.finished = {host.sequencer(0)->finished()};
  return summarise(host, recorder, run);
}

TEST(VerdictFlown, AVehiclePushedEightMetresOffMissesItsPassByAndDeviates) {
  const nlohmann::json j = fly_pushed(8.0);
  ASSERT_TRUE(j["completed"].get<bool>()) << j.dump(2);  // the mission ran to its end ...
  EXPECT_EQ(j["outcome"], "deviated");                   // ... off its plan
  const auto& v = j["vehicles"][0];
  EXPECT_EQ(v["outcome"], "deviated");
  const auto& w = v["path"]["worst_waypoint"];
  EXPECT_EQ(w["line"], 2) << v["path"].dump(2);
  EXPECT_EQ(w["command"], "FlyTo");
  EXPECT_GT(w["miss_m"].get<double>(), 3.0);
  const auto& c = v["path"]["cross_track"];
  EXPECT_GT(c["max_m"].get<double>(), 5.0);
  EXPECT_EQ(c["line"], 2);
  ASSERT_TRUE(v["deviation"].is_string());
  const std::string why = v["deviation"];
  RecordProperty("deviation", why);
  EXPECT_EQ(why.rfind("waypoint (40, 0, -10) (line 2) missed by ", 0), 0u) << why;
  EXPECT_NE(why.find("(tolerance 3 m); cross-track "), std::string::npos) << why;
  EXPECT_NE(why.find(" during line 2 (tolerance 5 m)"), std::string::npos) << why;

  char* text = nullptr;
  std::size_t size = 0;
  std::FILE* mem = open_memstream(&text, &size);
  print_summary(mem, j, 300);
  std::fclose(mem);
  const std::string printed(text, size);
  std::free(text);
  EXPECT_NE(printed.find("pushed.vcl: deviated; final"), std::string::npos) << printed;
  EXPECT_NE(printed.find("\n  path: worst waypoint miss "), std::string::npos) << printed;
  EXPECT_NE(printed.find("\ndeviated: " + why + "\n"), std::string::npos) << printed;
}

// The control: the same mission and tracker, not pushed, flies its plan.
TEST(VerdictFlown, TheSameMissionFlownAsPlannedIsCompleted) {
  const nlohmann::json j = fly_pushed(0.0);
  EXPECT_EQ(j["outcome"], "completed") << j.dump(2);
  const auto& v = j["vehicles"][0];
  EXPECT_EQ(v["outcome"], "completed");
  EXPECT_TRUE(v["deviation"].is_null());
  EXPECT_TRUE(v["path"]["worst_waypoint"]["within"].get<bool>());
  EXPECT_TRUE(v["path"]["cross_track"]["within"].get<bool>());
  EXPECT_LT(v["path"]["cross_track"]["max_m"].get<double>(), 3.0);
  RecordProperty("figures", describe_path(v["path"]));
}

}  // namespace
}  // namespace fms::report
