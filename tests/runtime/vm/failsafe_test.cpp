// The envelope failsafes in flight: the altitude floor (outside take-off and landing) and a
// persistent overspeed, next to the fence and ceiling. Programs are loaded straight into the
// sequencer, past the gate, as a fault or a bypassed gate would deliver them.
#include <gtest/gtest.h>

#include "harness.h"
#include "vm/sequencer.h"

namespace fms::vm {
namespace {

using testing::PerfectTracking;
using testing::ProgramBuilder;
using testing::verdict;

TEST(Failsafe, DescentBelowTheFloorHoldsAboveIt) {
  Sequencer seq;  // the default profile's floor is 2 m
  ASSERT_EQ(verdict(seq.load(ProgramBuilder().takeoff(-10).fly_to(20, 0, -0.5).land().build())),
            "");
  PerfectTracking sim{seq};
  sim.run();
  const auto failsafes = sim.of(EventKind::kFailsafe);
  ASSERT_EQ(failsafes.size(), 1u);
  EXPECT_NE(failsafes[0].message.find("altitude floor breach: altitude 1.4"), std::string::npos)
      << failsafes[0].message;
  EXPECT_NE(failsafes[0].message.find("below the floor of 2.0"), std::string::npos);
  EXPECT_EQ(failsafes[0].line, 2u);
  EXPECT_EQ(seq.status().last_failsafe, Failsafe::kAltitudeFloor);
  EXPECT_FALSE(seq.completed());
  sim.run_for(20);  // climbs back to a metre above the floor and holds there
  EXPECT_NEAR(sim.vehicle.position.z(), -3, 0.05);
  EXPECT_LT(sim.vehicle.velocity.norm(), 1e-3);
}

TEST(Failsafe, TakeoffAndLandingPassThroughTheFloor) {
  Sequencer seq;
  ASSERT_EQ(
      verdict(seq.load(ProgramBuilder().takeoff(-10).hover(1).land().takeoff(-5).land().build())),
      "");
  PerfectTracking sim{seq};
  sim.run();
  EXPECT_TRUE(seq.completed());
  EXPECT_TRUE(sim.of(EventKind::kFailsafe).empty());
}

TEST(Failsafe, FlyingOnFromTheGroundAfterLandIsCaughtAtTheFloor) {
  Sequencer seq;  // a program the gate refuses (only TakeoffTo may follow Land)
  ASSERT_EQ(verdict(seq.load(ProgramBuilder().takeoff(-10).land().fly_to(20, 0, -10).build())), "");
  PerfectTracking sim{seq};
  sim.run();
  const auto failsafes = sim.of(EventKind::kFailsafe);
  ASSERT_EQ(failsafes.size(), 1u);
  EXPECT_EQ(failsafes[0].line, 3u);
  EXPECT_EQ(seq.status().last_failsafe, Failsafe::kAltitudeFloor);
}

// The perfect tracker flies the reference, which keeps to the profile; a gust (or a faulty
// tracker) is played here by overwriting the velocity the sequencer observes.
void gust(PerfectTracking& sim, double speed_mps, double seconds) {
  const double end = sim.t + seconds;
  while (sim.t < end) {
    sim.vehicle.velocity = {speed_mps, 0, 0};
    sim.tick();
  }
}

TEST(Failsafe, PersistentOverspeedHolds) {
  Sequencer seq;  // maximum 10 m/s; the failsafe is above 11 m/s for 1 s
  ASSERT_EQ(verdict(seq.load(ProgramBuilder().takeoff(-10).hover(60).land().build())), "");
  PerfectTracking sim{seq};
  while (seq.status().line != 2) sim.tick();
  gust(sim, 14, 0.6);  // a short one passes
  sim.run_for(1);
  gust(sim, 10.5, 3);  // within the tolerance
  EXPECT_TRUE(sim.of(EventKind::kFailsafe).empty());
  gust(sim, 14, 1.5);
  const auto failsafes = sim.of(EventKind::kFailsafe);
  ASSERT_EQ(failsafes.size(), 1u);
  EXPECT_NE(failsafes[0].message.find("overspeed: speed 14.0"), std::string::npos)
      << failsafes[0].message;
  EXPECT_NE(failsafes[0].message.find("above the maximum of 10.0"), std::string::npos);
  EXPECT_EQ(failsafes[0].line, 2u);
  EXPECT_EQ(seq.status().last_failsafe, Failsafe::kOverspeed);
  EXPECT_EQ(seq.state(), RunState::kHolding);
}

TEST(Failsafe, AboveTheCeilingIsAGeofenceBreach) {
  SequencerOptions o;
  o.profile.ceiling_m = 20;
  Sequencer seq(o);
  ASSERT_EQ(verdict(seq.load(ProgramBuilder().takeoff(-10).fly_to(0, 0, -40).land().build())), "");
  PerfectTracking sim{seq};
  sim.run();
  ASSERT_EQ(sim.of(EventKind::kFailsafe).size(), 1u);
  EXPECT_EQ(seq.status().last_failsafe, Failsafe::kGeofence);
  sim.run_for(30);
  EXPECT_GE(sim.vehicle.position.z(), -19 - 1e-6);
}

}  // namespace
}  // namespace fms::vm
