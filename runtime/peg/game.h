// The pursuit-evasion game of the paper's Section 4: the evader and sensor models, the exact
// Bayes filter of the evader map, the features f1 f2 f3 of eq. 6, and one run of the game
// driven by a policy (docs/peg.md pins every rule down).
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <span>
#include <string>
#include <vector>

#include "peg/grid.h"

namespace fms::peg {

// Every number of the game; each is a flag of `fms peg` with this default.
struct GameConfig {
  int grid = 10;             // N: the field is N x N cells
  double cell = 1.0;         // cell size, metres
  int pursuers = 2;          // n_p
  int view = 4;              // visibility region: Chebyshev half-width in cells
  double capture = 1.5;      // capture distance, metres (1.5 with 1 m cells: the 3x3 block)
  double evader_stay = 0.2;  // probability that the evader stays; else a uniform 8-neighbour
  double p_miss = 0.2;       // false-negative rate q of a visible cell holding the evader
  double p_false = 0.1;      // false-positive rate p of a visible empty cell
};
// Throws std::invalid_argument naming the flag ("--p-miss must be in [0, 1)").
void validate(const GameConfig& config);

// The game's one random mixer: the splitmix64 finalizer of z + 0x9e3779b97f4a7c15 (Steele,
// Lea and Flood 2014). splitmix64 is the sequence it makes: the mix of state, then state
// advances by that constant. unit_uniform turns a mixed word into [0, 1) (its top 53 bits).
std::uint64_t mix64(std::uint64_t z);
std::uint64_t splitmix64(std::uint64_t& state);
double unit_uniform(std::uint64_t bits);
// A draw u in [0, 1) turned into one of `count` choices, 0 .. count - 1.
int pick(double u, int count);

// A uniform stream in [0, 1) for one scenario, fixed by (seed, scenario): draw j of kind k at
// step t for pursuer (or cell) i. Counter-based, so a draw never depends on how many draws
// came before it: the evader's path in a scenario is the same for every policy.
enum class Draw : std::uint64_t { kStart = 1, kEvader, kSensor, kDecision };
class ScenarioStream {
 public:
  ScenarioStream(std::uint64_t seed, std::uint64_t scenario);
  double uniform(Draw kind, std::uint64_t t, std::uint64_t i, std::uint64_t j) const;

 private:
  std::uint64_t key_;
};

// The decision draws of pursuer k at step t: (kDecision, t, k, 0), (t, k, 1), ... in the
// order the policy asks. Handed to a policy as std::ref(draws), so no draw allocates.
struct DecisionDraws {
  const ScenarioStream* stream = nullptr;
  std::uint64_t t = 0, k = 0, j = 0;
  void start(int step, std::size_t pursuer) {
    t = static_cast<std::uint64_t>(step);
    k = pursuer;
    j = 0;
  }
  double operator()() { return stream->uniform(Draw::kDecision, t, k, j++); }
};

// The evader's Markov motion: p'(y) = stay p(y) + sum over in-grid neighbours x of y of
// (1 - stay) p(x) / n(x), with n(x) the number of in-grid neighbours of x.
void predict(int n, double stay, std::span<const double> in, std::span<double> out);

// The predicted maps p_e(x_e(t+1+tau) | Z^t), tau = 0, 1, ...: tau 0 is the map the game
// gives the policy, the later ones are computed on demand and kept for the step.
class Forecast {
 public:
  void reset(int n, double stay, std::span<const double> next);
  std::span<const double> at(int tau);

