#include "nmpc/nmpc.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>

#include <time.h>
#include <unistd.h>

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wshadow"
#pragma GCC diagnostic ignored "-Wold-style-cast"
#pragma GCC diagnostic ignored "-Wnon-virtual-dtor"
#pragma GCC diagnostic ignored "-Woverloaded-virtual"
#pragma GCC diagnostic ignored "-Wunused-parameter"
#include <IpIpoptApplication.hpp>
#include <IpTNLP.hpp>
#pragma GCC diagnostic pop

#include "nmpc/lqr.h"

namespace fms::nmpc {

using Ipopt::Index;
using Ipopt::Number;
using model::Input;
using model::InputMatrix;
using model::kNumInputs;
using model::kNumStates;
using model::State;
using model::StateMatrix;

namespace {

constexpr int kNx = kNumStates;
constexpr int kNu = kNumInputs;
constexpr double kInfBound = 2e19;  // Ipopt's nlp_upper_bound_inf is 1e19
constexpr int kOutputStates[4] = {model::kX, model::kY, model::kZ, model::kPsi};

// The variable layout, in one place: w = [x_0, u_0, x_1, u_1, ..., x_{N-1}, u_{N-1}, x_N],
// constraints g_k = x_{k+1} - F(x_k, u_k), k = 0..N-1, stacked.
struct Layout {
  int n_steps = 0;
  int x_index(int k, int i) const { return k * (kNx + kNu) + i; }
  int u_index(int k, int j) const { return k * (kNx + kNu) + kNx + j; }
  int g_index(int k, int i) const { return k * kNx + i; }
  int num_vars() const { return n_steps * (kNx + kNu) + kNx; }
  int num_constraints() const { return n_steps * kNx; }
};

double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The multiple-shooting NLP. Ipopt sees only this class; TNLP order as in Ipopt's hs071 example.
class TrackingNlp final : public Ipopt::TNLP {
 public:
  explicit TrackingNlp(const NmpcConfig& c) : cfg_(c) {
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
    trim_ = model::trim_hover(c.params);
    build_jacobian_pattern();
  }

  const Layout& layout() const { return lay_; }

  // The estimated disturbance (wind, NED) the prediction uses, and the hover trim in it at the
  // reference heading (re-solved when the wind or the heading has moved): offset-free tracking.
  void set_wind(const Eigen::Vector3d& wind) { wind_ = wind; }
  const Eigen::Vector3d& wind() const { return wind_; }
  void update_trim(double psi) {
    if (wind_.isZero() && trim_wind_.isZero()) return;  // calm air: the construction's trim
    if ((wind_ - trim_wind_).norm() < 0.05 && std::fabs(model::wrap_angle(psi - trim_psi_)) < 0.02)
      return;
    const model::Trim t = model::trim_hover(cfg_.params, psi, wind_);
    if (!t.ok) return;  // keep the last trim: the cost stays well defined
    trim_ = t;
    trim_wind_ = wind_;
    trim_psi_ = psi;
  }

