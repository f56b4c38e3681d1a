// State and disturbance estimation: an extended Kalman filter on the helicopter model that
// estimates the 15 model states and the air mass velocity (wind, NED) from noisy measurements
// of position, attitude, body velocity and body rates. The wind is the disturbance the model
// does not know; handed to the tracker's prediction it makes tracking offset-free in a steady
// wind. docs/nmpc.md ("State and disturbance estimation") documents the filter and its noise
// settings. No heap allocation after construction.
#pragma once

#include <Eigen/Core>

#include "model/model.h"

namespace fms::estimate {

constexpr int kNumWind = 3;
constexpr int kNumAugmented = model::kNumStates + kNumWind;  // x (15), wind NED (3)
constexpr int kNumMeasured = 12;  // x, y, z, phi, theta, psi, u, v, w, p, q, r

using Augmented = Eigen::Matrix<double, kNumAugmented, 1>;
using Covariance = Eigen::Matrix<double, kNumAugmented, kNumAugmented>;
using Measurement = Eigen::Matrix<double, kNumMeasured, 1>;

// The measured state indices, in Measurement order.
extern const int kMeasuredIndex[kNumMeasured];

struct EstimatorConfig {
  double step_s = 0.05;  // time between updates (the control step)
  // RK4 steps per update in the prediction (and its Jacobian): the rotor's flapping is fast
  // next to one 50 ms step, and what a single step gets wrong in a transient the filter reads
  // as wind (measured: one step made a resumed FlyTo accelerate late, 0.9 s lost; five match
  // the simulator's 200 Hz integration to within the flight's reporting).
  int substeps = 5;
  model::Params params;

  // Process noise: standard deviation of the white noise driving each state group, per
  // sqrt(second) (the discrete variance is sigma^2 * step_s). The model is the simulator's,
  // so its own states need little; the wind is a random walk whose rate sets how fast the
  // estimate follows a gust (about sqrt(2) sigma_g / sqrt(tau_g) for a Gauss-Markov gust).
  double q_position_m = 0.01;
  double q_angle_rad = 0.005;
  double q_velocity_mps = 0.1;
  double q_rate_radps = 0.05;
  double q_flapping_rad = 0.005;
  double q_gyro_radps = 0.01;
  double q_wind_mps = 1.5;

  // Measurement noise standard deviations (the sensors'; sim::NoiseConfig's defaults of the
  // benchmark's --noise: 2 cm, 0.3 deg, 2 cm/s, 0.5 deg/s). Must be positive.
  double r_position_m = 0.02;
  double r_angle_rad = 0.005;
  double r_velocity_mps = 0.02;
  double r_rate_radps = 0.01;

  // Initial standard deviations of the unmeasured parts.
  double p0_wind_mps = 5.0;
  double p0_flapping_rad = 0.02;
  double p0_gyro_radps = 0.2;

  // Wind estimates are held within this magnitude (m/s): a bound against divergence.
  double max_wind_mps = 25.0;
};

class Estimator {
 public:
  explicit Estimator(const EstimatorConfig& config);

  // Starts from a measured (or true) state and a wind guess.
  void reset(const model::State& x0, const Eigen::Vector3d& wind0 = Eigen::Vector3d::Zero());
  // One step: predicts over step_s with u_applied (the input held since the last update),
  // then corrects with the measured state (only its kMeasuredIndex entries are read). A
  // non-finite measurement skips the correction.
  void update(const model::Input& u_applied, const model::State& measured);

  const model::State& state() const { return x_; }
  const Eigen::Vector3d& wind_ned() const { return wind_; }
  const Covariance& covariance() const { return p_; }
  const EstimatorConfig& config() const { return config_; }
  // Normalised innovation squared of the last correction (about 12 on average when the
  // noise settings match the sensors; a diagnostic).
  double last_nis() const { return nis_; }

 private:
  EstimatorConfig config_;
  model::State x_ = model::State::Zero();
  Eigen::Vector3d wind_ = Eigen::Vector3d::Zero();
  Covariance p_ = Covariance::Zero();
  Covariance q_ = Covariance::Zero();
  Eigen::Matrix<double, kNumMeasured, kNumMeasured> r_;
  double nis_ = 0.0;
};

}  // namespace fms::estimate
