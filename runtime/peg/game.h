// The pursuit-evasion game of the paper's Section 4: one run of the game driven by a policy
// (a Decider), on the rules of rules.h, with the evader map of filter.h and the features of
// features.h (docs/peg.md pins every rule down).
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <span>
#include <string>
#include <vector>

#include "peg/features.h"
#include "peg/filter.h"
#include "peg/grid.h"
#include "peg/rules.h"

namespace fms::peg {

using Uniform01 = std::function<double()>;
using ParamSet = std::map<std::string, double>;

// The view the pursuers decide from at step t: the predicted map p_e(x_e(t) | Z^{t-1}) as the
// belief, their cells, the game's square view region and evader model, the forecast (reset
// here on `predicted`) and the reward weights (empty: none). acting_pursuer is the caller's.
PlannerView decision_view(const GameConfig& config, int t, std::span<const Cell> pursuers,
                          std::span<const double> predicted, std::span<const double> weights,
                          Forecast& forecast);

// What plays the pursuers: one decision per pursuer per step.
class Decider {
 public:
  virtual ~Decider() = default;
  virtual void configure(const ParamSet& /*theta*/) {}
  virtual void start() {}  // before each run
  // Must return an offered action (the game rejects one that leaves the grid).
  virtual Action decide(const PlannerView& view, const Uniform01& uniform) = 0;
  // Reward weights for step t; false means none (all 1).
  virtual bool reward(int /*n*/, int /*t*/, std::span<double> /*out*/) { return false; }
};

// What happened in one run; the trace is filled only when asked for.
struct Outcome {
  int steps = 0;  // capture step, or the cap when not captured
  bool captured = false;
  // The first step after whose moves the evader was in a pursuer's visibility region (the search
  // ends there and the chase begins), or `steps` if it never was.
  int first_sight = 0;
};
struct Trace {
  std::vector<std::vector<Cell>> pursuers;  // per step 0..steps
  std::vector<Cell> evader;
  std::vector<double> final_map;
};

// One game: owns every buffer, so a run allocates nothing per step.
class Game {
 public:
  explicit Game(const GameConfig& config, std::vector<double> prior = {});
  // Plays until capture or `cap` steps.
  Outcome run(Decider& decider, const ScenarioStream& stream, int cap, Trace* trace = nullptr);
  const GameConfig& config() const { return config_; }

 private:
  GameConfig config_;
  std::vector<double> prior_, weights_;
  EvaderMap map_;
  Forecast forecast_;
  std::vector<Cell> pursuers_, next_;
  std::vector<std::uint8_t> detected_;
};

// Integer totals of many runs, so that sums over threads and ranks are exact.
struct Totals {
  std::int64_t runs = 0, captured = 0, sum = 0, sum_sq = 0, max = 0, first_sight_sum = 0;
  void add(const Outcome& outcome);
  void merge(const Totals& other);
  double mean() const;
  double mean_first_sight() const;
  double std() const;  // sample standard deviation
};

}  // namespace fms::peg
