#include "nmpc/estimator.h"

#include <cmath>
#include <stdexcept>

#include <Eigen/Cholesky>

namespace fms::estimate {

using model::Input;
using model::State;

const int kMeasuredIndex[kNumMeasured] = {model::kX,     model::kY,   model::kZ, model::kPhi,
                                          model::kTheta, model::kPsi, model::kU, model::kV,
                                          model::kW,     model::kP,   model::kQ, model::kR};

namespace {

// The discrete map of the augmented state: the model over one step in the estimated wind,
// the wind held (random walk).
Augmented propagate(const Augmented& z, const Input& u, const EstimatorConfig& c) {
  Augmented out;
  const State x = z.head<model::kNumStates>();
  const Eigen::Vector3d wind = z.tail<kNumWind>();
  State s = x;
  const double h = c.step_s / c.substeps;
  for (int i = 0; i < c.substeps; ++i) s = model::step_rk4(s, u, h, c.params, wind);
  out.head<model::kNumStates>() = s;
  out.tail<kNumWind>() = wind;
  return out;
}

}  // namespace

Estimator::Estimator(const EstimatorConfig& config) : config_(config) {
  const EstimatorConfig& c = config_;
  if (!(c.step_s > 0.0) || c.substeps < 1 || !(c.r_position_m > 0.0) || !(c.r_angle_rad > 0.0) ||
      !(c.r_velocity_mps > 0.0) || !(c.r_rate_radps > 0.0))
    throw std::invalid_argument(
        "estimate: step_s, substeps and every measurement noise must be positive");
  auto var = [&](double sigma) { return sigma * sigma * c.step_s; };
  using namespace model;
  for (int i : {kX, kY, kZ}) q_(i, i) = var(c.q_position_m);
  for (int i : {kPhi, kTheta, kPsi}) q_(i, i) = var(c.q_angle_rad);
  for (int i : {kU, kV, kW}) q_(i, i) = var(c.q_velocity_mps);
  for (int i : {kP, kQ, kR}) q_(i, i) = var(c.q_rate_radps);
  for (int i : {kA1s, kB1s}) q_(i, i) = var(c.q_flapping_rad);
  q_(kRfb, kRfb) = var(c.q_gyro_radps);
  for (int i = 0; i < kNumWind; ++i) q_(kNumStates + i, kNumStates + i) = var(c.q_wind_mps);
  r_.setZero();
  const double rs[4] = {c.r_position_m, c.r_angle_rad, c.r_velocity_mps, c.r_rate_radps};
  for (int k = 0; k < kNumMeasured; ++k) r_(k, k) = rs[k / 3] * rs[k / 3];
  reset(State::Zero());
}

void Estimator::reset(const State& x0, const Eigen::Vector3d& wind0) {
  x_ = x0;
  wind_ = wind0;
  p_.setZero();
  for (int k = 0; k < kNumMeasured; ++k) p_(kMeasuredIndex[k], kMeasuredIndex[k]) = r_(k, k);
  using namespace model;
  for (int i : {kA1s, kB1s}) p_(i, i) = config_.p0_flapping_rad * config_.p0_flapping_rad;
  p_(kRfb, kRfb) = config_.p0_gyro_radps * config_.p0_gyro_radps;
  for (int i = 0; i < kNumWind; ++i)
    p_(kNumStates + i, kNumStates + i) = config_.p0_wind_mps * config_.p0_wind_mps;
  nis_ = 0.0;
}

void Estimator::update(const Input& u_applied, const State& measured) {
  const Input u = model::clamp_input(u_applied, config_.params);
  Augmented z;
  z << x_, wind_;
  // Prediction. The Jacobian of the discrete map by central differences (36 RK4 steps of
  // about 0.5 us each): the model's AutoDiff Jacobian has no wind columns.
  const Augmented z_pred = propagate(z, u, config_);
  Covariance f;
  for (int j = 0; j < kNumAugmented; ++j) {
    const double h = 1e-6 * std::fmax(1.0, std::fabs(z[j]));
    Augmented zp = z, zm = z;
    zp[j] += h;
    zm[j] -= h;
    f.col(j) = (propagate(zp, u, config_) - propagate(zm, u, config_)) / (2.0 * h);
  }
  p_ = f * p_ * f.transpose() + q_;
  z = z_pred;

  bool finite = true;
  for (int k = 0; k < kNumMeasured; ++k)
    finite = finite && std::isfinite(measured[kMeasuredIndex[k]]);
  if (finite && z.allFinite()) {
    // Correction: H selects the measured states; the heading innovation is wrapped.
    Measurement innov;
    for (int k = 0; k < kNumMeasured; ++k)
      innov[k] = measured[kMeasuredIndex[k]] - z[kMeasuredIndex[k]];
    innov[5] = model::wrap_angle(innov[5]);
    Eigen::Matrix<double, kNumAugmented, kNumMeasured> pht;
    for (int k = 0; k < kNumMeasured; ++k) pht.col(k) = p_.col(kMeasuredIndex[k]);
    Eigen::Matrix<double, kNumMeasured, kNumMeasured> s;
    for (int k = 0; k < kNumMeasured; ++k) s.row(k) = pht.row(kMeasuredIndex[k]);
    s += r_;
    const Eigen::LDLT<Eigen::Matrix<double, kNumMeasured, kNumMeasured>> ldlt(s);
    const Eigen::Matrix<double, kNumMeasured, kNumAugmented> kt = ldlt.solve(pht.transpose());
    z += kt.transpose() * innov;
    nis_ = innov.dot(ldlt.solve(innov));
    // Joseph-free form, symmetrised: P - K S K' = P - K H P.
    Eigen::Matrix<double, kNumMeasured, kNumAugmented> hp = pht.transpose();
    p_ -= kt.transpose() * hp;
    p_ = 0.5 * (p_ + p_.transpose()).eval();
  }
  if (!z.allFinite()) {
    // Never hand a NaN on: restart from the measurement (or keep the last estimate).
    State fresh = x_;
    for (int k = 0; k < kNumMeasured; ++k)
      if (std::isfinite(measured[kMeasuredIndex[k]]))
        fresh[kMeasuredIndex[k]] = measured[kMeasuredIndex[k]];
    reset(fresh, wind_);
    return;
  }
  x_ = z.head<model::kNumStates>();
  x_[model::kPsi] = model::wrap_angle(x_[model::kPsi]);
  wind_ = z.tail<kNumWind>();
  const double wn = wind_.norm();
  if (wn > config_.max_wind_mps) wind_ *= config_.max_wind_mps / wn;
}

}  // namespace fms::estimate
