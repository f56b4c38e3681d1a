#include "vm/sequencer.h"

#include <atomic>
#include <chrono>
#include <cmath>
#include <ostream>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "harness.h"

namespace fms::vm {
namespace {

using bytecode::Opcode;
using testing::kDt;
using testing::PerfectTracking;
using testing::ProgramBuilder;
using testing::verdict;

bytecode::Program square_mission() {
  return ProgramBuilder()
      .takeoff(-10)            // line 1
      .fly_to(20, 0, -10)      // 2
      .fly_to(20, 20, -10, 4)  // 3
      .hover(2)                // 4
      .land()                  // 5
      .build();
}

TEST(Sequencer, FliesAMissionModeByModeWithItsLines) {
  Sequencer seq;
  ASSERT_EQ(verdict(seq.load(square_mission())), "");
  PerfectTracking sim{seq};
  sim.run();
  ASSERT_TRUE(seq.completed());
  const auto started = sim.of(EventKind::kModeStarted);
  const auto done = sim.of(EventKind::kModeFinished);
  ASSERT_EQ(started.size(), 5u);
  ASSERT_EQ(done.size(), 5u);
  const char* names[] = {"TakeoffTo", "FlyTo", "FlyTo", "Hover", "Land"};
  for (std::uint32_t i = 0; i < 5; ++i) {
    EXPECT_EQ(started[i].command, names[i]);
    EXPECT_EQ(started[i].line, i + 1);
    EXPECT_EQ(started[i].pc, i);
    EXPECT_EQ(started[i].source, "test.vcl");
    EXPECT_EQ(done[i].line, i + 1);
    EXPECT_LE(started[i].t, done[i].t);
    if (i > 0) {
      EXPECT_DOUBLE_EQ(started[i].t, done[i - 1].t);  // the next starts in that tick
    }
    EXPECT_LT(done[i].max_err_m, 1.0);  // the perfect tracker lags one tick at most
  }
  EXPECT_EQ(sim.of(EventKind::kMissionComplete).size(), 1u);
  EXPECT_EQ(sim.of(EventKind::kFailsafe).size(), 0u);
  EXPECT_NEAR(sim.vehicle.position.x(), 20, 0.5);
  EXPECT_NEAR(sim.vehicle.position.y(), 20, 0.5);
  EXPECT_NEAR(sim.vehicle.position.z(), 0, 0.2);
  // After the mission the vehicle holds where it landed.
  const Eigen::Vector3d landed = sim.vehicle.position;
  sim.run_for(5);
  EXPECT_LT((sim.vehicle.position - landed).norm(), 1e-6);
  EXPECT_EQ(seq.status().state, RunState::kIdle);
}

// The status names the program its line comes from, so that a door can say "item 2" for an
// imported mission (compiler::line_label) rather than "line 2".
TEST(Sequencer, TheStatusNamesTheProgramOfItsLine) {
  Sequencer seq;
  bytecode::Program mission = square_mission();
  mission.source_name = "survey.plan";
  ASSERT_EQ(verdict(seq.load(std::move(mission))), "");
  PerfectTracking sim{seq};
  sim.run_for(1);
  EXPECT_EQ(seq.status().line, 1u);
  ASSERT_TRUE(seq.status().source);
  EXPECT_EQ(*seq.status().source, "survey.plan");
}

TEST(Sequencer, RejectsUnverifiedBytecode) {
  Sequencer seq;
  auto bad = square_mission();
  bad.code[1].vel = -3;
  EXPECT_NE(verdict(seq.load(bad)), "");
  PerfectTracking sim{seq};
  sim.tick();
  EXPECT_EQ(seq.state(), RunState::kEmpty);
  EXPECT_TRUE(sim.events.empty());
}

TEST(Sequencer, RepeatRunsTheBodyCountTimesWithoutTakingATick) {
  ProgramBuilder b;
  b.takeoff(-10);                                         // line 1
  b.repeat(3, [&] {                                       // Repeat line 2
    b.fly_to(10, 0, -10, 5, bytecode::Transit::kPassby);  // 3
    b.repeat(2, [&] { b.fly_to(0, 0, -10); });            // Repeat 4, FlyTo 5, Next 6
  });                                                     // Next 7
  b.land();                                               // 8
  Sequencer seq;
  ASSERT_EQ(verdict(seq.load(b.build())), "");
  PerfectTracking sim{seq};
  sim.run();
  ASSERT_TRUE(seq.completed());
  std::vector<std::uint32_t> lines;
  for (const Event& e : sim.of(EventKind::kModeStarted)) lines.push_back(e.line);
  EXPECT_EQ(lines, (std::vector<std::uint32_t>{1, 3, 5, 5, 3, 5, 5, 3, 5, 5, 8}));
  const auto started = sim.of(EventKind::kModeStarted);
  const auto done = sim.of(EventKind::kModeFinished);
  for (std::size_t i = 1; i < started.size(); ++i) EXPECT_DOUBLE_EQ(started[i].t, done[i - 1].t);
}

TEST(Sequencer, EmptyLoopNestsDoNotStallATick) {
  ProgramBuilder b;
  b.takeoff(-10);
  b.repeat(100000, [&] { b.repeat(100000, [] {}); });
  b.land();
  SequencerOptions options;
  options.max_control_steps_per_tick = 1000;
  Sequencer seq(options);
  ASSERT_EQ(verdict(seq.load(b.build())), "");
  PerfectTracking sim{seq};
  sim.run_for(15);  // takeoff done, now in the loops: each tick yields after 1000 steps
  EXPECT_EQ(seq.state(), RunState::kRunning);
  EXPECT_STREQ(seq.status().mode, "Hold");
  EXPECT_GT(seq.status().queued_instructions, 0u);
}

// A mode that never completes, or fails at once: the failsafe paths.
class StuckMode final : public flight::Mode {
 public:
  explicit StuckMode(bool fail) : fail_(fail) {}
  const char* name() const override { return "Stuck"; }
  void start(const flight::Kinematics& now, double) override { at_ = now; }
  flight::Setpoint reference(double) const override {
    return {at_.position, {0, 0, 0}, at_.heading};
  }
  flight::ModeStatus check(const flight::Kinematics&, double) override {
    return fail_ ? flight::ModeStatus::kFailed : flight::ModeStatus::kRunning;
  }
  double nominal_duration_s() const override { return 4; }
  double progress(double) const override { return 0; }
  Eigen::Vector3d goal() const override { return at_.position; }

