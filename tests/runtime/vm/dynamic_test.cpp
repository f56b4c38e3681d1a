// Dynamic VCL: text compiled against the vehicle's current state while it flies, then queued.
#include "dynamic.h"

#include <gtest/gtest.h>

#include "harness.h"

namespace fms::vm {
namespace {

using testing::PerfectTracking;
using testing::ProgramBuilder;

TEST(Dynamic, CompiledFragmentFliesFromWhereTheVehicleIs) {
  Sequencer seq;
  profile::VehicleProfile profile;
  ASSERT_EQ(seq.load(ProgramBuilder("m").takeoff(-10).fly_to(10, 0, -10).build()), "");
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
  ASSERT_EQ(seq.load(ProgramBuilder("m").takeoff(-10).fly_to(10, 0, -10).land().build()), "");
  PerfectTracking sim{seq};
  sim.run_for(2);
  const DynamicResult r = submit_vcl(seq, "FlyTo (0, 5, 0) rel vel 2 mps\nFlyTo (1, 2) abs\n",
                                     Placement::kReplaceRest, profile, "op-bad");
  EXPECT_FALSE(r.ok);
  ASSERT_FALSE(r.diagnostics.empty());
  EXPECT_EQ(r.diagnostics[0].line, 2u);
  EXPECT_EQ(r.diagnostics[0].file, "op-bad");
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
  ASSERT_EQ(seq.load(ProgramBuilder("m").takeoff(-10).fly_to(10, 0, -10).land().build()), "");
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
  ASSERT_EQ(seq.load(ProgramBuilder("m").takeoff(-10).hover(30).build()), "");
  PerfectTracking sim{seq};
  sim.run_for(12);
  const DynamicResult r =
      submit_vcl(seq, "FlyTo (10, 0, -10) abs vel 40 mps\n", Placement::kInsertNext, profile);
  EXPECT_FALSE(r.ok);  // faster than the profile's maximum
  EXPECT_EQ(seq.status().queued_instructions, 0u);
}

// Bytecode fragments (an upload, the planner) pass the same gate as compiled ones.
TEST(Dynamic, BytecodeFragmentPassesTheGateBeforeItIsQueued) {
  Sequencer seq;
  profile::VehicleProfile profile;
  ASSERT_EQ(seq.load(ProgramBuilder("m").takeoff(-10).hover(30).build()), "");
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
