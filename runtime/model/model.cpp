#include "model/model.h"

#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>

#include <Eigen/LU>
#include <unsupported/Eigen/AutoDiff>

#include "model/dynamics.h"

namespace fms::model {

namespace {

constexpr int kNumVars = kNumStates + kNumInputs;
using Derivative = Eigen::Matrix<double, kNumVars, 1>;
using Ad = Eigen::AutoDiffScalar<Derivative>;

void seed(const State& x, const Input& u, detail::StateT<Ad>* xa, detail::InputT<Ad>* ua) {
  for (int i = 0; i < kNumStates; ++i) (*xa)[i] = Ad(x[i], kNumVars, i);
  for (int j = 0; j < kNumInputs; ++j) (*ua)[j] = Ad(u[j], kNumVars, kNumStates + j);
}

void unseed(const detail::StateT<Ad>& ya, State* y, StateMatrix* a, InputMatrix* b) {
  for (int i = 0; i < kNumStates; ++i) {
    if (y) (*y)[i] = ya[i].value();
    if (a) a->row(i) = ya[i].derivatives().head<kNumStates>().transpose();
    if (b) b->row(i) = ya[i].derivatives().tail<kNumInputs>().transpose();
  }
}

}  // namespace

Eigen::Matrix3d rotation_body_to_ned(double phi, double theta, double psi) {
  const double cph = std::cos(phi), sph = std::sin(phi);
  const double cth = std::cos(theta), sth = std::sin(theta);
  const double cps = std::cos(psi), sps = std::sin(psi);
  Eigen::Matrix3d r;
  r << cps * cth, cps * sth * sph - sps * cph, cps * sth * cph + sps * sph,  //
      sps * cth, sps * sth * sph + cps * cph, sps * sth * cph - cps * sph,   //
      -sth, cth * sph, cth * cph;
  return r;
}

State f_c(const State& x, const Input& u, const Params& p, const Eigen::Vector3d& wind_ned) {
  return detail::dynamics<double>(x, u, p, wind_ned);
}

void f_c_jacobian(const State& x, const Input& u, const Params& p, StateMatrix* a, InputMatrix* b,
                  const Eigen::Vector3d& wind_ned) {
  detail::StateT<Ad> xa;
  detail::InputT<Ad> ua;
  seed(x, u, &xa, &ua);
  unseed(detail::dynamics<Ad>(xa, ua, p, wind_ned), nullptr, a, b);
}

State step_rk4(const State& x, const Input& u, double dt, const Params& p,
               const Eigen::Vector3d& wind_ned) {
  return detail::rk4<double>(x, u, dt, p, wind_ned);
}

State step_rk4_jacobian(const State& x, const Input& u, double dt, const Params& p, StateMatrix* a,
                        InputMatrix* b, const Eigen::Vector3d& wind_ned) {
  detail::StateT<Ad> xa;
  detail::InputT<Ad> ua;
  seed(x, u, &xa, &ua);
  State y;
  unseed(detail::rk4<Ad>(xa, ua, dt, p, wind_ned), &y, a, b);
  return y;
}

void step_rk4_weighted_hessian(const State& x, const Input& u, double dt, const Params& p,
                               const State& weights, StageHessian* h,
                               const Eigen::Vector3d& wind_ned) {
  // Outer derivatives carry inner derivatives: the outer gradient's own derivatives are the
  // Hessian. Seeding both levels with the same unit directions gives the full 19 x 19 block.
  using Outer = Eigen::AutoDiffScalar<Eigen::Matrix<Ad, kNumVars, 1>>;
  detail::StateT<Outer> xo;
  detail::InputT<Outer> uo;
  auto seed_one = [](double v, int i) {
    Outer o(Ad(v, kNumVars, i), kNumVars, i);
    return o;
  };
  for (int i = 0; i < kNumStates; ++i) xo[i] = seed_one(x[i], i);
  for (int j = 0; j < kNumInputs; ++j) uo[j] = seed_one(u[j], kNumStates + j);
  const detail::StateT<Outer> y = detail::rk4<Outer>(xo, uo, dt, p, wind_ned);
  h->setZero();
  for (int i = 0; i < kNumStates; ++i) {
    if (weights[i] == 0.0) continue;
    for (int a = 0; a < kNumVars; ++a)
      h->row(a) += weights[i] * y[i].derivatives()[a].derivatives().transpose();
  }
}

Eigen::Vector3d velocity_ned(const State& x) {
  return rotation_body_to_ned(x[kPhi], x[kTheta], x[kPsi]) * Eigen::Vector3d(x[kU], x[kV], x[kW]);
}

double wrap_angle(double a) {
  constexpr double kPi = std::numbers::pi;
  double w = std::remainder(a, 2.0 * kPi);  // in [-pi, pi]
  if (w <= -kPi) w += 2.0 * kPi;
  return w;
}

Input input_min(const Params& p) {
  return p.input_min;
}
Input input_max(const Params& p) {
  return p.input_max;
}

Input clamp_input(const Input& u, const Params& p) {
  Input c;
  for (int j = 0; j < kNumInputs; ++j) {
    // A NaN component is replaced by the middle of its range: never pass NaN to a servo.
    const double v = std::isfinite(u[j]) ? u[j] : 0.5 * (p.input_min[j] + p.input_max[j]);
    c[j] = std::fmin(std::fmax(v, p.input_min[j]), p.input_max[j]);
  }
  return c;
}

State state_max(const Params& p) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  State s;
  s << kInf, kInf, kInf, p.max_roll_pitch, p.max_roll_pitch, kInf, p.max_speed_u, p.max_speed_v,
      p.max_body_rate, p.max_body_rate, p.max_flapping, p.max_flapping, p.max_speed_w,
      p.max_yaw_rate, p.max_gyro_state;
  return s;
}

