#include "nmpc/lqr.h"

#include <cmath>
#include <stdexcept>

#include <Eigen/Cholesky>

namespace fms::nmpc {

using model::Input;
using model::State;

HoverLqr::HoverLqr(const HoverLqrConfig& config) : config_(config) {
  const Result<model::Trim> trim = model::trim_hover(config_.params, 0.0);
  if (!trim) throw std::runtime_error("lqr: " + trim.error().message);
  trim_ = *trim;
  model::step_rk4_jacobian(trim_.x, trim_.u, config_.step_s, config_.params, &a_, &b_);
  const model::StateMatrix q = config_.q.asDiagonal();
  const Eigen::Matrix4d r = config_.r.asDiagonal();
  model::StateMatrix p = q;
  bool converged = false;
  for (int it = 0; it < 20000 && !converged; ++it) {
    const Eigen::Matrix4d s = r + b_.transpose() * p * b_;
    const Gain k = s.ldlt().solve(b_.transpose() * p * a_);
    model::StateMatrix next = q + a_.transpose() * p * (a_ - b_ * k);
    next = 0.5 * (next + next.transpose()).eval();
    converged = (next - p).lpNorm<Eigen::Infinity>() <= 1e-10 * (1.0 + p.lpNorm<Eigen::Infinity>());
    p = next;
    k_ = k;
  }
  if (!converged || !k_.allFinite()) throw std::runtime_error("lqr: Riccati iteration diverged");
}

Input HoverLqr::input(const State& x, const Eigen::Vector4d& reference) const {
  if (!x.allFinite() || !reference.allFinite()) return model::clamp_input(trim_.u, config_.params);
  const double psi_ref = reference[3];
  // Deviation from the trim at the reference, in the reference heading's frame.
  const double c = std::cos(psi_ref), s = std::sin(psi_ref);
  Eigen::Vector3d e = x.head<3>() - reference.head<3>();
  const double n = e.norm();
  if (n > config_.max_position_error_m) e *= config_.max_position_error_m / n;
  State dx = x - trim_.x;
  dx[model::kX] = c * e.x() + s * e.y();
  dx[model::kY] = -s * e.x() + c * e.y();
  dx[model::kZ] = e.z();
  dx[model::kPsi] = model::wrap_angle(x[model::kPsi] - psi_ref);
  return model::clamp_input(trim_.u - k_ * dx, config_.params);
}

Input HoverLqr::feedback(const State& x, const State& x_plan, const Input& u_plan) const {
  if (!x_plan.allFinite() || !u_plan.allFinite())  // no usable plan: hold where it is
    return input(x, Eigen::Vector4d(x[model::kX], x[model::kY], x[model::kZ], x[model::kPsi]));
  if (!x.allFinite()) return model::clamp_input(u_plan, config_.params);
  const double psi = x_plan[model::kPsi];
  const double c = std::cos(psi), s = std::sin(psi);
  Eigen::Vector3d e = x.head<3>() - x_plan.head<3>();
  const double n = e.norm();
  if (n > config_.max_position_error_m) e *= config_.max_position_error_m / n;
  State dx = x - x_plan;
  dx[model::kX] = c * e.x() + s * e.y();
  dx[model::kY] = -s * e.x() + c * e.y();
  dx[model::kZ] = e.z();
  dx[model::kPsi] = model::wrap_angle(x[model::kPsi] - psi);
  return model::clamp_input(u_plan - k_ * dx, config_.params);
}

}  // namespace fms::nmpc
