// The sequencer's lookahead: the running mode is told the flight instruction that follows it
// (through Repeat/Next, and as dynamic commands change the queue), and a pass-by hands over to
// the next mode on the planned turn. Flown with the perfect tracker of harness.h.
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "harness.h"

namespace fms::vm {
namespace {

using Eigen::Vector3d;
using testing::PerfectTracking;
using testing::ProgramBuilder;
using testing::verdict;

// Forwards to the real mode and logs (line of the mode, line of the successor it was told).
class Recorder final : public flight::Mode {
 public:
  Recorder(std::unique_ptr<flight::Mode> inner, std::uint32_t line,
           std::vector<std::pair<std::uint32_t, std::uint32_t>>* log)
      : inner_(std::move(inner)), line_(line), log_(log) {}
  const char* name() const override { return inner_->name(); }
  void start(const flight::Kinematics& now, double t) override { inner_->start(now, t); }
  void start_after(const flight::Handover& h, double t) override { inner_->start_after(h, t); }
  void set_next(const bytecode::Instruction* next, double t) override {
    log_->push_back({line_, next ? next->line : 0});
    inner_->set_next(next, t);
  }
  std::optional<flight::Handover> handover(double t) const override { return inner_->handover(t); }
  flight::Setpoint reference(double t) const override { return inner_->reference(t); }
  flight::ModeStatus check(const flight::Kinematics& now, double t) override {
    return inner_->check(now, t);
  }
  double nominal_duration_s() const override { return inner_->nominal_duration_s(); }
  double progress(double t) const override { return inner_->progress(t); }
  Eigen::Vector3d goal() const override { return inner_->goal(); }

