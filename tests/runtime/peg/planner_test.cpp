// The online planner (issue 32): a hand-worked joint action, determinism for a seed, the budget
// respected, and lua/planner.lua playing games through ctx.plan with a tiny budget.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "peg/planner.h"
#include "peg/script_policy.h"

namespace fms::peg {
namespace {

// 7x7, view 1 (3x3 views), capture 1.5 m with 1 m cells: the evader is at (3,3) or (5,5) with
// probability 1/2 each. Pursuer 1 at (1,1) captures at (3,3) only by SE (to (2,2), one diagonal
// away; E or S leave it two away), pursuer 2 at (7,7) captures at (5,5) only by NW. So (SE, NW)
// captures for certain at this step (expected steps 1); every other joint move captures with
// probability 1/2 at most.
struct TwoCells {
  GameConfig game;
  std::vector<double> map;
  std::vector<Cell> pursuers{{1, 1}, {7, 7}};
  TwoCells() {
    game.grid = 7;
    game.view = 1;
    map.assign(49, 0.0);
    map[index_of(7, {3, 3})] = 0.5;
    map[index_of(7, {5, 5})] = 0.5;
  }
};

TEST(Planner, TheHandWorkedJointActionCapturesForCertain) {
  TwoCells c;
  Planner p(c.game);
  PlannerSettings s;
  s.simulations = 200;
  const std::vector<Action> a = p.plan(c.map, c.pursuers, s, 7);
  ASSERT_EQ(a.size(), 2u);
  EXPECT_EQ(a[0], Action::kSE);
  EXPECT_EQ(a[1], Action::kNW);
  EXPECT_DOUBLE_EQ(p.stats().value, 1.0);  // captured at this step in every simulation
  EXPECT_GT(p.stats().scenarios, 0);
  // The base policy alone (no simulations) sees it too: capture mass 1 against 1/2.
  std::vector<Action> base;
  p.base_policy(c.map, c.pursuers, base);
  EXPECT_EQ(base, a);
  // Pursuer 1 going E instead (to (2,1), two from (3,3)) loses the half it would capture.
  EXPECT_GT(p.score(c.map, std::vector<Cell>{{2, 2}, {6, 6}}),
            p.score(c.map, std::vector<Cell>{{2, 1}, {6, 6}}) + 0.4);
}

TEST(Planner, SameSeedSamePlanAndAnotherSeedIsAnotherSearch) {
  GameConfig g;
  g.grid = 12;
  std::vector<double> map(144, 1.0 / 144.0);
  const std::vector<Cell> at{{2, 3}, {9, 10}};
  PlannerSettings s;
  s.simulations = 60;
  Planner a(g), b(g);
  const std::vector<Action> pa = a.plan(map, at, s, 42);
  const std::vector<Action> pb = b.plan(map, at, s, 42);
  EXPECT_EQ(pa, pb);
  EXPECT_EQ(a.stats().value, b.stats().value);
  EXPECT_EQ(a.stats().simulations, b.stats().simulations);
  b.plan(map, at, s, 43);
  EXPECT_NE(a.stats().value, b.stats().value);  // other scenarios, other estimates
}

TEST(Planner, TheSimulationBudgetIsKeptAndWallTimeCutsASearchShort) {
  GameConfig g;
  g.grid = 20;
  std::vector<double> map(400, 1.0 / 400.0);
  const std::vector<Cell> at{{5, 5}, {15, 15}};
  Planner p(g);
  for (const int sims : {0, 1, 12, 13, 100, 500}) {
    PlannerSettings s;
    s.simulations = sims;
    p.plan(map, at, s, 1);
    EXPECT_LE(p.stats().simulations, sims) << sims;
    // Whole scenarios only: at least the first round's (one per candidate) when it fits.
    if (sims >= s.candidates) {
      EXPECT_GE(p.stats().simulations, s.candidates) << sims;
    }
    if (sims == 0) {
      EXPECT_EQ(p.stats().simulations, 0);
    }
  }
  PlannerSettings s;
  s.simulations = 10'000'000;
  s.wall_ms = 5.0;
  p.plan(map, at, s, 1);
  EXPECT_LT(p.stats().simulations, 10'000'000);
  EXPECT_GT(p.stats().simulations, 0);
  EXPECT_LT(p.stats().wall_ms, 200.0);  // 5 ms and one scenario of 12 rollouts past it
  s.simulations = -1;
  EXPECT_THROW(p.plan(map, at, s, 1), std::invalid_argument);
}

DeciderFactory planner_lua(double sims) {
  ScriptSetup s;
  s.policy_file = std::string(FMS_SOURCE_DIR) + "/lua/planner.lua";
  s.overrides["sims"] = sims;
  return script_factory(s);
}

bool same(const Totals& a, const Totals& b) {
  return a.runs == b.runs && a.captured == b.captured && a.sum == b.sum && a.sum_sq == b.sum_sq &&
         a.max == b.max && a.first_sight_sum == b.first_sight_sum;
}

// lua/planner.lua plays through ctx.plan: the same seed replays, 1 thread equals 2 (each game's
// stream is its own), and it captures.
TEST(Planner, ThePlannerPolicyReplaysForItsSeed) {
  GameConfig g;
  g.grid = 10;
  Evaluator one(g, planner_lua(24), 1), two(g, planner_lua(24), 2);
  const Totals a = one.run({}, 5, 0, 6, 60);
  const Totals b = two.run({}, 5, 0, 6, 60);
  const Totals c = one.run({}, 5, 0, 6, 60);
  EXPECT_TRUE(same(a, b));
  EXPECT_TRUE(same(a, c));
  EXPECT_EQ(a.captured, 6);
}

// A bad budget from Lua is the script's error, named: the dry run every load makes finds it.
TEST(Planner, ABadBudgetFromLuaIsTheScriptsError) {
  ScriptSetup s;
  s.policy_file = "bad_planner.lua";
  s.policy_text = "return { name = 'bad', act = function(ctx) return ctx.plan(-1) end }";
  try {
    script_factory(s);
    FAIL() << "accepted";
  } catch (const script::ScriptError& e) {
    EXPECT_NE(std::string(e.what()).find("simulations must be in 0..10000000"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace fms::peg
