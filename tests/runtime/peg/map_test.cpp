// The evader model and the exact Bayes filter, against updates worked by hand.
#include <gtest/gtest.h>

#include <numeric>
#include <vector>

#include "peg/game.h"

namespace fms::peg {
namespace {

std::size_t at(int n, Cell c) {
  return static_cast<std::size_t>((c.y - 1) * n + (c.x - 1));
}

TEST(Predict, InteriorAndCornerCells) {
  std::vector<double> in(9, 0.0), out(9, 0.0);
  in[at(3, {2, 2})] = 1.0;
  predict(3, 0.2, in, out);
  EXPECT_DOUBLE_EQ(out[at(3, {2, 2})], 0.2);
  EXPECT_DOUBLE_EQ(out[at(3, {1, 1})], 0.1);  // 0.8 over the 8 neighbours
  EXPECT_DOUBLE_EQ(out[at(3, {3, 2})], 0.1);
  in.assign(9, 0.0);
  in[at(3, {1, 1})] = 1.0;  // a corner has 3 in-grid neighbours: nothing leaves the grid
  predict(3, 0.2, in, out);
  EXPECT_DOUBLE_EQ(out[at(3, {1, 1})], 0.2);
  EXPECT_NEAR(out[at(3, {2, 1})], 0.8 / 3, 1e-15);
  EXPECT_NEAR(out[at(3, {2, 2})], 0.8 / 3, 1e-15);
  EXPECT_DOUBLE_EQ(out[at(3, {3, 3})], 0.0);
  EXPECT_NEAR(std::accumulate(out.begin(), out.end(), 0.0), 1.0, 1e-15);
}

// 5x5, evader never moves (stay 1: the prediction is the identity), view 1, capture 0 (only
// the pursuer's own cell), pursuer at the corner (1, 1): it reads (1,1) (2,1) (1,2) (2,2).
GameConfig still_game(double q, double p) {
  GameConfig c;
  c.grid = 5;
  c.view = 1;
  c.capture = 0.0;
  c.evader_stay = 1.0;
  c.p_miss = q;
  c.p_false = p;
  return c;
}

TEST(EvaderMap, StartsUniformAndPredicts) {
  EvaderMap m(still_game(0, 0));
  for (double v : m.posterior()) EXPECT_DOUBLE_EQ(v, 1.0 / 25);
  for (double v : m.predicted()) EXPECT_DOUBLE_EQ(v, 1.0 / 25);
}

TEST(EvaderMap, PerfectSensorClearsTheView) {
  EvaderMap m(still_game(0, 0));
  const std::vector<Cell> p{{1, 1}};
  const std::vector<std::uint8_t> z(25, 0);
  m.update(p, z);
  for (Cell c : {Cell{1, 1}, Cell{2, 1}, Cell{1, 2}, Cell{2, 2}})
    EXPECT_DOUBLE_EQ(m.posterior()[at(5, c)], 0.0);
  EXPECT_DOUBLE_EQ(m.posterior()[at(5, {3, 3})], 1.0 / 21);
  EXPECT_DOUBLE_EQ(m.predicted()[at(5, {3, 3})], 1.0 / 21);
}

TEST(EvaderMap, MissedDetectionsKeepSomeMass) {
  // q = 0.5: the three visible cells keep 0.5/25 each, the captured corner nothing:
  // normaliser 22.5/25, so 1/45 in view and 2/45 elsewhere.
  EvaderMap m(still_game(0.5, 0));
  m.update(std::vector<Cell>{{1, 1}}, std::vector<std::uint8_t>(25, 0));
  EXPECT_DOUBLE_EQ(m.posterior()[at(5, {1, 1})], 0.0);
  EXPECT_NEAR(m.posterior()[at(5, {2, 2})], 1.0 / 45, 1e-15);
  EXPECT_NEAR(m.posterior()[at(5, {5, 5})], 2.0 / 45, 1e-15);
}

TEST(EvaderMap, FalseAlarmsAndDetections) {
  // q = 0.5, p = 0.25, detection at (2,2) only. Likelihood ratios against "evader out of view":
  // detected cell (1-q)/p = 2, silent visible cells q/(1-p) = 2/3, captured corner 0, rest 1.
  // Normaliser 21 + 2 * 2/3 + 2 = 73/3: (2,2) -> 6/73, (2,1) -> 2/73, (5,5) -> 3/73.
  EvaderMap m(still_game(0.5, 0.25));
  std::vector<std::uint8_t> z(25, 0);
  z[at(5, {2, 2})] = 1;
  z[at(5, {4, 4})] = 1;  // out of view: never read
  m.update(std::vector<Cell>{{1, 1}}, z);
  EXPECT_NEAR(m.posterior()[at(5, {2, 2})], 6.0 / 73, 1e-15);
  EXPECT_NEAR(m.posterior()[at(5, {2, 1})], 2.0 / 73, 1e-15);
  EXPECT_NEAR(m.posterior()[at(5, {5, 5})], 3.0 / 73, 1e-15);
  EXPECT_NEAR(m.posterior()[at(5, {4, 4})], 3.0 / 73, 1e-15);
}

TEST(EvaderMap, DetectionWithoutFalseAlarmsLocatesTheEvader) {
  EvaderMap m(still_game(0.3, 0));
  std::vector<std::uint8_t> z(25, 0);
  z[at(5, {2, 1})] = 1;
  m.update(std::vector<Cell>{{1, 1}}, z);
  EXPECT_DOUBLE_EQ(m.posterior()[at(5, {2, 1})], 1.0);
  z[at(5, {1, 2})] = 1;  // two detections by one pursuer cannot happen with p = 0
  EXPECT_THROW(m.update(std::vector<Cell>{{1, 1}}, z), std::invalid_argument);
}

TEST(EvaderMap, TwoPursuersMultiplyTheirReadings) {
  // Both pursuers see (2,2) (view 1 from (1,1) and (3,3)); q = 0.5 twice: 1/4 of the mass.
  EvaderMap m(still_game(0.5, 0));
  m.update(std::vector<Cell>{{1, 1}, {3, 3}}, std::vector<std::uint8_t>(50, 0));
  const double shared = m.posterior()[at(5, {2, 2})], once = m.posterior()[at(5, {2, 1})];
  const double far = m.posterior()[at(5, {5, 1})];
  EXPECT_NEAR(shared / far, 0.25, 1e-12);
  EXPECT_NEAR(once / far, 0.5, 1e-12);
}

TEST(EvaderMap, PriorsAndBadInput) {
  EvaderMap m(still_game(0, 0));
  std::vector<double> prior(25, 0.0);
  prior[at(5, {4, 4})] = 3.0;  // normalised
  m.reset(prior);
  EXPECT_DOUBLE_EQ(m.posterior()[at(5, {4, 4})], 1.0);
  EXPECT_THROW(m.reset(std::vector<double>(24, 1.0)), std::invalid_argument);
  EXPECT_THROW(m.reset(std::vector<double>(25, 0.0)), std::invalid_argument);
  GameConfig bad = still_game(1.0, 0);
  EXPECT_THROW(validate(bad), std::invalid_argument);
  bad = still_game(0, 0);
  bad.grid = 1;
  EXPECT_THROW(validate(bad), std::invalid_argument);
}

TEST(RegionPrior, JeffreysRuleKeepsTheShapeInsideEachPart) {
  // Four cells, the map 1 : 3 : 0 : 4 (total 8); region 0 = cells 0 and 1 gets 0.5, the rest
  // (cells 2 and 3) 0.5: cell 0 0.5 * 1/4, cell 1 0.5 * 3/4, cell 2 0, cell 3 0.5.
  const std::vector<double> map{1.0, 3.0, 0.0, 4.0};
  const std::vector<int> owner{0, 0, -1, -1};
  const std::vector<double> p{0.5};
  const std::vector<double> out = region_prior(map, owner, p);
  ASSERT_EQ(out.size(), 4u);
  EXPECT_NEAR(out[0], 0.125, 1e-15);
  EXPECT_NEAR(out[1], 0.375, 1e-15);
  EXPECT_DOUBLE_EQ(out[2], 0.0);
  EXPECT_NEAR(out[3], 0.5, 1e-15);
  // A region with no mass in the map is spread uniformly over its cells.
  const std::vector<double> empty = region_prior(std::vector<double>{0.0, 0.0, 1.0, 1.0}, owner, p);
  EXPECT_NEAR(empty[0], 0.25, 1e-15);
  EXPECT_NEAR(empty[1], 0.25, 1e-15);
  EXPECT_THROW(region_prior(map, owner, std::vector<double>{1.2}), std::invalid_argument);
  EXPECT_THROW(region_prior(map, std::vector<int>{0, 0, 0, 0}, p), std::invalid_argument);
  EXPECT_THROW(region_prior(map, std::vector<int>{0, 1, -1, -1}, p), std::invalid_argument);
  EXPECT_THROW(region_prior(map, std::vector<int>{0, 0}, p), std::invalid_argument);
}

TEST(Capture, TheThreeByThreeBlockInsideTheView) {
  GameConfig c;  // cell 1 m, capture 1.5 m
  c.view = 2;
  EXPECT_TRUE(in_capture(c, {5, 5}, {6, 6}));
  EXPECT_TRUE(in_capture(c, {5, 5}, {5, 5}));
  EXPECT_FALSE(in_capture(c, {5, 5}, {7, 5}));
  EXPECT_TRUE(in_view(c, {5, 5}, {7, 3}));
  EXPECT_FALSE(in_view(c, {5, 5}, {8, 5}));
  c.view = 0;  // out of view: never captured
  EXPECT_FALSE(in_capture(c, {5, 5}, {6, 6}));
  c.view = 2;
  c.cell = 2.0;  // 2 m cells: the diagonal neighbour is 2.83 m away
  EXPECT_FALSE(in_capture(c, {5, 5}, {6, 6}));
  EXPECT_FALSE(in_capture(c, {5, 5}, {6, 5}));
}

}  // namespace
}  // namespace fms::peg
