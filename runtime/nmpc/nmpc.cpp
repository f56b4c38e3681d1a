#include "nmpc/nmpc.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include <time.h>

#include "nmpc/lqr.h"
#include "nmpc/tracker_impl.h"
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
  // The KKT matrix is small and banded: plain AMD orders it as well as the automatic choice
  // (AMF) at less cost, and the maximum-weight matching and scaling MUMPS would compute from the
  // values at every analysis buy nothing on a matrix this well scaled.
  o.SetIntegerValue("mumps_pivot_order", 0);
  o.SetIntegerValue("mumps_permuting_scaling", 0);
  o.SetIntegerValue("mumps_scaling", 0);
  // Ipopt refines every solution of the KKT system at least once by default; it still refines
  // when the residual is above residual_ratio_max, so the unconditional one is dropped.
  o.SetIntegerValue("min_refinement_steps", 0);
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
    // warm_start_init_point itself is chosen per solve (step()).
    o.SetNumericValue("warm_start_bound_push", 1e-6);
    o.SetNumericValue("warm_start_bound_frac", 1e-6);
    o.SetNumericValue("warm_start_mult_bound_push", 1e-6);
  }
}

}  // namespace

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

tracker::SeparationTerm NmpcTracker::separation() const {
  const NmpcConfig& c = impl_->cfg;
  if (c.collision_weight <= 0.0) return {};
  // c(d) = w / (1 + exp((d - r_a) / l)) is w / 100 at d = r_a + l ln 99.
  return {c.collision_radius_m,
          c.collision_radius_m + c.collision_margin_m + c.collision_softness_m * std::log(99.0)};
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

void fill_output(const TrackingNlp& nlp, const NmpcConfig& c, const std::vector<double>& w,
                 TrackerOutput& out) {
  for (int k = 0; k <= c.horizon; ++k) out.predicted[k] = nlp.state(w.data(), k);
  out.input = model::clamp_input(nlp.input(w.data(), 0), c.params);
}

namespace {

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
  const bool measured_ok = model::all_finite(x);
  bool solved = false;
  if (measured_ok) {
    if (c.warm_start && m.have_plan)
      shifted(lay, m.plan, 1, x, c, nlp.wind(), &nlp.guess());
    else
      cold_guess(lay, x, nlp.trim_input(), c, nlp.wind(), &nlp.guess());
    nlp.set_problem(x, reference, neighbours);
    // The duals of the solve that made the plan, shifted with it, when the plan is fresh (a
    // fallback since, a reset or no plan: Ipopt's own initial multipliers).
    const bool warm_duals = c.warm_start_multipliers && c.warm_start && m.have_plan &&
                            m.plan_age == 0 && m.optimized_once;
    if (warm_duals) nlp.shift_multipliers();
    if (c.warm_start_multipliers)
      m.app->Options()->SetStringValue("warm_start_init_point", warm_duals ? "yes" : "no");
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
    // Once Ipopt has set up its structures (a solve that computed a step has factorised the
    // KKT matrix), the next re-optimisations keep them instead of rebuilding them: the
    // problem's dimensions, sparsity and bounds' pattern never change. The restoration phase
    // builds its own system when it is first entered, so it keeps building.
    if (c.tuned_options && !m.same_structure && out.stats.iterations > 0) {
      m.app->Options()->SetStringValue("warm_start_same_structure", "yes");
      m.app->Options()->SetStringValue("resto.warm_start_same_structure", "no");
      m.same_structure = true;
    }
    const bool usable_status = st == Ipopt::Solve_Succeeded ||
                               st == Ipopt::Solved_To_Acceptable_Level ||
                               st == Ipopt::Maximum_Iterations_Exceeded ||
                               (st == Ipopt::User_Requested_Stop && nlp.good_enough());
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
      fill_output(nlp, c, m.plan, out);
    }
  }
  if (!solved) fall_back(x, measured_ok, reference, out);
  if (!model::all_finite(out.input)) out.input = model::clamp_input(nlp.trim_input(), c.params);
  out.stats.solve_ms = seconds_since(t0) * 1e3;
  out.stats.cpu_ms = (thread_cpu_s() - cpu0) * 1e3;
  out.stats.deadline_missed =
      (measured_ok && nlp.deadline_hit()) || out.stats.solve_ms > c.deadline_ms;
  return out;
}

}  // namespace fms::nmpc
