#include "nmpc/tracking_nlp.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>

namespace fms::nmpc {

namespace {

constexpr double kInfBound = 2e19;  // Ipopt's nlp_upper_bound_inf is 1e19
constexpr int kOutputStates[4] = {model::kX, model::kY, model::kZ, model::kPsi};

}  // namespace

TrackingNlp::TrackingNlp(const NmpcConfig& c) : cfg_(c) {
  lay_.n_steps = c.horizon;
  const int n = c.horizon;
  a_.resize(n);
  b_.resize(n);
  ref_.resize(n + 1);
  xs_.resize(n + 1);
  guess_.assign(lay_.num_vars(), 0.0);
  solution_.assign(lay_.num_vars(), 0.0);
  z_l_.assign(lay_.num_vars(), 0.0);
  z_u_.assign(lay_.num_vars(), 0.0);
  lambda_.assign(lay_.num_constraints(), 0.0);
  trim_ = model::trim_hover(c.params).value();
  build_jacobian_pattern();
}

void TrackingNlp::update_trim(double psi) {
  if (wind_.isZero() && trim_wind_.isZero()) return;  // calm air: the construction's trim
  if ((wind_ - trim_wind_).norm() < 0.05 && std::fabs(model::wrap_angle(psi - trim_psi_)) < 0.02)
    return;
  const Result<model::Trim> t = model::trim_hover(cfg_.params, psi, wind_);
  if (!t) return;  // keep the last trim: the cost stays well defined
  trim_ = *t;
  trim_wind_ = wind_;
  trim_psi_ = psi;
}

void TrackingNlp::set_problem(const State& x0, std::span<const ReferencePoint> ref,
                              std::span<const NeighbourPrediction> neighbours) {
  x0_ = x0;
  neighbours_ = neighbours;
  const int n = lay_.n_steps;
  // Heading references are unwrapped next to the initial guess so that the cost is one smooth
  // quadratic within this solve; the wrap itself is then exactly (-pi, pi] at the guess.
  for (int k = 0; k <= n; ++k) {
    const ReferencePoint& r = ref[k];
    const double psi_guess = guess_[lay_.x_index(k, model::kPsi)];
    ref_[k] = Eigen::Vector4d(r.x, r.y, r.z, psi_guess + model::wrap_angle(r.psi - psi_guess));
  }
  // The non-output states are pulled towards hover trim (in the estimated wind, at the
  // reference heading) moving with the reference velocity.
  update_trim(ref_[0][3]);
  for (int k = 0; k <= n; ++k) {
    const int k0 = std::min(k, n - 1);
    const Eigen::Vector3d v_ned = (ref_[k0 + 1].head<3>() - ref_[k0].head<3>()) / cfg_.step_s;
    const double cps = std::cos(ref_[k][3]), sps = std::sin(ref_[k][3]);
    State xs = trim_.x;
    xs[model::kU] = cps * v_ned.x() + sps * v_ned.y();
    xs[model::kV] = -sps * v_ned.x() + cps * v_ned.y();
    xs[model::kW] = v_ned.z();
    xs_[k] = xs;
  }
  // State bounds, widened where the measured state already lies outside them: otherwise a
  // gust that tips the vehicle past a limit would make the problem infeasible.
  xmin_ = model::state_min(cfg_.params);
  xmax_ = model::state_max(cfg_.params);
  for (int i = 0; i < kNx; ++i) {
    if (x0[i] < xmin_[i]) xmin_[i] = x0[i] - 0.1 * std::fabs(x0[i]);
    if (x0[i] > xmax_[i]) xmax_[i] = x0[i] + 0.1 * std::fabs(x0[i]);
  }
  fail_this_solve_ = false;
}

void TrackingNlp::start_clock(double deadline_s, bool enforce) {
  t0_ = std::chrono::steady_clock::now();
  deadline_s_ = deadline_s;
  enforce_deadline_ = enforce;
  deadline_hit_ = false;
  good_enough_ = false;
  iterations_ = 0;
}

bool TrackingNlp::get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag,
                               IndexStyleEnum& index_style) {
  n = lay_.num_vars();
  m = lay_.num_constraints();
  nnz_jac_g = static_cast<Index>(jac_nnz_);
  nnz_h_lag = static_cast<Index>(hess_nnz());
  index_style = C_STYLE;
  return true;
}

