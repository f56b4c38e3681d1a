// The features f1 f2 f3 of eq. 6 for the acting pursuer's actions, and phi (docs/peg.md,
// "Features and policies").
#pragma once

#include <array>

#include "peg/grid.h"

namespace fms::peg {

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
// The paper's f3 for action a of a pursuer at `from` (Section 4; f3 of features() is this at
// the acting pursuer, with the reward weights when `weighted`): the sum over the cells c of
// R(from, a) of gamma^d(next, c) / n_d * belief(c), where next = move_clamped(from, a), d is the
// Chebyshev distance, n_d the number of cells of R at distance d from next, and R(from, a) the
// quadrant ahead of a: the cells c != from whose direction from `from` lies within (-45, +45]
// degrees of a's heading, measured clockwise (docs/peg.md). 0 for STAY. `from` may be off the
// grid (R holds grid cells only). Throws std::invalid_argument for gamma outside [0, 1] or an
// inconsistent view.
double heading_mass(const PlannerView& view, Cell from, Action a, double gamma);
// eq. 6 from the features and theta.
struct Theta {
  double alpha1 = 0, alpha2 = 0, alpha3 = 1, alpha4 = 0, alpha5 = 0, alpha6 = 0;
  double beta = 1, gamma2 = 0, gamma3 = 0;
  int horizon = 5;
};
double phi(const Features& f, const Theta& theta);

}  // namespace fms::peg