 private:
  bool fail_;
  flight::Kinematics at_;
};

SequencerOptions with_stuck(Opcode which, bool fail) {
  SequencerOptions o;
  o.make_mode = [which, fail](const bytecode::Instruction& ins,
                              const profile::VehicleProfile& p) -> std::unique_ptr<flight::Mode> {
    if (ins.op == which) return std::make_unique<StuckMode>(fail);
    return flight::make_mode(ins, p);
  };
  return o;
}

TEST(Sequencer, ModeTimeoutTriggersTheFailsafe) {
  Sequencer seq(with_stuck(Opcode::kFlyTo, false));
  ASSERT_EQ(verdict(seq.load(square_mission())), "");
  PerfectTracking sim{seq};
  sim.run();
  EXPECT_FALSE(seq.completed());
  EXPECT_EQ(seq.state(), RunState::kHolding);
  const auto timeouts = sim.of(EventKind::kModeTimedOut);
  ASSERT_EQ(timeouts.size(), 1u);
  EXPECT_EQ(timeouts[0].line, 2u);
  const auto started = sim.of(EventKind::kModeStarted);
  ASSERT_EQ(started.size(), 2u);
  // 1.5 x the nominal 4 s + 10 s margin.
  EXPECT_NEAR(timeouts[0].t - started[1].t, 16, kDt + 1e-9);
  const auto failsafes = sim.of(EventKind::kFailsafe);
  ASSERT_EQ(failsafes.size(), 1u);
  EXPECT_NE(failsafes[0].message.find("mode timeout"), std::string::npos);
  EXPECT_EQ(failsafes[0].line, 2u);
  EXPECT_EQ(seq.status().last_failsafe, Failsafe::kModeTimeout);
  // Nothing after the failed mode runs; the vehicle hovers.
  const Eigen::Vector3d p = sim.vehicle.position;
  sim.run_for(5);
  EXPECT_LT((sim.vehicle.position - p).norm(), 1e-6);
  EXPECT_EQ(sim.of(EventKind::kModeStarted).size(), 2u);
}

TEST(Sequencer, FailingModeTriggersTheFailsafe) {
  Sequencer seq(with_stuck(Opcode::kHover, true));
  ASSERT_EQ(verdict(seq.load(square_mission())), "");
  PerfectTracking sim{seq};
  sim.run();
  EXPECT_FALSE(seq.completed());
  const auto failed = sim.of(EventKind::kModeFailed);
  ASSERT_EQ(failed.size(), 1u);
  EXPECT_EQ(failed[0].line, 4u);
  EXPECT_EQ(failed[0].command, "Hover");
  EXPECT_EQ(seq.status().last_failsafe, Failsafe::kModeFailed);
  EXPECT_EQ(sim.of(EventKind::kFailsafe).size(), 1u);
}

// A mode that times out or fails asks explain_unfinished for the cause the sequencer cannot see
// (the host names a vehicle holding it off); the mode's end and the failsafe both carry it, the
// failsafe's message still beginning with the failsafe's name. An empty answer adds nothing.
TEST(Sequencer, AnUnfinishedModeCarriesTheCauseItIsToldOf) {
  for (const bool fail : {false, true}) {
    SequencerOptions o = with_stuck(Opcode::kFlyTo, fail);
    std::vector<Eigen::Vector3d> asked;
    o.explain_unfinished = [&asked](const Eigen::Vector3d& goal) {
      asked.push_back(goal);
      return std::string("held 1.6 m from its goal by the separation from vehicle b");
    };
    Sequencer seq(o);
    ASSERT_EQ(verdict(seq.load(square_mission())), "");
    PerfectTracking sim{seq};
    sim.run();
    const std::string what = fail ? "FlyTo failed" : "FlyTo did not complete by its timeout";
    const auto ended = sim.of(fail ? EventKind::kModeFailed : EventKind::kModeTimedOut);
    ASSERT_EQ(ended.size(), 1u);
    EXPECT_EQ(ended[0].message,
              what + ": held 1.6 m from its goal by the separation from vehicle b");
    const auto failsafes = sim.of(EventKind::kFailsafe);
    ASSERT_EQ(failsafes.size(), 1u);
    EXPECT_EQ(failsafes[0].message,
              std::string(fail ? "mode failed: " : "mode timeout: ") + what +
                  ": held 1.6 m from its goal by the separation from vehicle b");
    // Asked once, with the stuck mode's goal (where it started: after the take-off).
    ASSERT_EQ(asked.size(), 1u);
    EXPECT_LT((asked[0] - ended[0].goal).norm(), 1e-9);
  }
  SequencerOptions o = with_stuck(Opcode::kFlyTo, false);
  o.explain_unfinished = [](const Eigen::Vector3d&) { return std::string(); };
  Sequencer seq(o);
  ASSERT_EQ(verdict(seq.load(square_mission())), "");
  PerfectTracking sim{seq};
  sim.run();
  const auto failsafes = sim.of(EventKind::kFailsafe);
  ASSERT_EQ(failsafes.size(), 1u);
  EXPECT_EQ(failsafes[0].message, "mode timeout: FlyTo did not complete by its timeout");
}

// The tracker's fallbacks are the host's failsafe (host::HostConfig::fallback_land_steps), not
// the sequencer's: however long they last, it flies on, and its status carries the last stats.
TEST(Sequencer, TrackerFallbacksTripNoFailsafeOfTheSequencers) {
  Sequencer seq;
  ASSERT_EQ(verdict(seq.load(square_mission())), "");
  PerfectTracking sim{seq};
  tracker::TrackerStats fallback;
  fallback.status = tracker::SolveStatus::kFallback;
  sim.run_for(3);
  for (int i = 0; i < 100; ++i) {  // 5 s
    seq.report_tracker(fallback, sim.t);
    sim.tick();
  }
  EXPECT_TRUE(sim.of(EventKind::kFailsafe).empty());
  EXPECT_EQ(seq.state(), RunState::kRunning);
  EXPECT_EQ(seq.status().tracker.status, tracker::SolveStatus::kFallback);
}

TEST(Sequencer, GeofenceBreachHoldsInsideTheFence) {
  SequencerOptions o;
  o.profile.geofence.x_max_m = 30;
  Sequencer seq(o);
  ASSERT_EQ(verdict(seq.load(ProgramBuilder().takeoff(-10).fly_to(60, 0, -10).land().build())), "");
  PerfectTracking sim{seq};
  sim.run();
  const auto failsafes = sim.of(EventKind::kFailsafe);
  ASSERT_EQ(failsafes.size(), 1u);
  EXPECT_NE(failsafes[0].message.find("geofence"), std::string::npos);
  EXPECT_EQ(failsafes[0].line, 2u);
  sim.run_for(20);
  // It holds a metre inside the face it crossed: not anywhere inside, not beyond.
  EXPECT_NEAR(sim.vehicle.position.x(), 29, 0.01);
  EXPECT_NEAR(sim.vehicle.position.y(), 0, 0.01);
  EXPECT_NEAR(sim.vehicle.position.z(), -10, 0.01);
  EXPECT_LT(sim.vehicle.velocity.norm(), 1e-6);
  EXPECT_EQ(seq.status().last_failsafe, Failsafe::kGeofence);
  EXPECT_EQ(seq.state(), RunState::kHolding);
  EXPECT_FALSE(seq.completed());
}

// Every face of the box and the ceiling: the failsafe fires on the one crossed and holds a
// metre inside it.
struct Face {
  const char* name;
  void (*tighten)(profile::VehicleProfile&);
  Eigen::Vector3d target;  // flown to from (0, 0, -10), beyond the tightened face
  Eigen::Vector3d hold;    // where the vehicle must end up
};
void PrintTo(const Face& f, std::ostream* os) {
  *os << f.name;
}

class GeofenceFace : public ::testing::TestWithParam<Face> {};

TEST_P(GeofenceFace, BreachHoldsAMetreInside) {
  const Face& f = GetParam();
  SequencerOptions o;
  f.tighten(o.profile);
  Sequencer seq(o);
  ASSERT_EQ(verdict(seq.load(ProgramBuilder()
                                 .takeoff(-10)
                                 .fly_to(f.target.x(), f.target.y(), f.target.z())
                                 .land()
                                 .build())),
            "");
  PerfectTracking sim{seq};
  sim.run();
  const auto failsafes = sim.of(EventKind::kFailsafe);
  ASSERT_EQ(failsafes.size(), 1u);
  EXPECT_NE(failsafes[0].message.find("geofence"), std::string::npos) << failsafes[0].message;
  EXPECT_EQ(failsafes[0].line, 2u);
  EXPECT_EQ(seq.status().last_failsafe, Failsafe::kGeofence);
  sim.run_for(30);
  EXPECT_LT((sim.vehicle.position - f.hold).norm(), 0.01) << sim.vehicle.position.transpose();
  EXPECT_LT(sim.vehicle.velocity.norm(), 1e-6);
  EXPECT_EQ(sim.of(EventKind::kModeStarted).size(), 2u);  // the Land never ran
}

INSTANTIATE_TEST_SUITE_P(
    Sequencer, GeofenceFace,
    ::testing::Values(Face{"x_min",
                           [](profile::VehicleProfile& p) { p.geofence.x_min_m = -30; },
                           {-60, 0, -10},
                           {-29, 0, -10}},
                      Face{"y_max",
                           [](profile::VehicleProfile& p) { p.geofence.y_max_m = 30; },
                           {0, 60, -10},
                           {0, 29, -10}},
                      Face{"y_min",
                           [](profile::VehicleProfile& p) { p.geofence.y_min_m = -30; },
                           {0, -60, -10},
                           {0, -29, -10}},
                      Face{"ceiling",
                           [](profile::VehicleProfile& p) { p.ceiling_m = 20; },
                           {0, 0, -40},
                           {0, 0, -19}}),
    [](const auto& param_info) { return std::string(param_info.param.name); });

// Paused, the vehicle brakes along its course; if that carries it over the fence, the failsafe
// fires all the same (and ends the pause: it holds inside the fence, waiting for commands).
TEST(Sequencer, GeofenceBreachWhilePausedTriggersTheFailsafe) {
  SequencerOptions o;
  o.profile.geofence.x_max_m = 30;
  Sequencer seq(o);
  ASSERT_EQ(verdict(seq.load(ProgramBuilder().takeoff(-10).fly_to(60, 0, -10).land().build())), "");
  PerfectTracking sim{seq};
  while (sim.vehicle.position.x() < 27 && sim.t < 120) sim.tick();
  ASSERT_GT(sim.vehicle.velocity.x(), 4.0);  // at cruise: braking takes it past x = 30
  seq.pause();
  sim.run_for(20);
  EXPECT_EQ(sim.of(EventKind::kPaused).size(), 1u);
  const auto failsafes = sim.of(EventKind::kFailsafe);
  ASSERT_EQ(failsafes.size(), 1u);
  EXPECT_NE(failsafes[0].message.find("geofence"), std::string::npos);
  EXPECT_EQ(seq.state(), RunState::kHolding);
  EXPECT_EQ(seq.status().last_failsafe, Failsafe::kGeofence);
  EXPECT_NEAR(sim.vehicle.position.x(), 29, 0.01);
  // Resume does not undo a failsafe.
  seq.resume();
  sim.run_for(5);
  EXPECT_EQ(seq.state(), RunState::kHolding);
  EXPECT_TRUE(sim.of(EventKind::kResumed).empty());
  EXPECT_NEAR(sim.vehicle.position.x(), 29, 0.01);
}

TEST(Sequencer, PauseHoldsPositionAndResumeFinishesTheMode) {
  Sequencer seq;
  ASSERT_EQ(verdict(seq.load(square_mission())), "");
  PerfectTracking sim{seq};
  while (seq.status().line != 2) sim.tick();
  sim.run_for(2);  // under way on the first leg, braking room short of its end
  ASSERT_GT(sim.vehicle.velocity.norm(), 1.0);
  seq.pause();
  sim.run_for(5);  // brakes to a stop
  const Eigen::Vector3d held = sim.vehicle.position;
  EXPECT_LT(sim.vehicle.velocity.norm(), 1e-6);
  EXPECT_EQ(seq.status().state, RunState::kPaused);
  EXPECT_STREQ(seq.status().mode, "Hold");
  EXPECT_STREQ(seq.status().command, "FlyTo");
  sim.run_for(40);  // far past the FlyTo's timeout: a pause must not time it out
  EXPECT_LT((sim.vehicle.position - held).norm(), 1e-9);
  EXPECT_EQ(sim.of(EventKind::kModeFinished).size(), 1u);  // only the takeoff
  seq.resume();
  sim.run();
  EXPECT_TRUE(seq.completed());
  EXPECT_EQ(sim.of(EventKind::kPaused).size(), 1u);
  EXPECT_EQ(sim.of(EventKind::kResumed).size(), 1u);
  EXPECT_TRUE(sim.of(EventKind::kFailsafe).empty());
  // The resumed leg still ended at its waypoint before the next one began, and it flew there
  // after the resume (the pause stopped it well short), within its fresh timeout.
  const auto done = sim.of(EventKind::kModeFinished);
  ASSERT_GE(done.size(), 2u);
  EXPECT_LT((done[1].goal - Eigen::Vector3d(20, 0, -10)).norm(), 1e-9);
  EXPECT_GT(done[1].t - sim.of(EventKind::kResumed)[0].t, 3.0);
  EXPECT_LT((held - Eigen::Vector3d(20, 0, -10)).norm(), 15.0);
  EXPECT_GT((held - Eigen::Vector3d(20, 0, -10)).norm(), 10.0);
}

TEST(Sequencer, AbortHoversThenWaitsForCommands) {
  Sequencer seq;
  ASSERT_EQ(verdict(seq.load(square_mission())), "");
  PerfectTracking sim{seq};
  while (seq.status().line != 3) sim.tick();
  sim.run_for(2);
  seq.abort();
  sim.run_for(10);
  EXPECT_EQ(seq.state(), RunState::kHolding);
  EXPECT_TRUE(seq.finished());
  EXPECT_FALSE(seq.completed());
  EXPECT_EQ(sim.of(EventKind::kModePreempted).size(), 1u);
  EXPECT_EQ(sim.of(EventKind::kAborted).size(), 1u);
  EXPECT_LT(sim.vehicle.velocity.norm(), 1e-6);
  // New commands put it back to work.
  ASSERT_EQ(verdict(seq.submit(ProgramBuilder("after-abort").land().build(), Placement::kAppend)),
            "");
  sim.run();
  const auto started = sim.of(EventKind::kModeStarted);
  EXPECT_EQ(started.back().command, "Land");
  EXPECT_EQ(started.back().source, "after-abort");
  EXPECT_NEAR(sim.vehicle.position.z(), 0, 0.2);
}

std::vector<std::string> started_sources(const PerfectTracking& sim) {
  std::vector<std::string> out;
  for (const Event& e : sim.of(EventKind::kModeStarted))
    out.push_back(e.source + ":" + std::to_string(e.line));
  return out;
}

TEST(Sequencer, DynamicAppendInsertAndReplace) {
  // Append: runs after the mission.
  {
    Sequencer seq;
    ASSERT_EQ(verdict(seq.load(ProgramBuilder("m").takeoff(-10).fly_to(10, 0, -10).build())), "");
    PerfectTracking sim{seq};
    sim.run_for(1);
    ASSERT_EQ(verdict(seq.submit(ProgramBuilder("a").fly_to(0, 10, -10).land().build(),
                                 Placement::kAppend)),
              "");
    sim.run();
    EXPECT_TRUE(seq.completed());
    EXPECT_EQ(started_sources(sim), (std::vector<std::string>{"m:1", "m:2", "a:1", "a:2"}));
  }
  // Insert next: runs after the mode in progress, before the rest of the mission.
  {
    Sequencer seq;
    ASSERT_EQ(verdict(seq.load(ProgramBuilder("m").takeoff(-10).fly_to(10, 0, -10).land().build())),
              "");
    PerfectTracking sim{seq};
    sim.run_for(1);
    ASSERT_EQ(verdict(seq.submit(ProgramBuilder("i").hover(1).build(), Placement::kInsertNext)),
              "");
    sim.run();
    EXPECT_EQ(started_sources(sim), (std::vector<std::string>{"m:1", "i:1", "m:2", "m:3"}));
  }
  // Replace the rest: the mode in progress is cut short, the old rest never runs.
  {
    Sequencer seq;
    ASSERT_EQ(verdict(seq.load(ProgramBuilder("m").takeoff(-10).fly_to(50, 0, -10).land().build())),
              "");
    PerfectTracking sim{seq};
    while (seq.status().line != 2) sim.tick();
    sim.run_for(3);
    ASSERT_EQ(verdict(seq.submit(ProgramBuilder("r").fly_to(0, 0, -12).land().build(),
                                 Placement::kReplaceRest)),
              "");
    sim.run();
    EXPECT_TRUE(seq.completed());
    EXPECT_EQ(started_sources(sim), (std::vector<std::string>{"m:1", "m:2", "r:1", "r:2"}));
    EXPECT_EQ(sim.of(EventKind::kModePreempted).size(), 1u);
    EXPECT_NEAR(sim.vehicle.position.x(), 0, 0.5);
  }
}

TEST(Sequencer, InvalidFragmentChangesNothing) {
  Sequencer seq;
  ASSERT_EQ(verdict(seq.load(square_mission())), "");
  PerfectTracking sim{seq};
  sim.run_for(2);
  ProgramBuilder bad("bad");
  bad.fly_to(1, 1, -10);
  bad.p.code[0].target = 7;  // a jump on a FlyTo: flags/loop structure are fine, range is not
  bad.p.code[0].vel = std::nan("");
  EXPECT_NE(verdict(seq.submit(bad.build(), Placement::kReplaceRest)), "");
  sim.run();
  EXPECT_TRUE(seq.completed());
  EXPECT_EQ(sim.of(EventKind::kModeStarted).size(), 5u);
  EXPECT_TRUE(sim.of(EventKind::kCommandsQueued).empty());
}

// Waits until pred() holds or `limit` passes; false on timeout. Every cross-thread wait in
// these tests goes through here, so a lost wake-up fails the test instead of hanging it.
template <typename Pred>
bool wait_for(Pred pred, std::chrono::milliseconds limit = std::chrono::seconds(30)) {
  const auto end = std::chrono::steady_clock::now() + limit;
  while (!pred()) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(std::chrono::microseconds(50));
  }
  return true;
}

// A pause and a resume from another thread while a third reads the status. The threads meet
// at handshakes, so the test does not depend on how the scheduler runs them: the control loop
// stops ticking until the commander's call is queued, then sees it at its next tick.
TEST(Sequencer, StatusAndCommandsFromOtherThreadsWhileFlying) {
  Sequencer seq;
  ASSERT_EQ(verdict(seq.load(square_mission())), "");
  std::atomic<bool> stop{false};
  std::atomic<int> reads{0};
  std::atomic<bool> consistent{true};
  std::thread reader([&] {
    double last_t = -1;
    std::uint64_t last_ticks = 0;
    while (!stop) {
      const Status s = seq.status();
      if (s.t < last_t || s.ticks < last_ticks || !s.position.allFinite() || s.progress < 0 ||
          s.progress > 1 || s.line > 5) {
        consistent = false;
      }
      last_t = s.t;
      last_ticks = s.ticks;
      ++reads;
      std::this_thread::yield();
    }
  });
  // 0: flying, 1: control asks for the pause, 2: pause queued, 3: control saw the pause,
  // 4: resume queued.
  std::atomic<int> phase{0};
  std::atomic<bool> commander_ok{true};
  std::thread commander([&] {
    if (!wait_for([&] { return phase == 1 || stop; }) || stop) {
      commander_ok = false;
      return;
    }
    seq.pause();
    phase = 2;
    if (!wait_for([&] { return phase == 3 || stop; }) || stop) {
      commander_ok = false;
      return;
    }
    seq.resume();
    phase = 4;
  });
  auto finish = [&] {
    stop = true;
    commander.join();
    reader.join();
  };
  PerfectTracking sim{seq};
  while (seq.status().line < 2 && sim.t < 600) sim.tick();
  ASSERT_EQ(seq.status().line, 2u);
  const double paused_at = sim.t;
  phase = 1;
  if (!wait_for([&] { return phase == 2; })) {
    finish();
    FAIL() << "the commander thread never queued its pause";
  }
  sim.tick();  // the pause is applied at the start of this tick
  EXPECT_EQ(seq.status().state, RunState::kPaused);
  sim.run_for(3);
  const int reads_before = reads;
  if (!wait_for([&] { return reads > reads_before; })) {
    finish();
    FAIL() << "the reader thread never read the status";
  }
  EXPECT_EQ(seq.status().state, RunState::kPaused);
  phase = 3;
  if (!wait_for([&] { return phase == 4; })) {
    finish();
    FAIL() << "the commander thread never queued its resume";
  }
  sim.run();
  finish();
  EXPECT_TRUE(commander_ok);
  EXPECT_TRUE(seq.completed());
  EXPECT_TRUE(consistent);
  EXPECT_GT(reads.load(), 0);
  const auto paused = sim.of(EventKind::kPaused);
  const auto resumed = sim.of(EventKind::kResumed);
  ASSERT_EQ(paused.size(), 1u);
  ASSERT_EQ(resumed.size(), 1u);
  EXPECT_DOUBLE_EQ(paused[0].t, paused_at);
  EXPECT_GE(resumed[0].t, paused_at + 3);
  EXPECT_EQ(seq.status().ticks, static_cast<std::uint64_t>(std::lround(sim.t / kDt)));
}

TEST(Sequencer, HorizonComesFromTheModeInCharge) {
  Sequencer seq;
  ASSERT_EQ(verdict(seq.load(square_mission())), "");
  PerfectTracking sim{seq};
  sim.run_for(1);
  std::array<flight::Setpoint, 21> horizon;
  seq.reference(sim.t, kDt, horizon);
  const double rate = profile::VehicleProfile{}.max_climb_rate_mps;
  // It starts where the vehicle is (a tick ahead at most) ...
  EXPECT_LT((horizon[0].position - sim.vehicle.position).norm(), rate * kDt + 1e-9);
  for (std::size_t k = 1; k < horizon.size(); ++k) {
    // ... and climbs: each point higher (more negative z) by at most climb rate x dt ...
    const double dz = horizon[k - 1].position.z() - horizon[k].position.z();
    EXPECT_GE(dz, 0);
    EXPECT_LE(dz, rate * kDt + 1e-9);
    EXPECT_NEAR(horizon[k].position.x(), 0, 1e-9);
    EXPECT_NEAR(horizon[k].position.y(), 0, 1e-9);
    EXPECT_LT(horizon[k].velocity.z(), -0.9 * rate);  // the velocity climbs with it
  }
  // ... at the climb rate, 1 s into the takeoff: a flat horizon (a hold) is not a takeoff's.
  const double climbed = horizon.front().position.z() - horizon.back().position.z();
  EXPECT_GT(climbed, 0.95 * rate * kDt * (horizon.size() - 1));
  // Paused, the hold is in charge: now the horizon is flat.
  seq.pause();
  sim.run_for(3);
  seq.reference(sim.t, kDt, horizon);
  EXPECT_LT((horizon.back().position - horizon.front().position).norm(), 1e-6);
}

}  // namespace
}  // namespace fms::vm
