// The game's rules end to end: capture, grid edges, scenario streams, and the operator's reward
// and prior scripts taking effect.
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>
#include <vector>

#include "peg/script_policy.h"

namespace fms::peg {
namespace {

const std::string kLua = std::string(FMS_SOURCE_DIR) + "/lua/";

class Fixed : public Decider {
 public:
  explicit Fixed(Action a) : a_(a) {}
  Action decide(const PlannerView&, const Uniform01&) override { return a_; }

 private:
  Action a_;
};

TEST(Game, CaptureOnTheFirstStepWhenTheBlockCoversTheGrid) {
  GameConfig c;
  c.grid = 2;  // every cell is within 1.5 m of every pursuer and in its view
  c.view = 1;
  Game g(c);
  Fixed stay(Action::kStay);
  for (std::uint64_t s = 0; s < 5; ++s) {
    const Outcome o = g.run(stay, ScenarioStream(1, s), 100);
    EXPECT_TRUE(o.captured);
    EXPECT_EQ(o.steps, 1);
  }
}

// A view wider than the grid sees all of it: on 3x3, view 4 (the default) plays exactly as
// view 2, which already covers the grid from every cell; views outside 0..1000 are refused.
TEST(Game, AViewWiderThanTheGridSeesAllOfIt) {
  GameConfig wide;
  wide.grid = 3;
  wide.view = 4;
  wide.pursuers = 1;
  wide.capture = 0.0;  // only the pursuer's own cell: the game lasts and the sensor matters
  GameConfig exact = wide;
  exact.view = 2;
  EXPECT_NO_THROW(validate(wide));
  Game a(wide), b(exact);
  Fixed stay(Action::kStay);
  int long_games = 0;
  for (std::uint64_t s = 0; s < 20; ++s) {
    Trace ta, tb;
    const Outcome oa = a.run(stay, ScenarioStream(3, s), 50, &ta);
    const Outcome ob = b.run(stay, ScenarioStream(3, s), 50, &tb);
    EXPECT_EQ(oa.steps, ob.steps);
    EXPECT_EQ(ta.final_map, tb.final_map);
    long_games += oa.steps > 1;
  }
  EXPECT_GT(long_games, 0);  // some games ran past a first reading
  wide.view = 1001;
  EXPECT_THROW(validate(wide), std::invalid_argument);
  wide.view = -1;
  EXPECT_THROW(validate(wide), std::invalid_argument);
}

TEST(Game, NoViewNoCapture) {
  GameConfig c;
  c.grid = 4;
  c.view = 0;
  c.capture = 0.0;
  c.pursuers = 1;
  Game g(c);
  Fixed stay(Action::kStay);
  Trace trace;
  const Outcome o = g.run(stay, ScenarioStream(9, 0), 300, &trace);
  // Captured only when the evader walks into the pursuer's own cell.
  if (o.captured) {
    EXPECT_EQ(trace.evader.back(), trace.pursuers.back()[0]);
  }
  EXPECT_EQ(trace.evader.size(), static_cast<std::size_t>(o.steps) + 1);
  for (const Cell e : trace.evader) {
    EXPECT_GE(e.x, 1);
    EXPECT_LE(e.x, 4);
    EXPECT_GE(e.y, 1);
    EXPECT_LE(e.y, 4);
  }
}

// The first sight is read off the trace: the first step t >= 1 whose positions put the evader in
// the pursuer's 3x3 view (the start is not a reading), or the run's length if none did.
TEST(Game, FirstSightIsTheFirstStepWithTheEvaderInView) {
  GameConfig c;
  c.grid = 8;
  c.view = 1;
  c.capture = 0.0;  // the pursuer's own cell: sightings without capture happen
  c.pursuers = 1;
  Game g(c);
  Fixed stay(Action::kStay);
  int seen_before_capture = 0, never_seen = 0;
  Totals totals;
  for (std::uint64_t s = 0; s < 40; ++s) {
    Trace t;
    const Outcome o = g.run(stay, ScenarioStream(5, s), 30, &t);
    int expected = o.steps;
    for (std::size_t k = 1; k < t.evader.size(); ++k)
      if (chebyshev(t.pursuers[k][0], t.evader[k]) <= 1) {
        expected = static_cast<int>(k);
        break;
      }
    EXPECT_EQ(o.first_sight, expected) << "scenario " << s;
    EXPECT_LE(o.first_sight, o.steps);
    seen_before_capture += o.first_sight < o.steps;
    never_seen +=
        expected == o.steps && !o.captured && chebyshev(t.pursuers.back()[0], t.evader.back()) > 1;
    totals.add(o);
  }
  EXPECT_GT(seen_before_capture, 0);
  EXPECT_GT(never_seen, 0);  // both branches of the rule were played
  std::int64_t sum = 0;
  for (std::uint64_t s = 0; s < 40; ++s) sum += g.run(stay, ScenarioStream(5, s), 30).first_sight;
  EXPECT_EQ(totals.first_sight_sum, sum);
  EXPECT_DOUBLE_EQ(totals.mean_first_sight(), static_cast<double>(sum) / 40.0);
}

TEST(Game, AnActionLeavingTheGridIsRejected) {
  GameConfig c;
  c.grid = 3;
  c.view = 0;
  c.capture = 0.0;
  Game g(c);
  Fixed north(Action::kN);
  try {
    for (std::uint64_t s = 0; s < 20; ++s) g.run(north, ScenarioStream(1, s), 10);
    ADD_FAILURE() << "expected a rejection";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("leaves the grid"), std::string::npos) << e.what();
  }
}

TEST(Game, ScenarioStreamsAreFixedBySeedAndScenario) {
  const ScenarioStream a(5, 17), b(5, 17), c(5, 18), d(6, 17);
  EXPECT_EQ(a.uniform(Draw::kEvader, 3, 0, 0), b.uniform(Draw::kEvader, 3, 0, 0));
  EXPECT_NE(a.uniform(Draw::kEvader, 3, 0, 0), c.uniform(Draw::kEvader, 3, 0, 0));
  EXPECT_NE(a.uniform(Draw::kEvader, 3, 0, 0), d.uniform(Draw::kEvader, 3, 0, 0));
  EXPECT_NE(a.uniform(Draw::kEvader, 3, 0, 0), a.uniform(Draw::kSensor, 3, 0, 0));
  // The evader's path does not depend on the policy.
  GameConfig cfg;
  cfg.grid = 8;
  cfg.view = 0;
  cfg.capture = 0.0;
  Game g(cfg);
  Fixed stay(Action::kStay), south(Action::kStay);
  Trace t1, t2;
  g.run(stay, a, 5, &t1);
  g.run(south, a, 5, &t2);
  EXPECT_EQ(t1.evader, t2.evader);
}

// The rules the grid game and the flown game share (rules of docs/peg.md, "The game").
TEST(Rules, TheMixerIsSplitmix64) {
  // splitmix64's published sequence from state 0.
  std::uint64_t state = 0;
  EXPECT_EQ(splitmix64(state), 0xe220a8397b1dcdafULL);
  EXPECT_EQ(splitmix64(state), 0x6e789e6aa1b965f4ULL);
  EXPECT_EQ(splitmix64(state), 0x06c45d188009454fULL);
  EXPECT_EQ(mix64(0), 0xe220a8397b1dcdafULL);
  EXPECT_EQ(unit_uniform(~std::uint64_t{0}), 1.0 - 0x1.0p-53);
  EXPECT_EQ(unit_uniform(0), 0.0);
  EXPECT_EQ(pick(0.0, 8), 0);
  EXPECT_EQ(pick(0.999, 8), 7);
  EXPECT_EQ(pick(1.0, 8), 7);  // never past the last choice
}

TEST(Rules, TheEvaderStaysOrMovesToAnInGridNeighbour) {
  GameConfig c;
  c.grid = 4;
  c.evader_stay = 0.2;
  int stayed = 0;
  for (int t = 1; t <= 400; ++t) {
    const ScenarioStream s(3, static_cast<std::uint64_t>(t));
    const Cell from{1, 1};
    const Cell to = move_evader(c, s, t, from);
    const bool stays = s.uniform(Draw::kEvader, static_cast<std::uint64_t>(t), 0, 0) < 0.2;
    EXPECT_EQ(to == from, stays);
    stayed += stays ? 1 : 0;
    EXPECT_TRUE(inside(4, 4, to));
    EXPECT_LE(chebyshev(from, to), 1);
  }
  EXPECT_GT(stayed, 40);
  EXPECT_LT(stayed, 120);
  c.evader_stay = 1.0;
  EXPECT_EQ(move_evader(c, ScenarioStream(1, 1), 1, {2, 3}), (Cell{2, 3}));
}

TEST(Rules, StartsAndReadings) {
  GameConfig c;
  c.grid = 5;
  c.view = 1;
  c.p_miss = 0.0;
  c.p_false = 0.0;
  const ScenarioStream s(9, 0);
  // All the start map's mass on one cell: the evader starts there, whatever the draw.
  std::vector<double> start(25, 0.0);
  start[index_of(5, {4, 2})] = 1.0;
  EXPECT_EQ(draw_evader_start(s, 5, start), (Cell{4, 2}));
  EXPECT_THROW(draw_evader_start(s, 5, std::vector<double>(24, 0.04)), std::invalid_argument);
  EXPECT_TRUE(inside(5, 5, draw_pursuer_start(s, 5, 1)));
  // A perfect sensor reads exactly the evader's cell, only inside the view region.
  std::vector<std::uint8_t> z(25, 7);
  read_sensor(c, s, 1, 0, {2, 2}, {3, 3}, z);
  for (int i = 0; i < 25; ++i) {
    const Cell cell = cell_of_index(5, static_cast<std::size_t>(i));
    const std::uint8_t want = !in_view(c, {2, 2}, cell) ? 7 : cell == Cell{3, 3} ? 1 : 0;
    EXPECT_EQ(z[static_cast<std::size_t>(i)], want) << cell.x << "," << cell.y;
  }
  EXPECT_THROW(policy_move(c, {1, 1}, Action::kN), std::runtime_error);
  EXPECT_EQ(policy_move(c, {1, 1}, Action::kSE), (Cell{2, 2}));
  // Capture: in the view region and within the capture distance (squared, metres).
  c.capture = 1.5;
  EXPECT_TRUE(captures(c, {2, 2}, {3, 3}, 2.0));
  EXPECT_FALSE(captures(c, {2, 2}, {3, 3}, 2.26));
  EXPECT_FALSE(captures(c, {2, 2}, {4, 4}, 0.0));  // outside the view region
}

TEST(Game, GreedyLuaCapturesAndIsReproducible) {
  ScriptSetup s;
  s.policy_file = kLua + "greedy.lua";
  auto make = script_factory(s);
  auto d1 = make(), d2 = make();
  GameConfig c;
  Game g(c);
  for (std::uint64_t k = 0; k < 10; ++k) {
    const Outcome a = g.run(*d1, ScenarioStream(2, k), 500);
    const Outcome b = g.run(*d2, ScenarioStream(2, k), 500);
    EXPECT_TRUE(a.captured);
    EXPECT_EQ(a.steps, b.steps);
  }
}

// An operator's reward script changes where the pursuers go: with the protect-area reward
// (top-left 4x4 weighted up to 5x) greedy pursuers spend measurably more steps there.
TEST(Game, RewardScriptChangesBehaviour) {
  GameConfig c;
  c.grid = 12;
  // A 5x5 view: the 4x4 area is seen from near it only. The default 9x9 sees it from mid-grid,
  // so the pursuers need not go there (1.35x there, too near the bar).
  c.view = 2;
  Game g(c);
  auto steps_in_area = [&](const std::string& reward) {
    ScriptSetup s;
    s.policy_file = kLua + "greedy.lua";
    s.reward_file = reward;
    auto d = script_factory(s)();
    int inside = 0, total = 0;
    for (std::uint64_t k = 0; k < 40; ++k) {
      Trace t;
      g.run(*d, ScenarioStream(4, k), 60, &t);
      for (std::size_t i = 1; i < t.pursuers.size(); ++i)
        for (const Cell p : t.pursuers[i]) {
          ++total;
          inside += p.x <= 4 && p.y <= 4;
        }
    }
    return static_cast<double>(inside) / total;
  };
  const double plain = steps_in_area(""),
               weighted = steps_in_area(kLua + "reward_protect_area.lua");
  EXPECT_GT(weighted, plain * 1.3) << "plain " << plain << " weighted " << weighted;
}

// The prior script shapes the initial map, and the evader's start is drawn from it.
TEST(Game, PriorScriptShapesTheStart) {
  ScriptSetup s;
  s.policy_file = kLua + "greedy.lua";
  s.prior_file = kLua + "prior_last_seen.lua";  // within 2 of (8,3) with 0.6
  const std::vector<double> prior = script_prior(s, 10);
  ASSERT_EQ(prior.size(), 100u);
  GameConfig c;
  Game g(c, prior);
  Fixed stay(Action::kStay);
  int near = 0;
  const int runs = 400;
  for (int k = 0; k < runs; ++k) {
    Trace t;
    g.run(stay, ScenarioStream(8, static_cast<std::uint64_t>(k)), 1, &t);
    const Cell e = t.evader[0];
    near += (e.x - 8) * (e.x - 8) + (e.y - 3) * (e.y - 3) <= 4;
  }
  EXPECT_NEAR(static_cast<double>(near) / runs, 0.6, 0.08);  // uniform would give 0.13
}

}  // namespace
}  // namespace fms::peg