bool TrackingNlp::get_bounds_info(Index n, Number* x_l, Number* x_u, Index m, Number* g_l,
                                  Number* g_u) {
  (void)n;
  const Input umin = model::input_min(cfg_.params), umax = model::input_max(cfg_.params);
  for (int k = 0; k <= lay_.n_steps; ++k) {
    for (int i = 0; i < kNx; ++i) {
      const int v = lay_.x_index(k, i);
      if (k == 0) {
        x_l[v] = x_u[v] = x0_[i];  // fixed: Ipopt treats x_0 as a parameter
      } else {
        x_l[v] = std::isfinite(xmin_[i]) ? xmin_[i] : -kInfBound;
        x_u[v] = std::isfinite(xmax_[i]) ? xmax_[i] : kInfBound;
      }
    }
    if (k == lay_.n_steps) break;
    for (int j = 0; j < kNu; ++j) {
      x_l[lay_.u_index(k, j)] = umin[j];
      x_u[lay_.u_index(k, j)] = umax[j];
    }
  }
  std::fill(g_l, g_l + m, 0.0);
  std::fill(g_u, g_u + m, 0.0);
  return true;
}

bool TrackingNlp::get_starting_point(Index n, bool init_x, Number* x, bool init_z, Number* z_l,
                                     Number* z_u, Index m, bool init_lambda, Number* lambda) {
  if (init_x) std::copy(guess_.begin(), guess_.end(), x);
  if (init_z) {
    std::copy(z_l_.begin(), z_l_.end(), z_l);
    std::copy(z_u_.begin(), z_u_.end(), z_u);
  }
  if (init_lambda) std::copy(lambda_.begin(), lambda_.end(), lambda);
  (void)n;
  (void)m;
  return true;
}

void TrackingNlp::shift_multipliers() {
  const int n = lay_.n_steps;
  for (int k = 0; k < n; ++k) {
    const int src = k + 1;
    for (int i = 0; i < kNx; ++i) {
      z_l_[lay_.x_index(k, i)] = z_l_[lay_.x_index(src, i)];
      z_u_[lay_.x_index(k, i)] = z_u_[lay_.x_index(src, i)];
    }
    if (src == n) break;  // u_{N-1} keeps its multipliers (the last input is repeated)
    for (int j = 0; j < kNu; ++j) {
      z_l_[lay_.u_index(k, j)] = z_l_[lay_.u_index(src, j)];
      z_u_[lay_.u_index(k, j)] = z_u_[lay_.u_index(src, j)];
    }
  }
  for (int k = 0; k + 1 < n; ++k)
    for (int i = 0; i < kNx; ++i) lambda_[lay_.g_index(k, i)] = lambda_[lay_.g_index(k + 1, i)];
}

bool TrackingNlp::eval_f(Index n, const Number* w, bool new_x, Number& obj_value) {
  (void)n;
  (void)new_x;
  obj_value = cost(w, nullptr);
  return std::isfinite(obj_value);
}

bool TrackingNlp::eval_grad_f(Index n, const Number* w, bool new_x, Number* grad_f) {
  (void)new_x;
  std::fill(grad_f, grad_f + n, 0.0);
  cost(w, grad_f);
  return true;
}

bool TrackingNlp::eval_g(Index n, const Number* w, bool new_x, Index m, Number* g) {
  (void)n;
  (void)new_x;
  (void)m;
  if (fail_this_solve_) return false;
  for (int k = 0; k < lay_.n_steps; ++k) {
    const State f = model::step_rk4(state(w, k), input(w, k), cfg_.step_s, cfg_.params, wind_);
    for (int i = 0; i < kNx; ++i) g[lay_.g_index(k, i)] = w[lay_.x_index(k + 1, i)] - f[i];
  }
  return true;
}

