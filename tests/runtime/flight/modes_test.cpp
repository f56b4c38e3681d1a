// Each mode in isolation: its reference (continuity, limits, where it ends) and its completion
// test, flown by a perfect tracker (the vehicle is exactly where the reference says).
#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "flight/leg.h"
#include "flight/mode.h"

namespace fms::flight {
namespace {

using bytecode::Frame;
using bytecode::HeadingMode;
using bytecode::Instruction;
using bytecode::Opcode;
using bytecode::Transit;
using Eigen::Vector3d;

constexpr double kDt = 0.05;
constexpr double kPi = std::numbers::pi;

Kinematics at(const Setpoint& s) {
  return {s.position, s.velocity, s.heading};
}
Kinematics still(double x, double y, double z, double heading = 0) {
  return {{x, y, z}, Vector3d::Zero(), heading};
}

struct Flight {
  bool done = false;
  bool failed = false;
  double t_end = 0;
  Kinematics final;
  double max_speed = 0, max_climb = 0, max_descent = 0, max_accel = 0, max_yaw_rate = 0;
  double max_jump = 0;  // largest reference position change in one step, m
};

// Starts the mode at t = 0 from `start` and tracks it perfectly until it reports completion.
Flight fly(Mode& mode, const Kinematics& start, double t_max = 300) {
  Flight f;
  mode.start(start, 0);
  Kinematics now = start;
  Setpoint prev = mode.reference(0);
  f.max_jump = (prev.position - start.position).norm();
  for (double t = 0; t <= t_max; t += kDt) {
    const ModeStatus s = mode.check(now, t);
    if (s != ModeStatus::kRunning) {
      f.done = s == ModeStatus::kDone;
      f.failed = s == ModeStatus::kFailed;
      f.t_end = t;
      break;
    }
    const Setpoint r = mode.reference(t + kDt);
    f.max_jump = std::max(f.max_jump, (r.position - prev.position).norm());
    f.max_speed = std::max(f.max_speed, r.velocity.norm());
    f.max_climb = std::max(f.max_climb, -r.velocity.z());
    f.max_descent = std::max(f.max_descent, r.velocity.z());
    f.max_accel = std::max(f.max_accel, (r.velocity - prev.velocity).norm() / kDt);
    f.max_yaw_rate = std::max(f.max_yaw_rate, std::abs(wrap_angle(r.heading - prev.heading)) / kDt);
    prev = r;
    now = at(r);
  }
  f.final = now;
  return f;
}

Instruction make(Opcode op, double x = 0, double y = 0, double z = 0) {
  Instruction ins;
  ins.op = op;
  ins.x = x;
  ins.y = y;
  ins.z = z;
  ins.line = 1;
  return ins;
}

Instruction fly_to(double x, double y, double z, double vel, Transit transit = Transit::kStopover) {
  Instruction ins = make(Opcode::kFlyTo, x, y, z);
  ins.vel = vel;
  ins.transit = transit;
  ins.heading_mode = HeadingMode::kAuto;
  return ins;
}

class Modes : public ::testing::Test {
 protected:
  profile::VehicleProfile p;
  double yaw_rate() const { return p.max_yaw_rate_deg_s * kPi / 180; }
};

TEST_F(Modes, ReferenceVelocityIsTheDerivativeOfPosition) {
  // A leg entered sideways, to exercise the blend as well as the profile.
  const StraightLeg leg({0, 0, -10}, {40, 0, -10}, {1, 3, 0}, 5, false, p);
  for (double t = 0.01; t < leg.duration() + 2; t += 0.1) {
    const Vector3d numeric = (leg.position(t + 1e-5) - leg.position(t - 1e-5)) / 2e-5;
    EXPECT_LT((numeric - leg.velocity(t)).norm(), 1e-4) << "t=" << t;
  }
  EXPECT_LT((leg.velocity(0) - Vector3d(1, 3, 0)).norm(), 1e-12);
  EXPECT_LT((leg.position(leg.duration()) - Vector3d(40, 0, -10)).norm(), 1e-9);
}

TEST_F(Modes, TakeoffClimbsAtTheClimbRateThenHolds) {
  auto m = make_mode(make(Opcode::kTakeoffTo, 0, 0, -10), p);
  const Flight f = fly(*m, still(0, 0, 0, 0.3));
  ASSERT_TRUE(f.done);
  EXPECT_LT((f.final.position - Vector3d(0, 0, -10)).norm(), p.acceptance_radius_m);
  EXPECT_LE(f.max_climb, p.max_climb_rate_mps + 1e-9);
  EXPECT_GT(f.max_climb, 0.99 * p.max_climb_rate_mps);
  EXPECT_LE(f.max_accel, p.max_accel_mps2 + 1e-6);
  EXPECT_DOUBLE_EQ(f.final.heading, 0.3);  // heading kept
  // 10 m at 1.5 m/s with 1 s ramps each end: 10/1.5 + 1 s.
  EXPECT_NEAR(f.t_end, 10 / 1.5 + 1.5 / 1.5, 2 * kDt);
  EXPECT_NEAR(m->nominal_duration_s(), 10 / 1.5 + 1, 1e-9);
  EXPECT_DOUBLE_EQ(m->progress(f.t_end), 1.0);
}

TEST_F(Modes, TakeoffRelIsRelativeToTheStart) {
  Instruction ins = make(Opcode::kTakeoffTo, 5, -3, -8);
  ins.frame = Frame::kRel;
  auto m = make_mode(ins, p);
  const Flight f = fly(*m, still(100, 50, 0));
  ASSERT_TRUE(f.done);
  EXPECT_LT((m->goal() - Vector3d(105, 47, -8)).norm(), 1e-12);
  EXPECT_LT((f.final.position - m->goal()).norm(), p.acceptance_radius_m);
}

TEST_F(Modes, TakeoffIsNotDoneWhileTheVehicleLags) {
  auto m = make_mode(make(Opcode::kTakeoffTo, 0, 0, -10), p);
  m->start(still(0, 0, 0), 0);
  // Long after the reference has arrived, a vehicle still on the ground has not taken off;
  // one hovering at the target but still moving has not either.
  EXPECT_EQ(m->check(still(0, 0, 0), 100), ModeStatus::kRunning);
  EXPECT_EQ(m->check({{0, 0, -10}, {0, 0, 1}, 0}, 100), ModeStatus::kRunning);
  EXPECT_EQ(m->check(still(0.2, 0, -10.2), 100), ModeStatus::kDone);
}

TEST_F(Modes, FlyToStopoverStopsAtTheWaypointFacingTheLeg) {
  auto m = make_mode(fly_to(30, 40, -10, 4), p);
  const Flight f = fly(*m, still(0, 0, -10, 0));
  ASSERT_TRUE(f.done);
  EXPECT_LT((f.final.position - Vector3d(30, 40, -10)).norm(), 1e-6);
  EXPECT_LT(f.final.velocity.norm(), 1e-9);
  EXPECT_NEAR(f.max_speed, 4, 1e-9);
  EXPECT_NEAR(f.final.heading, std::atan2(40, 30), 1e-12);  // autoheading
  EXPECT_LE(f.max_yaw_rate, yaw_rate() + 1e-9);
  EXPECT_LE(f.max_accel, p.max_accel_mps2 + 1e-6);
}

TEST_F(Modes, FlyToRespectsTheDescentRate) {
  auto m = make_mode(fly_to(10, 0, -2, 8), p);  // 8 m down over 10 m: steeper than allowed
  const Flight f = fly(*m, still(0, 0, -10));
  ASSERT_TRUE(f.done);
  EXPECT_LE(f.max_descent, p.max_descent_rate_mps + 1e-9);
}

TEST_F(Modes, FlyToFixedHeading) {
  Instruction ins = fly_to(0, 20, -10, 3);
  ins.heading_mode = HeadingMode::kFixed;
  ins.heading = kPi;  // backwards-ish
  auto m = make_mode(ins, p);
  const Flight f = fly(*m, still(0, 0, -10, 0));
  ASSERT_TRUE(f.done);
  EXPECT_NEAR(std::abs(f.final.heading), kPi, 1e-9);
}

TEST_F(Modes, FlyToStopoverNeedsTheAcceptanceRadiusAndStopSpeed) {
  auto m = make_mode(fly_to(20, 0, -10, 5), p);
  m->start(still(0, 0, -10), 0);
  const double late = m->nominal_duration_s() + 1;
  EXPECT_EQ(m->check(still(20 - 1.01 * p.acceptance_radius_m, 0, -10), late), ModeStatus::kRunning);
  EXPECT_EQ(m->check({{20, 0, -10}, {1.1 * p.stop_speed_mps, 0, 0}, 0}, late),
            ModeStatus::kRunning);
  EXPECT_EQ(m->check(still(20, 0, -10), 1.0), ModeStatus::kRunning);  // reference not there yet
  EXPECT_EQ(m->check(still(20, 0.9 * p.acceptance_radius_m, -10), late), ModeStatus::kDone);
}

TEST_F(Modes, FlyToPassbyHandsOverAtSpeedAndTheNextLegIsSmooth) {
  auto first = make_mode(fly_to(40, 0, -10, 5, Transit::kPassby), p);
  const Flight f = fly(*first, still(0, 0, -10));
  ASSERT_TRUE(f.done);
  // Done at the pass radius, still at cruise speed.
  EXPECT_NEAR((f.final.position - Vector3d(40, 0, -10)).norm(), p.pass_radius_m, 5 * kDt);
  EXPECT_NEAR(f.final.velocity.norm(), 5, 1e-9);
  // The next leg turns 90 degrees; its reference begins at the vehicle with the vehicle's
  // velocity, and stays within the acceleration limit through the corner.
  auto second = make_mode(fly_to(40, 40, -10, 5), p);
  const Flight g = fly(*second, f.final);
  ASSERT_TRUE(g.done);
  EXPECT_LT(g.max_jump, 1.055 * 5 * kDt);
  EXPECT_LE(g.max_accel, p.max_accel_mps2 * (1 + 1e-6));
  EXPECT_LT((g.final.position - Vector3d(40, 40, -10)).norm(), 1e-6);
}

TEST_F(Modes, FlyToPassbyIsDoneOnceTheWaypointPlaneIsCrossed) {
  auto m = make_mode(fly_to(40, 0, -10, 5, Transit::kPassby), p);
  m->start(still(0, 0, -10), 0);
  EXPECT_EQ(m->check(still(39, 10, -10), 5), ModeStatus::kRunning);  // wide of it, short
  EXPECT_EQ(m->check(still(40.5, 10, -10), 5), ModeStatus::kDone);   // wide of it, past it
}

TEST_F(Modes, MoveToHoldsOneHeadingThroughout) {
  Instruction ins = make(Opcode::kMoveTo, 20, 20, -10);
  ins.vel = 3;
  ins.heading_mode = HeadingMode::kKeep;
  auto m = make_mode(ins, p);
  const Flight f = fly(*m, still(0, 0, -10, 1.0));
  ASSERT_TRUE(f.done);
  EXPECT_DOUBLE_EQ(f.final.heading, 1.0);
  EXPECT_DOUBLE_EQ(f.max_yaw_rate, 0.0);
  EXPECT_LT((f.final.position - Vector3d(20, 20, -10)).norm(), 1e-6);

  ins.heading_mode = HeadingMode::kAuto;  // the bearing from the start, then constant
  auto a = make_mode(ins, p);
  const Flight g = fly(*a, still(0, 0, -10, 0));
  EXPECT_NEAR(g.final.heading, kPi / 4, 1e-12);
}

TEST_F(Modes, BankToTurnFollowsTheArc) {
  for (const double turn : {kPi / 2, -kPi / 2, 2 * kPi}) {
    Instruction ins = make(Opcode::kBankToTurn);
    ins.turn = turn;
    ins.radius = 20;
    ins.vel = 5;
    auto m = make_mode(ins, p);
    // Entering northbound at speed: the arc is tangent to the course.
    const Kinematics start{{0, 0, -15}, {5, 0, 0}, 0};
    const Flight f = fly(*m, start);
    ASSERT_TRUE(f.done) << turn;
    // Right turn (positive) curves east about (0, 20); left about (0, -20).
    const double sign = turn > 0 ? 1 : -1;
    const Vector3d center(0, sign * 20, -15);
    const Vector3d end_expected = center + 20 * Vector3d(std::cos(-sign * kPi / 2 + turn),
                                                         std::sin(-sign * kPi / 2 + turn), 0);
    EXPECT_LT((m->goal() - end_expected).norm(), 1e-9) << turn;
    EXPECT_NEAR(wrap_angle(f.final.heading - turn), 0, 0.05 * 5 / 20 + 1e-9) << turn;
    EXPECT_NEAR(f.max_speed, 5, 1e-9);
    EXPECT_DOUBLE_EQ(f.final.position.z(), -15);
    // Centripetal acceleration v^2/r, and the yaw rate v/r, as a coordinated turn has.
    EXPECT_NEAR(f.max_accel, 25.0 / 20, 0.05);
    EXPECT_NEAR(f.max_yaw_rate, 5.0 / 20, 1e-6);
  }
}

TEST_F(Modes, BankToTurnRadiusIsKeptAlongTheArc) {
  Instruction ins = make(Opcode::kBankToTurn);
  ins.turn = kPi;
  ins.radius = 12;
  ins.vel = 4;
  auto m = make_mode(ins, p);
  m->start({{10, 10, -20}, {0, 4, 0}, 0}, 0);  // eastbound: a right turn circles (-2, 10)
  for (double t = 0; t < m->nominal_duration_s(); t += 0.5) {
    const Setpoint s = m->reference(t);
    EXPECT_NEAR((s.position - Vector3d(-2, 10, -20)).norm(), 12, 1e-9);
  }
}

// Paused part way round (the hold stops the vehicle) and resumed, a turn flies only the angle
// it has left, from where the pause left the vehicle.
TEST_F(Modes, BankToTurnResumedTurnsOnlyWhatIsLeft) {
  Instruction ins = make(Opcode::kBankToTurn);
  ins.turn = kPi / 2;
  ins.radius = 20;
  ins.vel = 5;
  auto m = make_mode(ins, p);
  Kinematics now{{0, 0, -15}, {5, 0, 0}, 0};
  m->start(now, 0);
  for (double t = 0; m->progress(t) < 0.5; t += kDt) {
    ASSERT_EQ(m->check(now, t), ModeStatus::kRunning);
    now = at(m->reference(t + kDt));
  }
  const double turned = now.heading;
  ASSERT_GT(turned, 0.3);
  ASSERT_LT(turned, kPi / 2 - 0.3);
  const Flight f = fly(*m, still(now.position.x(), now.position.y(), now.position.z(), turned));
  ASSERT_TRUE(f.done);
  EXPECT_NEAR(f.final.heading, kPi / 2, 0.05);
}

TEST_F(Modes, HoverHoldsForTheDuration) {
  Instruction ins = make(Opcode::kHover, 0, 0, 0);
  ins.frame = Frame::kRel;
  ins.duration = 5;
  ins.heading_mode = HeadingMode::kFixed;
  ins.heading = -kPi / 2;
  auto m = make_mode(ins, p);
  const Flight f = fly(*m, still(3, 4, -10, 0));
  ASSERT_TRUE(f.done);
  EXPECT_NEAR(f.t_end, 5, kDt + 1e-9);
  EXPECT_LT((f.final.position - Vector3d(3, 4, -10)).norm(), 1e-12);
  // 90 degrees at the yaw rate fits in 5 s.
  EXPECT_NEAR(f.final.heading, -kPi / 2, 1e-9);
}

TEST_F(Modes, HoverPausedDoesNotLoseHoldTime) {
  Instruction ins = make(Opcode::kHover, 0, 0, -10);
  ins.duration = 10;
  auto m = make_mode(ins, p);
  const Kinematics here = still(0, 0, -10);
  m->start(here, 0);
  for (double t = 0; t < 4; t += kDt) ASSERT_EQ(m->check(here, t), ModeStatus::kRunning);
  m->start(here, 100);  // resumed after a long pause
  EXPECT_EQ(m->check(here, 105), ModeStatus::kRunning);
  EXPECT_EQ(m->check(here, 106.1), ModeStatus::kDone);
}

TEST_F(Modes, LandDescendsAtTheDescentRateAndDetectsTouchdown) {
  auto m = make_mode(make(Opcode::kLand), p);
  const Flight f = fly(*m, {{10, 0, -12}, {3, 0, 0}, 0.5});
  ASSERT_TRUE(f.done);
  EXPECT_NEAR(f.final.position.z(), kGroundZ, 1e-9);
  // Braked along its track first: 3 m/s at 1.5 m/s^2 stops 3 m on.
  EXPECT_NEAR(f.final.position.x(), 13, 1e-9);
  EXPECT_LE(f.max_descent, p.max_descent_rate_mps + 1e-9);
  EXPECT_DOUBLE_EQ(f.final.heading, 0.5);
}

TEST_F(Modes, LandNeedsToStayDownToCountAsTouchdown) {
  auto m = make_mode(make(Opcode::kLand), p);
  m->start(still(0, 0, -5), 0);
  EXPECT_EQ(m->check(still(0, 0, -1), 50), ModeStatus::kRunning);
  EXPECT_EQ(m->check(still(0, 0, -0.05), 50), ModeStatus::kRunning);                 // just arrived
  EXPECT_EQ(m->check({{0, 0, -0.05}, {0, 0, 0.5}, 0}, 50.2), ModeStatus::kRunning);  // bounced
  EXPECT_EQ(m->check(still(0, 0, -0.05), 50.3), ModeStatus::kRunning);
  // The bounce restarted the touchdown hold: 0.4 s since 50.3 is not enough yet.
  EXPECT_EQ(m->check(still(0, 0, -0.05), 50.7), ModeStatus::kRunning);
  EXPECT_EQ(m->check(still(0, 0, -0.05), 50.9), ModeStatus::kDone);
}

TEST_F(Modes, HoldBrakesAndNeverFinishes) {
  auto m = make_hold(p);
  const Flight f = fly(*m, {{0, 0, -10}, {0, 3, 0}, 0}, 20);
  EXPECT_FALSE(f.done);
  EXPECT_FALSE(f.failed);
  EXPECT_NEAR(f.final.position.y(), 3.0 * 3 / (2 * p.max_accel_mps2), 1e-9);
  EXPECT_LT(f.final.velocity.norm(), 1e-9);
}

TEST_F(Modes, NonFiniteStateFailsTheMode) {
  auto m = make_mode(fly_to(10, 0, -10, 3), p);
  m->start(still(0, 0, -10), 0);
  EXPECT_EQ(m->check(still(std::nan(""), 0, -10), 1), ModeStatus::kFailed);
}

}  // namespace
}  // namespace fms::flight
