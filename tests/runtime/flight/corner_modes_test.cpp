// Pass-by corners in the modes (lookahead through set_next, hand-over to the next mode), flown by
// a perfect tracker: the turn is tangent to both legs and passes within the pass radius, its
// lateral acceleration stays within g tan(bank), the next leg is flown on its own line, a next
// instruction learnt before the turn re-plans it and one learnt during the turn does not.
#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "flight/mode.h"
#include "path/corner.h"

namespace fms::flight {
namespace {

using bytecode::Frame;
using bytecode::HeadingMode;
using bytecode::Instruction;
using bytecode::Opcode;
using bytecode::Transit;
using Eigen::Vector3d;

constexpr double kDt = 0.05;

Instruction fly_to(double x, double y, double z, double vel, Transit transit = Transit::kStopover) {
  Instruction ins;
  ins.op = Opcode::kFlyTo;
  ins.x = x;
  ins.y = y;
  ins.z = z;
  ins.vel = vel;
  ins.transit = transit;
  ins.heading_mode = HeadingMode::kAuto;
  ins.line = 1;
  return ins;
}

struct Flown {
  bool done = false;
  double t_end = 0;
  double closest = 1e9;  // to `waypoint`
  double max_jump = 0, max_speed = 0, max_accel = 0;
  Kinematics final;
};

// Tracks the mode perfectly from t0 until done; `during(t)` may poke it on each tick.
template <typename F>
Flown fly(Mode& m, Kinematics now, double t0, const Vector3d& waypoint, F during) {
  Flown f;
  Setpoint prev = m.reference(t0);
  for (double t = t0; t < t0 + 120; t += kDt) {
    during(t);
    if (m.check(now, t) == ModeStatus::kDone) {
      f.done = true;
      f.t_end = t;
      break;
    }
    const Setpoint r = m.reference(t + kDt);
    f.max_jump = std::max(f.max_jump, (r.position - prev.position).norm());
    f.max_speed = std::max(f.max_speed, r.velocity.norm());
    f.max_accel = std::max(f.max_accel, (r.velocity - prev.velocity).norm() / kDt);
    f.closest = std::min(f.closest, (r.position - waypoint).norm());
    prev = r;
    now = {r.position, r.velocity, r.heading};
  }
  f.final = now;
  return f;
}

class Corners : public ::testing::Test {
 protected:
  profile::VehicleProfile p;
  const Kinematics start{{0, 0, -10}, Vector3d::Zero(), 0};
  double lateral() const { return path::corner_limits(p).lateral_accel_mps2; }
};

TEST_F(Corners, RightAngleIsATurnTangentToBothLegsAndTheNextLegStaysOnItsLine) {
  auto a = make_mode(fly_to(40, 0, -10, 5, Transit::kPassby), p);
  const Instruction next = fly_to(40, 40, -10, 5);
  a->start(start, 0);
  a->set_next(&next, 0);
  const Flown f = fly(*a, start, 0, {40, 0, -10}, [](double) {});
  ASSERT_TRUE(f.done);
  EXPECT_LE(f.closest, p.pass_radius_m - path::kTrackingMarginM + 1e-6);
  EXPECT_LE(f.max_jump, 5 * kDt + 1e-6);  // continuous, never faster than the leg
  EXPECT_LE(f.max_speed, 5 + 1e-9);
  // Centripetal 5^2/4.41 = g tan(30 deg); the along-track ramp adds nothing in the turn.
  EXPECT_LE(f.max_accel, lateral() + 0.1);
  const auto h = a->handover(f.t_end);
  ASSERT_TRUE(h.has_value());
  EXPECT_NEAR(h->state.position.x(), 40, 1e-9);  // on the next leg's line ...
  EXPECT_NEAR(h->state.velocity.x(), 0, 1e-9);   // ... moving along it
  EXPECT_GT(h->state.velocity.y(), 4.9);
  EXPECT_EQ(h->rel_origin, Vector3d(40, 0, -10));

  auto b = make_mode(next, p);
  b->start_after(*h, f.t_end);
  double max_off = 0;
  for (double t = f.t_end; t < f.t_end + b->nominal_duration_s(); t += kDt) {
    max_off = std::max(max_off, std::abs(b->reference(t).position.x() - 40));
  }
  EXPECT_LT(max_off, 1e-9);  // straight legs stay straight
}

TEST_F(Corners, SharpCornerSlowsToPassWithinThePassRadius) {
  auto a = make_mode(fly_to(30, 8, -10, 6, Transit::kPassby), p);
  const Instruction next = fly_to(0, 16, -10, 6, Transit::kPassby);
  a->start(start, 0);
  a->set_next(&next, 0);
  const Flown f = fly(*a, start, 0, {30, 8, -10}, [](double) {});
  ASSERT_TRUE(f.done);
  EXPECT_NEAR(f.closest, p.pass_radius_m - path::kTrackingMarginM, 0.05);
  EXPECT_LE(f.max_accel, lateral() + 0.1);
  EXPECT_LT(a->handover(f.t_end)->state.velocity.norm(), 4);  // slowed for the 150 deg turn
}

TEST_F(Corners, NextLearntBeforeTheTurnReplansItAndDuringTheTurnDoesNot) {
  auto a = make_mode(fly_to(40, 0, -10, 5, Transit::kPassby), p);
  const Instruction left = fly_to(40, -40, -10, 5), right = fly_to(40, 40, -10, 5);
  a->start(start, 0);
  a->set_next(&right, 0);
  bool switched = false, late = false;
  const Flown f = fly(*a, start, 0, {40, 0, -10}, [&](double t) {
    if (!switched && t >= 3) {  // well before the turn: re-planned to the left
      a->set_next(&left, t);
      switched = true;
    }
    if (!late && a->reference(t).position.y() < -0.5) {  // turning: too late to change
      a->set_next(&right, t);
      late = true;
    }
  });
  ASSERT_TRUE(f.done && switched && late);
  EXPECT_LE(f.max_jump, 5 * kDt + 1e-6);
  const auto h = a->handover(f.t_end);
  EXPECT_LT(h->state.velocity.y(), -4.9);  // the started left turn was finished
  EXPECT_NEAR(h->state.position.x(), 40, 1e-9);
}

TEST_F(Corners, RelNextIsAnOffsetFromTheWaypoint) {
  auto a = make_mode(fly_to(40, 0, -10, 5, Transit::kPassby), p);
  Instruction next = fly_to(0, 40, 0, 5);
  next.frame = Frame::kRel;
  a->start(start, 0);
  a->set_next(&next, 0);
  const Flown f = fly(*a, start, 0, {40, 0, -10}, [](double) {});
  const auto h = a->handover(f.t_end);
  ASSERT_TRUE(h.has_value());
  auto b = make_mode(next, p);
  b->start_after(*h, f.t_end);
  EXPECT_EQ(b->goal(), Vector3d(40, 40, -10));
}

TEST_F(Corners, IntoABankToTurnHandsOverAtTheWaypointOnTheLegAtTheTurnsSpeed) {
  auto a = make_mode(fly_to(40, 0, -10, 5, Transit::kPassby), p);
  Instruction turn;
  turn.op = Opcode::kBankToTurn;
  turn.turn = std::numbers::pi;
  turn.radius = 12;
  turn.vel = 3;
  a->start(start, 0);
  a->set_next(&turn, 0);
  const Flown f = fly(*a, start, 0, {40, 0, -10}, [](double) {});
  const auto h = a->handover(f.t_end);
  ASSERT_TRUE(h.has_value());
  EXPECT_NEAR(h->state.position.y(), 0, 1e-9);
  EXPECT_NEAR(h->state.position.x(), 40, 3 * kDt + 1e-9);
  EXPECT_NEAR(h->state.velocity.x(), 3, 1e-9);
}

TEST_F(Corners, IntoLandOrWithNothingNextThereIsNoPlannedCorner) {
  auto a = make_mode(fly_to(40, 0, -10, 5, Transit::kPassby), p);
  Instruction land;
  land.op = Opcode::kLand;
  a->start(start, 0);
  a->set_next(&land, 0);
  const Flown f = fly(*a, start, 0, {40, 0, -10}, [](double) {});
  ASSERT_TRUE(f.done);
  EXPECT_FALSE(a->handover(f.t_end).has_value());
  EXPECT_NEAR(f.final.position.x(), 40 - p.pass_radius_m, 5 * kDt);  // today's pass radius
}

TEST_F(Corners, BankToTurnIntoAStopSlowsOnItsArc) {
  Instruction turn;
  turn.op = Opcode::kBankToTurn;
  turn.turn = std::numbers::pi;
  turn.radius = 12;
  turn.vel = 4;
  auto a = make_mode(turn, p);
  const Kinematics moving{{0, 24, -10}, {-4, 0, 0}, std::numbers::pi};
  const Instruction stop = fly_to(0, 0, -10, 3);  // at the arc's end
  a->start(moving, 0);
  a->set_next(&stop, 0);
  const Flown f = fly(*a, moving, 0, {0, 0, -10}, [](double) {});
  ASSERT_TRUE(f.done);
  EXPECT_LT(f.final.velocity.norm(), 0.05);
  EXPECT_LT((f.final.position - Vector3d(0, 0, -10)).norm(), 0.05);
}

}  // namespace
}  // namespace fms::flight