bool TrackingNlp::eval_jac_g(Index n, const Number* w, bool new_x, Index m, Index nele_jac,
                             Index* i_row, Index* j_col, Number* values) {
  (void)n;
  (void)new_x;
  (void)m;
  // Structure pass and value pass share one index walk.
  if (values) {
    for (int k = 0; k < lay_.n_steps; ++k)
      model::step_rk4_jacobian(state(w, k), input(w, k), cfg_.step_s, cfg_.params, &a_[k], &b_[k],
                               wind_);
  }
  std::size_t idx = 0;
  for (int k = 0; k < lay_.n_steps; ++k) {
    for (int i = 0; i < kNx; ++i) {
      const int row = lay_.g_index(k, i);
      for (int c = 0; c < kNx; ++c) {
        if (!a_pattern_(i, c)) continue;
        if (values)
          values[idx] = -a_[k](i, c);
        else
          i_row[idx] = row, j_col[idx] = lay_.x_index(k, c);
        ++idx;
      }
      for (int c = 0; c < kNu; ++c) {
        if (!b_pattern_(i, c)) continue;
        if (values)
          values[idx] = -b_[k](i, c);
        else
          i_row[idx] = row, j_col[idx] = lay_.u_index(k, c);
        ++idx;
      }
      if (values)
        values[idx] = 1.0;
      else
        i_row[idx] = row, j_col[idx] = lay_.x_index(k + 1, i);
      ++idx;
    }
  }
  if (idx != static_cast<std::size_t>(nele_jac)) throw std::logic_error("nmpc: jac nnz");
  return true;
}

bool TrackingNlp::eval_h(Index n, const Number* w, bool new_x, Number obj_factor, Index m,
                         const Number* lambda, bool new_lambda, Index nele_hess, Index* i_row,
                         Index* j_col, Number* values) {
  (void)n;
  (void)new_x;
  (void)m;
  (void)new_lambda;
  std::size_t idx = 0;
  auto put = [&](int r, int c, double v) {
    if (values)
      values[idx] = v;
    else
      i_row[idx] = r, j_col[idx] = c;
    ++idx;
  };
  const bool exact = cfg_.hessian == HessianMode::kExact;
  for (int k = 0; k <= lay_.n_steps; ++k) {
    const bool terminal = k == lay_.n_steps;
    Eigen::Matrix3d hc = Eigen::Matrix3d::Zero();
    if (values && k >= 1) collision(w, k, nullptr, &hc);
    if (exact && !terminal) {
      model::StageHessian hb = model::StageHessian::Zero();
      if (values) {
        const State lam = Eigen::Map<const State>(lambda + lay_.g_index(k, 0));
        model::step_rk4_weighted_hessian(state(w, k), input(w, k), cfg_.step_s, cfg_.params, lam,
                                         &hb, wind_);
        hb = -hb;
        for (int i = 0; i < kNx; ++i) hb(i, i) += obj_factor * state_weight(k, i);
        hb.topLeftCorner<3, 3>() += obj_factor * hc;
        for (int j = 0; j < kNu; ++j) hb(kNx + j, kNx + j) += obj_factor * cfg_.r_input[j];
      }
      auto var = [&](int zi) { return zi < kNx ? lay_.x_index(k, zi) : lay_.u_index(k, zi - kNx); };
      for (int r = 0; r < kNx + kNu; ++r)
        for (int c = 0; c <= r; ++c) put(var(r), var(c), values ? hb(r, c) : 0.0);
      continue;
    }
    for (int i = 0; i < kNx; ++i)
      put(lay_.x_index(k, i), lay_.x_index(k, i),
          values ? obj_factor * (state_weight(k, i) + (i < 3 ? hc(i, i) : 0.0)) : 0.0);
    put(lay_.x_index(k, 1), lay_.x_index(k, 0), values ? obj_factor * hc(1, 0) : 0.0);
    put(lay_.x_index(k, 2), lay_.x_index(k, 0), values ? obj_factor * hc(2, 0) : 0.0);
    put(lay_.x_index(k, 2), lay_.x_index(k, 1), values ? obj_factor * hc(2, 1) : 0.0);
    if (terminal) break;
    for (int j = 0; j < kNu; ++j)
      put(lay_.u_index(k, j), lay_.u_index(k, j), values ? obj_factor * cfg_.r_input[j] : 0.0);
  }
  if (idx != static_cast<std::size_t>(nele_hess)) throw std::logic_error("nmpc: hess nnz");
  return true;
}

