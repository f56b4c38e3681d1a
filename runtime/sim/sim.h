// The simulator: several helicopters in one air mass, integrated with RK4 at a fixed rate above
// the controller's, with steady wind plus gusts and sensor noise on what the controller sees.
// Everything random comes from one seeded generator, so a run is reproducible.
#pragma once

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "model/model.h"

namespace fms::sim {

struct WindConfig {
  Eigen::Vector3d steady_ned = Eigen::Vector3d::Zero();  // m/s
  // Gusts: per NED axis a first-order Gauss-Markov process (the Dryden spectrum's low-order
  // form) with this standard deviation and correlation time.
  double gust_stddev_mps = 0.0;
  double gust_time_constant_s = 1.0;
};

// Standard deviations of the white noise added to the observed state.
struct NoiseConfig {
  double position_m = 0.0;
  double angle_rad = 0.0;
  double velocity_mps = 0.0;
  double rate_radps = 0.0;
};

struct WorldConfig {
  double dt_s = 0.005;  // integration step (200 Hz)
  std::uint64_t seed = 1;
  WindConfig wind;
  NoiseConfig noise;
  model::Params params;
};

class World {
 public:
  explicit World(const WorldConfig& config);

  // Adds a vehicle at x0, holding `hold` (clamped to the limits); returns its id (0, 1, ...).
  int add_vehicle(const model::State& x0, const model::Input& hold);
  int num_vehicles() const { return static_cast<int>(vehicles_.size()); }

  // The input is clamped to the limits (and NaN replaced) before it reaches the vehicle.
  void set_input(int id, const model::Input& u);
  const model::Input& input(int id) const { return vehicles_.at(id).u; }

  // Advances by duration_s (a whole number of integration steps, at least one), each input held.
  void step(double duration_s);

  double time_s() const { return time_s_; }
  const model::State& true_state(int id) const { return vehicles_.at(id).x; }
  // The state as the controller sees it: true state plus the noise drawn at the last step.
  const model::State& observed_state(int id) const { return vehicles_.at(id).observed; }
  Eigen::Vector3d wind_ned() const { return config_.wind.steady_ned + gust_; }
  const WorldConfig& config() const { return config_; }

 private:
  struct Vehicle {
    model::State x;
    model::State observed;
    model::Input u;
  };
  void observe(Vehicle* v);

  WorldConfig config_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  Eigen::Vector3d gust_ = Eigen::Vector3d::Zero();
  double time_s_ = 0.0;
  std::vector<Vehicle> vehicles_;
};

}  // namespace fms::sim
