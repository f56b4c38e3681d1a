// Evaluating policies on fixed scenarios, in threads and across MPI ranks, and the PEGASUS
// policy search over theta of eq. 6-7 with NLopt. Every total is an integer sum, so results
// are bit-identical for any number of threads or ranks.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "peg/game.h"

namespace fms::peg {

// The MPI world when the process was started by mpirun, else a world of one. join() calls
// MPI_Init only under a launcher (Open MPI's or PMIx's environment), so a plain run never
// touches MPI. One Cluster per process; its destructor finalises.
class Cluster {
 public:
  Cluster();
  ~Cluster();
  Cluster(const Cluster&) = delete;
  Cluster& operator=(const Cluster&) = delete;
  int rank() const { return rank_; }
  int size() const { return size_; }
  void sum(std::int64_t* values, int count) const;  // in place, over all ranks
  void max(std::int64_t* values, int count) const;
  static bool built_with_mpi();

 private:
  int rank_ = 0, size_ = 1;
  bool mpi_ = false;
};

using DeciderFactory = std::function<std::unique_ptr<Decider>()>;

// Runs scenarios [first, first + count) of `seed`, each until capture or `cap` steps, on
// `threads` workers (one Decider each, made by the factory) and, with a cluster, over its
// ranks (scenario i goes to rank i mod size). A run not captured counts `cap` steps.
class Evaluator {
 public:
  Evaluator(GameConfig config, DeciderFactory factory, int threads, std::vector<double> prior = {});
  ~Evaluator();
  Totals run(const ParamSet& theta, std::uint64_t seed, std::int64_t first, std::int64_t count,
             int cap, const Cluster* cluster = nullptr);
  int threads() const { return static_cast<int>(workers_.size()); }

 private:
  struct Worker;
  GameConfig config_;
  std::vector<std::unique_ptr<Worker>> workers_;
};

// The searched part of theta: alpha3 = 1 fixes the scale (phi enters only as beta * phi) and
// T is fixed; the rest is searched within these bounds (beta on a log scale).
struct Dimension {
  std::string name;
  double lo, hi;
  bool log10;
};
const std::vector<Dimension>& search_space();
ParamSet theta_from(const std::vector<double>& x, int horizon_T);

struct SearchSettings {
  int samples = 1000;   // m scenarios
  int horizon = 40;     // H; a run not captured within H scores H + 1
  int max_evals = 300;  // NLopt evaluations in all
  std::uint64_t seed = 1;
  int T = 5;               // the policy's look-ahead, fixed during the search
  int heldout_runs = 100;  // scenarios m .. m + runs - 1, played to heldout_cap steps
  int heldout_cap = 1000;
  ParamSet start;  // the start point (alpha3 1 or absent); empty: the built-in one
  std::function<void(int evals, double best, double elapsed)> progress;  // rank 0 only
};
struct SearchResult {
  ParamSet theta;
  double value = 0.0;  // mean scored capture time on the m scenarios
  int evals = 0;
  Totals heldout;
  double seconds = 0.0;
  std::string algorithm;
};
// The search's progress line: "peg search 20x20: 120/300 evals, best 11.203, 95 s elapsed, ~142 s
// left" (the time left extrapolated from the time per evaluation so far).
std::string search_progress_text(int grid, int evals, int max_evals, double best, double elapsed_s);
// Global CRS2 (GN_CRS2_LM) for most of the budget, then a local Sbplx polish from the best.
SearchResult pegasus_search(Evaluator& evaluator, const SearchSettings& s, const Cluster* cluster);

}  // namespace fms::peg
