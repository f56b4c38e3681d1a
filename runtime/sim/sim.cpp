#include "sim/sim.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <stdexcept>
#include <string>

namespace fms::sim {

using model::Input;
using model::State;

namespace {

// The right-hand side of a vehicle resting on its skids (velocity and roll and pitch rates
// zero): the model's, with the ground's reaction applied. The reaction holds the position,
// the velocity, roll and pitch (no sliding, no tipping model) and pushes back whatever presses
// the vehicle into the ground: the normal force N = m a_down, a_down the NED downward
// acceleration the forces and gravity would give (with the velocity zero, R (u', v', w')).
// The yaw torque (Izz r', p = q = 0) is held by static friction up to mu N l (mu the skids'
// friction, l their half-length); above it, or while the vehicle turns, friction of that size
// opposes the turn. *normal_n gets N (0 when the thrust carries the weight).
State resting_rhs(const State& x, const Input& u, const model::Params& p, const GroundConfig& g,
                  const Eigen::Vector3d& wind, double* normal_n) {
  using namespace model;
  State xd = f_c(x, u, p, wind);
  const Eigen::Matrix3d r = rotation_body_to_ned(x[kPhi], x[kTheta], x[kPsi]);
  const double a_down = (r * Eigen::Vector3d(xd[kU], xd[kV], xd[kW])).z();
  const double normal = std::max(0.0, p.mass_kg * a_down);
  *normal_n = normal;
  for (int i : {kX, kY, kZ, kPhi, kTheta, kU, kV, kW, kP, kQ}) xd[i] = 0.0;
  const double torque = p.izz * xd[kR];
  const double limit = g.skid_friction * normal * g.skid_half_length_m;
  if (x[kR] == 0.0 && std::fabs(torque) <= limit) {
    xd[kR] = 0.0;  // sticking: with r = 0 the model's psi' is 0 too
  } else {
    const double sense = x[kR] != 0.0 ? std::copysign(1.0, x[kR]) : std::copysign(1.0, torque);
    xd[kR] = (torque - sense * limit) / p.izz;  // psi' = r cos(phi) / cos(theta), the model's
  }
  return xd;
}

}  // namespace

World::World(const WorldConfig& config) : config_(config), rng_(config.seed) {
  if (!(config_.dt_s > 0.0)) throw std::invalid_argument("sim: dt_s must be positive");
  // Start the gust process in its stationary distribution so that a run has no warm-up.
  for (int i = 0; i < 3; ++i) gust_[i] = config_.wind.gust_stddev_mps * normal_(rng_);
}

int World::add_vehicle(const State& x0, const Input& hold) {
  if (config_.ground.solid && x0[model::kZ] > config_.ground.ground_z_m)
    throw std::invalid_argument("sim: vehicle " + std::to_string(num_vehicles()) +
                                " starts below the ground (z " + std::to_string(x0[model::kZ]) +
                                " m, ground at z " + std::to_string(config_.ground.ground_z_m) +
                                " m, NED)");
  Vehicle v{x0, x0, model::clamp_input(hold, config_.params)};
  // Standing on the ground from the start (as contact() would say after the first step).
  v.on_ground = config_.ground.solid && x0[model::kZ] >= config_.ground.ground_z_m - 1e-3;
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

bool World::step_resting(Vehicle* v, const Eigen::Vector3d& wind) {
  const GroundConfig& g = config_.ground;
  using namespace model;
  // Resting: on the ground and still, as contact() leaves a landed vehicle (a vehicle placed on
  // the ground with a speed, or moving up, takes the free step and contact() judges it).
  if (!g.solid || v->x[kZ] != g.ground_z_m || velocity_ned(v->x).norm() > 1e-9) return false;
  State x = v->x;
  for (int i : {kU, kV, kW, kP, kQ}) x[i] = 0.0;
  const double dt = config_.dt_s;
  double normal = 0.0, unused = 0.0;
  const State k1 = resting_rhs(x, v->u, config_.params, g, wind, &normal);
  if (!(normal > 0.0)) return false;  // the thrust carries the weight: lifting off
  const State k2 = resting_rhs(x + 0.5 * dt * k1, v->u, config_.params, g, wind, &unused);
  const State k3 = resting_rhs(x + 0.5 * dt * k2, v->u, config_.params, g, wind, &unused);
  const State k4 = resting_rhs(x + dt * k3, v->u, config_.params, g, wind, &unused);
  State next = x + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  // Friction stops a turn; it never reverses one.
  if (x[kR] != 0.0 && next[kR] * x[kR] <= 0.0) next[kR] = 0.0;
  v->x = next;
  return true;
}

void World::contact(int id, Vehicle* v) {
  const GroundConfig& g = config_.ground;
  using namespace model;
  if (!g.solid) return;
  // On the ground within a millimetre counts as resting on it (a landed vehicle sits at z_g).
  v->on_ground = v->x[kZ] >= g.ground_z_m - 1e-3;
  if (v->x[kZ] < g.ground_z_m) return;
  const Eigen::Matrix3d r = rotation_body_to_ned(v->x[kPhi], v->x[kTheta], v->x[kPsi]);
  const Eigen::Vector3d v_ned = velocity_ned(v->x);
  if (v_ned.z() <= 0.0 && v->x[kZ] == g.ground_z_m) return;  // resting or lifting off
  const double speed = v_ned.norm();
  v->x[kZ] = g.ground_z_m;
  if (speed > g.landing_speed_mps) {
    v->crashed = true;
    v->x[kU] = v->x[kV] = v->x[kW] = 0.0;  // (u, v, w) are not contiguous in the state
    v->x.segment<2>(kP).setZero();
    v->x[kR] = 0.0;
    crashes_.push_back({id, time_s_ + config_.dt_s, speed, v->x.segment<3>(kX)});
    return;
  }
  // Skids: no motion into the ground, along it, nor rotation on it (no tipping model); an
  // upward velocity (lift-off) is kept.
  Eigen::Vector3d kept = Eigen::Vector3d::Zero();
  kept.z() = std::min(v_ned.z(), 0.0);
  const Eigen::Vector3d body = r.transpose() * kept;
  v->x[kU] = body.x();
  v->x[kV] = body.y();
  v->x[kW] = body.z();
  v->x.segment<2>(kP).setZero();
  v->x[kR] = 0.0;
}

void World::step(double duration_s) {
  const int steps = std::max(1, static_cast<int>(std::lround(duration_s / config_.dt_s)));
  const WindConfig& w = config_.wind;
  const double decay =
      w.gust_time_constant_s > 0.0 ? std::exp(-config_.dt_s / w.gust_time_constant_s) : 0.0;
  const double drive = w.gust_stddev_mps * std::sqrt(1.0 - decay * decay);
  for (int s = 0; s < steps; ++s) {
    const Eigen::Vector3d wind = wind_ned();
    for (int id = 0; id < num_vehicles(); ++id) {
      Vehicle& v = vehicles_[id];
      if (v.crashed) continue;
      if (!step_resting(&v, wind))
        v.x = model::step_rk4(v.x, v.u, config_.dt_s, config_.params, wind);
      v.x[model::kPsi] = model::wrap_angle(v.x[model::kPsi]);
      contact(id, &v);
    }
    if (w.gust_stddev_mps > 0.0)
      for (int i = 0; i < 3; ++i) gust_[i] = decay * gust_[i] + drive * normal_(rng_);
    time_s_ += config_.dt_s;
  }
  for (Vehicle& v : vehicles_) observe(&v);
}

}  // namespace fms::sim
