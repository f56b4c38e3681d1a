// f1, f2, f3 and phi of eq. 6 on small grids worked by hand; the greedy reading of the paper.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "peg/game.h"
#include "script/script_host.h"

namespace fms::peg {
namespace {

struct Board {
  int n;
  std::vector<double> belief;
  std::vector<Cell> pursuers;
  Forecast forecast;
  explicit Board(int size)
      : n(size), belief(static_cast<std::size_t>(size * size), 1.0 / (size * size)) {}
  PlannerView view(double stay = 1.0, int view_half_width = 1) {
    PlannerView v;
    v.width = v.height = n;
    v.belief = belief;
    v.pursuers = pursuers;
    v.visibility_radius = view_half_width;
    v.visibility_shape = VisibilityShape::kSquare;
    v.evader_stay = stay;
    forecast.reset(n, stay, belief);
    v.forecast = &forecast;
    return v;
  }
};

Features of(const std::array<Features, kActionCount>& f, Action a) {
  return f[static_cast<std::size_t>(a)];
}

TEST(Features, OnlyInGridActionsAreOffered) {
  Board b(5);
  b.pursuers = {{1, 1}};
  const auto f = features(b.view(), FeatureSettings{});
  for (Action a : {Action::kStay, Action::kE, Action::kSE, Action::kS})
    EXPECT_TRUE(of(f, a).offered);
  for (Action a : {Action::kN, Action::kNE, Action::kSW, Action::kW, Action::kNW})
    EXPECT_FALSE(of(f, a).offered);
}

TEST(Features, F1IsTheLogOfTheSpread) {
  Board b(5);
  b.pursuers = {{1, 1}, {5, 5}, {5, 1}};
  FeatureSettings s;
  s.alpha1 = 0.5;
  const auto f = features(b.view(), s);
  // E: next (2,1); distances 4 to (5,5) and 3 to (5,1).
  EXPECT_DOUBLE_EQ(of(f, Action::kE).f1, std::log(4 + 3 + 0.5 + 1));
  EXPECT_DOUBLE_EQ(of(f, Action::kStay).f1, std::log(4 + 4 + 0.5 + 1));
}

TEST(Features, F2AtTZeroIsTheNextViewMass) {
  Board b(5);
  b.pursuers = {{1, 1}};
  FeatureSettings s;
  s.horizon = 0;
  s.gamma2 = 0.0;
  const auto f = features(b.view(), s);
  EXPECT_NEAR(of(f, Action::kSE).f2, 9.0 / 25, 1e-15);  // (2,2): the whole 3x3
  EXPECT_NEAR(of(f, Action::kE).f2, 6.0 / 25, 1e-15);   // (2,1): clipped by the north edge
  EXPECT_NEAR(of(f, Action::kStay).f2, 4.0 / 25, 1e-15);
}

TEST(Features, F2FollowsTheFrontierGreedyPath) {
  // E to (2,1) sees 6 cells. From there the frontier-greedy step is SE to (3,2): 5 cells not yet
  // seen (column 4 rows 1-3, row 3 columns 2-3) against E 2, S 3, SW 2. gamma2 = 0.5.
  Board b(5);
  b.pursuers = {{1, 1}};
  FeatureSettings s;
  s.horizon = 1;
  s.gamma2 = 0.5;
  const auto f = features(b.view(), s);
  EXPECT_NEAR(of(f, Action::kE).f2, (6 + 0.5 * 5) / 25.0, 1e-15);
}

TEST(Features, F2UsesThePredictedMaps) {
  // All mass at (5,3); the pursuer at (1,3) cannot see it at tau 0, but with a moving evader
  // the forecast spreads it to column 4 by tau 1 and the path sees some of it.
  Board b(5);
  b.belief.assign(25, 0.0);
  b.belief[2 * 5 + 4] = 1.0;
  b.pursuers = {{1, 3}};
  FeatureSettings s;
  s.horizon = 1;
  s.gamma2 = 1.0;
  const auto still = features(b.view(1.0), s);
  const auto moving = features(b.view(0.2), s);
  EXPECT_DOUBLE_EQ(of(still, Action::kE).f2, 0.0);  // path (2,3) -> (3,3) sees columns <= 4
  // Moving: p_e(t+2) at column 4 = 0.8 * 3/5 (cells (4,2) (4,3) (4,4) of the 5 neighbours).
  EXPECT_NEAR(of(moving, Action::kE).f2, 0.8 * 3.0 / 5.0, 1e-12);
}

TEST(Features, F3OverTheQuadrant) {
  // From (3,3) heading N: R = (3,2) (4,2) [vy = -1], (2,1) (3,1) (4,1) (5,1) [vy = -2]; the
  // ray to the clockwise side (NE diagonal) is in, the counter-clockwise one (NW) is out.
  // Distances from next = (3,2): n_0 = 1, n_1 = 4, n_2 = 1 ((5,1)). gamma3 = 0.5.
  Board b(5);
  b.pursuers = {{3, 3}};
  FeatureSettings s;
  s.gamma3 = 0.5;
  const auto f = features(b.view(), s);
  EXPECT_NEAR(of(f, Action::kN).f3, (1.0 + 0.5 * 4 / 4 + 0.25 * 1 / 1) / 25, 1e-15);
  EXPECT_DOUBLE_EQ(of(f, Action::kStay).f3, 0.0);
  // Heading NE from (3,3): v with v.h > 0 and -dot < cross <= dot for h = (1, -1).
  // Cells: (4,2) d0; (3,2)? v=(0,-1): dot 1, cross = 1*-1 - (-1)*0 = -1 -> -1 < -1 false: out;
  // (4,3)? v=(1,0): dot 1, cross = 1*0 - (-1)*1 = 1 <= 1: in. So E-ward ray in, N-ward out.
  const double ne = of(f, Action::kNE).f3;
  b.belief[2 * 5 + 3] *= 2;  // (4,3) heavier: NE's f3 grows
  const auto f2 = features(b.view(), s);
  EXPECT_GT(of(f2, Action::kNE).f3, ne);
  b.belief[2 * 5 + 3] /= 2;
  b.belief[1 * 5 + 2] *= 2;  // (3,2) heavier: NE's f3 does not see it
  const auto f3 = features(b.view(), s);
  EXPECT_DOUBLE_EQ(of(f3, Action::kNE).f3, ne);
}

// Which f3 is the paper's. Section 4 sums f3 "over the quadrant, depending on the proceeding
// direction": R(x, u) is a quarter of the plane around x, so the quadrants of N, E, S and W
// share out the cells around x, each cell in exactly one, and so do those of NE, SE, SW, NW.
// Cells on a 45-degree ray must then go to one side: an open cone (both rays out) leaves the
// diagonal cells in no axis quadrant, a closed one puts them in two. Ours gives each ray to the
// quadrant it is 45 degrees clockwise of (docs/peg.md).
TEST(Features, F3RegionsAreQuadrantsThatShareOutTheGrid) {
  for (const Cell from : {Cell{3, 3}, Cell{2, 4}, Cell{1, 1}, Cell{5, 2}}) {
    for (int i = 0; i < 25; ++i) {
      const Cell c = cell_of_index(5, static_cast<std::size_t>(i));
      if (c == from) continue;
      Board b(5);
      b.belief.assign(25, 0.0);
      b.belief[static_cast<std::size_t>(i)] = 1.0;
      b.pursuers = {from};
      const PlannerView v = b.view();
      int axis = 0, diagonal = 0;
      for (Action a : {Action::kN, Action::kE, Action::kS, Action::kW})
        axis += heading_mass(v, from, a, 0.5) > 0.0 ? 1 : 0;
      for (Action a : {Action::kNE, Action::kSE, Action::kSW, Action::kNW})
        diagonal += heading_mass(v, from, a, 0.5) > 0.0 ? 1 : 0;
      EXPECT_EQ(axis, 1) << "cell (" << c.x << ", " << c.y << ") from (" << from.x << ", " << from.y
                         << ")";
      EXPECT_EQ(diagonal, 1) << "cell (" << c.x << ", " << c.y << ") from (" << from.x << ", "
                             << from.y << ")";
    }
  }
}

// The case both definitions were pinned on: 5x5, uniform belief 1/25, the pursuer at (3,3),
// heading N, gamma 0.5, so next = (3,2). By hand, R((3,3), N) = the cells (x, y) with y < 3 and
// -45 < angle <= 45 degrees clockwise from N, i.e. -(3 - y) < x - 3 <= (3 - y):
//   row 2 (3 - y = 1): x - 3 in (-1, 1]: (3,2) (4,2)           [(2,2), on the NW ray, is out]
//   row 1 (3 - y = 2): x - 3 in (-2, 2]: (2,1) (3,1) (4,1) (5,1) [(1,1), on the NW ray, is out]
// Chebyshev distance from next (3,2): (3,2) 0; (4,2) (2,1) (3,1) (4,1) 1; (5,1) 2. So n_0 = 1,
// n_1 = 4, n_2 = 1, and f3 = (0.5^0 * 1/1 + 0.5^1 * 4/4 + 0.5^2 * 1/1) / 25 = 1.75 / 25 = 0.07.
// The open cone that ctx.heading_mass had dropped (4,2) and (5,1): (1 + 0.5 * 3/3) / 25 = 0.06,
// which the test above rejects (the cells on the NE ray from (3,3) were in no axis quadrant).
TEST(Features, F3OfTheCaseWorkedByHandIsPointZeroSeven) {
  Board b(5);
  b.pursuers = {{3, 3}};
  const PlannerView v = b.view();
  EXPECT_NEAR(heading_mass(v, {3, 3}, Action::kN, 0.5), 0.07, 1e-15);
  FeatureSettings s;
  s.gamma3 = 0.5;
  EXPECT_NEAR(of(features(v, s), Action::kN).f3, 0.07, 1e-15);
}

// ctx.heading_mass and the features' f3 are one definition: equal for every action, on a
// map that is not uniform and a grid whose edges clip the quadrants.
TEST(Features, HeadingMassIsTheFeaturesF3) {
  Board b(7);
  double sum = 0.0;
  for (std::size_t i = 0; i < b.belief.size(); ++i)
    sum += b.belief[i] = 1.0 + static_cast<double>((i * 7) % 11);
  for (double& p : b.belief) p /= sum;
  for (const Cell me : {Cell{4, 3}, Cell{1, 7}, Cell{7, 2}}) {
    b.pursuers = {me};
    const PlannerView v = b.view();
    FeatureSettings s;
    s.gamma3 = 0.7;
    const auto f = features(v, s);
    for (int a = 0; a < kActionCount; ++a) {
      if (!of(f, static_cast<Action>(a)).offered) continue;
      EXPECT_DOUBLE_EQ(heading_mass(v, me, static_cast<Action>(a), 0.7),
                       of(f, static_cast<Action>(a)).f3)
          << "action " << a;
    }
  }
}

TEST(Phi, Equation6) {
  Features f;
  f.f1 = 0.7;
  f.f2 = 0.2;
  f.f3 = 0.1;
  Theta t;
  t.alpha2 = 2;
  t.alpha3 = 3;
  t.alpha4 = 5;
  t.alpha5 = 7;
  t.alpha6 = 11;
  t.gamma2 = 0.5;
  t.gamma3 = 0.75;
  EXPECT_NEAR(phi(f, t), 2 * 0.7 + 3 * 0.4 + 5 * std::sqrt(0.4) + 7 * 0.4 + 11 * std::sqrt(0.4),
              1e-12);
}

// The paper's greedy setting (alpha2 = alpha4 = alpha5 = alpha6 = 0, gamma2 = 0, T = 0) of the
// eq. 6-7 class gives the same distribution as greedy.lua: Boltzmann over the next view mass.
TEST(Features, GreedySettingOfTheClassIsGreedyLua) {
  namespace fs = fms::script;
  const std::string lua = std::string(FMS_SOURCE_DIR) + "/lua/";
  auto greedy = fs::Policy::load(fs::read_source(lua + "greedy.lua").value(),
                                 fs::parse_params_json(R"({"beta": 40})").value())
                    .value();
  auto cls = fs::Policy::load(fs::read_source(lua + "boltzmann.lua").value(),
                              fs::parse_params_json(R"({"beta": 40, "alpha2": 0, "alpha4": 0,
                                   "alpha5": 0, "alpha6": 0, "gamma2": 0, "T": 0})")
                                  .value())
                 .value();
  Board b(8);
  for (std::size_t i = 0; i < b.belief.size(); ++i)
    b.belief[i] = 1.0 + static_cast<double>((i * 5) % 7);
  double sum = 0;
  for (double v : b.belief) sum += v;
  for (double& v : b.belief) v /= sum;
  b.pursuers = {{2, 3}, {7, 7}};
  PlannerView v = b.view(0.2, 2);
  const auto f = features(v, FeatureSettings{0, 0.0, 0.0, 0.0, false});
  const fs::Decision dg = greedy->act(v, fs::probe_uniform(3));
  const fs::Decision dc = cls->act(v, fs::probe_uniform(3));
  int best = 0;
  for (int a = 0; a < kActionCount; ++a) {
    EXPECT_NEAR(dg.distribution[static_cast<std::size_t>(a)],
                dc.distribution[static_cast<std::size_t>(a)], 1e-12);
    if (f[static_cast<std::size_t>(a)].offered &&
        f[static_cast<std::size_t>(a)].f2 > f[static_cast<std::size_t>(best)].f2)
      best = a;
  }
  EXPECT_EQ(dg.action, dc.action);
  // The most probable action is the one whose next view holds the most mass.
  std::size_t top = 0;
  for (std::size_t a = 1; a < kActionCount; ++a)
    if (dg.distribution[a] > dg.distribution[top]) top = a;
  EXPECT_EQ(static_cast<int>(top), best);
}

}  // namespace
}  // namespace fms::peg