bool TrackingNlp::intermediate_callback(Ipopt::AlgorithmMode mode, Index iter, Number obj_value,
                                        Number inf_pr, Number inf_du, Number mu, Number d_norm,
                                        Number regularization_size, Number alpha_du,
                                        Number alpha_pr, Index ls_trials,
                                        const Ipopt::IpoptData* ip_data,
                                        Ipopt::IpoptCalculatedQuantities* ip_cq) {
  (void)obj_value, (void)inf_du, (void)mu, (void)d_norm;
  (void)regularization_size, (void)alpha_du, (void)alpha_pr, (void)ls_trials, (void)ip_data;
  (void)ip_cq;
  iterations_ = iter;
  if (enforce_deadline_ && seconds_since(t0_) > deadline_s_) {
    deadline_hit_ = true;
    return false;  // User_Requested_Stop: the caller falls back
  }
  // inf_pr is the largest constraint violation (no NLP scaling): the largest shooting gap.
  if (mode == Ipopt::RegularMode && iter >= 1 && iter < cfg_.max_iterations &&
      inf_pr < cfg_.iterate_gap) {
    good_enough_ = true;
    return false;  // User_Requested_Stop: the caller flies this iterate
  }
  return true;
}

void TrackingNlp::finalize_solution(Ipopt::SolverReturn status, Index n, const Number* w,
                                    const Number* z_l, const Number* z_u, Index m, const Number* g,
                                    const Number* lambda, Number obj_value,
                                    const Ipopt::IpoptData* ip_data,
                                    Ipopt::IpoptCalculatedQuantities* ip_cq) {
  (void)ip_data;
  (void)ip_cq;
  solver_status_ = status;
  solution_cost_ = obj_value;
  std::copy(w, w + n, solution_.begin());
  std::copy(z_l, z_l + n, z_l_.begin());
  std::copy(z_u, z_u + n, z_u_.begin());
  std::copy(lambda, lambda + m, lambda_.begin());
  double viol = 0.0;
  for (int i = 0; i < m; ++i) viol = std::max(viol, std::isfinite(g[i]) ? std::fabs(g[i]) : 1e300);
  solution_violation_ = viol;
}

double TrackingNlp::cost(const Number* w, Number* grad) const {
  double j = 0.0;
  for (int k = 0; k <= lay_.n_steps; ++k) {
    const bool terminal = k == lay_.n_steps;
    const Eigen::Vector4d& qy = terminal ? cfg_.p_terminal : cfg_.q_output;
    for (int o = 0; o < 4; ++o) {
      const int v = lay_.x_index(k, kOutputStates[o]);
      const double e = ref_[k][o] - w[v];
      j += 0.5 * qy[o] * e * e;
      if (grad) grad[v] -= qy[o] * e;
    }
    for (int i = 0; i < kNx; ++i) {
      if (is_output(i)) continue;
      const int v = lay_.x_index(k, i);
      const double d = w[v] - xs_[k][i];
      j += 0.5 * cfg_.s_state[i] * d * d;
      if (grad) grad[v] += cfg_.s_state[i] * d;
    }
    if (k >= 1) {
      Eigen::Vector3d gc = Eigen::Vector3d::Zero();
      j += collision(w, k, grad ? &gc : nullptr, nullptr);
      if (grad)
        for (int i = 0; i < 3; ++i) grad[lay_.x_index(k, i)] += gc[i];
    }
    if (terminal) break;
    for (int jj = 0; jj < kNu; ++jj) {
      const int v = lay_.u_index(k, jj);
      const double d = w[v] - trim_.u[jj];
      j += 0.5 * cfg_.r_input[jj] * d * d;
      if (grad) grad[v] += cfg_.r_input[jj] * d;
    }
  }
  return j;
}