 private:
  int n_ = 0;
  double stay_ = 0.0;
  std::span<const double> next_;
  std::vector<std::vector<double>> maps_;  // maps_[tau - 1]; capacity kept across steps
  int ready_ = 0;
};

// The exact Bayes filter. posterior() is p(x_e(t) | Z^t), predicted() is p(x_e(t+1) | Z^t).
class EvaderMap {
 public:
  explicit EvaderMap(const GameConfig& config);
  // t = 0: posterior = prior (uniform if empty; normalised), predicted = its prediction.
  void reset(std::span<const double> prior = {});
  // One measurement at t+1 from the pursuers at `pursuers`: detected[k * N*N + cell] is
  // pursuer k's reading of that cell (only cells in its visibility region are read). No
  // capture happened, so the capture cells of every pursuer are empty for certain; each
  // reading multiplies in P(z | evader there) = 1-q or q, P(z | evader elsewhere) = p or 1-p.
  // Throws std::invalid_argument if the readings are impossible under the model.
  // `cleared`, if given (one flag per cell), replaces the capture cells as the cells known
  // empty: the flown game (flight.h) clears what the flown positions would have captured.
  void update(std::span<const Cell> pursuers, std::span<const std::uint8_t> detected,
              std::span<const std::uint8_t> cleared = {});
  std::span<const double> posterior() const { return posterior_; }
  std::span<const double> predicted() const { return predicted_; }

 private:
  GameConfig config_;
  std::vector<double> posterior_, predicted_;
};

// True if c is in the visibility region of a pursuer at p, and if it would be captured there.
bool in_view(const GameConfig& config, Cell p, Cell c);
bool in_capture(const GameConfig& config, Cell p, Cell c);
// The capture rule: the evader's cell e is in the view region of the pursuer's cell p and the
// pursuer is within `capture` metres of it, distance_sq_m2 being the squared horizontal
// distance (in_capture: between the cells' centres; the flown game: from where it flies).
bool captures(const GameConfig& config, Cell p, Cell e, double distance_sq_m2);
// Calls f(c) for every cell c of the visibility region of a pursuer at p, row by row.
template <class F>
void for_each_in_view(const GameConfig& config, Cell p, F&& f) {
  const int n = config.grid, r = config.view;
  for (int y = std::max(1, p.y - r); y <= std::min(n, p.y + r); ++y)
    for (int x = std::max(1, p.x - r); x <= std::min(n, p.x + r); ++x) f(Cell{x, y});
}

// The rules of one run, drawn from the scenario's stream (docs/peg.md, "The game"):
// - the evader's start: the cell where the draw (kStart, 0, 0, 0) falls in the cumulative
//   start map (row-major, N x N; the uniform map or the prior);
Cell draw_evader_start(const ScenarioStream& stream, int n, std::span<const double> start_map);
// - pursuer k's start: uniform over the N x N cells, draw (kStart, 0, k + 1, 0);
Cell draw_pursuer_start(const ScenarioStream& stream, int n, std::size_t k);
// - the evader's move at step t: it stays with probability evader_stay (draw (kEvader, t, 0,
//   0)), else it moves to one of its in-grid king neighbours, uniformly (the same draw);
Cell move_evader(const GameConfig& config, const ScenarioStream& stream, int t, Cell evader);
// - pursuer k's readings at step t from the cell `at`: z[cell] for every cell of its view
//   region (the others are left as they are), 1 for a detection; the evader's cell is missed
//   with probability p_miss, an empty cell detected with p_false (draw (kSensor, t, k, cell));
void read_sensor(const GameConfig& config, const ScenarioStream& stream, int t, std::size_t k,
                 Cell at, Cell evader, std::span<std::uint8_t> z);
// - the cell a policy's action takes a pursuer to; throws std::runtime_error ("policy chose N
//   at (3, 1), which leaves the grid") if the move leaves the grid.
Cell policy_move(const GameConfig& config, Cell from, Action a);

// The features of eq. 6 for one action of the acting pursuer (docs/peg.md gives the exact
// reading). Actions that leave the grid are not offered and have no features.
struct Features {
  bool offered = false;
  double f1 = 0.0, f2 = 0.0, f3 = 0.0;
};
struct FeatureSettings {
  int horizon = 5;  // T
  double gamma2 = 0.8, gamma3 = 0.8, alpha1 = 0.0;
  bool weighted = false;  // multiply the maps by the view's reward weights
};
std::array<Features, kActionCount> features(const PlannerView& view, const FeatureSettings& s);
// eq. 6 from the features and theta.
struct Theta {
  double alpha1 = 0, alpha2 = 0, alpha3 = 1, alpha4 = 0, alpha5 = 0, alpha6 = 0;
  double beta = 1, gamma2 = 0, gamma3 = 0;
  int horizon = 5;
};
double phi(const Features& f, const Theta& theta);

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
