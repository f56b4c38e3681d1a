// The NMPC tracker: derivatives, limits, NaN safety, fallback, short closed loops, avoidance.
// Closed loops are a few simulated seconds each; speed is measured by `fms bench nmpc`, not here.
#include "nmpc/nmpc.h"
#include "nmpc/lqr.h"
#include "nmpc/mumps_analysis.h"

#include <cmath>
#include <limits>
#include <numbers>

#include <gtest/gtest.h>
#include <Eigen/Eigenvalues>

#include "host/maneuvers.h"
#include "sim/sim.h"

namespace fms::nmpc {
namespace {

using host::circle;
using host::hover_in_gusts;
using host::hover_step;
using host::LoopResult;
using host::Maneuver;
using model::Input;
using model::State;

std::vector<ReferencePoint> constant_reference(int n, ReferencePoint r) {
  return std::vector<ReferencePoint>(static_cast<std::size_t>(n) + 1, r);
}

bool input_ok(const Input& u, const model::Params& p) {
  return model::all_finite(u) && (u.array() >= p.input_min.array()).all() &&
         (u.array() <= p.input_max.array()).all();
}

// Tests that check behaviour, not speed, must not depend on the machine's load: no solve is
// stopped by the deadline, and none counts as a miss for being slow (under the sanitizers on
// a loaded machine a solve takes over 40 ms).
NmpcConfig test_config() {
  NmpcConfig c;
  c.enforce_deadline = false;
  c.deadline_ms = 1e6;
  return c;
}

TEST(Nmpc, IpoptDerivativeCheckerFindsNoErrors) {
  NmpcConfig c = test_config();
  c.collision_weight = 50.0;  // exercise the collision term's derivatives too
  NmpcTracker t(c);
  State x = model::trim_level_flight(c.params, 3.0, 0.4)->x;
  x[model::kX] = 1.0;
  x[model::kZ] = -10.0;
  x[model::kP] = 0.2;
  const auto ref = constant_reference(c.horizon, {4.0, -2.0, -11.0, 3.0});
  NeighbourPrediction nb;
  for (int k = 0; k <= c.horizon; ++k) nb.positions.emplace_back(3.0 + 0.1 * k, -1.0, -10.5);
  const std::vector<NeighbourPrediction> nbs{nb};
  EXPECT_EQ(t.derivative_test(x, ref, nbs), 0);
}

TEST(Nmpc, ExactHessianPassesSecondOrderDerivativeCheck) {
  // Ipopt checks every constraint's Hessian separately: a short horizon keeps this fast.
  NmpcConfig c = test_config();
  c.horizon = 3;
  c.hessian = HessianMode::kExact;
  c.collision_weight = 50.0;
  NmpcTracker t(c);
  State x = model::trim_level_flight(c.params, 3.0, 0.4)->x;
  x[model::kR] = 0.3;
  x[model::kZ] = -10.0;
  const auto ref = constant_reference(c.horizon, {1.0, 0.5, -10.5, 0.2});
  NeighbourPrediction nb;
  for (int k = 0; k <= c.horizon; ++k) nb.positions.emplace_back(0.5, 0.5, -10.0);
  const std::vector<NeighbourPrediction> nbs{nb};
  EXPECT_EQ(t.derivative_test(x, ref, nbs), 0);
}

TEST(Nmpc, GaussNewtonHessianIsTheCostHessian) {
  // The Gauss-Newton Hessian drops the constraints' curvature by design, so Ipopt's
  // second-order checker (which weights each constraint) does not apply; instead the Hessian
  // we hand Ipopt must equal finite differences of the exact cost gradient.
  NmpcConfig c = test_config();
  c.collision_weight = 50.0;
  NmpcTracker t(c);
  State x = model::trim_hover(c.params)->x;
  x[model::kZ] = -10.0;
  const auto ref = constant_reference(c.horizon, {2.0, 1.0, -10.0, 0.5});
  NeighbourPrediction nb;
  for (int k = 0; k <= c.horizon; ++k) nb.positions.emplace_back(1.0 + 0.1 * k, 0.5, -10.0);
  const std::vector<NeighbourPrediction> nbs{nb};
  EXPECT_LT(t.cost_hessian_error(x, ref, nbs), 1e-5);
}

TEST(Nmpc, HoverHoldsTrimAndInputsAreInsideLimits) {
  const NmpcConfig c = test_config();
  NmpcTracker t(c);
  State x = model::trim_hover(c.params)->x;
  x[model::kZ] = -10.0;
  const auto ref = constant_reference(c.horizon, {0.0, 0.0, -10.0, 0.0});
  const TrackerOutput out = t.step(x, ref, {});
  EXPECT_EQ(out.stats.status, SolveStatus::kSolved);
  EXPECT_TRUE(input_ok(out.input, c.params));
  EXPECT_LT((out.input - model::trim_hover(c.params)->u).lpNorm<Eigen::Infinity>(), 0.01);
  ASSERT_EQ(out.predicted.size(), static_cast<std::size_t>(c.horizon) + 1);
  EXPECT_LT((model::position_ned(out.predicted.back()) - Eigen::Vector3d(0, 0, -10)).norm(), 0.05);
}

// As the programs that fly link it (with the host): Ipopt's analysis of the KKT matrix is made on
// the first solve and reused after (nmpc/mumps_analysis.h), whoever binds dmumps_c.
TEST(Nmpc, TheKktIsAnalysedOnceAFlight) {
  const NmpcConfig c = test_config();
  NmpcTracker t(c);
  State x = model::trim_hover(c.params)->x;
  x[model::kZ] = -10.0;
  const MumpsAnalyses before = mumps_analyses();
  for (int k = 0; k < 10; ++k) {
    const auto ref = constant_reference(c.horizon, {0.3 * k, 0.0, -10.0, 0.0});
    const TrackerOutput out = t.step(x, ref, {});
    ASSERT_EQ(out.stats.status, SolveStatus::kSolved) << "solve " << k;
    x = out.predicted[1];
  }
  const MumpsAnalyses after = mumps_analyses();
  EXPECT_EQ(after.run - before.run, 1)
      << "analyses made (0: call_mumps is not on the way to MUMPS)";
  EXPECT_EQ(after.reused - before.reused, 9);
}

TEST(Nmpc, FarReferenceSaturatesButNeverLeavesTheLimits) {
  const NmpcConfig c = test_config();
  NmpcTracker t(c);
  State x = model::trim_hover(c.params)->x;
  const auto ref = constant_reference(c.horizon, {0.0, 0.0, -200.0, 0.0});  // 200 m straight up
  Input max_seen = Input::Constant(-1e9);
  for (int i = 0; i < 10; ++i) {
    const TrackerOutput out = t.step(x, ref, {});
    ASSERT_TRUE(input_ok(out.input, c.params)) << out.input.transpose();
    max_seen = max_seen.cwiseMax(out.input);
    x = model::step_rk4(x, out.input, c.step_s, c.params);
  }
  // The climb uses (nearly) all the collective there is.
  EXPECT_GT(max_seen[model::kUthetaM], c.params.input_max[model::kUthetaM] - 0.01);
  EXPECT_LT(x[model::kW], -1.0);  // climbing
}

TEST(Nmpc, NanStateNeverProducesNanInput) {
  const NmpcConfig c = test_config();
  NmpcTracker t(c);
  State x = model::trim_hover(c.params)->x;
  const auto ref = constant_reference(c.horizon, {0.0, 0.0, 0.0, 0.0});
  State bad = x;
  bad[model::kU] = std::numeric_limits<double>::quiet_NaN();
  TrackerOutput out = t.step(bad, ref, {});
  EXPECT_EQ(out.stats.status, SolveStatus::kHoverFallback);
  EXPECT_TRUE(input_ok(out.input, c.params));
  // After a good step there is a plan: a bad measurement then falls back to it.
  out = t.step(x, ref, {});
  ASSERT_EQ(out.stats.status, SolveStatus::kSolved);
  out = t.step(bad, ref, {});
  EXPECT_EQ(out.stats.status, SolveStatus::kFallback);
  EXPECT_TRUE(input_ok(out.input, c.params));
  // A NaN reference must not get through either.
  auto nan_ref = ref;
  nan_ref[3].x = std::numeric_limits<double>::quiet_NaN();
  out = t.step(x, nan_ref, {});
  EXPECT_NE(out.stats.status, SolveStatus::kSolved);
  EXPECT_TRUE(input_ok(out.input, c.params));
}

TEST(Nmpc, ForcedFailureFallsBackToShiftedPlan) {
  NmpcConfig c = test_config();
  c.force_failure_every = 3;
  NmpcTracker t(c);
  State x = model::trim_hover(c.params)->x;
  const auto ref = constant_reference(c.horizon, {3.0, 0.0, 0.0, 0.0});
  std::vector<TrackerOutput> outs;
  for (int i = 0; i < 3; ++i) {
    if (i > 0) x = model::step_rk4(x, outs.back().input, c.step_s, c.params);
    outs.push_back(t.step(x, ref, {}));
  }
  EXPECT_EQ(outs[0].stats.status, SolveStatus::kSolved);
  EXPECT_EQ(outs[1].stats.status, SolveStatus::kSolved);
  ASSERT_EQ(outs[2].stats.status, SolveStatus::kFallback);
  // The fallback is the previous plan one step on, re-anchored at the measured state: its
  // x_k is the previous plan's x_{k+1} (a hover fallback would predict x throughout).
  const TrackerOutput& prev = outs[1];
  ASSERT_EQ(outs[2].predicted.size(), prev.predicted.size());
  EXPECT_LT((outs[2].predicted[0] - x).norm(), 1e-12);
  for (int k = 1; k < c.horizon; ++k) {
    EXPECT_LT((outs[2].predicted[k] - prev.predicted[k + 1]).norm(), 1e-12) << "k=" << k;
  }
  // The plan moves towards the reference 3 m north: not the hover that a trim fallback holds.
  EXPECT_GT(outs[2].predicted.back()[model::kX] - x[model::kX], 0.05);
  EXPECT_TRUE(input_ok(outs[2].input, c.params));
  EXPECT_LT((prev.predicted[1] - x).norm(), 0.05);  // the plan was good: the shift is consistent
}

// With nothing but bad measurements the tracker flies its last plan on, one step per tick, and
// after N - 1 steps it has no plan left: only then the trim input. A good state recovers.
TEST(Nmpc, RunsOutOfPlanAfterTheHorizon) {
  const NmpcConfig c = test_config();
  NmpcTracker t(c);
  State x = model::trim_hover(c.params)->x;
  const auto ref = constant_reference(c.horizon, {3.0, 0.0, 0.0, 0.0});
  const TrackerOutput first = t.step(x, ref, {});
  ASSERT_EQ(first.stats.status, SolveStatus::kSolved);
  State bad = x;
  bad[model::kU] = std::numeric_limits<double>::quiet_NaN();
  for (int k = 1; k < c.horizon; ++k) {
    const TrackerOutput out = t.step(bad, ref, {});
    ASSERT_EQ(out.stats.status, SolveStatus::kFallback) << "fallback " << k;
    // Without a measurement the plan is anchored where it said the vehicle would be.
    EXPECT_LT((out.predicted[0] - first.predicted[static_cast<std::size_t>(k)]).norm(), 1e-12)
        << "fallback " << k;
    EXPECT_TRUE(input_ok(out.input, c.params));
  }
  const TrackerOutput out = t.step(bad, ref, {});
  EXPECT_EQ(out.stats.status, SolveStatus::kHoverFallback);
  EXPECT_LT((out.input - model::trim_hover(c.params)->u).lpNorm<Eigen::Infinity>(), 1e-12);
  EXPECT_TRUE(input_ok(out.input, c.params));
  EXPECT_EQ(t.step(bad, ref, {}).stats.status, SolveStatus::kHoverFallback);
  EXPECT_EQ(t.step(x, ref, {}).stats.status, SolveStatus::kSolved);
}

// Issue 16: a deadline miss with a previous plan falls back to that plan, shifted, not to
// hover; and the fallback flies it closed loop (issue 15): the plan's input plus the LQR's
// feedback on the state the plan predicted. The miss is forced (force_deadline_miss_every),
// so the test does not depend on the machine's speed.
TEST(Nmpc, ForcedDeadlineMissFliesTheShiftedPlanClosedLoop) {
  NmpcConfig c = test_config();
  c.force_deadline_miss_every = 3;
  NmpcTracker t(c), twin(c), on_plan(c);
  State x = model::trim_hover(c.params)->x;
  const auto ref = constant_reference(c.horizon, {3.0, 0.0, 0.0, 0.0});
  std::vector<TrackerOutput> outs;
  for (int i = 0; i < 2; ++i) {
    if (i > 0) x = model::step_rk4(x, outs.back().input, c.step_s, c.params);
    outs.push_back(t.step(x, ref, {}));
    twin.step(x, ref, {});
    on_plan.step(x, ref, {});
  }
  ASSERT_EQ(outs[1].stats.status, SolveStatus::kSolved);
  EXPECT_FALSE(outs[1].stats.deadline_missed);
  const TrackerOutput& prev = outs[1];
  x = model::step_rk4(x, prev.input, c.step_s, c.params);
  // The twin sees the vehicle 0.2 m east of where it is, and 0.1 m/s faster forward; the
  // third exactly where the plan said it would be.
  State pushed = x;
  pushed[model::kY] += 0.2;
  pushed[model::kU] += 0.1;
  const State predicted = prev.predicted[1];
  const TrackerOutput miss = t.step(x, ref, {});
  const TrackerOutput miss_pushed = twin.step(pushed, ref, {});
  const TrackerOutput miss_on_plan = on_plan.step(predicted, ref, {});
  for (const TrackerOutput* o : {&miss, &miss_pushed, &miss_on_plan}) {
    ASSERT_EQ(o->stats.status, SolveStatus::kFallback);
    EXPECT_TRUE(o->stats.deadline_missed);
    EXPECT_EQ(o->stats.iterations, 0);
    EXPECT_TRUE(input_ok(o->input, c.params));
  }
  // Not hover: the previous plan one step on (its x_k is the previous x_{k+1}).
  for (int k = 1; k < c.horizon; ++k) {
    EXPECT_LT((miss.predicted[k] - prev.predicted[k + 1]).norm(), 1e-12) << "k=" << k;
  }
  EXPECT_GT(miss.predicted.back()[model::kX] - x[model::kX], 0.05);
  // On the plan the fallback applies the plan's input, which moves towards the reference:
  // neither the trim nor the LQR's hover input.
  const Input u_plan = miss_on_plan.input;
  HoverLqrConfig lc;
  lc.step_s = c.step_s;
  const HoverLqr lqr(lc);
  EXPECT_GT((u_plan - model::trim_hover(c.params)->u).norm(), 1e-3);
  EXPECT_GT((u_plan - lqr.input(predicted, {3.0, 0.0, 0.0, 0.0})).norm(), 1e-3);
  // Off the plan, closed loop: u_plan - K (x - x_plan) (an open-loop replay of the plan would
  // give u_plan for all three).
  EXPECT_LT((miss.input - lqr.feedback(x, predicted, u_plan)).norm(), 1e-9);
  EXPECT_LT((miss_pushed.input - lqr.feedback(pushed, predicted, u_plan)).norm(), 1e-9);
  EXPECT_GT((miss_pushed.input - miss.input).norm(), 1e-3);
  // Pushed east, it steers west (b1s down, as the hover LQR does).
  EXPECT_LT(miss_pushed.input[model::kUb1s], miss.input[model::kUb1s]);
}

// Issue 16: every solve from the second on misses its deadline: the first plan is flown on,
// shifted, for N - 1 steps, then the tracker has no plan left and the LQR about hover (the
// stabilising controller) takes over, not the trim.
TEST(Nmpc, DeadlineMissesRunOutOfPlanAfterNMinusOneFallbacks) {
  NmpcConfig c = test_config();
  c.force_deadline_miss_every = 1;
  c.force_from_solve = 2;
  NmpcTracker t(c);
  State x = model::trim_hover(c.params)->x;
  const auto ref = constant_reference(c.horizon, {3.0, 0.0, 0.0, 0.0});
  TrackerOutput out = t.step(x, ref, {});
  ASSERT_EQ(out.stats.status, SolveStatus::kSolved);
  int fallbacks = 0;
  for (;;) {
    x = model::step_rk4(x, out.input, c.step_s, c.params);
    out = t.step(x, ref, {});
    EXPECT_TRUE(out.stats.deadline_missed);
    EXPECT_TRUE(input_ok(out.input, c.params));
    if (out.stats.status != SolveStatus::kFallback) break;
    ASSERT_LT(++fallbacks, 10 * c.horizon);
  }
  EXPECT_EQ(fallbacks, c.horizon - 1);
  ASSERT_EQ(out.stats.status, SolveStatus::kHoverFallback);
  HoverLqrConfig lc;
  lc.step_s = c.step_s;
  const HoverLqr lqr(lc);
  EXPECT_LT((out.input - lqr.input(x, {3.0, 0.0, 0.0, 0.0})).norm(), 1e-12);
  EXPECT_GT((out.input - model::trim_hover(c.params)->u).norm(), 1e-3);
}

// In a known wind the hover fallback holds about the hover trim in that wind: at that trim,
// on the reference, it applies the trim input (the calm-air LQR would apply the calm trim).
TEST(Lqr, HoverFallbackInWindHoldsAboutTheWindTrim) {
  NmpcConfig c = test_config();
  c.force_failure_every = 1;
  NmpcTracker t(c);
  const Eigen::Vector3d wind(10.0, 0.0, 0.0);
  t.set_disturbance(wind);
  const model::Trim trim = model::trim_hover(c.params, 0.0, wind).value();
  State x = trim.x;
  x[model::kZ] = -10.0;
  const auto ref = constant_reference(c.horizon, {0.0, 0.0, -10.0, 0.0});
  const TrackerOutput out = t.step(x, ref, {});
  ASSERT_EQ(out.stats.status, SolveStatus::kHoverFallback);
  EXPECT_LT((out.input - trim.u).norm(), 1e-6);
  EXPECT_GT((out.input - model::trim_hover(c.params)->u).norm(), 1e-2);
}

// The iteration budget is two, but with iterate_gap set a solve whose first Newton step leaves
// shooting gaps under it stops there and its plan is flown: steady hover takes at most one
// iteration, a jump of the reference (20 m north, 10 m up, 3 rad of heading: the first iterate's
// gaps are large) both; with iterate_gap 0 a solve ends after one iteration only when Ipopt
// converged there (a start already converged is solved at iteration 0 either way).
TEST(Nmpc, AFirstIterateThatFitsTheModelIsFlown) {
  auto fly = [](double iterate_gap, std::vector<int>* iterations, std::vector<bool>* solved,
                std::vector<bool>* converged) {
    NmpcConfig c = test_config();
    c.iterate_gap = iterate_gap;
    NmpcTracker t(c);
    State x = model::trim_hover(c.params)->x;
    x[model::kZ] = -10.0;
    for (int k = 0; k < 8; ++k) {
      const ReferencePoint r =
          k < 6 ? ReferencePoint{0.0, 0.0, -10.0, 0.0} : ReferencePoint{20.0, 0.0, -20.0, 3.0};
      const TrackerOutput out = t.step(x, constant_reference(c.horizon, r), {});
      iterations->push_back(out.stats.iterations);
      solved->push_back(out.stats.status == SolveStatus::kSolved);
      converged->push_back(out.stats.converged);
      x = out.predicted[1];
    }
  };
  ASSERT_EQ(NmpcConfig{}.max_iterations, 2);
  std::vector<int> early, full;
  std::vector<bool> early_ok, full_ok, early_conv, full_conv;
  fly(5e-4, &early, &early_ok, &early_conv);  // the lever, off by default (nmpc.h)
  fly(0.0, &full, &full_ok, &full_conv);
  EXPECT_EQ(early_ok, std::vector<bool>(8, true));
  EXPECT_EQ(full_ok, std::vector<bool>(8, true));
  for (int k = 0; k < 6; ++k) EXPECT_LE(early[k], 1) << "steady hover, solve " << k;
  EXPECT_EQ(early[0], 1);
  EXPECT_EQ(early[6], 2) << "the jump";
  for (int k = 0; k < 8; ++k)  // one iteration only if Ipopt met its tolerance there
    EXPECT_TRUE(full[k] != 1 || full_conv[k]) << "whole budget, solve " << k;
  EXPECT_FALSE(early_conv[0]) << "stopped early: not declared converged";
  EXPECT_EQ(full[6], 2);
}

// A solve that runs past the deadline is stopped at its first iteration and falls back; not
// enforced, the same solve finishes and is only counted as a miss; a deadline it meets is not
// a miss. (1 us: no solve of this NLP, on any machine, finishes within it.)
TEST(Nmpc, DeadlineStopsTheSolveAndFallsBack) {
  NmpcConfig c;
  c.deadline_ms = 1e-3;
  ASSERT_TRUE(c.enforce_deadline);
  NmpcTracker t(c);
  State x = model::trim_hover(c.params)->x;
  const auto ref = constant_reference(c.horizon, {1.0, 0.0, 0.0, 0.0});
  for (int i = 0; i < 3; ++i) {
    const TrackerOutput out = t.step(x, ref, {});
    EXPECT_TRUE(out.stats.deadline_missed);
    EXPECT_EQ(out.stats.status, SolveStatus::kHoverFallback);  // never a plan to fall back to
    EXPECT_EQ(out.stats.iterations, 0);
    EXPECT_TRUE(input_ok(out.input, c.params));
    x = model::step_rk4(x, out.input, c.step_s, c.params);
  }

  NmpcConfig counted = c;
  counted.enforce_deadline = false;
  NmpcTracker t2(counted);
  const TrackerOutput late = t2.step(model::trim_hover(c.params)->x, ref, {});
  EXPECT_TRUE(late.stats.deadline_missed);
  EXPECT_EQ(late.stats.status, SolveStatus::kSolved);
  EXPECT_GT(late.stats.iterations, 0);

  NmpcConfig generous = c;
  generous.deadline_ms = 1e6;
  NmpcTracker t3(generous);
  const TrackerOutput in_time = t3.step(model::trim_hover(c.params)->x, ref, {});
  EXPECT_FALSE(in_time.stats.deadline_missed);
  EXPECT_EQ(in_time.stats.status, SolveStatus::kSolved);
  EXPECT_LT(in_time.stats.solve_ms, generous.deadline_ms);
}

// The fallback flies: the LQR about hover stabilises the model's linearisation, and it is
// what the tracker applies when it has no plan (here: every solve over its deadline).
TEST(Lqr, StabilisesTheHoverLinearisation) {
  const HoverLqrConfig lc;
  const HoverLqr lqr(lc);
  const model::StateMatrix closed = lqr.a() - lqr.b() * lqr.gain();
  const double rho = closed.eigenvalues().cwiseAbs().maxCoeff();
  EXPECT_LT(rho, 0.999);
  EXPECT_GT(lqr.a().eigenvalues().cwiseAbs().maxCoeff(), 0.9999);  // open loop is not
  // At the reference it gives the trim; displaced east it tilts the disc west (b1s down).
  const State x = lqr.trim().x;
  EXPECT_LT((lqr.input(x, {0, 0, 0, 0}) - lqr.trim().u).norm(), 1e-12);
  State east = x;
  east[model::kY] = 1.0;
  EXPECT_LT(lqr.input(east, {0, 0, 0, 0})[model::kUb1s], lqr.trim().u[model::kUb1s]);
  // The same displacement seen at heading 90 deg is a displacement to the vehicle's left.
  State rotated = x;
  rotated[model::kX] = -1.0;
  rotated[model::kPsi] = std::numbers::pi / 2;
  EXPECT_LT(
      (lqr.input(rotated, {0, 0, 0, std::numbers::pi / 2}) - lqr.input(east, {0, 0, 0, 0})).norm(),
      1e-9);
  State bad = x;
  bad[model::kZ] = std::nan("");
  EXPECT_TRUE(lqr.input(bad, {0, 0, 0, 0}).allFinite());
}

TEST(Lqr, TrackerWithoutPlanAppliesTheLqrNotTheTrim) {
  NmpcConfig c;
  c.deadline_ms = 0.0;  // no plan ever
  NmpcTracker t(c);
  State x = model::trim_hover(c.params)->x;
  x[model::kX] = -1.0;  // a metre short of the reference
  const auto ref = constant_reference(c.horizon, {0.0, 0.0, 0.0, 0.0});
  const TrackerOutput out = t.step(x, ref, {});
  ASSERT_EQ(out.stats.status, SolveStatus::kHoverFallback);
  HoverLqrConfig lc;
  lc.step_s = c.step_s;
  const HoverLqr lqr(lc);
  EXPECT_LT((out.input - lqr.input(x, {0, 0, 0, 0})).norm(), 1e-12);
  EXPECT_GT((out.input - model::trim_hover(c.params)->u).norm(), 1e-3);
  // Disc tilted forward (a1s below trim) to close the metre.
  EXPECT_LT(out.input[model::kUa1s], model::trim_hover(c.params)->u[model::kUa1s]);
}

TEST(Nmpc, HeadingErrorIsWrapped) {
  // Current heading just below +pi, reference just above -pi: the short way is +0.2 rad,
  // so the plan must turn right (positive yaw rate), not 6 rad the other way.
  const NmpcConfig c = test_config();
  NmpcTracker t(c);
  const double pi = std::numbers::pi;
  State x = model::trim_hover(c.params, pi - 0.1)->x;
  const auto ref = constant_reference(c.horizon, {0.0, 0.0, 0.0, -pi + 0.1});
  const TrackerOutput out = t.step(x, ref, {});
  ASSERT_EQ(out.stats.status, SolveStatus::kSolved);
  const double turned = out.predicted.back()[model::kPsi] - x[model::kPsi];
  EXPECT_GT(turned, 0.05);
  EXPECT_LT(turned, 0.4);
}

// The NMPC with this configuration for every vehicle the host flies.
host::TrackerFactory nmpc_factory(const NmpcConfig& c) {
  return [c](std::size_t, std::size_t) { return std::make_unique<NmpcTracker>(c); };
}

TEST(ClosedLoop, StepOfThreeMetresSettles) {
  const NmpcConfig c = test_config();
  const Maneuver m = hover_step(c.params, 5.0, 3.0);
  const LoopResult r = host::fly_maneuver(nmpc_factory(c), m, sim::WorldConfig{});
  EXPECT_TRUE(r.inputs_valid);
  EXPECT_EQ(r.fallbacks + r.hover_fallbacks, 0);
  EXPECT_LT(r.final_err_m, 0.2);
  EXPECT_LT(r.max_err_m, 3.3);  // no large overshoot beyond the initial error
}

TEST(ClosedLoop, CircleIsTrackedClosely) {
  const NmpcConfig c = test_config();
  const Maneuver m = circle(c.params, 4.0, 10.0, 5.0);
  const LoopResult r = host::fly_maneuver(nmpc_factory(c), m, sim::WorldConfig{});
  EXPECT_TRUE(r.inputs_valid);
  EXPECT_LT(r.rms_m, 0.3);
}

TEST(ClosedLoop, HoverInGustsWithNoiseStaysClose) {
  const NmpcConfig c = test_config();
  const Maneuver m = hover_in_gusts(c.params, 4.0, 2.0);
  sim::WorldConfig w;
  w.seed = 3;
  w.noise.position_m = 0.02;
  w.noise.angle_rad = 0.005;
  const LoopResult r = host::fly_maneuver(nmpc_factory(c), m, w);
  EXPECT_TRUE(r.inputs_valid);
  EXPECT_LT(r.max_err_m, 0.5);
}

// Two vehicles whose references cross head-on at the same altitude (0.5 m apart laterally,
// so that the symmetric problem has a side to choose): with the collision term they keep the
// safety distance, then return to their references.
TEST(Avoidance, HeadOnCrossingKeepsSafetyDistance) {
  NmpcConfig c = test_config();
  c.collision_weight = 400.0;
  c.collision_radius_m = 3.0;
  const double speed = 3.0, start = 10.0, duration = 8.0;
  sim::WorldConfig wc;
  sim::World world(wc);
  auto ref_a = [&](double t) { return ReferencePoint{-start + speed * t, 0.25, -10.0, 0.0}; };
  auto ref_b = [&](double t) { return ReferencePoint{start - speed * t, -0.25, -10.0, 0.0}; };
  State xa = model::trim_hover(c.params)->x, xb = xa;
  xa[model::kX] = -start;
  xa[model::kY] = 0.25;
  xa[model::kZ] = -10.0;
  xb[model::kX] = start;
  xb[model::kY] = -0.25;
  xb[model::kZ] = -10.0;
  const Input hold = model::trim_hover(c.params)->u;
  world.add_vehicle(xa, hold);
  world.add_vehicle(xb, hold);
  NmpcTracker ta(c), tb(c);
  std::vector<NeighbourPrediction> pred_a(1), pred_b(1);  // what each sees of the other
  std::vector<ReferencePoint> ra(c.horizon + 1), rb(c.horizon + 1);
  double min_dist = 1e9, final_err = 0.0;
  const int ticks = static_cast<int>(duration / c.step_s);
  for (int i = 0; i < ticks; ++i) {
    const double t = world.time_s();
    for (int k = 0; k <= c.horizon; ++k) {
      ra[k] = ref_a(t + k * c.step_s);
      rb[k] = ref_b(t + k * c.step_s);
    }
    const TrackerOutput oa = ta.step(world.observed_state(0), ra, pred_b);
    const TrackerOutput ob = tb.step(world.observed_state(1), rb, pred_a);
    ASSERT_TRUE(input_ok(oa.input, c.params));
    ASSERT_TRUE(input_ok(ob.input, c.params));
    // Each plan, shifted by one step, is the other's prediction at the next tick.
    auto shift = [&](const TrackerOutput& o, NeighbourPrediction* p) {
      p->positions.clear();
      for (int k = 0; k <= c.horizon; ++k)
        p->positions.push_back(model::position_ned(o.predicted[std::min(k + 1, c.horizon)]));
    };
    shift(oa, &pred_a[0]);
    shift(ob, &pred_b[0]);
    world.set_input(0, oa.input);
    world.set_input(1, ob.input);
    world.step(c.step_s);
    const Eigen::Vector3d pa = model::position_ned(world.true_state(0));
    const Eigen::Vector3d pb = model::position_ned(world.true_state(1));
    min_dist = std::min(min_dist, (pa - pb).norm());
    const ReferencePoint fa = ref_a(world.time_s()), fb = ref_b(world.time_s());
    final_err = std::max((pa - Eigen::Vector3d(fa.x, fa.y, fa.z)).norm(),
                         (pb - Eigen::Vector3d(fb.x, fb.y, fb.z)).norm());
  }
  EXPECT_GE(min_dist, c.collision_radius_m);
  EXPECT_LT(final_err, 0.5);
}

TEST(Avoidance, WithoutTheTermTheyWouldCollide) {
  // The same crossing with collision_weight = 0 passes within 1 m: the term above is what
  // keeps them apart, not the references.
  NmpcConfig c = test_config();
  const double speed = 3.0, start = 10.0;
  sim::World world(sim::WorldConfig{});
  State xa = model::trim_hover(c.params)->x, xb = xa;
  xa[model::kX] = -start;
  xa[model::kY] = 0.25;
  xb[model::kX] = start;
  xb[model::kY] = -0.25;
  world.add_vehicle(xa, model::trim_hover(c.params)->u);
  world.add_vehicle(xb, model::trim_hover(c.params)->u);
  NmpcTracker ta(c), tb(c);
  std::vector<ReferencePoint> ra(c.horizon + 1), rb(c.horizon + 1);
  double min_dist = 1e9;
  for (int i = 0; i < static_cast<int>(4.5 / c.step_s); ++i) {
    const double t = world.time_s();
    for (int k = 0; k <= c.horizon; ++k) {
      ra[k] = {-start + speed * (t + k * c.step_s), 0.25, 0.0, 0.0};
      rb[k] = {start - speed * (t + k * c.step_s), -0.25, 0.0, 0.0};
    }
    world.set_input(0, ta.step(world.observed_state(0), ra, {}).input);
    world.set_input(1, tb.step(world.observed_state(1), rb, {}).input);
    world.step(c.step_s);
    min_dist = std::min(min_dist, (model::position_ned(world.true_state(0)) -
                                   model::position_ned(world.true_state(1)))
                                      .norm());
  }
  EXPECT_LT(min_dist, 1.0);
}

}  // namespace
}  // namespace fms::nmpc
