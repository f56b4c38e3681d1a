// PEGASUS determinism to the last bit: the same seed gives the same value, 1 thread equals 2.
// (1 rank equals 2 is the peg_search_ranks CTest test, under mpirun.)
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>
#include <vector>

#include "peg/script_policy.h"

namespace fms::peg {
namespace {

DeciderFactory boltzmann() {
  ScriptSetup s;
  s.policy_file = std::string(FMS_SOURCE_DIR) + "/lua/boltzmann.lua";
  return script_factory(s);
}

bool same(const Totals& a, const Totals& b) {
  return a.runs == b.runs && a.captured == b.captured && a.sum == b.sum && a.sum_sq == b.sum_sq &&
         a.max == b.max && a.first_sight_sum == b.first_sight_sum;
}

TEST(Evaluator, SameSeedSameTotalsAndThreadsDoNotMatter) {
  GameConfig c;
  c.grid = 8;
  const ParamSet theta{{"beta", 30.0}, {"alpha2", 0.2}, {"alpha5", 0.5}};
  Evaluator one(c, boltzmann(), 1), two(c, boltzmann(), 2);
  const Totals a = one.run(theta, 11, 0, 40, 25);
  const Totals b = one.run(theta, 11, 0, 40, 25);
  const Totals t = two.run(theta, 11, 0, 40, 25);
  EXPECT_TRUE(same(a, b));
  EXPECT_TRUE(same(a, t));
  EXPECT_EQ(a.runs, 40);
  const Totals other = one.run(theta, 12, 0, 40, 25);
  EXPECT_FALSE(same(a, other));  // a different seed is a different sample
}

TEST(Search, OneThreadEqualsTwo) {
  GameConfig c;
  c.grid = 6;
  SearchSettings s;
  s.samples = 16;
  s.horizon = 10;
  s.max_evals = 12;
  s.seed = 5;
  s.heldout_runs = 8;
  s.heldout_cap = 100;
  Evaluator one(c, boltzmann(), 1), two(c, boltzmann(), 2);
  const SearchResult a = pegasus_search(one, s, nullptr);
  const SearchResult b = pegasus_search(two, s, nullptr);
  const SearchResult again = pegasus_search(one, s, nullptr);
  EXPECT_EQ(a.evals, 12);
  EXPECT_EQ(a.value, b.value);
  EXPECT_EQ(a.theta, b.theta);
  EXPECT_EQ(a.value, again.value);
  EXPECT_EQ(a.theta, again.theta);
  EXPECT_TRUE(same(a.heldout, b.heldout));
  EXPECT_GT(a.value, 0.0);
  EXPECT_LE(a.value, s.horizon + 1.0);
  EXPECT_EQ(a.theta.at("alpha3"), 1.0);
  EXPECT_EQ(a.theta.at("T"), 5.0);
}

// A warm start is the first point the search plays, so the best is never worse than it.
TEST(Search, StartPointIsPlayedFirstAndBadStartsAreRejected) {
  GameConfig c;
  c.grid = 6;
  SearchSettings s;
  s.samples = 16;
  s.horizon = 10;
  s.max_evals = 6;
  s.seed = 5;
  s.heldout_runs = 4;
  s.start = {{"alpha1", 1.0}, {"alpha2", 0.3}, {"alpha4", 0.0}, {"alpha5", 0.5}, {"alpha6", 0.0},
             {"beta", 50.0},  {"gamma2", 0.6}, {"gamma3", 0.4}, {"alpha3", 1.0}, {"T", 5.0}};
  std::vector<double> seen;
  s.progress = [&](int, double best, double) { seen.push_back(best); };
  Evaluator ev(c, boltzmann(), 1);
  const Totals at_start = ev.run(s.start, s.seed, 0, s.samples, s.horizon + 1);
  const SearchResult r = pegasus_search(ev, s, nullptr);
  ASSERT_FALSE(seen.empty());
  EXPECT_EQ(seen.front(), at_start.mean());
  EXPECT_LE(r.value, at_start.mean());
  SearchSettings bad = s;
  bad.start["alpha3"] = 2.0;
  EXPECT_THROW(pegasus_search(ev, bad, nullptr), std::invalid_argument);
  bad = s;
  bad.start["alpha7"] = 1.0;
  EXPECT_THROW(pegasus_search(ev, bad, nullptr), std::invalid_argument);
  bad = s;
  bad.start["T"] = 3.0;
  EXPECT_THROW(pegasus_search(ev, bad, nullptr), std::invalid_argument);
}

}  // namespace
}  // namespace fms::peg
