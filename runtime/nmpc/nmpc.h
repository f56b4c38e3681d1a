// The Ipopt NMPC tracker (paper Section 3.2, eq. 4-5), one implementation of Tracker.
//
//   min  sum_{k=0}^{N-1} [ 1/2 y~_k' Q y~_k + 1/2 dx_k' S dx_k + 1/2 du_k' R du_k ]
//        + 1/2 y~_N' P0 y~_N + 1/2 dx_N' S dx_N + sum_{k=1}^{N} sum_j c(|p_k - p_j,k|)
//   s.t. x_{k+1} = F(x_k, u_k)  (RK4 over one step),  x_0 = measured state,
//        u_min <= u_k <= u_max,  x_min <= x_k <= x_max (attitude, rates, speeds, flapping).
// y~ = y_d - C x with y = (x, y, z, psi), heading error wrapped to (-pi, pi]; dx is the state
// minus the trim state (with the reference's velocity, in body axes), du the input minus trim;
// c is a logistic collision potential over the neighbours' predicted positions.
// docs/nmpc.md has the variable layout, the options and the measured numbers.
#pragma once

#include <memory>
#include <span>

#include "tracker/tracker.h"

namespace fms::nmpc {

// The tracker interface's names, as the NMPC implements them.
using tracker::NeighbourPrediction;
using tracker::ReferencePoint;
using tracker::SolveStatus;
using tracker::to_string;
using tracker::Tracker;
using tracker::TrackerOutput;
using tracker::TrackerStats;

enum class HessianMode {
  kGaussNewton,    // the cost's exact Hessian, constraint curvature dropped (PSD but for c)
  kExact,          // exact Hessian of the Lagrangian (second derivatives of the RK4 map)
  kLimitedMemory,  // Ipopt's L-BFGS
};

struct NmpcConfig {
  int horizon = 20;      // N
  double step_s = 0.05;  // controller step = shooting interval
  model::Params params;

  // Weights, eq. 5 (diagonals). Outputs: x, y, z [1/m^2], psi [1/rad^2].
  Eigen::Vector4d q_output{8.0, 8.0, 8.0, 4.0};
  Eigen::Vector4d p_terminal{40.0, 40.0, 40.0, 10.0};
  // States (positions and heading are outputs: their S entries are ignored).
  model::State s_state =
      (model::State() << 0, 0, 0, 2.0, 2.0, 0, 1.0, 1.0, 0.2, 0.2, 2.0, 2.0, 1.0, 0.3, 0.1)
          .finished();
  model::Input r_input{20.0, 20.0, 20.0, 0.5};

  // Real time.
  double deadline_ms = 40.0;     // a solve running longer is stopped and counted as a miss
  bool enforce_deadline = true;  // false: let Ipopt finish (only counts misses)
  int max_iterations = 2;        // per control step (real-time iterations); 0: Ipopt default
  // With a budget, a solve stops after an iteration short of it whose largest shooting gap
  // |x_{k+1} - F(x_k, u_k)| is below this: a plan that already fits the model this closely
  // after one Newton step is flown (0: always spend the whole budget). Off by default: with
  // 5e-4 the demo flown in a test process parted from the same flight by the fms binary
  // (HostFly.DemoInProcessMatchesTheBinary; each deterministic on its own), cause not found.
  double iterate_gap = 0;
  bool warm_start = true;  // shifted previous plan as the initial point
  // Also start from the multipliers of the solve that made the plan, shifted with it (bounds'
  // and constraints'), when that plan is fresh. Off: it tracks as well, but changed a crossing
  // near the ground (Avoidance.WithoutTheTermTheyWouldCollide) beyond its test.
  bool warm_start_multipliers = false;
  HessianMode hessian = HessianMode::kGaussNewton;
  bool tuned_options = true;         // false: Ipopt's default options (the naive baseline)
  bool skip_multiplier_init = true;  // no least-squares multiplier estimate at the start
  int mumps_mem_percent = 10;        // MUMPS workspace head-room over its estimate, percent

  // Collision avoidance (paper Section 3.3): c(d) = w / (1 + exp((d - r_a) / l)).
  double collision_weight = 0.0;      // w; 0 disables the term
  double collision_radius_m = 3.0;    // the safety distance to keep
  double collision_margin_m = 1.5;    // r_a = radius + margin: where the potential is half
  double collision_softness_m = 0.4;  // l

  // An iterate cut short by the iteration budget is used when its largest shooting gap
  // |x_{k+1} - F(x_k, u_k)| is below this; otherwise the step falls back.
  double max_plan_gap = 0.2;

  // Testing hooks (0: never): every n-th solve is made to fail (the NLP reports an evaluation
  // error), or is stopped at its first iteration as a deadline miss would stop it, whether or
  // not the deadline is enforced. Either applies only from solve number force_from_solve on
  // (solves count from 1), so a test can fly a good plan first.
  int force_failure_every = 0;
  int force_deadline_miss_every = 0;
  int force_from_solve = 1;
};

class NmpcTracker final : public Tracker {
 public:
  explicit NmpcTracker(const NmpcConfig& config);
  ~NmpcTracker() override;
  NmpcTracker(const NmpcTracker&) = delete;
  NmpcTracker& operator=(const NmpcTracker&) = delete;

  double step_s() const override;
  int horizon() const override;
  void reset(const model::State& x) override;
  TrackerOutput step(const model::State& x, std::span<const ReferencePoint> reference,
                     std::span<const NeighbourPrediction> neighbours) override;
  // The collision term: keeps collision_radius_m; c(d) falls under 1 % of its weight beyond
  // r_a + l ln 99. None when collision_weight is 0.
  tracker::SeparationTerm separation() const override;

  const NmpcConfig& config() const;
  // Offset-free tracking: the disturbance the prediction uses from the next step() on, the
  // estimated wind (air mass velocity, NED, m/s; estimate::Estimator). The cost's trim becomes
  // the hover trim in that wind at the reference heading. Zero (the default) is calm air, as
  // before. A non-finite value is taken as zero.
  void set_disturbance(const Eigen::Vector3d& wind_ned);
  const Eigen::Vector3d& disturbance() const;
  // Runs Ipopt's derivative checker on the NLP at a perturbed cold start from x: first order
  // (gradient, constraint Jacobian), plus second order in kExact mode. Returns the number of
  // entries it flagged, -1 if it did not report.
  int derivative_test(const model::State& x, std::span<const ReferencePoint> reference,
                      std::span<const NeighbourPrediction> neighbours);
  // Largest entry of |H - FD(grad J)| for the Hessian handed to Ipopt (Gauss-Newton mode,
  // multipliers zero), at the same kind of point.
  double cost_hessian_error(const model::State& x, std::span<const ReferencePoint> reference,
                            std::span<const NeighbourPrediction> neighbours);

 private:
  // step()'s fallbacks when the step made no new plan (fallback.cpp).
  void fall_back(const model::State& x, bool measured_ok, std::span<const ReferencePoint> reference,
                 TrackerOutput& out);
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace fms::nmpc
