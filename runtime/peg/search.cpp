// PEGASUS: every candidate theta is played on the same m scenarios; the value is an integer
// sum reduced over threads and ranks, so the optimiser sees the same numbers in every layout.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <mutex>
#include <nlopt.hpp>
#include <stdexcept>
#include <thread>

#include "peg/search.h"

#ifdef FMS_HAVE_MPI
#include <mpi.h>
#endif

namespace fms::peg {

// ---------------------------------------------------------------------------------------------
// Cluster

namespace {

bool launched_by_mpirun() {
  for (const char* var : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK"})
    if (std::getenv(var) != nullptr) return true;
  return false;
}

}  // namespace

bool Cluster::built_with_mpi() {
#ifdef FMS_HAVE_MPI
  return true;
#else
  return false;
#endif
}

Cluster::Cluster() {
#ifdef FMS_HAVE_MPI
  if (!launched_by_mpirun()) return;
  int initialised = 0;
  MPI_Initialized(&initialised);
  if (!initialised) {
    int provided = 0;
    MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
  }
  mpi_ = true;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
#endif
}

Cluster::~Cluster() {
#ifdef FMS_HAVE_MPI
  if (mpi_) MPI_Finalize();
#endif
}

void Cluster::sum(std::int64_t* values, int count) const {
#ifdef FMS_HAVE_MPI
  if (mpi_) MPI_Allreduce(MPI_IN_PLACE, values, count, MPI_INT64_T, MPI_SUM, MPI_COMM_WORLD);
#else
  (void)values;
  (void)count;
#endif
}

void Cluster::max(std::int64_t* values, int count) const {
#ifdef FMS_HAVE_MPI
  if (mpi_) MPI_Allreduce(MPI_IN_PLACE, values, count, MPI_INT64_T, MPI_MAX, MPI_COMM_WORLD);
#else
  (void)values;
  (void)count;
#endif
}

// ---------------------------------------------------------------------------------------------
// Evaluator

struct Evaluator::Worker {
  std::unique_ptr<Decider> decider;
  Game game;
  Totals totals;
  std::exception_ptr error;
  Worker(std::unique_ptr<Decider> d, const GameConfig& c, const std::vector<double>& prior)
      : decider(std::move(d)), game(c, prior) {}
};

Evaluator::Evaluator(GameConfig config, DeciderFactory factory, int threads,
                     std::vector<double> prior)
    : config_(config) {
  validate(config_);
  if (threads < 1 || threads > 256) throw std::invalid_argument("--threads must be in 1..256");
  for (int i = 0; i < threads; ++i)
    workers_.push_back(std::make_unique<Worker>(factory(), config_, prior));
}

Evaluator::~Evaluator() = default;

Totals Evaluator::run(const ParamSet& theta, std::uint64_t seed, std::int64_t first,
                      std::int64_t count, int cap, const Cluster* cluster) {
  if (cap < 1) throw std::invalid_argument("the step cap must be >= 1");
  const int rank = cluster ? cluster->rank() : 0, ranks = cluster ? cluster->size() : 1;
  // This rank's scenarios are first + rank, first + rank + ranks, ...
  const std::int64_t mine = count > rank ? (count - rank + ranks - 1) / ranks : 0;
  std::atomic<std::int64_t> next{0};
  auto work = [&](Worker& w) {
    try {
      w.totals = Totals{};
      w.decider->configure(theta);
      for (std::int64_t j; (j = next.fetch_add(1)) < mine;) {
        const std::int64_t scenario = first + rank + j * ranks;
        const Outcome o =
            w.game.run(*w.decider, ScenarioStream(seed, static_cast<std::uint64_t>(scenario)), cap);
        w.totals.add(o);
      }
    } catch (...) {
      w.error = std::current_exception();
      next.store(mine);
    }
  };
  for (auto& w : workers_) w->error = nullptr;
  if (workers_.size() == 1) {
    work(*workers_[0]);
  } else {
    std::vector<std::thread> pool;
    for (std::size_t i = 1; i < workers_.size(); ++i)
      pool.emplace_back(work, std::ref(*workers_[i]));
    work(*workers_[0]);
    for (auto& t : pool) t.join();
  }
  Totals total;
  std::int64_t failed = 0;
  for (auto& w : workers_) {
    if (w->error) failed = 1;
    total.merge(w->totals);
  }
  if (cluster) {
    // The failure flag travels with the sums, so every rank stops together.
    std::int64_t sums[6] = {total.runs,   total.captured,        total.sum,
                            total.sum_sq, total.first_sight_sum, failed};
    cluster->sum(sums, 6);
    std::int64_t mx = total.max;
    cluster->max(&mx, 1);
    total = Totals{sums[0], sums[1], sums[2], sums[3], mx, sums[4]};
    failed = sums[5];
  }
  for (auto& w : workers_)
    if (w->error) std::rethrow_exception(w->error);
  if (failed) throw std::runtime_error("another rank failed while evaluating (see its message)");
  return total;
}

// ---------------------------------------------------------------------------------------------
// Search

const std::vector<Dimension>& search_space() {
  // The weights' bounds are wide enough that no term is capped relative to alpha3 F2: on 20x20
  // the per-cell probabilities are small, so the f3 terms need weights an order above F2's.
  static const std::vector<Dimension> space = {
      {"alpha1", 0.0, 20.0, false},   {"alpha2", -10.0, 10.0, false},
      {"alpha4", -10.0, 10.0, false}, {"alpha5", -20.0, 20.0, false},
      {"alpha6", -20.0, 20.0, false}, {"beta", 0.0, 4.5, true},
      {"gamma2", 0.0, 0.99, false},   {"gamma3", 0.0, 0.99, false},
  };
  return space;
}

ParamSet theta_from(const std::vector<double>& x, int horizon_T) {
  const auto& space = search_space();
  ParamSet t;
  for (std::size_t i = 0; i < space.size(); ++i)
    t[space[i].name] = space[i].log10 ? std::pow(10.0, x[i]) : x[i];
  t["alpha3"] = 1.0;
  t["T"] = horizon_T;
  return t;
}

std::string search_progress_text(int grid, int evals, int max_evals, double best,
                                 double elapsed_s) {
  const double left = elapsed_s / evals * (max_evals - evals);
  char b[160];
  std::snprintf(b, sizeof b,
                "peg search %dx%d: %d/%d evals, best %.3f, %.0f s elapsed, ~%.0f s left", grid,
                grid, evals, max_evals, best, elapsed_s, std::max(0.0, left));
  return b;
}

SearchResult pegasus_search(Evaluator& ev, const SearchSettings& s, const Cluster* cluster) {
  if (s.samples < 1) throw std::invalid_argument("--samples must be >= 1");
  if (s.horizon < 1) throw std::invalid_argument("--horizon must be >= 1");
  if (s.max_evals < 2) throw std::invalid_argument("--max-evals must be >= 2");
  for (const auto& [name, value] : s.start) {
    const auto& dims = search_space();
    const bool searched =
        std::any_of(dims.begin(), dims.end(), [&](const Dimension& d) { return d.name == name; });
    if (!searched && name != "alpha3" && name != "T")
      throw std::invalid_argument("the start point names '" + name + "', not a parameter of theta");
    if (name == "T" && value != s.T)
      throw std::invalid_argument("the start point's T differs from --T");
  }
  const auto a3 = s.start.find("alpha3");
  if (a3 != s.start.end() && a3->second != 1.0)
    throw std::invalid_argument("the start point must have alpha3 = 1 (the search fixes it)");
  const auto b = s.start.find("beta");
  if (b != s.start.end() && !(b->second > 0.0))
    throw std::invalid_argument("the start point's beta must be > 0");
  const auto start = std::chrono::steady_clock::now();
  const auto& space = search_space();
  const unsigned n = static_cast<unsigned>(space.size());
  std::vector<double> lo(n), hi(n), x(n);
  for (unsigned i = 0; i < n; ++i) {
    lo[i] = space[i].lo;
    hi[i] = space[i].hi;
  }
  SearchResult r;
  double best = HUGE_VAL;
  std::vector<double> best_x;
  auto objective = [&](const std::vector<double>& v) {
    const Totals t = ev.run(theta_from(v, s.T), s.seed, 0, s.samples, s.horizon + 1, cluster);
    // Runs not captured within H played to H + 1 steps, so they score H + 1.
    const double value = static_cast<double>(t.sum) / static_cast<double>(t.runs);
    ++r.evals;
    if (value < best) {
      best = value;
      best_x = v;
    }
    if (s.progress) {
      const double elapsed =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      s.progress(r.evals, best, elapsed);
    }
    return value;
  };
  using Fn = decltype(objective);
  auto thunk = [](const std::vector<double>& v, std::vector<double>&, void* data) {
    return (*static_cast<Fn*>(data))(v);
  };

  nlopt::srand(s.seed);
  // Half the budget goes to the global CRS2, the rest to Sbplx restarts from the best point.
  const int global_evals = std::max(1, s.max_evals / 2);
  {
    nlopt::opt opt(nlopt::GN_CRS2_LM, n);
    opt.set_lower_bounds(lo);
    opt.set_upper_bounds(hi);
    opt.set_min_objective(thunk, &objective);
    opt.set_maxeval(global_evals);
    opt.set_population(
        std::max(2u * (n + 1), std::min(10u * (n + 1), static_cast<unsigned>(global_evals / 3))));
    // The one point CRS2 does not draw at random: the greedy end of the class with a look-ahead
    // (alpha3 = 1 alone, beta 100, gamma2 = gamma3 = 0.5).
    for (unsigned i = 0; i < n; ++i) {
      const std::string& name = space[i].name;
      x[i] = name == "beta" ? 2.0 : name.rfind("gamma", 0) == 0 ? 0.5 : std::max(lo[i], 0.0);
      // A given start point replaces it (a warm start from an earlier search), clamped to the box.
      const auto given = s.start.find(name);
      if (given != s.start.end()) {
        const double v = space[i].log10 ? std::log10(given->second) : given->second;
        x[i] = std::clamp(v, lo[i], hi[i]);
      }
    }
    double f = 0.0;
    try {
      opt.optimize(x, f);
    } catch (const nlopt::roundoff_limited&) {
      // a plateau: keep the best point so far
    }
  }
  // Sbplx from the best point; when a simplex collapses on a plateau (its values differ by less
  // than one step of one scenario, 1/m) it restarts from the best point with a smaller step.
  for (int restart = 0; r.evals < s.max_evals && !best_x.empty(); ++restart) {
    nlopt::opt opt(nlopt::LN_SBPLX, n);
    opt.set_lower_bounds(lo);
    opt.set_upper_bounds(hi);
    opt.set_min_objective(thunk, &objective);
    opt.set_maxeval(s.max_evals - r.evals);
    opt.set_ftol_abs(0.5 / s.samples);
    std::vector<double> dx(n);
    const double scale = restart % 3 == 0 ? 0.1 : restart % 3 == 1 ? 0.03 : 0.01;
    for (unsigned i = 0; i < n; ++i) dx[i] = scale * (hi[i] - lo[i]);
    opt.set_initial_step(dx);
    x = best_x;
    const int before = r.evals;
    double f = 0.0;
    try {
      opt.optimize(x, f);
    } catch (const nlopt::roundoff_limited&) {
    }
    if (r.evals == before) break;  // nothing left to try
  }
  r.algorithm = "NLopt GN_CRS2_LM then LN_SBPLX with restarts";
  r.value = best;
  r.theta = theta_from(best_x, s.T);
  r.heldout = ev.run(r.theta, s.seed, s.samples, s.heldout_runs, s.heldout_cap, cluster);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

}  // namespace fms::peg