  // Per-solve data, set before each OptimizeTNLP.
  void set_problem(const State& x0, std::span<const ReferencePoint> ref,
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

  std::vector<double>& guess() { return guess_; }
  const std::vector<double>& solution() const { return solution_; }
  std::vector<double>& z_l() { return z_l_; }
  std::vector<double>& z_u() { return z_u_; }
  std::vector<double>& lambda() { return lambda_; }
  double solution_cost() const { return solution_cost_; }
  double solution_max_violation() const { return solution_violation_; }
  Ipopt::SolverReturn solver_status() const { return solver_status_; }
  int iterations() const { return iterations_; }
  bool deadline_hit() const { return deadline_hit_; }
  void start_clock(double deadline_s, bool enforce) {
    t0_ = std::chrono::steady_clock::now();
    deadline_s_ = deadline_s;
    enforce_deadline_ = enforce;
    deadline_hit_ = false;
    iterations_ = 0;
  }
  void force_failure() { fail_this_solve_ = true; }
  bool use_multipliers = false;

  // --- TNLP, in Ipopt's order ---

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override {
    n = lay_.num_vars();
    m = lay_.num_constraints();
    nnz_jac_g = static_cast<Index>(jac_nnz_);
    nnz_h_lag = static_cast<Index>(hess_nnz());
    index_style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Index n, Number* x_l, Number* x_u, Index m, Number* g_l,
                       Number* g_u) override {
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

  bool get_starting_point(Index n, bool init_x, Number* x, bool init_z, Number* z_l, Number* z_u,
                          Index m, bool init_lambda, Number* lambda) override {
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

  bool eval_f(Index n, const Number* w, bool new_x, Number& obj_value) override {
    (void)n;
    (void)new_x;
    obj_value = cost(w, nullptr);
    return std::isfinite(obj_value);
  }

  bool eval_grad_f(Index n, const Number* w, bool new_x, Number* grad_f) override {
    (void)new_x;
    std::fill(grad_f, grad_f + n, 0.0);
    cost(w, grad_f);
    return true;
  }

  bool eval_g(Index n, const Number* w, bool new_x, Index m, Number* g) override {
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

  bool eval_jac_g(Index n, const Number* w, bool new_x, Index m, Index nele_jac, Index* i_row,
                  Index* j_col, Number* values) override {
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

  // Hessian of the Lagrangian, lower triangle. Gauss-Newton: the cost's Hessian only (per step
  // a diagonal over x_k and u_k plus the x/y/z block of the collision term). Exact: per step
  // k < N the dense (x_k, u_k) block, adding -d^2(lambda_k' F(x_k, u_k)) from g_k.
  bool eval_h(Index n, const Number* w, bool new_x, Number obj_factor, Index m,
              const Number* lambda, bool new_lambda, Index nele_hess, Index* i_row, Index* j_col,
              Number* values) override {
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
        auto var = [&](int zi) {
          return zi < kNx ? lay_.x_index(k, zi) : lay_.u_index(k, zi - kNx);
        };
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

  bool intermediate_callback(Ipopt::AlgorithmMode mode, Index iter, Number obj_value, Number inf_pr,
                             Number inf_du, Number mu, Number d_norm, Number regularization_size,
                             Number alpha_du, Number alpha_pr, Index ls_trials,
                             const Ipopt::IpoptData* ip_data,
                             Ipopt::IpoptCalculatedQuantities* ip_cq) override {
    (void)mode, (void)obj_value, (void)inf_pr, (void)inf_du, (void)mu, (void)d_norm;
    (void)regularization_size, (void)alpha_du, (void)alpha_pr, (void)ls_trials, (void)ip_data;
    (void)ip_cq;
    iterations_ = iter;
    if (enforce_deadline_ && seconds_since(t0_) > deadline_s_) {
      deadline_hit_ = true;
      return false;  // User_Requested_Stop: the caller falls back
    }
    return true;
  }

  void finalize_solution(Ipopt::SolverReturn status, Index n, const Number* w, const Number* z_l,
                         const Number* z_u, Index m, const Number* g, const Number* lambda,
                         Number obj_value, const Ipopt::IpoptData* ip_data,
                         Ipopt::IpoptCalculatedQuantities* ip_cq) override {
    (void)ip_data;
    (void)ip_cq;
    solver_status_ = status;
    solution_cost_ = obj_value;
    std::copy(w, w + n, solution_.begin());
    std::copy(z_l, z_l + n, z_l_.begin());
    std::copy(z_u, z_u + n, z_u_.begin());
    std::copy(lambda, lambda + m, lambda_.begin());
    double viol = 0.0;
    for (int i = 0; i < m; ++i)
      viol = std::max(viol, std::isfinite(g[i]) ? std::fabs(g[i]) : 1e300);
    solution_violation_ = viol;
  }

  // J at w, and its gradient added into grad when given.
  double cost(const Number* w, Number* grad) const {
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

  State state(const Number* w, int k) const {
    return Eigen::Map<const State>(w + lay_.x_index(k, 0));
  }
  Input input(const Number* w, int k) const {
    return Eigen::Map<const Input>(w + lay_.u_index(k, 0));
  }
  const State& trim_state() const { return trim_.x; }
  const Input& trim_input() const { return trim_.u; }

 private:
  static bool is_output(int i) {
    return i == model::kX || i == model::kY || i == model::kZ || i == model::kPsi;
  }
  double state_weight(int k, int i) const {
    const Eigen::Vector4d& qy = k == lay_.n_steps ? cfg_.p_terminal : cfg_.q_output;
    for (int o = 0; o < 4; ++o)
      if (kOutputStates[o] == i) return qy[o];
    return cfg_.s_state[i];
  }
  std::size_t hess_nnz() const {
    constexpr int kBlock = (kNx + kNu) * (kNx + kNu + 1) / 2;
    if (cfg_.hessian == HessianMode::kExact)
      return static_cast<std::size_t>(lay_.n_steps * kBlock + kNx + 3);
    return static_cast<std::size_t>((lay_.n_steps + 1) * (kNx + 3) + lay_.n_steps * kNu);
  }

  // Sum over neighbours of c(d) at step k, d = sqrt(|p_k - q|^2 + eps^2); gradient and Hessian
  // with respect to p_k added into grad / hess when given.
  double collision(const Number* w, int k, Eigen::Vector3d* grad, Eigen::Matrix3d* hess) const {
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

  // The Jacobian's sparsity is the model's: union of nonzeros of A and B at a few random points
  // (a structural zero stays zero everywhere; a numerical coincidence at three random points is
  // negligible, and the derivative test would catch it).
  void build_jacobian_pattern() {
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

  NmpcConfig cfg_;
  Layout lay_;
  model::Trim trim_;
  Eigen::Vector3d wind_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d trim_wind_ = Eigen::Vector3d::Zero();
  double trim_psi_ = 0.0;
  State x0_ = State::Zero();
  State xmin_, xmax_;
  std::span<const NeighbourPrediction> neighbours_;
  std::vector<Eigen::Vector4d> ref_;
  std::vector<State> xs_;
  std::vector<StateMatrix> a_;
  std::vector<InputMatrix> b_;
  Eigen::Matrix<int, kNx, kNx> a_pattern_;
  Eigen::Matrix<int, kNx, kNu> b_pattern_;
  std::size_t jac_nnz_ = 0;
  std::vector<double> guess_, solution_, z_l_, z_u_, lambda_;
  double solution_cost_ = 0.0, solution_violation_ = 0.0;
  Ipopt::SolverReturn solver_status_ = Ipopt::INTERNAL_ERROR;
  int iterations_ = 0;
  std::chrono::steady_clock::time_point t0_;
  double deadline_s_ = 1e9;
  bool enforce_deadline_ = false;
  bool deadline_hit_ = false;
  bool fail_this_solve_ = false;
};

void set_options(Ipopt::IpoptApplication& app, const NmpcConfig& c) {
  Ipopt::OptionsList& o = *app.Options();
  o.SetIntegerValue("print_level", 0);
  o.SetStringValue("sb", "yes");
  o.SetStringValue("hessian_approximation",
                   c.hessian == HessianMode::kLimitedMemory ? "limited-memory" : "exact");
  if (c.max_iterations > 0) o.SetIntegerValue("max_iter", c.max_iterations);
  if (!c.tuned_options) return;
  // Gradient-based scaling costs an extra Jacobian per solve and the problem is well scaled.
  o.SetStringValue("nlp_scaling_method", "none");
  o.SetNumericValue("tol", 1e-4);
  o.SetNumericValue("acceptable_tol", 1e-3);
  o.SetNumericValue("constr_viol_tol", 1e-5);
  o.SetStringValue("check_derivatives_for_naninf", "no");
  // MUMPS's default reserves 10x its workspace estimate, allocated afresh per factorisation.
  o.SetIntegerValue("mumps_mem_percent", c.mumps_mem_percent);
  if (c.skip_multiplier_init) {
    // The least-squares estimate of the initial constraint multipliers costs one extra KKT
    // factorisation per solve; the multipliers start at zero instead.
    o.SetNumericValue("constr_mult_init_max", 0.0);
  }
  if (c.warm_start) {
    // A shifted plan is already close: start the barrier small and do not push it far inside.
    o.SetNumericValue("mu_init", 1e-3);
    o.SetNumericValue("bound_push", 1e-6);
    o.SetNumericValue("bound_frac", 1e-6);
    o.SetNumericValue("slack_bound_push", 1e-6);
    o.SetNumericValue("slack_bound_frac", 1e-6);
  }
  if (c.warm_start_multipliers) {
    o.SetStringValue("warm_start_init_point", "yes");
    o.SetNumericValue("warm_start_bound_push", 1e-6);
    o.SetNumericValue("warm_start_bound_frac", 1e-6);
    o.SetNumericValue("warm_start_mult_bound_push", 1e-6);
  }
}

}  // namespace

struct NmpcTracker::Impl {
  NmpcConfig cfg;
  Ipopt::SmartPtr<TrackingNlp> nlp;
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app;
  // The last returned plan, as NLP variables, and how many steps ago it was made.
  std::vector<double> plan;
  bool have_plan = false;
  int plan_age = 0;
  int solves = 0;
  bool optimized_once = false;
  // The fallback that flies when there is no plan at all.
  std::unique_ptr<HoverLqr> lqr;
};

NmpcTracker::NmpcTracker(const NmpcConfig& config) : impl_(std::make_unique<Impl>()) {
  if (config.horizon < 2) throw std::invalid_argument("nmpc: horizon must be at least 2");
  if (!(config.step_s > 0.0)) throw std::invalid_argument("nmpc: step must be positive");
  impl_->cfg = config;
  HoverLqrConfig lc;
  lc.step_s = config.step_s;
  lc.params = config.params;
  impl_->lqr = std::make_unique<HoverLqr>(lc);
  impl_->nlp = new TrackingNlp(config);
  impl_->nlp->use_multipliers = config.warm_start_multipliers;
  impl_->app = IpoptApplicationFactory();
  set_options(*impl_->app, config);
  if (impl_->app->Initialize() != Ipopt::Solve_Succeeded)
    throw std::runtime_error("nmpc: Ipopt failed to initialise");
  impl_->plan.assign(impl_->nlp->layout().num_vars(), 0.0);
}

NmpcTracker::~NmpcTracker() = default;

double NmpcTracker::step_s() const {
  return impl_->cfg.step_s;
}
int NmpcTracker::horizon() const {
  return impl_->cfg.horizon;
}
const NmpcConfig& NmpcTracker::config() const {
  return impl_->cfg;
}

void NmpcTracker::set_disturbance(const Eigen::Vector3d& wind_ned) {
  impl_->nlp->set_wind(wind_ned.allFinite() ? wind_ned : Eigen::Vector3d::Zero());
}

const Eigen::Vector3d& NmpcTracker::disturbance() const {
  return impl_->nlp->wind();
}

void NmpcTracker::reset(const State& x) {
  (void)x;
  impl_->have_plan = false;
  impl_->plan_age = 0;
}

namespace {

// Fills `w` with the trajectory that holds the trim input from x (cold start).
void cold_guess(const Layout& lay, const State& x, const Input& u, const NmpcConfig& c,
                const Eigen::Vector3d& wind, std::vector<double>* w) {
  State s = x;
  for (int k = 0; k <= lay.n_steps; ++k) {
    for (int i = 0; i < kNx; ++i) (*w)[lay.x_index(k, i)] = s[i];
    if (k == lay.n_steps) break;
    for (int j = 0; j < kNu; ++j) (*w)[lay.u_index(k, j)] = u[j];
    s = model::step_rk4(s, u, c.step_s, c.params, wind);
    if (!s.allFinite()) s = x;
  }
}

// Shifts a plan by `by` steps (repeating its last input), re-anchors x_0 at the measured state
// and moves the heading by whole turns so that the plan starts next to the measured heading.
void shifted(const Layout& lay, const std::vector<double>& plan, int by, const State& x,
             const NmpcConfig& c, const Eigen::Vector3d& wind, std::vector<double>* w) {
  const int n = lay.n_steps;
  for (int k = 0; k <= n; ++k) {
    const int src = std::min(k + by, n);
    for (int i = 0; i < kNx; ++i) (*w)[lay.x_index(k, i)] = plan[lay.x_index(src, i)];
    if (k == n) break;
    const int su = std::min(k + by, n - 1);
    for (int j = 0; j < kNu; ++j) (*w)[lay.u_index(k, j)] = plan[lay.u_index(su, j)];
  }
  // Steps beyond the old horizon: propagate the model with the repeated last input.
  for (int k = std::max(1, n - by + 1); k <= n; ++k) {
    State s = Eigen::Map<const State>(w->data() + lay.x_index(k - 1, 0));
    const Input u = Eigen::Map<const Input>(w->data() + lay.u_index(k - 1, 0));
    s = model::step_rk4(s, u, c.step_s, c.params, wind);
    if (s.allFinite())
      for (int i = 0; i < kNx; ++i) (*w)[lay.x_index(k, i)] = s[i];
  }
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  const double turns = std::round(((*w)[lay.x_index(0, model::kPsi)] - x[model::kPsi]) / kTwoPi);
  for (int k = 0; k <= n; ++k) (*w)[lay.x_index(k, model::kPsi)] -= turns * kTwoPi;
  for (int i = 0; i < kNx; ++i) (*w)[lay.x_index(0, i)] = x[i];
}

bool plan_finite(const std::vector<double>& w) {
  return std::all_of(w.begin(), w.end(), [](double v) { return std::isfinite(v); });
}

}  // namespace

TrackerOutput NmpcTracker::step(const State& x, std::span<const ReferencePoint> reference,
                                std::span<const NeighbourPrediction> neighbours) {
  const auto t0 = std::chrono::steady_clock::now();
  const double cpu0 = thread_cpu_s();
  Impl& m = *impl_;
  const NmpcConfig& c = m.cfg;
  TrackingNlp& nlp = *m.nlp;
  const Layout& lay = nlp.layout();
  const int n = c.horizon;
  if (static_cast<int>(reference.size()) != n + 1)
    throw std::invalid_argument("nmpc: step() needs horizon + 1 reference points");

  TrackerOutput out;
  out.predicted.resize(static_cast<std::size_t>(n) + 1);
  auto fill_output = [&](const std::vector<double>& w) {
    for (int k = 0; k <= n; ++k) out.predicted[k] = nlp.state(w.data(), k);
    out.input = model::clamp_input(nlp.input(w.data(), 0), c.params);
  };

  const bool measured_ok = model::all_finite(x);
  bool solved = false;
  if (measured_ok) {
    if (c.warm_start && m.have_plan)
      shifted(lay, m.plan, 1, x, c, nlp.wind(), &nlp.guess());
    else
      cold_guess(lay, x, nlp.trim_input(), c, nlp.wind(), &nlp.guess());
    nlp.set_problem(x, reference, neighbours);
    ++m.solves;
    const bool hooked = m.solves >= c.force_from_solve;
    if (hooked && c.force_failure_every > 0 && m.solves % c.force_failure_every == 0)
      nlp.force_failure();
    if (hooked && c.force_deadline_miss_every > 0 && m.solves % c.force_deadline_miss_every == 0)
      nlp.start_clock(-1.0, true);  // past the deadline at the first iteration
    else
      nlp.start_clock(c.deadline_ms * 1e-3, c.enforce_deadline);
    // The NLP's structure never changes: re-optimising keeps Ipopt's set-up (and MUMPS's
    // symbolic analysis) from the first solve instead of redoing it every control step.
    const bool reuse = c.tuned_options && m.optimized_once;
    const Ipopt::ApplicationReturnStatus st =
        reuse ? m.app->ReOptimizeTNLP(m.nlp) : m.app->OptimizeTNLP(m.nlp);
    m.optimized_once = true;
    out.stats.iterations = nlp.iterations();
    const bool usable_status = st == Ipopt::Solve_Succeeded ||
                               st == Ipopt::Solved_To_Acceptable_Level ||
                               st == Ipopt::Maximum_Iterations_Exceeded;
    // An iterate cut short by the iteration budget is still a plan (real-time iterations), as
    // long as its shooting gaps are small; a deadline stop or a failure is not.
    if (usable_status && !nlp.deadline_hit() && plan_finite(nlp.solution()) &&
        nlp.solution_max_violation() < c.max_plan_gap) {
      m.plan = nlp.solution();
      m.have_plan = true;
      m.plan_age = 0;
      solved = true;
      out.stats.status = SolveStatus::kSolved;
      out.stats.converged = st == Ipopt::Solve_Succeeded || st == Ipopt::Solved_To_Acceptable_Level;
      out.stats.cost = nlp.solution_cost();
      fill_output(m.plan);
    }
  }
  if (!solved) {
    if (m.have_plan && m.plan_age + 1 < n) {
      // Fallback: the previous plan, one step on, flown closed loop: its input for this step
      // plus the LQR's feedback on the state it predicted for now (never open loop).
      const State x_plan = nlp.state(m.plan.data(), 1);
      const Input u_plan = nlp.input(m.plan.data(), 1);
      std::vector<double>& w = nlp.guess();
      shifted(lay, m.plan, 1, measured_ok ? x : x_plan, c, nlp.wind(), &w);
      m.plan = w;
      ++m.plan_age;
      out.stats.status = SolveStatus::kFallback;
      out.stats.cost = nlp.cost(m.plan.data(), nullptr);
      fill_output(m.plan);
      out.input =
          measured_ok ? m.lqr->feedback(x, x_plan, u_plan) : model::clamp_input(u_plan, c.params);
    } else {
      m.have_plan = false;
      out.stats.status = SolveStatus::kHoverFallback;
      // No plan: the LQR about hover holds the current reference point (never open loop),
      // about the hover trim in the estimated wind once the NLP has one (set_problem ran).
      const ReferencePoint& r0 = reference.front();
      if (measured_ok && !nlp.wind().isZero()) {
        State hover = nlp.trim_state();
        hover[model::kX] = r0.x;
        hover[model::kY] = r0.y;
        hover[model::kZ] = r0.z;
        hover[model::kPsi] = r0.psi;
        out.input = m.lqr->feedback(x, hover, nlp.trim_input());
      } else {
        out.input = measured_ok ? m.lqr->input(x, Eigen::Vector4d(r0.x, r0.y, r0.z, r0.psi))
                                : model::clamp_input(nlp.trim_input(), c.params);
      }
      for (auto& s : out.predicted) s = measured_ok ? x : nlp.trim_state();
      out.stats.cost = std::numeric_limits<double>::quiet_NaN();
    }
  }
  if (!model::all_finite(out.input)) out.input = model::clamp_input(nlp.trim_input(), c.params);
  out.stats.solve_ms = seconds_since(t0) * 1e3;
  out.stats.cpu_ms = (thread_cpu_s() - cpu0) * 1e3;
  out.stats.deadline_missed =
      (measured_ok && nlp.deadline_hit()) || out.stats.solve_ms > c.deadline_ms;
  return out;
}

namespace {

// The perturbed cold start both checks run at, so that neither is made at a special point.
void check_point(TrackingNlp& nlp, const NmpcConfig& c, const State& x,
                 std::span<const ReferencePoint> reference,
                 std::span<const NeighbourPrediction> neighbours) {
  if (static_cast<int>(reference.size()) != c.horizon + 1)
    throw std::invalid_argument("nmpc: derivative checks need horizon + 1 reference points");
  cold_guess(nlp.layout(), x, nlp.trim_input(), c, nlp.wind(), &nlp.guess());
  for (std::size_t i = 0; i < nlp.guess().size(); ++i)
    nlp.guess()[i] += 0.01 * std::sin(1.7 * static_cast<double>(i));
  nlp.set_problem(x, reference, neighbours);
}

}  // namespace

double NmpcTracker::cost_hessian_error(const State& x, std::span<const ReferencePoint> reference,
                                       std::span<const NeighbourPrediction> neighbours) {
  Impl& m = *impl_;
  TrackingNlp& nlp = *m.nlp;
  check_point(nlp, m.cfg, x, reference, neighbours);
  Index n = 0, mc = 0, nnz_j = 0, nnz_h = 0;
  Ipopt::TNLP::IndexStyleEnum style;
  nlp.get_nlp_info(n, mc, nnz_j, nnz_h, style);
  std::vector<Index> rows(nnz_h), cols(nnz_h);
  std::vector<double> vals(nnz_h), lambda(mc, 0.0);
  const std::vector<double> w = nlp.guess();
  nlp.eval_h(n, w.data(), true, 1.0, mc, lambda.data(), true, nnz_h, rows.data(), cols.data(),
             nullptr);
  nlp.eval_h(n, w.data(), true, 1.0, mc, lambda.data(), true, nnz_h, nullptr, nullptr, vals.data());
  Eigen::MatrixXd h = Eigen::MatrixXd::Zero(n, n);
  for (Index e = 0; e < nnz_h; ++e) {
    h(rows[e], cols[e]) += vals[e];
    if (rows[e] != cols[e]) h(cols[e], rows[e]) += vals[e];
  }
  double worst = 0.0;
  std::vector<double> wp = w, wm = w, gp(n), gm(n);
  for (Index i = 0; i < n; ++i) {
    const double step = 1e-6;
    wp[i] = w[i] + step;
    wm[i] = w[i] - step;
    nlp.eval_grad_f(n, wp.data(), true, gp.data());
    nlp.eval_grad_f(n, wm.data(), true, gm.data());
    wp[i] = wm[i] = w[i];
    for (Index r = 0; r < n; ++r)
      worst = std::max(worst, std::fabs((gp[r] - gm[r]) / (2 * step) - h(r, i)));
  }
  m.have_plan = false;
  return worst;
}

int NmpcTracker::derivative_test(const State& x, std::span<const ReferencePoint> reference,
                                 std::span<const NeighbourPrediction> neighbours) {
  Impl& m = *impl_;
  TrackingNlp& nlp = *m.nlp;
  check_point(nlp, m.cfg, x, reference, neighbours);
  nlp.start_clock(1e9, false);
  const std::string path = "/tmp/fms_nmpc_derivative_test_" + std::to_string(::getpid()) + ".txt";
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  Ipopt::OptionsList& o = *app->Options();
  o.SetIntegerValue("print_level", 0);
  o.SetStringValue("sb", "yes");
  o.SetStringValue("output_file", path);
  o.SetIntegerValue("file_print_level", 5);
  const bool second = m.cfg.hessian == HessianMode::kExact;
  o.SetStringValue("derivative_test", second ? "second-order" : "first-order");
  o.SetNumericValue("derivative_test_tol", 1e-4);
  o.SetNumericValue("derivative_test_perturbation", 1e-7);
  o.SetIntegerValue("max_iter", 0);
  o.SetStringValue("hessian_approximation", second ? "exact" : "limited-memory");
  app->Initialize();
  app->OptimizeTNLP(m.nlp);
  app = nullptr;  // closes the output file
  std::ifstream in(path);
  std::string line;
  int errors = -1;
  while (std::getline(in, line)) {
    if (line.find("No errors detected by derivative checker") != std::string::npos) errors = 0;
    const std::size_t at = line.find("Derivative checker detected");
    int count = 0;
    if (at != std::string::npos &&
        std::sscanf(line.c_str() + at + sizeof("Derivative checker detected") - 1, "%d", &count) ==
            1)
      errors = count;
  }
  std::remove(path.c_str());
  m.have_plan = false;
  return errors;
}

}  // namespace fms::nmpc
