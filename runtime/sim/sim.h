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

// The ground: a flat solid surface at NED z = ground_z_m (a ground height h above the NED
// origin is ground_z_m = -h). A vehicle never passes below it. Touching it at a speed up to
// landing_speed_mps is a landing: the skids stop the vehicle's motion into and along the
// ground and it rests there until its thrust lifts it off. Faster is a crash: the vehicle
// stops where it hit, stays there (it no longer responds to inputs) and the world records it.
//
// Resting on the skids (at the ground and at rest, the forces pressing it down: normal force
// N > 0) the vehicle is integrated with the ground's reaction inside the step: its position,
// velocity, roll and pitch are held (no sliding, no tipping model), and its heading is held by
// the skids' static friction up to a yaw torque of skid_friction * N * skid_half_length_m;
// a larger yaw torque (a vehicle light on its skids) turns it against that friction torque
// until the torque falls below the limit and the turn stops. The rotor, flapping and gyro
// states evolve as in the air. Thrust above the weight (N <= 0) releases the contact.
struct GroundConfig {
  bool solid = true;
  double ground_z_m = 0.0;  // m, NED
  // Largest touchdown speed |v| (ground velocity magnitude) that is still a landing: 1.5 m/s,
  // chosen: skid gear of this class absorbs a firm touchdown; the profile's default descent
  // rate (1 m/s) stays below it, so a Land at full descent rate is not a crash.
  double landing_speed_mps = 1.5;
  // Friction coefficient of the skids on the ground (static = sliding), chosen: 0.5, between
  // metal or plastic on concrete and on grass.
  double skid_friction = 0.5;
  // Lever arm of the skids' friction about the vehicle's vertical axis, m: half the skids'
  // length, chosen: 0.2 m (skids of an X-Cell .60 class helicopter are about 0.4 m long).
  double skid_half_length_m = 0.2;
};

struct WorldConfig {
  double dt_s = 0.005;  // integration step (200 Hz)
  std::uint64_t seed = 1;
  WindConfig wind;
  NoiseConfig noise;
  GroundConfig ground;
  model::Params params;
};

// A vehicle that hit the ground faster than the landing speed.
struct Crash {
  int vehicle = 0;
  double t_s = 0.0;                                        // simulated time of the impact
  double speed_mps = 0.0;                                  // |v| at the impact
  Eigen::Vector3d position_ned = Eigen::Vector3d::Zero();  // where it hit (on the ground)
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
  // Ground contact: on the ground now (landed or crashed), and whether it crashed (once
  // crashed a vehicle stays crashed). crashes() lists every crash in the order they happened.
  bool on_ground(int id) const { return vehicles_.at(id).on_ground; }
  bool crashed(int id) const { return vehicles_.at(id).crashed; }
  const std::vector<Crash>& crashes() const { return crashes_; }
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
    bool on_ground = false;
    bool crashed = false;
  };
  void observe(Vehicle* v);
  // One integration step of a vehicle resting on its skids (see GroundConfig); false if it is
  // not resting (in the air, moving up, or its thrust lifts it), and then nothing changed.
  bool step_resting(Vehicle* v, const Eigen::Vector3d& wind);
  void contact(int id, Vehicle* v);

  WorldConfig config_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  Eigen::Vector3d gust_ = Eigen::Vector3d::Zero();
  double time_s_ = 0.0;
  std::vector<Vehicle> vehicles_;
  std::vector<Crash> crashes_;
};

}  // namespace fms::sim
