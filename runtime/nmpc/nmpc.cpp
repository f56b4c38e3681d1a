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

#include "nmpc/lqr.h"
#include "nmpc/tracking_nlp.h"

namespace fms::nmpc {

namespace {

double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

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
