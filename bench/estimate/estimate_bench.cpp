// Cost per control step of what issue 15 adds to the loop: one estimator update (predict with
// the model's RK4 and its finite-difference Jacobian, correct with 12 measurements) and one
// LQR fallback input (hover, or feedback about the previous plan). Target: under 0.5 ms
// together. Run: build/bench/estimate/estimate_bench
#include <cmath>

#include <benchmark/benchmark.h>

#include "nmpc/estimator.h"
#include "nmpc/lqr.h"

namespace {

void BM_EstimatorUpdate(benchmark::State& state) {
  const fms::estimate::EstimatorConfig ec;
  fms::estimate::Estimator est(ec);
  const fms::model::Trim t = fms::model::trim_hover(ec.params).value();
  est.reset(t.x, Eigen::Vector3d(10.0, 0.0, 0.0));
  fms::model::State meas = t.x;
  int k = 0;
  for (auto _ : state) {
    meas[fms::model::kX] = 0.01 * std::sin(0.1 * k++);  // a measurement that moves
    est.update(t.u, meas);
    benchmark::DoNotOptimize(est.state().data());
  }
}
BENCHMARK(BM_EstimatorUpdate)->Unit(benchmark::kMicrosecond);

void BM_LqrFallbackInput(benchmark::State& state) {
  const fms::nmpc::HoverLqr lqr{fms::nmpc::HoverLqrConfig{}};
  fms::model::State x = lqr.trim().x;
  x[fms::model::kX] = 0.5;
  for (auto _ : state) {
    const fms::model::Input u = lqr.input(x, Eigen::Vector4d(0.0, 0.0, -10.0, 0.3));
    benchmark::DoNotOptimize(u.data());
  }
}
BENCHMARK(BM_LqrFallbackInput)->Unit(benchmark::kMicrosecond);

// The plan fallback's input: the previous plan's input plus the LQR's feedback on its state.
void BM_LqrPlanFeedback(benchmark::State& state) {
  const fms::nmpc::HoverLqr lqr{fms::nmpc::HoverLqrConfig{}};
  fms::model::State plan = lqr.trim().x;
  plan[fms::model::kPsi] = 0.3;
  fms::model::State x = plan;
  x[fms::model::kX] = 0.5;
  for (auto _ : state) {
    const fms::model::Input u = lqr.feedback(x, plan, lqr.trim().u);
    benchmark::DoNotOptimize(u.data());
  }
}
BENCHMARK(BM_LqrPlanFeedback)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
