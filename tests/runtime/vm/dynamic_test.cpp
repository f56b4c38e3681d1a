// Dynamic VCL: text compiled against the vehicle's current state while it flies, then queued.
#include "vm/dynamic.h"

#include <gtest/gtest.h>

#include "harness.h"

namespace fms::vm {
namespace {

using testing::PerfectTracking;
using testing::ProgramBuilder;
using testing::verdict;

std::vector<std::string> started_sources(const PerfectTracking& sim) {
  std::vector<std::string> out;
  for (const Event& e : sim.of(EventKind::kModeStarted))
    out.push_back(e.source + ":" + std::to_string(e.line));
  return out;
}

TEST(Dynamic, CompiledFragmentFliesFromWhereTheVehicleIs) {
  Sequencer seq;
  profile::VehicleProfile profile;
  ASSERT_EQ(verdict(seq.load(ProgramBuilder("m").takeoff(-10).fly_to(10, 0, -10).build())), "");
  PerfectTracking sim{seq};
  while (seq.status().line != 2) sim.tick();
  // Airborne now: the fragment may start with any command; rel is relative to where the
  // vehicle will be when the command starts (after the FlyTo in progress).
  const DynamicResult r =
      submit_vcl(seq, "FlyTo (0, 5, 0) rel vel 2 mps\nLand\n", Placement::kAppend, profile, "op-1");
  ASSERT_TRUE(r.ok) << r.error;
  sim.run();
  EXPECT_TRUE(seq.completed());
  const auto started = sim.of(EventKind::kModeStarted);
  ASSERT_EQ(started.size(), 4u);
  EXPECT_EQ(started[2].source, "op-1");
  EXPECT_EQ(started[2].line, 1u);
  EXPECT_EQ(started[3].command, "Land");
  EXPECT_NEAR(sim.vehicle.position.x(), 10, 0.5);
  EXPECT_NEAR(sim.vehicle.position.y(), 5, 0.5);
}

TEST(Dynamic, FragmentThatFailsToCompileChangesNothing) {
  Sequencer seq;
  profile::VehicleProfile profile;
  ASSERT_EQ(verdict(seq.load(ProgramBuilder("m").takeoff(-10).fly_to(10, 0, -10).land().build())),
            "");
  PerfectTracking sim{seq};
  sim.run_for(2);
  const DynamicResult r = submit_vcl(seq, "FlyTo (0, 5, 0) rel vel 2 mps\nFlyTo (1, 2) abs\n",
                                     Placement::kReplaceRest, profile, "op-bad");
  EXPECT_FALSE(r.ok);
  ASSERT_FALSE(r.diagnostics.empty());
  EXPECT_EQ(r.diagnostics[0].line, 2u);
  EXPECT_EQ(r.diagnostics[0].file, "op-bad");
  // The count is of the diagnostics returned (it read "rejected, 0 error(s)": counted after
  // they were moved out).
  EXPECT_EQ(r.error, "op-bad: rejected, " + std::to_string(compiler::error_count(r.diagnostics)) +
                         " error(s)");
  EXPECT_EQ(r.error.find("rejected, 0 error"), std::string::npos) << r.error;
  sim.run();
  EXPECT_TRUE(seq.completed());
  EXPECT_EQ(sim.of(EventKind::kModeStarted).size(), 3u);
  EXPECT_TRUE(sim.of(EventKind::kCommandsQueued).empty());
}

TEST(Dynamic, OnTheGroundTheFragmentMustTakeOffFirst) {
  Sequencer seq;
  profile::VehicleProfile profile;
  PerfectTracking sim{seq};
  sim.tick();
  const DynamicResult bad = submit_vcl(seq, "FlyTo (5, 0, -10) abs\n", Placement::kAppend, profile);
  EXPECT_FALSE(bad.ok);
  const DynamicResult good =
      submit_vcl(seq, "TakeoffTo (0, 0, -5) abs\nLand\n", Placement::kAppend, profile);
  ASSERT_TRUE(good.ok) << good.error;
  sim.run();
  EXPECT_TRUE(seq.completed());
  EXPECT_EQ(sim.of(EventKind::kModeStarted).size(), 2u);
}

TEST(Dynamic, AppendedBehindALandMustTakeOffAgain) {
  Sequencer seq;
  profile::VehicleProfile profile;
  ASSERT_EQ(verdict(seq.load(ProgramBuilder("m").takeoff(-10).fly_to(10, 0, -10).land().build())),
            "");
  PerfectTracking sim{seq};
  sim.run_for(3);  // airborne, but the queue ends on the ground
  EXPECT_TRUE(seq.status().on_ground_after_queue);
  EXPECT_FALSE(seq.status().on_ground_after_current);
  EXPECT_FALSE(submit_vcl(seq, "FlyTo (0, 5, -10) abs\n", Placement::kAppend, profile).ok);
  // Inserted next it runs while still airborne: no takeoff needed.
  EXPECT_TRUE(submit_vcl(seq, "Hover (0, 0, 0) rel 1 sec\n", Placement::kInsertNext, profile).ok);
  const DynamicResult again =
      submit_vcl(seq, "TakeoffTo (0, 0, -6) rel\nLand\n", Placement::kAppend, profile, "again");
  ASSERT_TRUE(again.ok) << again.error;
  sim.run();
  EXPECT_TRUE(seq.completed());
  EXPECT_EQ(sim.of(EventKind::kModeStarted).size(), 6u);
  EXPECT_NEAR(sim.vehicle.position.x(), 10, 0.5);
}

TEST(Dynamic, FragmentIsCheckedAgainstTheProfile) {
  Sequencer seq;
  profile::VehicleProfile profile;
  ASSERT_EQ(verdict(seq.load(ProgramBuilder("m").takeoff(-10).hover(30).build())), "");
  PerfectTracking sim{seq};
  sim.run_for(12);
  const DynamicResult r =
      submit_vcl(seq, "FlyTo (10, 0, -10) abs vel 40 mps\n", Placement::kInsertNext, profile);
  EXPECT_FALSE(r.ok);  // faster than the profile's maximum
  EXPECT_EQ(seq.status().queued_instructions, 0u);
}

// A replacing fragment starts at once, from the vehicle's velocity: turning away from a
// fast course swings the vehicle out along it, and the compiler checks that swing against the
// fence on the reference the modes fly from that velocity. The same turn from a standstill, or a
// fragment that keeps the course, is fine.
TEST(Dynamic, ReplaceIsCheckedFromTheVehiclesVelocity) {
  SequencerOptions o;
  o.profile.geofence.y_max_m = 100;
  Sequencer seq(o);
  ASSERT_EQ(verdict(seq.load(ProgramBuilder("m").takeoff(-10).fly_to(0, 200, -10, 8).build())), "");
  PerfectTracking sim{seq};
  while (sim.vehicle.position.y() < 75 && sim.t < 120) sim.tick();
  ASSERT_GT(sim.vehicle.velocity.y(), 7.9);
  const std::string y = std::to_string(sim.vehicle.position.y());
  const std::string turn_west = "FlyTo (-50, " + y + ", -10) abs\nLand\n";
  const DynamicResult turned = submit_vcl(seq, turn_west, Placement::kReplaceRest, o.profile, "r");
  EXPECT_FALSE(turned.ok);
  ASSERT_FALSE(turned.diagnostics.empty());
  EXPECT_NE(turned.diagnostics[0].message.find("leaves the geofence at"), std::string::npos)
      << turned.diagnostics[0].message;
  EXPECT_NE(turned.diagnostics[0].message.find("during this FlyTo: y = 10"), std::string::npos)
      << turned.diagnostics[0].message;
  // Keeping the course (and stopping short of the fence) is accepted at the same speed.
  const DynamicResult straight =
      submit_vcl(seq, "FlyTo (0, 95, -10) abs\nLand\n", Placement::kReplaceRest, o.profile, "s");
  ASSERT_TRUE(straight.ok) << straight.error
                           << (straight.diagnostics.empty() ? "" : straight.diagnostics[0].message);
  sim.run();
  EXPECT_TRUE(seq.completed());
  EXPECT_TRUE(sim.of(EventKind::kFailsafe).empty());
  EXPECT_NEAR(sim.vehicle.position.y(), 95, 0.5);
  // Hovering, the turn that was refused at speed is accepted.
  Sequencer still(o);
  ASSERT_EQ(
      verdict(still.load(ProgramBuilder("m").takeoff(-10).fly_to(0, 80, -10).hover(30).build())),
      "");
  PerfectTracking sim2{still};
  while (std::string(still.status().command) != "Hover" && sim2.t < 120) sim2.tick();
  sim2.run_for(1);
  ASSERT_LT(sim2.vehicle.velocity.norm(), 0.01);
  const DynamicResult from_rest =
      submit_vcl(still, "FlyTo (-50, 80, -10) abs\nLand\n", Placement::kReplaceRest, o.profile);
  EXPECT_TRUE(from_rest.ok) << from_rest.error;
}

// Replacing while paused drops the suspended mode at once, but the new commands wait for the
// resume; then they fly from where the pause left the vehicle.
TEST(Dynamic, ReplaceWhilePausedWaitsForTheResume) {
  Sequencer seq;
  profile::VehicleProfile profile;
  ASSERT_EQ(verdict(seq.load(ProgramBuilder("m").takeoff(-10).fly_to(40, 0, -10).land().build())),
            "");
  PerfectTracking sim{seq};
  while (seq.status().line != 2) sim.tick();
  sim.run_for(4);
  seq.pause();
  sim.run_for(8);
  ASSERT_LT(sim.vehicle.velocity.norm(), 1e-6);
  const Eigen::Vector3d held = sim.vehicle.position;
  const DynamicResult r = submit_vcl(seq, "FlyTo (0, 10, 0) rel vel 2 mps\nLand\n",
                                     Placement::kReplaceRest, profile, "r");
  ASSERT_TRUE(r.ok) << r.error;
  sim.run_for(10);
  EXPECT_EQ(seq.state(), RunState::kPaused);
  EXPECT_LT((sim.vehicle.position - held).norm(), 1e-9);  // still held
  const auto preempted = sim.of(EventKind::kModePreempted);
  ASSERT_EQ(preempted.size(), 1u);
  EXPECT_EQ(preempted[0].line, 2u);
  seq.resume();
  sim.run();
  EXPECT_TRUE(seq.completed());
  EXPECT_EQ(started_sources(sim), (std::vector<std::string>{"m:1", "m:2", "r:1", "r:2"}));
  EXPECT_NEAR(sim.vehicle.position.x(), held.x(), 0.5);
  EXPECT_NEAR(sim.vehicle.position.y(), held.y() + 10, 0.5);
  EXPECT_NEAR(sim.vehicle.position.z(), 0, 0.2);
}

// After a failsafe, replacing the rest is a new plan: flown to its end it counts as
// completed. Appending only continues the failed one, which stays failed.
TEST(Dynamic, ReplaceAfterAFailsafeIsANewPlan) {
  for (const Placement placement : {Placement::kReplaceRest, Placement::kAppend}) {
    SequencerOptions o;
    o.profile.geofence.x_max_m = 30;
    Sequencer seq(o);
    ASSERT_EQ(verdict(seq.load(ProgramBuilder("m").takeoff(-10).fly_to(60, 0, -10).land().build())),
              "");
    PerfectTracking sim{seq};
    sim.run();
    ASSERT_EQ(seq.status().last_failsafe, Failsafe::kGeofence);
    sim.run_for(20);
    ASSERT_EQ(seq.state(), RunState::kHolding);
    const DynamicResult r =
        submit_vcl(seq, "FlyTo (0, 0, -10) abs\nLand\n", placement, o.profile, "after");
    ASSERT_TRUE(r.ok) << r.error;
    sim.run();
    EXPECT_EQ(seq.completed(), placement == Placement::kReplaceRest);
    EXPECT_EQ(seq.state(), RunState::kIdle);
    const auto started = started_sources(sim);
    ASSERT_EQ(started.size(), 4u);
    EXPECT_EQ(started[2], "after:1");
    EXPECT_EQ(started[3], "after:2");
    EXPECT_NEAR(sim.vehicle.position.x(), 0, 0.5);
    EXPECT_NEAR(sim.vehicle.position.z(), 0, 0.2);
  }
}

// Bytecode fragments (an upload, the planner) pass the same gate as compiled ones.
TEST(Dynamic, BytecodeFragmentPassesTheGateBeforeItIsQueued) {
  Sequencer seq;
  profile::VehicleProfile profile;
  ASSERT_EQ(verdict(seq.load(ProgramBuilder("m").takeoff(-10).hover(30).build())), "");
  PerfectTracking sim{seq};
  while (seq.status().line != 2) sim.tick();
  const std::uint32_t queued = seq.status().queued_instructions;

  // 120 m/s: valid bytecode, outside the vehicle's envelope.
  DynamicResult fast = submit(seq, ProgramBuilder("up-1").fly_to(20, 0, -10, 120).build(),
                              Placement::kAppend, profile, "up-1");
  EXPECT_FALSE(fast.ok);
  ASSERT_EQ(compiler::error_count(fast.diagnostics), 1u);
  EXPECT_EQ(compiler::format_diagnostic(fast.diagnostics[0]),
            "up-1: instruction 0 (line 1, FlyTo): velocity 120 m/s exceeds the vehicle's "
            "maximum speed of 10 m/s\n");
  EXPECT_NE(fast.error.find("refused by the gate"), std::string::npos);

  // Into the ground, from where the vehicle is (rel: 10 m below it is z = 0).
  bytecode::Program down = ProgramBuilder("up-2").fly_to(0, 0, 10).build();
  down.code[0].frame = bytecode::Frame::kRel;
  DynamicResult ground = submit(seq, down, Placement::kInsertNext, profile, "up-2");
  EXPECT_FALSE(ground.ok);
  ASSERT_FALSE(ground.diagnostics.empty());
  EXPECT_NE(ground.diagnostics[0].message.find("is below the floor of 2 m"), std::string::npos)
      << ground.diagnostics[0].message;
  sim.tick();
  EXPECT_EQ(seq.status().queued_instructions, queued);  // nothing queued

  DynamicResult fine = submit(seq, ProgramBuilder("up-3").fly_to(20, 0, -10).land().build(),
                              Placement::kAppend, profile, "up-3");
  EXPECT_TRUE(fine.ok) << fine.error;
  sim.run();
  EXPECT_TRUE(seq.completed());
  EXPECT_NEAR(sim.vehicle.position.x(), 20, 0.5);
}

TEST(Dynamic, BytecodeFragmentOnTheGroundMustTakeOffFirst) {
  Sequencer seq;
  profile::VehicleProfile profile;
  DynamicResult r = submit(seq, ProgramBuilder("up").fly_to(20, 0, -10).build(), Placement::kAppend,
                           profile, "up");
  EXPECT_FALSE(r.ok);
  ASSERT_FALSE(r.diagnostics.empty());
  EXPECT_NE(r.diagnostics[0].message.find("the first flight command must be TakeoffTo"),
            std::string::npos);
}

}  // namespace
}  // namespace fms::vm
