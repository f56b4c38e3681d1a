#include "sim.h"

#include <cmath>
#include <iomanip>
#include <stdexcept>

namespace fms::sim {

using model::Input;
using model::State;

World::World(const WorldConfig& config) : config_(config), rng_(config.seed) {
  if (!(config_.dt_s > 0.0)) throw std::invalid_argument("sim: dt_s must be positive");
  // Start the gust process in its stationary distribution so that a run has no warm-up.
  for (int i = 0; i < 3; ++i) gust_[i] = config_.wind.gust_stddev_mps * normal_(rng_);
}

int World::add_vehicle(const State& x0, const Input& hold) {
  Vehicle v{x0, x0, model::clamp_input(hold, config_.params)};
  observe(&v);
  vehicles_.push_back(v);
  return num_vehicles() - 1;
}

void World::set_input(int id, const Input& u) {
  vehicles_.at(id).u = model::clamp_input(u, config_.params);
}

void World::observe(Vehicle* v) {
  const NoiseConfig& n = config_.noise;
  v->observed = v->x;
  auto add = [&](int index, double sigma) {
    if (sigma > 0.0) v->observed[index] += sigma * normal_(rng_);
  };
  using namespace model;
  for (int i : {kX, kY, kZ}) add(i, n.position_m);
  for (int i : {kPhi, kTheta, kPsi}) add(i, n.angle_rad);
  for (int i : {kU, kV, kW}) add(i, n.velocity_mps);
  for (int i : {kP, kQ, kR}) add(i, n.rate_radps);
  v->observed[kPsi] = wrap_angle(v->observed[kPsi]);
}

void World::step(double duration_s) {
  const int steps = std::max(1, static_cast<int>(std::lround(duration_s / config_.dt_s)));
  const WindConfig& w = config_.wind;
  const double decay =
      w.gust_time_constant_s > 0.0 ? std::exp(-config_.dt_s / w.gust_time_constant_s) : 0.0;
  const double drive = w.gust_stddev_mps * std::sqrt(1.0 - decay * decay);
  for (int s = 0; s < steps; ++s) {
    const Eigen::Vector3d wind = wind_ned();
    for (Vehicle& v : vehicles_) {
      v.x = model::step_rk4(v.x, v.u, config_.dt_s, config_.params, wind);
      v.x[model::kPsi] = model::wrap_angle(v.x[model::kPsi]);
    }
    if (w.gust_stddev_mps > 0.0)
      for (int i = 0; i < 3; ++i) gust_[i] = decay * gust_[i] + drive * normal_(rng_);
    time_s_ += config_.dt_s;
  }
  for (Vehicle& v : vehicles_) observe(&v);
}

}  // namespace fms::sim
