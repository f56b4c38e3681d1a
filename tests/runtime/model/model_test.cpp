// Physics sign checks, trim, linearisation modes, discretisation and Jacobians of the model.
#include "model/model.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include <gtest/gtest.h>
#include <Eigen/Eigenvalues>

namespace fms::model {
namespace {

constexpr double kPi = std::numbers::pi;

TEST(Rotation, OrthonormalWithUnitDeterminant) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> ang(-1.4, 1.4);
  for (int i = 0; i < 100; ++i) {
    const Eigen::Matrix3d r = rotation_body_to_ned(ang(rng), ang(rng), 2 * ang(rng));
    EXPECT_LT((r * r.transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-12);
    EXPECT_NEAR(r.determinant(), 1.0, 1e-12);
  }
}

TEST(Rotation, YawNinetyMapsForwardToEast) {
  const Eigen::Vector3d fwd = rotation_body_to_ned(0, 0, kPi / 2) * Eigen::Vector3d::UnitX();
  EXPECT_NEAR(fwd.x(), 0.0, 1e-12);
  EXPECT_NEAR(fwd.y(), 1.0, 1e-12);
  EXPECT_NEAR(fwd.z(), 0.0, 1e-12);
  // Positive pitch raises the nose: body-forward points up, i.e. negative z in NED.
  EXPECT_LT((rotation_body_to_ned(0, 0.3, 0) * Eigen::Vector3d::UnitX()).z(), 0.0);
  // Positive roll lowers the right side: body-right points down.
  EXPECT_GT((rotation_body_to_ned(0.3, 0, 0) * Eigen::Vector3d::UnitY()).z(), 0.0);
}

TEST(Physics, ThrustPointsUpAndGravityDown) {
  const Params p;
  const Trim t = trim_hover(p).value();
  // More collective than trim accelerates upwards (negative w_dot in NED), less falls.
  Input more = t.u, less = t.u;
  more[kUthetaM] += 0.05;
  less[kUthetaM] -= 0.05;
  EXPECT_LT(f_c(t.x, more, p)[kW], -1.0);
  EXPECT_GT(f_c(t.x, less, p)[kW], 1.0);
  // With zero collective thrust, free fall at g.
  Input none = t.u;
  none[kUthetaM] = p.collective_zero_thrust;
  State level = State::Zero();
  EXPECT_NEAR(f_c(level, none, p)[kW], p.gravity, 1e-9);
}

TEST(Physics, PitchRateRaisesNoseAndCyclicSigns) {
  const Params p;
  const Trim t = trim_hover(p).value();
  State x = t.x;
  x[kQ] = 0.5;
  EXPECT_GT(f_c(x, t.u, p)[kTheta], 0.4);
  x = t.x;
  x[kP] = 0.5;
  EXPECT_GT(f_c(x, t.u, p)[kPhi], 0.4);
  // Disc tilted back (a1s > 0): nose-up moment and backwards force.
  x = t.x;
  x[kA1s] += 0.05;
  EXPECT_GT(f_c(x, t.u, p)[kQ], 1.0);
  EXPECT_LT(f_c(x, t.u, p)[kU], -0.3);
  // Disc tilted right (b1s > 0): right roll and force to the right.
  x = t.x;
  x[kB1s] += 0.05;
  EXPECT_GT(f_c(x, t.u, p)[kP], 1.0);
  EXPECT_GT(f_c(x, t.u, p)[kV], 0.3);
  // Nose down (theta < 0) accelerates forward through gravity's projection.
  x = t.x;
  x[kTheta] -= 0.1;
  EXPECT_GT(f_c(x, t.u, p)[kU], 0.5);
  // A positive yaw rate reference yaws the nose right once the gyro state follows.
  x = t.x;
  x[kRfb] += 0.5;
  EXPECT_GT(f_c(x, t.u, p)[kR], 1.0);
  // Body-forward velocity at heading 90 deg moves the vehicle east.
  x = t.x;
  x[kPsi] = kPi / 2;
  x[kU] = 3.0;
  EXPECT_NEAR(velocity_ned(x).y(), 3.0, 0.05);
}

TEST(Trim, HoverResidualAndPlausibleAttitude) {
  const Params p;
  const Trim t = trim_hover(p, 0.7).value();
  EXPECT_LT(t.residual, 1e-9);
  EXPECT_LT(f_c(t.x, t.u, p).lpNorm<Eigen::Infinity>(), 1e-9);
  EXPECT_NEAR(t.x[kPsi], 0.7, 0.0);
  // Tail rotor side force is balanced by a small right roll; collective near 7-8 deg.
  EXPECT_GT(t.x[kPhi], 0.0);
  EXPECT_LT(std::fabs(t.x[kPhi]), 0.1);
  EXPECT_NEAR(t.u[kUthetaM], 0.134, 0.01);
}

// A trim that needs more than the inputs give is refused, and says so, rather than returned
// with inputs past their limits.
TEST(Trim, RefusesAWindTooStrongToHoverIn) {
  const Params p;
  const Result<Trim> t = trim_hover(p, 0.0, Eigen::Vector3d(60.0, 0.0, 0.0));
  ASSERT_FALSE(t);
  EXPECT_EQ(t.error().text(),
            "no trim at 0.0 m/s, heading 0.00 rad, wind 60.0 m/s: it needs an input outside its "
            "limits");
  Params heavy;
  heavy.mass_kg *= 20;
  EXPECT_FALSE(trim_hover(heavy));
}

TEST(Trim, LevelFlightAtFiveMetresPerSecond) {
  const Params p;
  const Trim t = trim_level_flight(p, 5.0, 0.3).value();
  State expect_rate = State::Zero();
  expect_rate.segment<3>(kX) = 5.0 * Eigen::Vector3d(std::cos(0.3), std::sin(0.3), 0.0);
  EXPECT_LT((f_c(t.x, t.u, p) - expect_rate).lpNorm<Eigen::Infinity>(), 1e-9);
  // Forward flight against drag tilts the thrust forward: nose slightly down, more collective.
  EXPECT_LT(t.x[kTheta], -0.01);
  EXPECT_GT(t.u[kUthetaM], trim_hover(p)->u[kUthetaM]);
}

// Eq. 3's printed moment terms beyond the flapping stiffness: the main rotor torque tilting with
// the disc (Q_M a1s, -Q_M b1s), the thrust at a hub offset (T_M c2, T_M c4, T_M b1s c4) and the
// tail rotor torque (-Q_T). Each is checked through the exact Jacobian or a trim balance.
TEST(Moments, MainRotorTorqueTiltsWithTheDisc) {
  const Params p;
  const Trim t = trim_hover(p).value();
  StateMatrix a;
  InputMatrix b;
  f_c_jacobian(t.x, t.u, p, &a, &b);
  const double wa = t.x[kW];  // hover in calm air: the air-relative heave is w
  const double thrust =
      p.thrust_per_collective * (t.u[kUthetaM] - p.collective_zero_thrust) + p.thrust_per_w * wa;
  const double q_m = p.torque_profile + p.torque_per_thrust * thrust;
  // Disc tilted back: the torque vector tilts back too, rolling left (-Q_M a1s / I_xx).
  EXPECT_NEAR(a(kP, kA1s), -q_m / p.ixx, 1e-9);
  // Disc tilted right: pitches the nose up (+Q_M b1s / I_yy) besides the thrust terms.
  EXPECT_NEAR(a(kQ, kB1s), q_m / p.iyy, 1e-9);
  // Roll from lateral flapping is the stiffness plus the thrust at the hub height only.
  EXPECT_NEAR(a(kP, kB1s), (p.flap_stiffness + thrust * p.hub_height_m) / p.ixx, 1e-9);
}

TEST(Moments, TailRotorTorqueIsTrimmedByTheDiscTiltedBack) {
  Params p;
  const Trim t = trim_hover(p).value();
  // The tail rotor's torque pitches the nose down; hover balances it with a small a1s > 0.
  const double thrust_t = p.tail_thrust_zero + p.tail_thrust_per_collective * t.u[kUthetaM] +
                          p.gyro_gain * (t.x[kRfb] - t.x[kR]);
  const double thrust_m = p.thrust_per_collective * t.u[kUthetaM];
  const double q_m = p.torque_profile + p.torque_per_thrust * thrust_m;
  const double flap = p.flap_stiffness + thrust_m * p.hub_height_m;
  EXPECT_GT(t.x[kA1s], 0.0);
  EXPECT_NEAR(t.x[kA1s] * flap + q_m * t.x[kB1s], p.tail_torque_per_thrust * thrust_t, 1e-6);
  p.tail_torque_per_thrust = 0.0;
  EXPECT_LT(std::fabs(trim_hover(p)->x[kA1s] * flap + q_m * trim_hover(p)->x[kB1s]), 1e-6);
}

TEST(Moments, HubOffsetMovesTheTrimmedDiscAndCouplesYaw) {
  Params p;
  p.hub_offset_x_m = 0.02;  // hub 2 cm ahead of the CG: thrust pitches the nose up
  const Trim t = trim_hover(p).value();
  EXPECT_LT(t.x[kA1s], trim_hover(Params{})->x[kA1s] - 0.01);  // disc tilted forward to balance
  StateMatrix a;
  InputMatrix b;
  f_c_jacobian(t.x, t.u, p, &a, &b);
  const double thrust = p.thrust_per_collective * t.u[kUthetaM];
  // T_M b1s c4: a lateral thrust component ahead of the CG yaws the nose right.
  EXPECT_NEAR(a(kR, kB1s), thrust * p.hub_offset_x_m / p.izz, 1e-9);
  p = Params{};
  p.hub_offset_y_m = 0.01;  // hub right of the CG: thrust rolls left, trimmed by b1s > 0
  const Trim ty = trim_hover(p).value();
  EXPECT_GT(ty.x[kB1s], trim_hover(Params{})->x[kB1s] + 0.005);
}

TEST(Linearisation, FastFlappingAndSlowTranslationalModes) {
  const Params p;
  const Trim t = trim_hover(p).value();
  StateMatrix a;
  InputMatrix b;
  f_c_jacobian(t.x, t.u, p, &a, &b);
  const Eigen::EigenSolver<StateMatrix> es(a);
  std::vector<double> mags;
  int unstable = 0;
  for (int i = 0; i < kNumStates; ++i) {
    const std::complex<double> l = es.eigenvalues()[i];
    mags.push_back(std::abs(l));
    if (l.real() > 1.0) ++unstable;
  }
  std::sort(mags.begin(), mags.end());
  // Coupled body/flapping modes (two complex pairs), the gyro and yaw lags: fast, |lambda| > 5.
  int fast = 0;
  for (double m : mags) fast += m > 5.0;
  EXPECT_GE(fast, 6);
  // Positions and heading are pure integrators; translational velocities and heave are slow.
  int slow = 0;
  for (double m : mags) slow += m < 1.5;
  EXPECT_GE(slow, 7);
  EXPECT_EQ(unstable, 0);
  // The fastest mode is the roll-flap pair near sqrt(L_b) = sqrt((K_beta + T h)/I_xx).
  const double lb = (p.flap_stiffness + p.mass_kg * p.gravity * p.hub_height_m) / p.ixx;
  EXPECT_NEAR(mags.back(), std::sqrt(lb), 0.2 * std::sqrt(lb));
}

TEST(Discretisation, Rk4ConvergesFourthOrder) {
  const Params p;
  const Trim t = trim_hover(p).value();
  State x = t.x;
  x[kQ] = 0.3;
  x[kU] = 2.0;
  x[kB1s] = 0.02;
  Input u = t.u;
  u[kUa1s] = -0.05;
  auto integrate = [&](int steps) {
    State s = x;
    for (int i = 0; i < steps; ++i) s = step_rk4(s, u, 0.4 / steps, p);
    return s;
  };
  const State ref = integrate(3200);
  const double e1 = (integrate(32) - ref).norm(), e2 = (integrate(64) - ref).norm();
  EXPECT_GT(e1 / e2, 12.0);  // ~16 for a fourth-order method
}

TEST(Jacobian, DiscreteMapMatchesFiniteDifferences) {
  const Params p;
  const Trim t = trim_level_flight(p, 3.0, 0.4).value();
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> d(-0.1, 0.1);
  State x = t.x;
  for (int i = 0; i < kNumStates; ++i) x[i] += d(rng);
  Input u = t.u;
  for (int j = 0; j < kNumInputs; ++j) u[j] += 0.3 * d(rng);
  StateMatrix a;
  InputMatrix b;
  const double dt = 0.05;
  const State y = step_rk4_jacobian(x, u, dt, p, &a, &b);
  EXPECT_LT((y - step_rk4(x, u, dt, p)).norm(), 1e-14);
  const double h = 1e-6;
  for (int i = 0; i < kNumStates; ++i) {
    State xp = x, xm = x;
    xp[i] += h;
    xm[i] -= h;
    const State col = (step_rk4(xp, u, dt, p) - step_rk4(xm, u, dt, p)) / (2 * h);
    EXPECT_LT((col - a.col(i)).lpNorm<Eigen::Infinity>(), 1e-6) << "state column " << i;
  }
  for (int j = 0; j < kNumInputs; ++j) {
    Input up = u, um = u;
    up[j] += h;
    um[j] -= h;
    const State col = (step_rk4(x, up, dt, p) - step_rk4(x, um, dt, p)) / (2 * h);
    EXPECT_LT((col - b.col(j)).lpNorm<Eigen::Infinity>(), 1e-6) << "input column " << j;
  }
}

// The tracker predicts in the estimated wind: the Jacobians in wind match differences too,
// and wind adds entries (the air-relative velocity depends on the attitude).
TEST(Jacobian, InWindMatchesFiniteDifferences) {
  const Params p;
  const Eigen::Vector3d wind(8.0, -3.0, 1.0);
  const Trim t = trim_hover(p, 0.4, wind).value();
  StateMatrix a, a_calm;
  InputMatrix b, b_calm;
  const double dt = 0.05;
  const State y = step_rk4_jacobian(t.x, t.u, dt, p, &a, &b, wind);
  EXPECT_LT((y - step_rk4(t.x, t.u, dt, p, wind)).norm(), 1e-14);
  step_rk4_jacobian(t.x, t.u, dt, p, &a_calm, &b_calm);
  EXPECT_GT((a - a_calm).lpNorm<Eigen::Infinity>(), 1e-3);
  const double h = 1e-6;
  for (int i = 0; i < kNumStates; ++i) {
    State xp = t.x, xm = t.x;
    xp[i] += h;
    xm[i] -= h;
    const State col = (step_rk4(xp, t.u, dt, p, wind) - step_rk4(xm, t.u, dt, p, wind)) / (2 * h);
    EXPECT_LT((col - a.col(i)).lpNorm<Eigen::Infinity>(), 1e-6) << "state column " << i;
  }
}

TEST(Trim, HoverInWindHoldsStillTiltedIntoTheWind) {
  const Params p;
  const Eigen::Vector3d wind(10.0, 0.0, 0.0);  // blowing towards north, heading north
  const Trim t = trim_hover(p, 0.0, wind).value();
  EXPECT_LT(f_c(t.x, t.u, p, wind).lpNorm<Eigen::Infinity>(), 1e-9);
  // A wind from behind pushes the vehicle north through the drag at the CG: the whole vehicle
  // pitches nose up (thrust tilted back), the disc stays near its calm-air place on the shaft.
  EXPECT_GT(t.x[kTheta], 0.05);
  EXPECT_NEAR(t.x[kA1s], trim_hover(p)->x[kA1s], 0.01);
  EXPECT_NEAR(t.x[kU], 0.0, 1e-9);  // still over the ground
}

TEST(Jacobian, WeightedSecondDerivativesMatchFiniteDifferences) {
  // The exact Lagrangian Hessian block: d^2 (w' F(z)) / dz^2 against differences of the exact
  // Jacobian (z = (x, u)).
  const Params p;
  const Trim t = trim_level_flight(p, 4.0, -0.3).value();
  State x = t.x;
  x[kP] = 0.2;
  x[kQ] = -0.1;
  x[kR] = 0.3;
  x[kV] = 1.0;
  State weights;
  for (int i = 0; i < kNumStates; ++i) weights[i] = std::sin(1.0 + i);
  StageHessian h;
  const double dt = 0.05;
  step_rk4_weighted_hessian(x, t.u, dt, p, weights, &h);
  EXPECT_LT((h - h.transpose()).norm(), 1e-9);
  const double step = 1e-6;
  double worst = 0.0;
  for (int c = 0; c < kNumStates + kNumInputs; ++c) {
    State xp = x, xm = x;
    Input up = t.u, um = t.u;
    if (c < kNumStates) {
      xp[c] += step;
      xm[c] -= step;
    } else {
      up[c - kNumStates] += step;
      um[c - kNumStates] -= step;
    }
    StateMatrix ap, am;
    InputMatrix bp, bm;
    step_rk4_jacobian(xp, up, dt, p, &ap, &bp);
    step_rk4_jacobian(xm, um, dt, p, &am, &bm);
    Eigen::Matrix<double, kNumStates + kNumInputs, 1> gp, gm;
    gp << ap.transpose() * weights, bp.transpose() * weights;
    gm << am.transpose() * weights, bm.transpose() * weights;
    worst = std::max(worst, ((gp - gm) / (2 * step) - h.col(c)).lpNorm<Eigen::Infinity>());
  }
  EXPECT_LT(worst, 1e-6);
  EXPECT_GT(h.lpNorm<Eigen::Infinity>(), 1e-3);  // the model is not linear
}

TEST(NoMalloc, ModelEvaluationsDoNotAllocate) {
  const Params p;
  const Trim t = trim_hover(p).value();
  StateMatrix a;
  InputMatrix b;
  Eigen::internal::set_is_malloc_allowed(false);
  State x = f_c(t.x, t.u, p, Eigen::Vector3d(1, 2, 0));
  x = step_rk4(t.x, t.u, 0.05, p);
  x = step_rk4_jacobian(x, t.u, 0.05, p, &a, &b);
  f_c_jacobian(x, t.u, p, &a, &b);
  StageHessian h;
  step_rk4_weighted_hessian(x, t.u, 0.05, p, State::Ones(), &h);
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_TRUE(all_finite(x));
}

TEST(Limits, ClampRemovesNanAndSaturates) {
  const Params p;
  Input u(1.0, -1.0, std::nan(""), 0.0);
  const Input c = clamp_input(u, p);
  EXPECT_TRUE(all_finite(c));
  EXPECT_EQ(c[kUa1s], p.input_max[kUa1s]);
  EXPECT_EQ(c[kUb1s], p.input_min[kUb1s]);
  EXPECT_GE(c[kUthetaM], p.input_min[kUthetaM]);
  EXPECT_LE(c[kUthetaM], p.input_max[kUthetaM]);
  EXPECT_NEAR(wrap_angle(kPi), kPi, 1e-15);
  EXPECT_NEAR(wrap_angle(-kPi), kPi, 1e-15);
  EXPECT_NEAR(wrap_angle(3 * kPi / 2), -kPi / 2, 1e-12);
}

}  // namespace
}  // namespace fms::model