 private:
  std::unique_ptr<flight::Mode> inner_;
  std::uint32_t line_;
  std::vector<std::pair<std::uint32_t, std::uint32_t>>* log_;
};

struct Track {
  double closest = 1e9;  // to the corner's waypoint
  double max_step = 0;   // largest move in one tick
  double off_line = 0;   // largest |x - 40| once past the turn, on the leg north of it
};

Track fly_and_watch(PerfectTracking& sim, const Vector3d& corner) {
  Track tr;
  Vector3d prev = sim.vehicle.position;
  do {
    sim.tick();
    const Vector3d& p = sim.vehicle.position;
    tr.closest = std::min(tr.closest, (p - corner).norm());
    tr.max_step = std::max(tr.max_step, (p - prev).norm());
    if (p.y() > 5 && p.z() < -9) tr.off_line = std::max(tr.off_line, std::abs(p.x() - 40));
    prev = p;
  } while (!sim.seq.finished() && sim.t < 300);
  return tr;
}

constexpr auto kPassby = bytecode::Transit::kPassby;

// Up, east to (40, 0) passing by, north to (40, 40), down.
bytecode::Program pass_by_then_north() {
  return ProgramBuilder("m")
      .takeoff(-10)
      .fly_to(40, 0, -10, 5, kPassby)
      .fly_to(40, 40, -10)
      .land()
      .build();
}

TEST(Lookahead, TheRunningModeIsToldItsSuccessorThroughLoops) {
  std::vector<std::pair<std::uint32_t, std::uint32_t>> told;
  SequencerOptions options;
  options.make_mode = [&](const bytecode::Instruction& ins, const profile::VehicleProfile& p) {
    return std::make_unique<Recorder>(flight::make_mode(ins, p), ins.line, &told);
  };
  Sequencer seq(options);
  ProgramBuilder b("m");
  b.takeoff(-10);                                                                          // line 1
  b.repeat(2, [&] { b.fly_to(20, 0, -10, 5, kPassby).fly_to(20, 20, -10, 5, kPassby); });  // 2-5
  b.fly_to(0, 0, -10).land();  // lines 6, 7
  ASSERT_EQ(verdict(seq.load(b.build())), "");
  PerfectTracking sim{seq};
  sim.run();
  ASSERT_TRUE(seq.completed());
  EXPECT_EQ(told, (std::vector<std::pair<std::uint32_t, std::uint32_t>>{
                      {1, 3}, {3, 4}, {4, 3}, {3, 4}, {4, 6}, {6, 7}, {7, 0}}));
}

TEST(Lookahead, BatchPassByTurnsBeforeTheWaypointAndFliesTheNextLegOnItsLine) {
  Sequencer seq;
  ASSERT_EQ(verdict(seq.load(pass_by_then_north())), "");
  PerfectTracking sim{seq};
  const Track tr = fly_and_watch(sim, {40, 0, -10});
  EXPECT_TRUE(seq.completed());
  EXPECT_LE(tr.closest, 2.5 + 1e-6);  // pass_radius_m - path::kTrackingMarginM
  EXPECT_LT(tr.off_line, 1e-6);
  EXPECT_LE(tr.max_step, 5 * testing::kDt + 1e-6);
}

TEST(Lookahead, ACommandAppendedBeforeTheTurnIsTurnedInto) {
  Sequencer seq;
  ASSERT_EQ(
      verdict(seq.load(ProgramBuilder("m").takeoff(-10).fly_to(40, 0, -10, 5, kPassby).build())),
      "");
  PerfectTracking sim{seq};
  while (sim.vehicle.position.x() < 15) sim.tick();
  ASSERT_EQ(verdict(seq.submit(ProgramBuilder("a").fly_to(40, 40, -10).land().build(),
                               Placement::kAppend)),
            "");
  const Track tr = fly_and_watch(sim, {40, 0, -10});
  EXPECT_TRUE(seq.completed());
  EXPECT_LE(tr.closest, 2.5 + 1e-6);
  EXPECT_LT(tr.off_line, 1e-6);
  EXPECT_LE(tr.max_step, 5 * testing::kDt + 1e-6);
}

TEST(Lookahead, ACommandAppendedWhilePausedIsTurnedIntoAfterTheResume) {
  Sequencer seq;
  ASSERT_EQ(
      verdict(seq.load(ProgramBuilder("m").takeoff(-10).fly_to(40, 0, -10, 5, kPassby).build())),
      "");
  PerfectTracking sim{seq};
  while (sim.vehicle.position.x() < 15) sim.tick();
  seq.pause();
  sim.run_for(2);
  ASSERT_EQ(verdict(seq.submit(ProgramBuilder("a").fly_to(40, 40, -10).land().build(),
                               Placement::kAppend)),
            "");
  sim.run_for(2);
  seq.resume();
  const Track tr = fly_and_watch(sim, {40, 0, -10});
  EXPECT_TRUE(seq.completed());
  EXPECT_LE(tr.closest, 2.5 + 1e-6);
  EXPECT_LT(tr.off_line, 1e-6);
}

// Paused after its turn's entry (braking to rest carries it past), a pass-by resumed turns from
// where it stopped, on a tighter arc, instead of running on through its waypoint and blending
// the next leg out of the velocity (which swung past the corner).
TEST(Lookahead, APassByResumedPastItsTurnsEntryTurnsFromWhereItStopped) {
  Sequencer seq;
  ASSERT_EQ(verdict(seq.load(ProgramBuilder("m")
                                 .takeoff(-10)
                                 .fly_to(40, 0, -10, 2, kPassby)  // the turn begins 0.71 m short
                                 .fly_to(40, 40, -10)
                                 .land()
                                 .build())),
            "");
  PerfectTracking sim{seq};
  while (sim.vehicle.position.x() < 38) sim.tick();
  seq.pause();  // braking from 2 m/s takes 1.33 m: it stops 0.67 m short, past the entry
  sim.run_for(5);
  ASSERT_GT(sim.vehicle.position.x(), 39.29);
  ASSERT_LT(sim.vehicle.position.x(), 40);
  seq.resume();
  double furthest_x = 0;
  do {
    sim.tick();
    furthest_x = std::max(furthest_x, sim.vehicle.position.x());
  } while (!seq.finished() && sim.t < 200);
  EXPECT_TRUE(seq.completed());
  EXPECT_LE(furthest_x, 40 + 1e-6);  // never past the corner
}

// Learnt after the point where its turn would have begun, the next leg is still turned into,
// on a tighter arc from where the vehicle is (braking harder than the profile's rate if it must),
// never by running on at speed and blending the next leg out of a 5 m/s sideways velocity, which
// swung 12 m past the corner.
TEST(Lookahead, ACommandAppendedPastWhereItsTurnWouldBeginIsStillTurnedInto) {
  Sequencer seq;
  ASSERT_EQ(
      verdict(seq.load(ProgramBuilder("m").takeoff(-10).fly_to(40, 0, -10, 5, kPassby).build())),
      "");
  PerfectTracking sim{seq};
  while (sim.vehicle.position.x() < 36.8) sim.tick();  // the turn at 5 m/s begins at x = 35.6
  ASSERT_EQ(verdict(seq.submit(ProgramBuilder("a").fly_to(40, 40, -10).land().build(),
                               Placement::kAppend)),
            "");
  double furthest_x = 0;
  do {
    sim.tick();
    furthest_x = std::max(furthest_x, sim.vehicle.position.x());
  } while (!seq.finished() && sim.t < 200);
  EXPECT_TRUE(seq.completed());
  EXPECT_LE(furthest_x, 40 + 1e-6);
}

TEST(Lookahead, ACommandInsertedDuringTheTurnLetsTheTurnFinishSmoothly) {
  Sequencer seq;
  ASSERT_EQ(verdict(seq.load(pass_by_then_north())), "");
  PerfectTracking sim{seq};
  while (sim.vehicle.position.y() < 0.5) sim.tick();  // turning towards (40, 40)
  ASSERT_EQ(
      verdict(seq.submit(ProgramBuilder("i").fly_to(60, 0, -10).build(), Placement::kInsertNext)),
      "");
  const Track tr = fly_and_watch(sim, {40, 0, -10});
  EXPECT_TRUE(seq.completed());
  EXPECT_LE(tr.closest, 2.5 + 1e-6);  // the turn was flown as planned
  // No jump anywhere; the inserted leg blends out the velocity the turn left it (at most the
  // leg's speed plus the blend's 5.4 %).
  EXPECT_LE(tr.max_step, 5 * 1.06 * testing::kDt);
  std::vector<std::string> started;
  for (const Event& e : sim.of(EventKind::kModeStarted))
    started.push_back(e.source + ":" + std::to_string(e.line));
  EXPECT_EQ(started, (std::vector<std::string>{"m:1", "m:2", "i:1", "m:3", "m:4"}));
}

}  // namespace
}  // namespace fms::vm
