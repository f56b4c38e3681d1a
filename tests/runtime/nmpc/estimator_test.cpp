// The estimator on logged flights: the simulator flies open loop (trim plus a cyclic and
// collective excitation, no tracker) in wind with sensor noise; the log of inputs, noisy
// observations and true states is then filtered and the estimate compared with the truth.
#include "nmpc/estimator.h"

#include <cmath>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "sim/sim.h"

namespace fms::estimate {
namespace {

using model::Input;
using model::State;

struct Log {
  std::vector<Input> inputs;
  std::vector<State> observed, truth;
  std::vector<Eigen::Vector3d> wind;
};

// Flies `seconds` at the estimator's step: trim with small sinusoidal cyclic and collective
// inputs (so that the wind shows in the motion as it would in a manoeuvre), 60 m up.
Log record(const sim::WorldConfig& wc, double step_s, double seconds) {
  sim::World w(wc);
  const model::Trim t = model::trim_hover(wc.params).value();
  State x0 = t.x;
  x0[model::kZ] = -60.0;
  w.add_vehicle(x0, t.u);
  Log log;
  const int n = static_cast<int>(std::lround(seconds / step_s));
  for (int k = 0; k < n; ++k) {
    const double s = k * step_s;
    Input u = t.u;
    u[model::kUa1s] += 0.01 * std::sin(1.3 * s);
    u[model::kUb1s] += 0.01 * std::sin(0.9 * s + 1.0);
    u[model::kUthetaM] += 0.01 * std::sin(0.7 * s);
    w.set_input(0, u);
    w.step(step_s);
    log.inputs.push_back(w.input(0));
    log.observed.push_back(w.observed_state(0));
    log.truth.push_back(w.true_state(0));
    log.wind.push_back(w.wind_ned());
  }
  return log;
}

sim::WorldConfig noisy_world(const Eigen::Vector3d& steady, double gust) {
  sim::WorldConfig wc;
  wc.seed = 3;
  wc.wind.steady_ned = steady;
  wc.wind.gust_stddev_mps = gust;
  wc.noise = {0.02, 0.005, 0.02, 0.01};
  return wc;
}

struct Errors {
  double wind_rms_late = 0.0;      // over the second half
  double position_rms = 0.0;       // m
  double velocity_rms = 0.0;       // m/s, body u, v, w
  double flapping_max_late = 0.0;  // rad
  double measured_position_rms = 0.0;
  double mean_nis = 0.0;
};

Errors run(const Log& log, const EstimatorConfig& ec) {
  Estimator est(ec);
  est.reset(log.observed.front());
  Errors e;
  const int n = static_cast<int>(log.inputs.size());
  int late = 0;
  for (int k = 1; k < n; ++k) {
    est.update(log.inputs[k], log.observed[k]);
    const State& x = est.state();
    EXPECT_TRUE(x.allFinite());
    e.position_rms += (x.head<3>() - log.truth[k].head<3>()).squaredNorm();
    e.measured_position_rms += (log.observed[k].head<3>() - log.truth[k].head<3>()).squaredNorm();
    for (int i : {model::kU, model::kV, model::kW})
      e.velocity_rms += std::pow(x[i] - log.truth[k][i], 2);
    e.mean_nis += est.last_nis();
    if (k >= n / 2) {
      e.wind_rms_late += (est.wind_ned() - log.wind[k]).squaredNorm();
      for (int i : {model::kA1s, model::kB1s})
        e.flapping_max_late = std::fmax(e.flapping_max_late, std::fabs(x[i] - log.truth[k][i]));
      ++late;
    }
  }
  e.position_rms = std::sqrt(e.position_rms / (n - 1));
  e.measured_position_rms = std::sqrt(e.measured_position_rms / (n - 1));
  e.velocity_rms = std::sqrt(e.velocity_rms / (n - 1));
  e.wind_rms_late = std::sqrt(e.wind_rms_late / late);
  e.mean_nis /= (n - 1);
  return e;
}

TEST(Estimator, SteadyWindIsFoundAndTheStateIsSmootherThanTheSensors) {
  const EstimatorConfig ec;
  const Log log = record(noisy_world({10.0, 0.0, 0.0}, 0.0), ec.step_s, 20.0);
  const Errors e = run(log, ec);
  EXPECT_LT(e.wind_rms_late, 0.5);  // of 10 m/s
  EXPECT_LT(e.position_rms, 0.8 * e.measured_position_rms);
  EXPECT_LT(e.velocity_rms, 0.03);
  EXPECT_LT(e.flapping_max_late, 0.005);  // flapping is never measured
  EXPECT_GT(e.mean_nis, 3.0);             // noise settings of the right size
  EXPECT_LT(e.mean_nis, 40.0);
}

TEST(Estimator, GustsAreFollowed) {
  const EstimatorConfig ec;
  const Log log = record(noisy_world({6.0, -4.0, 0.0}, 2.0), ec.step_s, 20.0);
  const Errors e = run(log, ec);
  // The gusts' own spread is 2 m/s per axis (3.5 m/s as a vector): the estimate follows them
  // to within half of it.
  EXPECT_LT(e.wind_rms_late, 1.75);  // measured 1.34 m/s (seed 3)
  EXPECT_LT(e.velocity_rms, 0.04);
}

TEST(Estimator, WithoutWindTheEstimateStaysNearZero) {
  const EstimatorConfig ec;
  const Log log = record(noisy_world(Eigen::Vector3d::Zero(), 0.0), ec.step_s, 10.0);
  const Errors e = run(log, ec);
  EXPECT_LT(e.wind_rms_late, 0.4);
}

TEST(Estimator, NanMeasurementIsSkippedAndBadConfigRefused) {
  EstimatorConfig ec;
  Estimator est(ec);
  const model::Trim t = model::trim_hover(ec.params).value();
  est.reset(t.x);
  State bad = t.x;
  bad[model::kX] = std::nan("");
  est.update(t.u, bad);
  EXPECT_TRUE(est.state().allFinite());
  EXPECT_LT((est.state() - t.x).norm(), 1e-3);
  ec.r_position_m = 0.0;
  EXPECT_THROW(Estimator{ec}, std::invalid_argument);
}

}  // namespace
}  // namespace fms::estimate
