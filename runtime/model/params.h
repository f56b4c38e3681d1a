// The helicopter parameter set: one file, every figure with its unit and source.
//
// Vehicle: a Miniature Aircraft X-Cell .60 class helicopter. Mass, inertia and geometry are
// Gavrilets' X-Cell .60 set (as transcribed in RoboticExplorationLab/RobotZoo.jl,
// src/helicopter.jl); servo limits are those of the autopilot.sourceforge.net X-Cell simulator
// (Heli.cpp). The paper's force/torque model is linear in u_thetaM, u, v, w, r, r_fb; the slopes
// below are chosen (marked "chosen") so that hover trims near 7.7 deg collective with the
// identified hover-model magnitudes of Mettler/Tischler/Kanade (Yamaha R-50) as a guide.
// docs/model.md lists the same table and the sign checks.
#pragma once

#include <Eigen/Core>

namespace fms::model {

struct Params {
  // Rigid body.
  double mass_kg = 8.2;      // Gavrilets X-Cell .60
  double gravity = 9.81;     // m/s^2
  double ixx = 0.18;         // kg m^2, Gavrilets
  double iyy = 0.34;         // kg m^2, Gavrilets
  double izz = 0.28;         // kg m^2, Gavrilets
  double air_density = 1.2;  // kg/m^3, sea level

  // Main rotor. Thrust T_M = thrust_per_collective * (u_thetaM - collective_zero_thrust)
  //                          + thrust_per_w * w_air   [N]; w_air > 0 (descending) raises thrust.
  double hub_height_m = 0.235;  // main rotor hub above CG, m, Gavrilets
  // Hub offsets from the CG's vertical, m (eq. 3's c_4 = hub_offset_x_m, c_2 = -hub_offset_y_m).
  // Gavrilets' X-Cell puts the hub on the CG's vertical (RobotZoo.jl: hub at (0, 0, h_mr)), so
  // both are 0 here; a vehicle with a measured CG offset sets them (tested with a nonzero one).
  double hub_offset_x_m = 0.0;           // hub ahead of the CG, m
  double hub_offset_y_m = 0.0;           // hub right of the CG, m
  double flap_stiffness = 54.0;          // K_beta, N m/rad, Gavrilets (hingeless equivalent)
  double flap_time_constant_s = 0.1;     // effective rotor+flybar tau, s, chosen between Mettler's
                                         // rotor 0.046 s and flybar 0.34 s
  double thrust_per_collective = 600.0;  // N/rad, chosen: hover at 7.7 deg, 2.3 g at full pitch
  double collective_zero_thrust = 0.0;   // rad, chosen
  double thrust_per_w = 8.2;             // N/(m/s), chosen: heave damping Z_w = -1.0 1/s
  // Main rotor torque Q_M = torque_profile + torque_per_thrust * T_M  [N m] (linear in u_thetaM,
  // w).
  double torque_profile = 1.0;      // N m, chosen (about 170 W profile power at 167 rad/s)
  double torque_per_thrust = 0.05;  // m, chosen: hover torque 5 N m, hover power ~840 W

  // Tail rotor, pushing the tail to -y so that its yaw moment opposes the main rotor torque
  // (X-Cell main rotor turns clockwise seen from above: reaction torque yaws the nose left).
  // T_T = tail_thrust_zero + tail_thrust_per_collective * u_thetaM (revo mixing)
  //       + gyro_gain * (r_fb - r)   [N]
  double tail_arm_m = 0.91;                  // tail hub behind CG, m, Gavrilets
  double tail_height_m = 0.08;               // tail hub above CG, m, Gavrilets
  double tail_thrust_zero = 1.1;             // N, chosen: balances torque_profile
  double tail_thrust_per_collective = 30.0;  // N/rad, chosen: ~90 % revo mix, so hover needs
                                             // a small pedal trim
  double gyro_gain = 2.46;                   // N/(rad/s), chosen: yaw damping N_r = -8 1/s
  double gyro_time_constant_s = 0.1;         // s, chosen: tail servo + gyro lag (u_rref -> r_fb)
  // Tail rotor torque Q_T = tail_torque_per_thrust * T_T [N m], about the tail shaft (body y).
  // A rotor's torque-to-thrust ratio is R C_Q / C_T; at the main rotor's C_Q / C_T the ratio
  // scales with the radius: torque_per_thrust-equivalent 0.0622 m (hover Q_M / T_M) times
  // R_T / R_M = 0.13 / 0.775 (Gavrilets' radii) = 0.0104 m. The tail rotor turns with its top
  // blade moving aft (the usual sense; chosen), so its reaction pitches the nose down: -Q_T.
  double tail_torque_per_thrust = 0.0104;  // m, derived as above

  // Fuselage. Linear hover derivatives (Mettler R-50 order of magnitude) plus quadratic drag.
  double drag_xu = -0.05;       // 1/s, X_u
  double drag_yv = -0.15;       // 1/s, Y_v
  double fus_area_x = 0.1;      // m^2, Gavrilets S_x^fus
  double fus_area_y = 0.22;     // m^2, Gavrilets S_y^fus
  double fus_area_z = 0.15;     // m^2, Gavrilets S_z^fus
  double drag_speed_eps = 0.5;  // m/s, smooths |V| at zero airspeed so f stays differentiable

  // Input limits, order u_a1s [rad], u_b1s [rad], u_thetaM [rad], u_rref [rad/s].
  // Cyclic +-8 deg and collective -12.5..18 deg: Heli.cpp servo limits; yaw rate: chosen.
  Eigen::Vector4d input_min{-0.1396, -0.1396, -0.2182, -2.0};
  Eigen::Vector4d input_max{0.1396, 0.1396, 0.3142, 2.0};

  // State limits enforced by the tracker (chosen flight envelope), symmetric: |x_i| <= limit.
  // Positions and heading are unbounded (infinity).
  double max_roll_pitch = 0.6;  // rad (34 deg)
  double max_body_rate = 3.0;   // rad/s, p and q
  double max_yaw_rate = 2.0;    // rad/s, r
  double max_speed_u = 12.0;    // m/s
  double max_speed_v = 8.0;     // m/s
  double max_speed_w = 5.0;     // m/s
  double max_flapping = 0.2;    // rad, a1s and b1s
  double max_gyro_state = 2.5;  // rad/s, r_fb
};

}  // namespace fms::model
