// Lua host benchmarks (Google Benchmark; --benchmark_format=json for machine output).
//   BM_LuaCallFloor       lua_pcall of an empty Lua function through the raw C API: what any
//                         host pays, for comparison
//   BM_Act*               Policy::act / PolicySlot::act for a trivial policy: the host's overhead
//                         per decision (target <= 2 us)
//   BM_Helper/<name>      one ctx helper called 1000 times from a Lua loop; ns_per_call includes
//                         the loop, compare with BM_Helper/lua_function and BM_Helper/empty_loop
//   BM_PolicyAct/<file>   the example policies on the paper's 20x20 grid
#include <benchmark/benchmark.h>

#include <lua.hpp>
#include <string>
#include <vector>

#include "script/script_host.h"

namespace fs = fms::script;

namespace {

struct World {
  std::vector<double> belief;
  std::vector<fs::Cell> pursuers{{3, 3}, {15, 12}};
  int size;
  explicit World(int n) : belief(static_cast<std::size_t>(n * n)), size(n) {
    double sum = 0.0;
    for (std::size_t i = 0; i < belief.size(); ++i)
      sum += belief[i] = 1.0 + static_cast<double>(i % 7);
    for (double& b : belief) b /= sum;
  }
  fs::PlannerView view() const {
    fs::PlannerView v;
    v.width = v.height = size;
    v.belief = belief;
    v.pursuers = pursuers;
    return v;
  }
};

void BM_LuaCallFloor(benchmark::State& state) {
  lua_State* L = luaL_newstate();
  luaL_dostring(L, "function f(ctx) return 0 end");
  lua_getglobal(L, "f");
  const int ref = luaL_ref(L, LUA_REGISTRYINDEX);
  for (auto _ : state) {
    lua_rawgeti(L, LUA_REGISTRYINDEX, ref);
    lua_pushnil(L);
    lua_pcall(L, 1, 1, 0);
    benchmark::DoNotOptimize(lua_tointeger(L, -1));
    lua_settop(L, 0);
  }
  lua_close(L);
}
BENCHMARK(BM_LuaCallFloor);

const char* kTrivial = "return {name='trivial', act=function(ctx) return 0 end}";

void BM_ActTrivialPolicy(benchmark::State& state) {
  auto p = fs::Policy::load(fs::Source{"trivial.lua", kTrivial}).value();
  const World w(20);
  const fs::PlannerView v = w.view();
  const fs::Uniform01 u = fs::probe_uniform();
  for (auto _ : state) benchmark::DoNotOptimize(p->act(v, u));
}
BENCHMARK(BM_ActTrivialPolicy);

void BM_ActTrivialSlot(benchmark::State& state) {
  fs::PolicySlot slot;
  slot.swap(fs::Source{"trivial.lua", kTrivial}).value();
  const World w(20);
  const fs::PlannerView v = w.view();
  const fs::Uniform01 u = fs::probe_uniform();
  for (auto _ : state) benchmark::DoNotOptimize(slot.act(v, u));
}
BENCHMARK(BM_ActTrivialSlot);

void BM_ActTrivialDistribution(benchmark::State& state) {
  auto p =
      fs::Policy::load(
          fs::Source{
              "dist.lua",
              "local d = {N = 1, E = 2, S = 3}\nreturn {name='d', act=function(ctx) return d end}"})
          .value();
  const World w(20);
  const fs::PlannerView v = w.view();
  const fs::Uniform01 u = fs::probe_uniform();
  for (auto _ : state) benchmark::DoNotOptimize(p->act(v, u));
}
BENCHMARK(BM_ActTrivialDistribution);

struct HelperCase {
  const char* name;
  const char* setup;  // binds `f` to what the loop calls
  const char* call;
};

const HelperCase kHelpers[] = {
    {"empty_loop", "", "local v = i"},
    {"lua_function", "local f = function(x, y) return x end", "local v = f(3, 4)"},
    {"belief", "local f = ctx.belief", "local v = f(3, 4)"},
    {"value", "local f = ctx.value", "local v = f(3, 4)"},
    {"ctx_field_lookup", "", "local v = ctx.belief"},
    {"mass_rect_3x3", "local f = ctx.mass_rect", "local v = f(2, 2, 4, 4)"},
    {"mass_rect_20x20", "local f = ctx.mass_rect", "local v = f(1, 1, 20, 20)"},
    {"mass_disc_r2", "local f = ctx.mass_disc", "local v = f(5, 5, 2)"},
    {"visible_mass", "local f = ctx.visible_mass", "local v = f(5, 5)"},
    {"visible_cells", "local f = ctx.visible_cells", "local v = f(5, 5)"},
    {"frontier_mass", "local f = ctx.frontier_mass", "local v = f(5, 5, 6, 6)"},
    {"heading_mass_20x20", "local f = ctx.heading_mass", "local v = f(5, 5, 2, 0.8)"},
    {"dist", "local f = ctx.dist", "local v = f(1, 1, 7, 9)"},
    {"euclid", "local f = ctx.euclid", "local v = f(1, 1, 7, 9)"},
    {"pursuer", "local f = ctx.pursuer", "local x, y = f(2)"},
    {"move", "local f = ctx.move", "local x, y = f(5, 5, 2)"},
    {"random", "local f = ctx.random", "local v = f()"},
    {"best_cell_20x20", "local f = ctx.best_cell", "local x, y, p = f()"},
};

void BM_Helper(benchmark::State& state, const HelperCase& h) {
  const std::string text = std::string("return {name='h', act=function(ctx)\n") + h.setup +
                           "\nfor i = 1, 1000 do " + h.call + " end\nreturn 0 end}";
  auto p = fs::Policy::load(fs::Source{"helper.lua", text}).value();
  const World w(20);
  const fs::PlannerView v = w.view();
  const fs::Uniform01 u = fs::probe_uniform();
  for (auto _ : state) benchmark::DoNotOptimize(p->act(v, u));
  // Seconds per helper call (printed with an SI prefix, e.g. 45n = 45 ns).
  state.counters["per_call"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * 1000.0,
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void BM_PolicyAct(benchmark::State& state, const char* file) {
  auto p = fs::Policy::load(fs::read_source(std::string(FMS_SOURCE_DIR) + "/lua/" + file).value())
               .value();
  const World w(20);
  const fs::PlannerView v = w.view();
  const fs::Uniform01 u = fs::probe_uniform();
  for (auto _ : state) benchmark::DoNotOptimize(p->act(v, u));
  state.counters["instructions_below"] =
      static_cast<double>((p->stats().last_call_instructions + 1) * fs::kInstructionGranularity);
}

void BM_SwapValidated(benchmark::State& state) {
  fs::PolicySlot slot;
  const fs::Source greedy =
      fs::read_source(std::string(FMS_SOURCE_DIR) + "/lua/greedy.lua").value();
  for (auto _ : state) slot.swap(greedy).value();
}
BENCHMARK(BM_SwapValidated)->Unit(benchmark::kMicrosecond);

const int kRegistered = [] {
  for (const HelperCase& h : kHelpers)
    benchmark::RegisterBenchmark((std::string("BM_Helper/") + h.name).c_str(), BM_Helper, h);
  for (const char* f : {"greedy.lua", "boltzmann.lua"})
    benchmark::RegisterBenchmark((std::string("BM_PolicyAct/") + f).c_str(), BM_PolicyAct, f)
        ->Unit(benchmark::kMicrosecond);
  return 0;
}();

}  // namespace

BENCHMARK_MAIN();
