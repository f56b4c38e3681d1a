// Two vehicles sent to one spot, flown with the host's default tracker (the estimator in front
// of the NMPC with its collision term): the term keeps them apart, so one of them cannot reach
// its goal, and its mode's timeout must say so, naming the vehicle that holds it off (issue 27);
// a vehicle parked on the ground under a landing one does not fall back (it cannot dodge, and
// is given no neighbours to dodge).
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "compiler/compiler.h"
#include "host/host.h"
#include "support/compile_at.h"
#include "support/tracker_doubles.h"

namespace fms::host {
namespace {

bytecode::Program compile(const std::string& name, const std::string& source,
                          const Eigen::Vector2d& start) {
  return testing::compile_at(name, source, start);
}

void add(VehicleHost& host, const std::string& name, const std::string& source,
         const Eigen::Vector2d& start) {
  VehicleSpec s;
  s.name = name;
  s.start = start;
  s.program = compile(name + ".vcl", source, start);
  host.add_vehicle(std::move(s)).value();
}

// Every event, and vehicle 0's solves while it stands on the ground after its mission.
struct Watch : Observer {
  struct Seen {
    std::size_t vehicle;
    vm::Event event;
  };
  std::vector<Seen> events;
  int parked_ticks = 0, parked_fallbacks = 0;
  const VehicleHost* host = nullptr;
  void on_event(const VehicleHost& h, std::size_t vehicle, const vm::Event& e) override {
    host = &h;
    events.push_back({vehicle, e});
  }
  void on_tick(const TickSample& s) override {
    if (s.vehicle != 0 || !host || !host->on_ground(0) || !host->sequencer(0)->completed()) return;
    ++parked_ticks;
    parked_fallbacks += s.output->stats.status != tracker::SolveStatus::kSolved;
  }
  std::vector<vm::Event> of(std::size_t vehicle, vm::EventKind kind) const {
    std::vector<vm::Event> out;
    for (const Seen& s : events)
      if (s.vehicle == vehicle && s.event.kind == kind) out.push_back(s.event);
    return out;
  }
};

// Issue 27's repro: two vehicles, from (0, 0) and (10, 0), each to a stop-over at (30, 0). The
// collision term holds them some 5.7 m apart, neither within the stop-over's acceptance radius,
// and both FlyTos time out; each timeout names the other vehicle and the figures.
TEST(HostSeparation, ATimeoutHeldOffByAnotherVehicleSaysBy) {
  const std::string mission =
      "TakeoffTo (0, 0, -5) rel\nFlyTo (30, 0, -5) abs vel 3 mps stopover\nLand\n";
  VehicleHost host;
  add(host, "a", mission, {0, 0});
  add(host, "b", mission, {10, 0});
  Watch watch;
  host.add_observer(&watch);
  RunOptions ro;
  ro.max_time_s = 60.0;
  EXPECT_EQ(host.run(ro), RunEnd::kDone);
  for (std::size_t i = 0; i < 2; ++i) {
    const std::string other = i == 0 ? "b" : "a";
    SCOPED_TRACE(host.name(i));
    const auto timeouts = watch.of(i, vm::EventKind::kModeTimedOut);
    ASSERT_EQ(timeouts.size(), 1u);
    EXPECT_EQ(timeouts[0].command, "FlyTo");
    const std::string& m = timeouts[0].message;
    const std::string head = "FlyTo did not complete by its timeout: held ";
    EXPECT_EQ(m.rfind(head, 0), 0u) << m;
    const std::string by = " m from its goal by the separation from vehicle " + other + " (";
    ASSERT_NE(m.find(by), std::string::npos) << m;
    // The figures are the flight's: how far from the goal, how far apart, the term's distances.
    const double from_goal = std::stod(m.substr(head.size()));
    const double apart = std::stod(m.substr(m.find(by) + by.size()));
    EXPECT_GT(from_goal, 1.0) << m;
    EXPECT_LT(from_goal, 6.0) << m;
    EXPECT_GT(apart, 4.5) << m;
    EXPECT_LT(apart, 6.4) << m;
    EXPECT_NE(m.find(" m apart; the collision term keeps 3.0 m and reaches 6.3 m)"),
              std::string::npos)
        << m;
    const auto failsafes = watch.of(i, vm::EventKind::kFailsafe);
    ASSERT_EQ(failsafes.size(), 1u);
    EXPECT_EQ(failsafes[0].message, "mode timeout: " + m);
  }
}

// Vehicle a lands at (20, 0); vehicle b, later and higher, is sent to land on the same spot.
// The collision term holds b some 5 m above a, so b's Land times out, naming a. Parked on the
// ground, a cannot dodge: it is given no neighbours, and its solves do not fail (before, its
// collision term made it plan away from b, solve after solve, and it fell back 494 times).
TEST(HostSeparation, TwoVehiclesLandingOnOneSpot) {
  VehicleHost host;
  add(host, "a", "TakeoffTo (0, 0, -5) rel\nFlyTo (20, 0, -5) abs vel 3 mps stopover\nLand\n",
      {0, 0});
  add(host, "b",
      "TakeoffTo (0, 0, -10) rel\nHover (0, 0, 0) rel 20 sec\n"
      "FlyTo (20, 0, -10) abs vel 3 mps stopover\nLand\n",
      {40, 0});
  Watch watch;
  host.add_observer(&watch);
  RunOptions ro;
  ro.max_time_s = 100.0;
  EXPECT_EQ(host.run(ro), RunEnd::kDone);
  EXPECT_TRUE(host.sequencer(0)->completed());
  EXPECT_TRUE(host.on_ground(0));
  EXPECT_GT(watch.parked_ticks, 600);  // parked from about 24 s, b landing on it from 36 s
  EXPECT_EQ(watch.parked_fallbacks, 0);
  const auto timeouts = watch.of(1, vm::EventKind::kModeTimedOut);
  ASSERT_EQ(timeouts.size(), 1u);
  EXPECT_EQ(timeouts[0].command, "Land");
  EXPECT_NE(timeouts[0].message.find("Land did not complete by its timeout: held "),
            std::string::npos)
      << timeouts[0].message;
  EXPECT_NE(timeouts[0].message.find(" m from its goal by the separation from vehicle a ("),
            std::string::npos)
      << timeouts[0].message;
}

// The cause is the host's reading of the real state, not a guess: with trackers that hold every
// vehicle where it is (a take-off on the ground never completes), the vehicle is named only when
// it is within the reach of the tracker's separation term and on the goal's side, and only when
// the tracker has such a term.
struct Placed {
  Eigen::Vector3d at;  // where the other vehicle hovers (or stands, z = 0)
  bool term = true;    // the trackers declare a separation term
  std::string expected;
};

std::string take_off_timeout(const Placed& p) {
  struct Separated : test::TrimTracker {
    using TrimTracker::TrimTracker;
    tracker::SeparationTerm separation() const override { return {3.0, 6.3}; }
  };
  HostConfig hc;
  hc.make_tracker = [&p](std::size_t, std::size_t) -> std::unique_ptr<tracker::Tracker> {
    if (p.term) return std::make_unique<Separated>(3);
    return std::make_unique<test::TrimTracker>(3);
  };
  VehicleHost host(hc);
  add(host, "a", "TakeoffTo (0, 0, -5) abs\nLand\n", {0, 0});
  VehicleSpec other;
  other.name = "b";
  other.initial = model::trim_hover({}, 0.0)->x;
  (*other.initial)[model::kX] = p.at.x();
  (*other.initial)[model::kY] = p.at.y();
  (*other.initial)[model::kZ] = p.at.z();
  host.add_vehicle(std::move(other)).value();
  Watch watch;
  host.add_observer(&watch);
  RunOptions ro;
  ro.max_time_s = 60.0;
  host.run(ro);
  const auto timeouts = watch.of(0, vm::EventKind::kModeTimedOut);
  return timeouts.size() == 1 ? timeouts[0].message : "no single timeout";
}

TEST(HostSeparation, TheVehicleNamedIsWithinReachOnTheGoalsSide) {
  const std::string plain = "TakeoffTo did not complete by its timeout";
  const Placed cases[] = {
      // Hovering 4 m above, where a climbs to: named, with the figures.
      {{0, 0, -4},
       true,
       plain + ": held 5.00 m from its goal by the separation from vehicle b (4.00 m apart; the "
               "collision term keeps 3.0 m and reaches 6.3 m)"},
      // As close, but the trackers have no separation term: no cause.
      {{0, 0, -4}, false, plain},
      // Above, but beyond the term's reach (7 m): no cause.
      {{0, 0, -7}, true, plain},
      // Standing beside a on the ground, 3 m away: beside the way up, not on the goal's side.
      {{3, 0, 0}, true, plain},
  };
  for (const Placed& p : cases) {
    SCOPED_TRACE(p.expected);
    EXPECT_EQ(take_off_timeout(p), p.expected);
  }
}

}  // namespace
}  // namespace fms::host
