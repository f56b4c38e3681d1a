// The evader map: the evader model's prediction and the exact Bayes filter of the readings.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "peg/rules.h"

namespace fms::peg {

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
  // Continues from `predicted` as the map of the next step (the planner's simulations start
  // from the game's map). Throws std::invalid_argument if it does not match the grid.
  void assume_predicted(std::span<const double> predicted);
  std::span<const double> posterior() const { return posterior_; }
  std::span<const double> predicted() const { return predicted_; }

 private:
  GameConfig config_;
  std::vector<double> posterior_, predicted_;
};

// A prior by Jeffrey's rule: region s of the map (the cells with owner[i] == s, s = 0 ..
// p.size() - 1) gets probability p[s], the cells no region claims (owner[i] < 0) get 1 - sum p;
// inside each part the map keeps its shape (uniform where it holds no mass). Returns the new
// map, normalised. Throws std::invalid_argument if sizes or owners do not match, or if the
// probabilities cannot be met ("the probabilities sum to 1.200000 > 1", "entry 2 lies outside
// the grid", "the entries cover the whole grid but their probabilities sum to 0.5, not 1").
std::vector<double> region_prior(std::span<const double> belief, std::span<const int> owner,
                                 std::span<const double> p);

}  // namespace fms::peg
