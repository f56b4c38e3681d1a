// The 15-state helicopter model of the paper (eq. 1-3 plus the Newton-Euler block), its trim,
// its RK4 discretisation (eq. 4) and the exact Jacobians of the discrete map.
//
// Frames: local NED (x north, y east, z down), body axes forward/right/down, ZYX Euler angles.
// Units: m, m/s, rad, rad/s, N, N m. No heap allocation in any evaluation below.
#pragma once

#include <Eigen/Core>

#include "model/params.h"
#include "result/result.h"

namespace fms::model {

constexpr int kNumStates = 15;
constexpr int kNumInputs = 4;

using State = Eigen::Matrix<double, kNumStates, 1>;
using Input = Eigen::Matrix<double, kNumInputs, 1>;
using StateMatrix = Eigen::Matrix<double, kNumStates, kNumStates>;
using InputMatrix = Eigen::Matrix<double, kNumStates, kNumInputs>;

// Paper eq. 1 order: x^K = [x, y, z, phi, theta, psi], x^D = [u, v, p, q, a1s, b1s, w, r, r_fb].
enum StateIndex : int { kX, kY, kZ, kPhi, kTheta, kPsi, kU, kV, kP, kQ, kA1s, kB1s, kW, kR, kRfb };
// Flapping commands [rad]: u_a1s tilts the disc fore/aft (a1s > 0 back: pitch, nose up) and
// u_b1s sideways (b1s > 0 right: roll right); main collective [rad]; yaw rate reference [rad/s].
enum InputIndex : int { kUa1s, kUb1s, kUthetaM, kUrref };

// Standard ZYX direction-cosine matrix, body -> NED (eq. 2 as printed has typos).
Eigen::Matrix3d rotation_body_to_ned(double phi, double theta, double psi);

// Continuous dynamics x_dot = f_c(x, u). wind_ned is the air mass velocity in NED (m/s): forces
// depend on the air-relative velocity, kinematics on the ground velocity.
State f_c(const State& x, const Input& u, const Params& p,
          const Eigen::Vector3d& wind_ned = Eigen::Vector3d::Zero());

// Continuous Jacobians df_c/dx, df_c/du (exact, forward-mode automatic differentiation), in a
// given (constant) wind.
void f_c_jacobian(const State& x, const Input& u, const Params& p, StateMatrix* a, InputMatrix* b,
                  const Eigen::Vector3d& wind_ned = Eigen::Vector3d::Zero());

// One classical RK4 step of length dt with u held (eq. 4), and the same step with its exact
// Jacobians A = dx+/dx, B = dx+/du.
State step_rk4(const State& x, const Input& u, double dt, const Params& p,
               const Eigen::Vector3d& wind_ned = Eigen::Vector3d::Zero());
State step_rk4_jacobian(const State& x, const Input& u, double dt, const Params& p, StateMatrix* a,
                        InputMatrix* b, const Eigen::Vector3d& wind_ned = Eigen::Vector3d::Zero());

// Hessian with respect to z = (x, u) of the scalar weights' * step_rk4(x, u, dt): the
// constraints' curvature for an exact Lagrangian Hessian (forward-over-forward AutoDiff).
using StageHessian = Eigen::Matrix<double, kNumStates + kNumInputs, kNumStates + kNumInputs>;
void step_rk4_weighted_hessian(const State& x, const Input& u, double dt, const Params& p,
                               const State& weights, StageHessian* h,
                               const Eigen::Vector3d& wind_ned = Eigen::Vector3d::Zero());

struct Trim {
  State x = State::Zero();
  Input u = Input::Zero();
  double residual = 0.0;  // inf-norm of the trim equations at the answer
};

// Hover at the origin with heading psi, in a steady wind (NED, m/s): held still over the ground.
// Fails when Newton finds no trim with every input inside its limits (a wind too strong for the
// helicopter, parameters that cannot lift it); the shipped parameters trim in calm air, so
// reading a calm-air trim's value is safe.
Result<Trim> trim_hover(const Params& p, double psi = 0.0,
                        const Eigen::Vector3d& wind_ned = Eigen::Vector3d::Zero());
// Steady straight level flight at speed_mps along heading psi (ground track = heading, no wind).
Result<Trim> trim_level_flight(const Params& p, double speed_mps, double psi = 0.0);

// Helpers for the layers above.
inline Eigen::Vector3d position_ned(const State& x) {
  return x.segment<3>(kX);
}
Eigen::Vector3d velocity_ned(const State& x);
inline double heading(const State& x) {
  return x[kPsi];
}
// Angle wrapped to (-pi, pi].
double wrap_angle(double a);

Input input_min(const Params& p);
Input input_max(const Params& p);
Input clamp_input(const Input& u, const Params& p);
// State bounds of the flight envelope (+-infinity where unbounded).
State state_min(const Params& p);
State state_max(const Params& p);
bool all_finite(const State& x);
bool all_finite(const Input& u);

}  // namespace fms::model