State state_min(const Params& p) {
  return -state_max(p);
}

bool all_finite(const State& x) {
  return x.allFinite();
}
bool all_finite(const Input& u) {
  return u.allFinite();
}

namespace {

// Trim unknowns z = [phi, theta, u, v, w, a1s, b1s, r_fb, inputs(4)]; equations: the nine
// dynamic rates vanish and the NED velocity equals the commanded ground velocity.
constexpr int kTrimN = 12;
using TrimVec = Eigen::Matrix<double, kTrimN, 1>;

void unpack(const TrimVec& z, double psi, State* x, Input* u) {
  x->setZero();
  (*x)[kPhi] = z[0];
  (*x)[kTheta] = z[1];
  (*x)[kU] = z[2];
  (*x)[kV] = z[3];
  (*x)[kW] = z[4];
  (*x)[kA1s] = z[5];
  (*x)[kB1s] = z[6];
  (*x)[kRfb] = z[7];
  (*x)[kPsi] = psi;
  *u = z.tail<4>();
}

TrimVec trim_residual(const TrimVec& z, double psi, const Eigen::Vector3d& v_ned, const Params& p,
                      const Eigen::Vector3d& wind) {
  State x;
  Input u;
  unpack(z, psi, &x, &u);
  const State xd = f_c(x, u, p, wind);
  TrimVec res;
  res << xd[kU], xd[kV], xd[kW], xd[kP], xd[kQ], xd[kR], xd[kA1s], xd[kB1s], xd[kRfb],
      xd.segment<3>(kX) - v_ned;
  return res;
}

Result<Trim> solve_trim(const Params& p, double speed, double psi, const Eigen::Vector3d& wind) {
  const Eigen::Vector3d v_ned(speed * std::cos(psi), speed * std::sin(psi), 0.0);
  TrimVec z = TrimVec::Zero();
  z[2] = speed;
  z[10] = p.mass_kg * p.gravity / p.thrust_per_collective + p.collective_zero_thrust;
  Trim t;
  for (int it = 0; it < 50; ++it) {
    const TrimVec res = trim_residual(z, psi, v_ned, p, wind);
    if (res.lpNorm<Eigen::Infinity>() < 1e-13) break;
    Eigen::Matrix<double, kTrimN, kTrimN> jac;
    for (int i = 0; i < kTrimN; ++i) {
      // Central differences suffice: Newton only needs a good direction, the residual decides.
      const double h = 1e-6 * std::fmax(1.0, std::fabs(z[i]));
      TrimVec zp = z, zm = z;
      zp[i] += h;
      zm[i] -= h;
      jac.col(i) =
          (trim_residual(zp, psi, v_ned, p, wind) - trim_residual(zm, psi, v_ned, p, wind)) /
          (2 * h);
    }
    z -= jac.partialPivLu().solve(res);
  }
  unpack(z, psi, &t.x, &t.u);
  t.residual = trim_residual(z, psi, v_ned, p, wind).lpNorm<Eigen::Infinity>();
  const auto why_not = [&](const char* reason) {
    char text[160];
    std::snprintf(text, sizeof text, "no trim at %.1f m/s, heading %.2f rad, wind %.1f m/s: %s",
                  speed, psi, wind.norm(), reason);
    return fail(text);
  };
  if (!(t.residual < 1e-9) || !t.u.allFinite()) return why_not("Newton did not converge");
  if ((t.u.array() < p.input_min.array()).any() || (t.u.array() > p.input_max.array()).any())
    return why_not("it needs an input outside its limits");
  return t;
}

}  // namespace

Result<Trim> trim_hover(const Params& p, double psi, const Eigen::Vector3d& wind_ned) {
  return solve_trim(p, 0.0, psi, wind_ned);
}

Result<Trim> trim_level_flight(const Params& p, double speed_mps, double psi) {
  return solve_trim(p, speed_mps, psi, Eigen::Vector3d::Zero());
}

}  // namespace fms::model
