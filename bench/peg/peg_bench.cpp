// The planner's hot paths on the 20x20 game of Table 1 (the defaults: view 3, two pursuers):
//   BM_MapUpdate      one Bayes step (measurement + prediction): items/s = map updates/s
//   BM_Features       the features of all nine actions for one pursuer, T = 5
//   BM_Decision/lua   one decision of lua/greedy.lua or lua/boltzmann.lua through the sandbox
//   BM_Game           whole games of lua/boltzmann.lua: items/s = decisions/s
#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "peg/script_policy.h"

namespace {

using namespace fms::peg;

GameConfig game20() {
  GameConfig c;
  c.grid = 20;
  return c;
}

void BM_MapUpdate(benchmark::State& state) {
  const GameConfig c = game20();
  EvaderMap m(c);
  const std::vector<Cell> p{{5, 5}, {15, 12}};
  const std::vector<std::uint8_t> z(2 * 400, 0);
  for (auto _ : state) {
    m.update(p, z);
    benchmark::DoNotOptimize(m.predicted().data());
    if (m.posterior()[0] < 1e-200) m.reset();
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_MapUpdate);

void BM_Features(benchmark::State& state) {
  const GameConfig c = game20();
  EvaderMap m(c);
  const std::vector<Cell> p{{5, 5}, {15, 12}};
  m.update(p, std::vector<std::uint8_t>(800, 0));
  Forecast fc;
  PlannerView v;
  v.width = v.height = 20;
  v.belief = m.predicted();
  v.pursuers = p;
  v.visibility_radius = c.view;
  v.visibility_shape = VisibilityShape::kSquare;
  v.forecast = &fc;
  FeatureSettings s;
  for (auto _ : state) {
    fc.reset(20, 0.2, m.predicted());  // a new step: the forecast is recomputed
    benchmark::DoNotOptimize(features(v, s));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Features);

void BM_Decision(benchmark::State& state, const char* file) {
  ScriptSetup s;
  s.policy_file = std::string(FMS_SOURCE_DIR) + "/lua/" + file;
  auto d = script_factory(s)();
  const GameConfig c = game20();
  EvaderMap m(c);
  const std::vector<Cell> p{{5, 5}, {15, 12}};
  m.update(p, std::vector<std::uint8_t>(800, 0));
  Forecast fc;
  PlannerView v;
  v.width = v.height = 20;
  v.belief = m.predicted();
  v.pursuers = p;
  v.visibility_radius = c.view;
  v.visibility_shape = VisibilityShape::kSquare;
  v.forecast = &fc;
  double x = 0.5;
  const Uniform01 u = [&x] { return x; };
  for (auto _ : state) {
    fc.reset(20, 0.2, m.predicted());
    benchmark::DoNotOptimize(d->decide(v, u));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK_CAPTURE(BM_Decision, greedy, "greedy.lua");
BENCHMARK_CAPTURE(BM_Decision, boltzmann, "boltzmann.lua");

void BM_Game(benchmark::State& state) {
  ScriptSetup s;
  s.policy_file = std::string(FMS_SOURCE_DIR) + "/lua/boltzmann.lua";
  auto d = script_factory(s)();
  Game g(game20());
  std::uint64_t k = 0, decisions = 0;
  for (auto _ : state)
    decisions += 2 * static_cast<std::uint64_t>(g.run(*d, ScenarioStream(1, k++), 41).steps);
  state.SetItemsProcessed(static_cast<std::int64_t>(decisions));
}
BENCHMARK(BM_Game);

}  // namespace

BENCHMARK_MAIN();
