// The model's right-hand side as a template, so that the same code runs on doubles and on
// Eigen's forward-mode AutoDiff scalars (exact Jacobians). Internal to runtime/model.
#pragma once

#include <cmath>

#include <Eigen/Core>

#include "model/model.h"

namespace fms::model::detail {

template <typename T>
using StateT = Eigen::Matrix<T, kNumStates, 1>;
template <typename T>
using InputT = Eigen::Matrix<T, kNumInputs, 1>;

// x_dot = f_c(x, u). Sign conventions (each checked in tests/runtime/model):
//   thrust acts along -z_body (up in hover); a1s > 0 tilts the disc back: force -T a1s on x_body
//   and nose-up moment (K_beta + T h) a1s; b1s > 0 tilts it right: force +T b1s, right-roll
//   moment. The rotor lags the fuselage, hence the -q and -p terms in the flapping equations.
//   The main rotor torque yaws the nose left (-Q_M) and tilts with the disc; the tail rotor
//   pushes the tail left (-T_T on y_body) which yaws the nose right (+l_T T_T) and, being above
//   the CG, rolls left; its own torque Q_T pitches the nose down.
template <typename T>
StateT<T> dynamics(const StateT<T>& x, const InputT<T>& in, const Params& p,
                   const Eigen::Vector3d& wind_ned) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  using std::tan;

  const T& phi = x[kPhi];
  const T& theta = x[kTheta];
  const T& psi = x[kPsi];
  const T& u = x[kU];
  const T& v = x[kV];
  const T& w = x[kW];
  const T& pr = x[kP];
  const T& qr = x[kQ];
  const T& rr = x[kR];
  const T& a1s = x[kA1s];
  const T& b1s = x[kB1s];
  const T& rfb = x[kRfb];

  const T cph = cos(phi), sph = sin(phi);
  const T cth = cos(theta), sth = sin(theta);
  const T cps = cos(psi), sps = sin(psi);

  // ZYX direction-cosine matrix, body -> NED.
  Eigen::Matrix<T, 3, 3> r;
  r << cps * cth, cps * sth * sph - sps * cph, cps * sth * cph + sps * sph,  //
      sps * cth, sps * sth * sph + cps * cph, sps * sth * cph - cps * sph,   //
      -sth, cth * sph, cth * cph;

  StateT<T> xd;
  const Eigen::Matrix<T, 3, 1> vb(u, v, w);
  xd.template segment<3>(kX) = r * vb;

  // Eq. 3: Euler angle rates from body rates.
  const T tth = tan(theta);
  xd[kPhi] = pr + sph * tth * qr + cph * tth * rr;
  xd[kTheta] = cph * qr - sph * rr;
  xd[kPsi] = (sph * qr + cph * rr) / cth;

  // Air-relative body velocity: wind enters the forces only.
  const Eigen::Matrix<T, 3, 1> wind_b = r.transpose() * wind_ned.cast<T>();
  const T ua = u - wind_b[0], va = v - wind_b[1], wa = w - wind_b[2];
  const T airspeed = sqrt(ua * ua + va * va + wa * wa + p.drag_speed_eps * p.drag_speed_eps);
  const double half_rho = 0.5 * p.air_density;

  const T& col = in[kUthetaM];
  const T thrust_m =
      p.thrust_per_collective * (col - p.collective_zero_thrust) + p.thrust_per_w * wa;
  const T torque_m = p.torque_profile + p.torque_per_thrust * thrust_m;
  const T thrust_t =
      p.tail_thrust_zero + p.tail_thrust_per_collective * col + p.gyro_gain * (rfb - rr);

  const double m = p.mass_kg, g = p.gravity;
  const T fx = -thrust_m * a1s + m * p.drag_xu * ua - half_rho * p.fus_area_x * ua * airspeed;
  const T fy =
      thrust_m * b1s - thrust_t + m * p.drag_yv * va - half_rho * p.fus_area_y * va * airspeed;
  const T fz = -thrust_m - half_rho * p.fus_area_z * wa * airspeed;

  xd[kU] = fx / m - g * sth + v * rr - w * qr;
  xd[kV] = fy / m + g * sph * cth + w * pr - u * rr;
  xd[kW] = fz / m + g * cph * cth + u * qr - v * pr;

  // Eq. 3's moments, every term of the printed rows (docs/model.md derives each sign):
  //   rotor flapping stiffness and thrust at the hub height: (K_beta + T_M h) (b1s, a1s);
  //   main rotor torque about the tilted disc normal n = (-a1s, b1s, -1): Q_M (-a1s, b1s, -1);
  //   thrust at the hub offset (x_h, y_h): (-T_M y_h, T_M x_h, T_M (x_h b1s + y_h a1s));
  //   tail thrust at (-l_T, 0, -h_T): (-h_T T_T, 0, l_T T_T); tail torque about y: -Q_T.
  const T flap_moment = p.flap_stiffness + thrust_m * p.hub_height_m;
  const T torque_t = p.tail_torque_per_thrust * thrust_t;
  const T l_roll =
      flap_moment * b1s - torque_m * a1s - thrust_m * p.hub_offset_y_m - p.tail_height_m * thrust_t;
  const T m_pitch = flap_moment * a1s + torque_m * b1s + thrust_m * p.hub_offset_x_m - torque_t;
  const T n_yaw = -torque_m + thrust_m * (p.hub_offset_x_m * b1s + p.hub_offset_y_m * a1s) +
                  p.tail_arm_m * thrust_t;
  xd[kP] = (l_roll + (p.iyy - p.izz) * qr * rr) / p.ixx;
  xd[kQ] = (m_pitch + (p.izz - p.ixx) * pr * rr) / p.iyy;
  xd[kR] = (n_yaw + (p.ixx - p.iyy) * pr * qr) / p.izz;

  xd[kA1s] = -qr - (a1s - in[kUa1s]) / p.flap_time_constant_s;
  xd[kB1s] = -pr - (b1s - in[kUb1s]) / p.flap_time_constant_s;
  xd[kRfb] = (in[kUrref] - rfb) / p.gyro_time_constant_s;
  return xd;
}

template <typename T>
StateT<T> rk4(const StateT<T>& x, const InputT<T>& u, double dt, const Params& p,
              const Eigen::Vector3d& wind_ned) {
  // Scalars as T: Eigen has no double * Matrix<nested AutoDiff> product.
  const T half(0.5 * dt), full(dt), sixth(dt / 6.0), two(2.0);
  const StateT<T> k1 = dynamics<T>(x, u, p, wind_ned);
  const StateT<T> k2 = dynamics<T>(x + k1 * half, u, p, wind_ned);
  const StateT<T> k3 = dynamics<T>(x + k2 * half, u, p, wind_ned);
  const StateT<T> k4 = dynamics<T>(x + k3 * full, u, p, wind_ned);
  return x + (k1 + k2 * two + k3 * two + k4) * sixth;
}

}  // namespace fms::model::detail