double TrackingNlp::state_weight(int k, int i) const {
  const Eigen::Vector4d& qy = k == lay_.n_steps ? cfg_.p_terminal : cfg_.q_output;
  for (int o = 0; o < 4; ++o)
    if (kOutputStates[o] == i) return qy[o];
  return cfg_.s_state[i];
}

std::size_t TrackingNlp::hess_nnz() const {
  constexpr int kBlock = (kNx + kNu) * (kNx + kNu + 1) / 2;
  if (cfg_.hessian == HessianMode::kExact)
    return static_cast<std::size_t>(lay_.n_steps * kBlock + kNx + 3);
  return static_cast<std::size_t>((lay_.n_steps + 1) * (kNx + 3) + lay_.n_steps * kNu);
}

double TrackingNlp::collision(const Number* w, int k, Eigen::Vector3d* grad,
                              Eigen::Matrix3d* hess) const {
  if (cfg_.collision_weight <= 0.0) return 0.0;
  const Eigen::Vector3d pk(w[lay_.x_index(k, 0)], w[lay_.x_index(k, 1)], w[lay_.x_index(k, 2)]);
  const double ra = cfg_.collision_radius_m + cfg_.collision_margin_m;
  const double l = cfg_.collision_softness_m;
  double total = 0.0;
  for (const NeighbourPrediction& nb : neighbours_) {
    if (nb.positions.empty()) continue;
    const std::size_t kk =
        std::min<std::size_t>(static_cast<std::size_t>(k), nb.positions.size() - 1);
    const Eigen::Vector3d delta = pk - nb.positions[kk];
    const double d = std::sqrt(delta.squaredNorm() + 1e-4);
    const double z = (d - ra) / l;
    if (z > 30.0) continue;  // negligible, and keeps exp() finite
    const double s = 1.0 / (1.0 + std::exp(z));
    total += cfg_.collision_weight * s;
    const double cz = -cfg_.collision_weight * s * (1.0 - s);
    const double czz = cfg_.collision_weight * s * (1.0 - s) * (1.0 - 2.0 * s);
    const Eigen::Vector3d e = delta / d;
    if (grad) *grad += (cz / l) * e;
    if (hess)
      *hess += (czz / (l * l)) * e * e.transpose() +
               (cz / l) * (Eigen::Matrix3d::Identity() - e * e.transpose()) / d;
  }
  return total;
}

void TrackingNlp::build_jacobian_pattern() {
  a_pattern_.setZero();
  b_pattern_.setZero();
  std::uint64_t s = 12345;
  auto rnd = [&s]() {
    s = s * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(s >> 11) / 9007199254740992.0 - 0.5;
  };
  for (int trial = 0; trial < 3; ++trial) {
    State x = trim_.x;
    Input u = trim_.u;
    for (int i = 0; i < kNx; ++i) x[i] += 0.4 * rnd();
    for (int j = 0; j < kNu; ++j) u[j] += 0.1 * rnd();
    StateMatrix a;
    InputMatrix b;
    // Wind makes the forces depend on the attitude through the air-relative velocity.
    const Eigen::Vector3d wind = trial == 0 ? Eigen::Vector3d::Zero() : Eigen::Vector3d(6, -4, 2);
    model::step_rk4_jacobian(x, u, cfg_.step_s, cfg_.params, &a, &b, wind);
    a_pattern_ = a_pattern_.array().max((a.array() != 0.0).cast<int>());
    b_pattern_ = b_pattern_.array().max((b.array() != 0.0).cast<int>());
  }
  jac_nnz_ = static_cast<std::size_t>(lay_.n_steps) *
             static_cast<std::size_t>(a_pattern_.sum() + b_pattern_.sum() + kNx);
}

}  // namespace fms::nmpc
