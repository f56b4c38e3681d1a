// The fallback that flies: a discrete LQR about hover, from the model's exact linearisation
// (step_rk4_jacobian at the hover trim, one control step). It holds a reference point and
// heading when the NMPC has no plan to give (failed or late solves with no usable previous
// plan), instead of the open-loop trim input. The model is invariant to a rotation about the
// vertical, so one gain serves every heading: the position error is expressed in the
// reference heading's frame. docs/nmpc.md ("The fallback") has the weights and the check.
#pragma once

#include <Eigen/Core>

#include "model/model.h"

namespace fms::nmpc {

struct HoverLqrConfig {
  double step_s = 0.05;
  model::Params params;
  // Weights (diagonals) of sum x' Q x + u' R u on deviations from the hover trim.
  model::State q =
      (model::State() << 4, 4, 4, 1, 1, 4, 1, 1, 0.1, 0.1, 0.1, 0.1, 1, 0.1, 0.01).finished();
  model::Input r{100.0, 100.0, 100.0, 1.0};
  // Position errors beyond this (m) are cut to it, so a far reference cannot saturate the
  // linear law: the fallback holds near where it is and closes in at a bounded speed.
  double max_position_error_m = 3.0;
};

class HoverLqr {
 public:
  // Solves the discrete Riccati equation (iterated to convergence); throws
  // std::runtime_error if the trim fails or the iteration does not converge.
  explicit HoverLqr(const HoverLqrConfig& config);

  // The input holding (x_ref, y_ref, z_ref, psi_ref), clamped to the limits; never NaN (a
  // non-finite state gives the trim input).
  model::Input input(const model::State& x, const Eigen::Vector4d& reference) const;
  // Feedback about a planned point instead of hover: u_plan - K (x - x_plan), the position
  // error in x_plan's heading frame and cut as in input(), clamped to the limits. The NMPC's
  // fallback flies its previous plan closed loop with it. A non-finite x gives u_plan.
  model::Input feedback(const model::State& x, const model::State& x_plan,
                        const model::Input& u_plan) const;

  using Gain = Eigen::Matrix<double, model::kNumInputs, model::kNumStates>;
  const Gain& gain() const { return k_; }
  const model::Trim& trim() const { return trim_; }
  // The discrete linearisation the gain was designed on.
  const model::StateMatrix& a() const { return a_; }
  const model::InputMatrix& b() const { return b_; }

 private:
  HoverLqrConfig config_;
  model::Trim trim_;
  model::StateMatrix a_;
  model::InputMatrix b_;
  Gain k_;
};

}  // namespace fms::nmpc
