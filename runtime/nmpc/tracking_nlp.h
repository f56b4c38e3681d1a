// The multiple-shooting NLP of the NMPC tracker (nmpc.h states the problem). Ipopt sees only
// this class; TNLP order as in Ipopt's hs071 example. Private to fms_nmpc.
#pragma once

#include <chrono>
#include <cstddef>
#include <span>
#include <vector>

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wshadow"
#pragma GCC diagnostic ignored "-Wold-style-cast"
#pragma GCC diagnostic ignored "-Wnon-virtual-dtor"
#pragma GCC diagnostic ignored "-Woverloaded-virtual"
#pragma GCC diagnostic ignored "-Wunused-parameter"
#include <IpIpoptApplication.hpp>
#include <IpTNLP.hpp>
#pragma GCC diagnostic pop

#include "nmpc/nmpc.h"

namespace fms::nmpc {

using Ipopt::Index;
using Ipopt::Number;
using model::Input;
using model::InputMatrix;
using model::kNumInputs;
using model::kNumStates;
using model::State;
using model::StateMatrix;

constexpr int kNx = kNumStates;
constexpr int kNu = kNumInputs;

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

inline double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

class TrackingNlp final : public Ipopt::TNLP {
 public:
  explicit TrackingNlp(const NmpcConfig& c);

  const Layout& layout() const { return lay_; }

  // The estimated disturbance (wind, NED) the prediction uses, and the hover trim in it at the
  // reference heading (re-solved when the wind or the heading has moved): offset-free tracking.
  void set_wind(const Eigen::Vector3d& wind) { wind_ = wind; }
  const Eigen::Vector3d& wind() const { return wind_; }
  void update_trim(double psi);

  // Per-solve data, set before each OptimizeTNLP.
  void set_problem(const State& x0, std::span<const ReferencePoint> ref,
                   std::span<const NeighbourPrediction> neighbours);

  std::vector<double>& guess() { return guess_; }
  const std::vector<double>& solution() const { return solution_; }
  std::vector<double>& z_l() { return z_l_; }
  std::vector<double>& z_u() { return z_u_; }
  std::vector<double>& lambda() { return lambda_; }
  // Moves the last solve's multipliers one step along the horizon, as shifted() moves its plan
  // (the last step's repeated): the dual half of the warm start.
  void shift_multipliers();
  double solution_cost() const { return solution_cost_; }
  double solution_max_violation() const { return solution_violation_; }
  Ipopt::SolverReturn solver_status() const { return solver_status_; }
  int iterations() const { return iterations_; }
  bool deadline_hit() const { return deadline_hit_; }
  // The solve stopped early because its iterate's shooting gaps were below iterate_gap.
  bool good_enough() const { return good_enough_; }
  void start_clock(double deadline_s, bool enforce);
  void force_failure() { fail_this_solve_ = true; }
  bool use_multipliers = false;

  // --- TNLP, in Ipopt's order ---

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override;

  bool get_bounds_info(Index n, Number* x_l, Number* x_u, Index m, Number* g_l,
                       Number* g_u) override;

  bool get_starting_point(Index n, bool init_x, Number* x, bool init_z, Number* z_l, Number* z_u,
                          Index m, bool init_lambda, Number* lambda) override;

  bool eval_f(Index n, const Number* w, bool new_x, Number& obj_value) override;

  bool eval_grad_f(Index n, const Number* w, bool new_x, Number* grad_f) override;

  bool eval_g(Index n, const Number* w, bool new_x, Index m, Number* g) override;

  bool eval_jac_g(Index n, const Number* w, bool new_x, Index m, Index nele_jac, Index* i_row,
                  Index* j_col, Number* values) override;

  // Hessian of the Lagrangian, lower triangle. Gauss-Newton: the cost's Hessian only (per step
  // a diagonal over x_k and u_k plus the x/y/z block of the collision term). Exact: per step
  // k < N the dense (x_k, u_k) block, adding -d^2(lambda_k' F(x_k, u_k)) from g_k.
  bool eval_h(Index n, const Number* w, bool new_x, Number obj_factor, Index m,
              const Number* lambda, bool new_lambda, Index nele_hess, Index* i_row, Index* j_col,
              Number* values) override;

  bool intermediate_callback(Ipopt::AlgorithmMode mode, Index iter, Number obj_value, Number inf_pr,
                             Number inf_du, Number mu, Number d_norm, Number regularization_size,
                             Number alpha_du, Number alpha_pr, Index ls_trials,
                             const Ipopt::IpoptData* ip_data,
                             Ipopt::IpoptCalculatedQuantities* ip_cq) override;

  void finalize_solution(Ipopt::SolverReturn status, Index n, const Number* w, const Number* z_l,
                         const Number* z_u, Index m, const Number* g, const Number* lambda,
                         Number obj_value, const Ipopt::IpoptData* ip_data,
                         Ipopt::IpoptCalculatedQuantities* ip_cq) override;

  // J at w, and its gradient added into grad when given.
  double cost(const Number* w, Number* grad) const;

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
  double state_weight(int k, int i) const;
  std::size_t hess_nnz() const;

  // Sum over neighbours of c(d) at step k, d = sqrt(|p_k - q|^2 + eps^2); gradient and Hessian
  // with respect to p_k added into grad / hess when given.
  double collision(const Number* w, int k, Eigen::Vector3d* grad, Eigen::Matrix3d* hess) const;

  // The Jacobian's sparsity is the model's: union of nonzeros of A and B at a few random points
  // (a structural zero stays zero everywhere; a numerical coincidence at three random points is
  // negligible, and the derivative test would catch it).
  void build_jacobian_pattern();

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
  bool good_enough_ = false;
  bool fail_this_solve_ = false;
};

}  // namespace fms::nmpc
