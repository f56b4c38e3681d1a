// The host's API: planner-view helpers, policy results, params, errors, reward and prior
// scripts, the example scripts in lua/, determinism for a fixed random stream.
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <string>

#include "test_util.h"

namespace fms::script {
namespace {

using test::expect_script_error;
using test::Grid;
using test::src;
using K = ScriptError::Kind;

TEST(PlannerView, GeometryHelpers) {
  Grid g(5, 4);
  const PlannerView v = g.view();
  EXPECT_EQ(chebyshev({1, 1}, {4, 3}), 3);
  EXPECT_DOUBLE_EQ(euclidean({1, 1}, {4, 5}), 5.0);
  EXPECT_EQ(move_clamped(v, {1, 1}, Action::kN), (Cell{1, 1}));   // north edge: stays
  EXPECT_EQ(move_clamped(v, {1, 1}, Action::kSE), (Cell{2, 2}));  // rows grow south
  EXPECT_EQ(step({3, 3}, Action::kNW), (Cell{2, 2}));
  EXPECT_NEAR(mass_rect(v, {5, 4}, {4, 3}), 4.0 / 20, 1e-12);      // corners in any order
  EXPECT_NEAR(mass_rect(v, {-10, -10}, {100, 100}), 1.0, 1e-12);   // clipped
  EXPECT_NEAR(mass_disc(v, {3, 2}, 1.0), 5.0 / 20, 1e-12);         // a plus shape
  EXPECT_NEAR(visible_mass(v, {3, 2}), 9.0 / 20, 1e-12);           // radius 1.5: 3x3
  EXPECT_NEAR(frontier_mass(v, {3, 2}, {4, 2}), 3.0 / 20, 1e-12);  // one new column
  EXPECT_NEAR(frontier_mass(v, {3, 2}, {4, 3}), 5.0 / 20, 1e-12);  // an L of five cells
  EXPECT_DOUBLE_EQ(frontier_mass(v, {3, 2}, {3, 2}), 0.0);
  PlannerView square = v;
  square.visibility_shape = VisibilityShape::kSquare;
  square.visibility_radius = 2.0;
  EXPECT_NEAR(visible_mass(square, {1, 1}), 9.0 / 20, 1e-12);
  EXPECT_TRUE(visible_from(square, {1, 1}, {3, 3}));
  EXPECT_FALSE(visible_from(v, {1, 1}, {3, 3}));
  EXPECT_DOUBLE_EQ(belief_at(v, {0, 1}), 0.0);
  EXPECT_DOUBLE_EQ(weight_at(v, {2, 2}), 1.0);
  EXPECT_EQ(action_from_name("SW"), Action::kSW);
  EXPECT_EQ(action_name(Action::kNE), "NE");
  EXPECT_FALSE(action_from_name("north").has_value());
}

TEST(PlannerView, HeadingMassIsThePapersF3) {
  Grid g(5, 5);
  const PlannerView v = g.view();
  // R({3,3}, N) = (3,2) at d = 0 from next = (3,2); (4,2), (2,1), (3,1), (4,1) at d = 1; (5,1)
  // at d = 2: the NE ray is in R(., N), the NW ray ((2,2), (1,1)) is not. So (1 + 0.5 * 4/4 +
  // 0.25 * 1/1) / 25 = 0.07 (features_test.cpp: F3OfTheCaseWorkedByHandIsPointZeroSeven).
  EXPECT_NEAR(heading_mass(v, {3, 3}, Action::kN, 0.5), (1.0 + 0.5 + 0.25) / 25, 1e-15);
  EXPECT_DOUBLE_EQ(heading_mass(v, {3, 3}, Action::kStay, 0.5), 0.0);
  EXPECT_DOUBLE_EQ(heading_mass(v, {3, 1}, Action::kN, 0.5), 0.0);  // nothing north of row 1
}

// The C++ helper against a plain Lua transcription of the same sum, on a non-uniform map: the
// quadrant ahead of a, -45 < angle <= 45 degrees clockwise (cross = ux vy - uy vx, y south).
TEST(PlannerView, HeadingMassMatchesALuaReference) {
  Grid g(9, 7);
  double sum = 0.0;
  for (std::size_t i = 0; i < g.belief.size(); ++i)
    sum += g.belief[i] = 1.0 + static_cast<double>((i * 7) % 11);
  for (double& b : g.belief) b /= sum;
  g.pursuers = {{4, 3}};
  auto p = Policy::load(src(R"(
    local DX = { [0] = 0, 0, 1, 1, 1, 0, -1, -1, -1 }
    local DY = { [0] = 0, -1, -1, 0, 1, 1, 1, 0, -1 }
    local function f3(ctx, x, y, a, gamma)
      if a == 0 then return 0 end
      local nx, ny = ctx.move(x, y, a)
      local ux, uy = DX[a], DY[a]
      local m, n = {}, {}
      for cy = 1, ctx.height do for cx = 1, ctx.width do
        local vx, vy = cx - x, cy - y
        local dot, cross = vx * ux + vy * uy, ux * vy - uy * vx
        if dot > 0 and -dot < cross and cross <= dot then
          local d = ctx.dist(nx, ny, cx, cy)
          m[d] = (m[d] or 0) + ctx.belief(cx, cy); n[d] = (n[d] or 0) + 1
        end
      end end
      local s = 0
      for d, md in pairs(m) do s = s + gamma ^ d / n[d] * md end
      return s
    end
    return { name = 'ref', act = function(ctx)
      for _, at in ipairs({ {4, 3}, {1, 1}, {9, 7}, {-3, 20} }) do
        for a = 0, 8 do
          local want, got = f3(ctx, at[1], at[2], a, 0.7), ctx.heading_mass(at[1], at[2], a, 0.7)
          assert(math.abs(want - got) < 1e-12, 'action ' .. a .. ': ' .. want .. ' vs ' .. got)
        end
      end
      return 0 end })"))
               .value();
  EXPECT_NO_THROW(p->act(g.view(), probe_uniform()));
}

// A cell far off the grid is a valid question (the quadrant holds the grid's cells seen from
// there); it wrote past the distance bins and crashed the host before (fms policy check on
// such a policy: segmentation fault).
TEST(PlannerView, HeadingMassFromFarOffTheGrid) {
  Grid g(10, 10);
  const PlannerView v = g.view();
  // gamma 1: the grid is ahead of NW, each distance's mean belief counted once (10 distances).
  const double far = heading_mass(v, {100000, 100000}, Action::kNW, 1.0);
  EXPECT_GT(far, 0.0);
  EXPECT_LE(far, 10.0 * 0.01 + 1e-12);
  EXPECT_DOUBLE_EQ(heading_mass(v, {100000, 100000}, Action::kNW, 0.5), 0.0);  // 0.5^99990
  EXPECT_DOUBLE_EQ(heading_mass(v, {100000, 100000}, Action::kSE, 1.0), 0.0);  // nothing ahead
  auto p = Policy::load(src(R"(
    return { name = 'far', act = function(ctx)
      local v = ctx.heading_mass(1 << 29, 1 << 29, 'NW', 0.5)
      assert(v >= 0 and v < 1, tostring(v))
      return 0 end })"))
               .value();
  EXPECT_NO_THROW(p->act(v, probe_uniform()));
}

TEST(PlannerView, ValidateRejectsInconsistentViews) {
  Grid g(3, 3);
  PlannerView v = g.view();
  v.acting_pursuer = 1;
  EXPECT_THROW(validate(v), std::invalid_argument);
  v = g.view();
  v.belief = v.belief.subspan(1);
  EXPECT_THROW(validate(v), std::invalid_argument);
  g.pursuers = {{4, 1}};
  EXPECT_THROW(validate(g.view()), std::invalid_argument);
}

TEST(Policy, ReturnsActionsAsIntegersNamesOrDistributions) {
  auto uniform = probe_uniform();
  EXPECT_EQ(Policy::load(src("return {name='a', act=function() return 3 end}"))
                .value()
                ->act(probe_view(), uniform)
                .action,
            Action::kE);
  EXPECT_EQ(Policy::load(src("return {name='a', act=function() return 'NW' end}"))
                .value()
                ->act(probe_view(), uniform)
                .action,
            Action::kNW);
  auto p =
      Policy::load(src("return {name='d', act=function() return {[fms.STAY]=1, E=3} end}")).value();
  double u = 0.2;
  Uniform01 fixed = [&u] { return u; };
  Decision d = p->act(probe_view(), fixed);
  EXPECT_TRUE(d.sampled);
  EXPECT_DOUBLE_EQ(d.distribution[0], 0.25);
  EXPECT_DOUBLE_EQ(d.distribution[3], 0.75);
  EXPECT_EQ(d.action, Action::kStay);  // u < 0.25
  u = 0.25;
  EXPECT_EQ(p->act(probe_view(), fixed).action, Action::kE);
  u = 0.999999;
  EXPECT_EQ(p->act(probe_view(), fixed).action, Action::kE);
}

TEST(Policy, RejectsBadResultsWithTheActLine) {
  auto uniform = probe_uniform();
  const char* bad[] = {
      "return {name='b',\n act=function() return 9 end}",
      "return {name='b',\n act=function() return 'UP' end}",
      "return {name='b',\n act=function() return nil end}",
      "return {name='b',\n act=function() return {N=-1} end}",
      "return {name='b',\n act=function() return {N=0} end}",
      "return {name='b',\n act=function() return {N=1, [1]=1} end}",
      "return {name='b',\n act=function() return {foo=1} end}",
      "return {name='b',\n act=function() return {N=0/0} end}",
  };
  for (const char* text : bad) {
    auto p = Policy::load(src(text)).value();
    const ScriptError e = expect_script_error([&] { p->act(probe_view(), uniform); }, K::kRuntime,
                                              "t.lua:2: act returned");
    EXPECT_EQ(e.line(), 2);
    EXPECT_FALSE(p->disabled());  // an ordinary error only fails the call
  }
}

TEST(Policy, ContextFieldsAndHelpers) {
  Grid g(6, 5);
  g.pursuers = {{2, 3}, {6, 5}};
  g.weights.assign(30, 2.0);
  g.concentrate({5, 2});
  const char* text = R"(
    return { name = 'probe', params = { k = 7 },
      act = function(ctx)
        assert(ctx.width == 6 and ctx.height == 5, 'size')
        assert(ctx.t == 11 and ctx.me == 2 and ctx.n_pursuers == 2, 'scalars')
        assert(ctx.radius == 1.5 and ctx.params.k == 7, 'radius/params')
        local x, y = ctx.pursuer(ctx.me)
        assert(x == 6 and y == 5, 'pursuer')
        assert(ctx.belief(5, 2) == 1 and ctx.value(5, 2) == 2 and ctx.weight(1, 1) == 2, 'cell')
        assert(ctx.mass_rect(4, 1, 6, 3) == 1 and ctx.mass_disc(1, 1, 2) == 0, 'mass')
        assert(ctx.visible_mass(6, 3) == 1 and ctx.visible(6, 3, 5, 2), 'visibility')
        assert(ctx.frontier_mass(6, 5, 6, 3) == 1 and ctx.frontier_mass(6, 3, 6, 2) == 0, 'frontier')
        assert(#ctx.visible_cells(1, 1) == 4, 'visible cells at a corner')
        assert(ctx.dist(1, 1, 4, 3) == 3 and ctx.euclid(1, 1, 4, 5) == 5, 'dist')
        local bx, by, bp = ctx.best_cell()
        assert(bx == 5 and by == 2 and bp == 1, 'best cell')
        local mx, my = ctx.move(6, 5, fms.SE)
        assert(mx == 6 and my == 5 and ctx.inside(6, 5) and not ctx.inside(7, 5), 'move')
        local u = ctx.random()
        assert(u >= 0 and u < 1, 'random')
        assert(fms.ACTIONS[fms.NE + 1] == 'NE', 'names')
        return fms.N
      end }
  )";
  auto p = Policy::load(src(text)).value();
  const PlannerView v = g.view(1, 11);
  EXPECT_EQ(p->act(v, probe_uniform()).action, Action::kN);
}

TEST(Policy, HelperArgumentErrorsArePositioned) {
  auto p = Policy::load(src("return {name='h', act=function(ctx)\n return ctx.belief('x', 1) end}"))
               .value();
  expect_script_error([&] { p->act(probe_view(), probe_uniform()); }, K::kRuntime,
                      "t.lua:2: bad argument #1 to 'belief'");
  auto q =
      Policy::load(src("return {name='h', act=function(ctx)\n return ctx.pursuer(3) end}")).value();
  expect_script_error([&] { q->act(probe_view(), probe_uniform()); }, K::kRuntime,
                      "ctx.pursuer: index 3 out of range 1..2");
}

TEST(Policy, LoadErrorsNameTheFileAndLine) {
  ScriptError e = expect_script_error(
      [] { return Policy::load(src("return {\n name='x',\n act = function(\n")); }, K::kSyntax,
      "t.lua:");
  EXPECT_GT(e.line(), 0);
  e = expect_script_error([] { return Policy::load(src("local x = 1\nreturn 42\n\n")); }, K::kApi,
                          "must return a table (it returned number)");
  EXPECT_EQ(e.line(), 2);  // the last non-blank line
  expect_script_error([] { return Policy::load(src("return {act=function() end}")); }, K::kApi,
                      "needs a non-empty string 'name'");
  // The table's fields are read raw: metamethods cannot feed the host.
  expect_script_error(
      [] {
        return Policy::load(
            src("return setmetatable({act=print}, {__index=function(t, k)"
                " return k == 'name' and string.rep('n', 64) or nil end})"));
      },
      K::kApi, "needs a non-empty string 'name'");
  expect_script_error([] { return Policy::load(src("return {name='n'}")); }, K::kApi,
                      "needs a function 'act' (it is nil)");
  expect_script_error([] { return Policy::load(src("return {name='n', act=print, init=3}")); },
                      K::kApi, "'init' must be a function");
  expect_script_error(
      [] { return Policy::load(src("return {name='n', act=print, params={x={}}}")); }, K::kApi,
      "params.x must be a number, boolean or string");
  e = expect_script_error(
      [] { return Policy::load(src("local a = nil\nlocal b = a.field\n", "dir/f.lua")); },
      K::kRuntime, "script 'f.lua': f.lua:2: attempt to index a nil value");
  EXPECT_EQ(e.location(), "f.lua:2: attempt to index a nil value (local 'a')");
}

TEST(Policy, ReadSourceSaysWhyAFileCannotBeRead) {
  // Before io::read_file a directory read as an empty script and a missing file said only
  // "cannot open PATH".
  const std::string dir = ::testing::TempDir();
  const Result<Source> directory = read_source(dir);
  ASSERT_FALSE(directory) << "a directory was read";
  EXPECT_EQ(directory.error().text(), "cannot read " + dir + ": Is a directory");
  EXPECT_TRUE(directory.error().io());
  const Result<Source> missing = read_source("/nonexistent/p.lua");
  ASSERT_FALSE(missing) << "a missing file was read";
  EXPECT_EQ(missing.error().text(), "cannot read /nonexistent/p.lua: No such file or directory");
}

TEST(Policy, InitRunsBeforeTheFirstActAndErrorsAreReported) {
  auto p = Policy::load(src(R"(
    local started
    return { name = 'i', init = function(ctx) started = ctx.t end,
             act = function(ctx) return started == 4 and 'N' or 'S' end })"))
               .value();
  Grid g(3, 3);
  EXPECT_EQ(p->act(g.view(0, 4), probe_uniform()).action, Action::kN);
  EXPECT_EQ(p->act(g.view(0, 5), probe_uniform()).action, Action::kN);  // init ran once
  p->reset();
  EXPECT_EQ(p->act(g.view(0, 5), probe_uniform()).action, Action::kS);
  auto q = Policy::load(src("return {name='i', init=function() error('no map') end, act=print}"))
               .value();
  expect_script_error([&] { q->act(probe_view(), probe_uniform()); }, K::kRuntime,
                      "t.lua:1: no map");
}

TEST(Policy, ParamsAreOverriddenOnlyWhenDeclaredWithTheSameType) {
  const auto text =
      src("return {name='p', params={beta=2, on=true, tag='a'}, act=function(ctx)"
          " return ctx.params.beta > 5 and 'E' or 'W' end}");
  EXPECT_EQ(Policy::load(text).value()->act(probe_view(), probe_uniform()).action, Action::kW);
  auto p =
      Policy::load(text, parse_params_json(R"({"beta": 7.5, "on": false, "tag": "b"})").value())
          .value();
  EXPECT_EQ(p->act(probe_view(), probe_uniform()).action, Action::kE);
  EXPECT_EQ(std::get<double>(p->params().at("beta")), 7.5);
  EXPECT_EQ(std::get<bool>(p->params().at("on")), false);
  EXPECT_EQ(std::get<std::string>(p->params().at("tag")), "b");
  expect_script_error(
      [&] { return Policy::load(text, parse_params_json(R"({"gamma": 1})").value()); }, K::kApi,
      "declares no parameter 'gamma'");
  expect_script_error(
      [&] { return Policy::load(text, parse_params_json(R"({"beta": "hot"})").value()); }, K::kApi,
      "'beta' must be a number");
  EXPECT_FALSE(parse_params_json("[1, 2]"));
  EXPECT_FALSE(parse_params_json(R"({"a": [1]})"));
  EXPECT_FALSE(parse_params_json("{"));
}

TEST(Params, ASearchFileIsAParameterFile) {
  // What fms peg search --out writes: the params under "params", the rest about the search.
  const Params p =
      parse_params_json(
          R"({"game": {"grid": 10}, "params": {"beta": 2.5, "T": 3}, "value": 4.1, "policy": "b"})")
          .value();
  ASSERT_EQ(p.size(), 2u);
  EXPECT_EQ(std::get<double>(p.at("beta")), 2.5);
  EXPECT_EQ(std::get<double>(p.at("T")), 3.0);
  EXPECT_EQ(parse_params_json(R"({"beta": 1, "name": "x"})").value().size(), 2u);  // the plain form
  EXPECT_FALSE(parse_params_json(R"({"params": {"bad": [1]}})"));
  EXPECT_FALSE(parse_params_json(R"({"game": {"grid": 10}})"));
}

TEST(Policy, VclGoesThroughTheHostHandler) {
  const auto text =
      src("return {name='v', act=function(ctx)\n fms.vcl(ctx.t == 0 and "
          "'Hover (0,0,-5) abs 2 sec' or 'Jump') return 0 end}");
  auto unlinked = Policy::load(text).value();
  expect_script_error([&] { unlinked->act(probe_view(), probe_uniform()); }, K::kRuntime,
                      "t.lua:2: fms.vcl: no vehicle link in this context");
  std::vector<std::string> sent;
  HostHooks hooks;
  hooks.vcl = [&sent](std::string_view text_in) {
    if (text_in.rfind("Hover", 0) != 0)
      throw std::runtime_error("1:1: error: unknown command 'Jump'");
    sent.emplace_back(text_in);
  };
  auto linked = Policy::load(text, {}, {}, hooks).value();
  EXPECT_EQ(linked->act(probe_view(), probe_uniform()).action, Action::kStay);
  ASSERT_EQ(sent.size(), 1u);
  EXPECT_EQ(sent[0], "Hover (0,0,-5) abs 2 sec");
  Grid g(3, 3);
  expect_script_error([&] { linked->act(g.view(0, 1), probe_uniform()); }, K::kRuntime,
                      "t.lua:2: fms.vcl: 1:1: error: unknown command 'Jump'");
}

TEST(Policy, PrintAndLogGoToTheSink) {
  std::vector<std::string> lines;
  HostHooks hooks;
  hooks.log = [&lines](std::string_view s) { lines.emplace_back(s); };
  auto p = Policy::load(src("print('loaded', 1, nil)\nreturn {name='l', act=function(ctx)"
                            " fms.log('t=' .. ctx.t) return 0 end}"),
                        {}, {}, hooks)
               .value();
  p->act(probe_view(), probe_uniform());
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(lines[0], "loaded\t1\tnil");
  EXPECT_EQ(lines[1], "t=0");
}

TEST(Examples, GreedyHeadsForTheMass) {
  // Stochastic greedy: Boltzmann over the next view mass; a large beta makes it near argmax.
  auto p =
      Policy::load(test::lua_file("greedy.lua"), parse_params_json(R"({"beta": 1000})").value())
          .value();
  EXPECT_EQ(p->name(), "greedy");
  Grid g(10, 10);
  g.pursuers = {{5, 5}};
  g.concentrate({7, 5});
  g.belief[5 * 10 + 6] = 1.0;  // and (7, 6): E and SE see both, an even draw between them
  const Decision tie = p->act(g.view(), probe_uniform());
  EXPECT_TRUE(tie.sampled);
  EXPECT_NEAR(tie.distribution[static_cast<std::size_t>(Action::kE)], 0.5, 1e-9);
  EXPECT_NEAR(tie.distribution[static_cast<std::size_t>(Action::kSE)], 0.5, 1e-9);
  g.concentrate({3, 7});  // only SW brings it into view
  EXPECT_EQ(p->act(g.view(), probe_uniform()).action, Action::kSW);
  // Reward weights change its mind when it weighs them.
  g.belief.assign(100, 0.01);
  g.weights.assign(100, 1.0);
  g.pursuers = {{6, 3}};
  g.weights[static_cast<std::size_t>(0 * 10 + 7)] = 50.0;  // cell (8, 1): seen only after NE
  EXPECT_EQ(p->act(g.view(), probe_uniform()).action, Action::kNE);
  // A move off the grid is never offered: from the corner only STAY, E, SE, S have mass.
  g.weights.clear();
  g.pursuers = {{1, 1}};
  const Decision corner = p->act(g.view(), probe_uniform());
  for (Action a : {Action::kN, Action::kNE, Action::kSW, Action::kW, Action::kNW})
    EXPECT_EQ(corner.distribution[static_cast<std::size_t>(a)], 0.0);
}

// The same scenario (random stream) gives the same decisions; a different one differs.
TEST(Examples, BoltzmannIsDeterministicForAFixedStream) {
  auto run = [](std::uint64_t seed) {
    auto p =
        Policy::load(test::lua_file("boltzmann.lua"), parse_params_json(R"({"beta": 3})").value())
            .value();
    Grid g(10, 10);
    g.pursuers = {{3, 3}, {8, 8}};
    auto uniform = probe_uniform(seed);
    std::vector<int> actions;
    for (int t = 0; t < 30; ++t) {
      const Decision d = p->act(g.view(t % 2, t), uniform);
      EXPECT_TRUE(d.sampled);
      EXPECT_NEAR(std::accumulate(d.distribution.begin(), d.distribution.end(), 0.0), 1.0, 1e-12);
      actions.push_back(static_cast<int>(d.action));
      Cell& me = g.pursuers[static_cast<std::size_t>(t % 2)];
      me = move_clamped(g.view(), me, d.action);
    }
    return actions;
  };
  EXPECT_EQ(run(7), run(7));
  EXPECT_NE(run(7), run(8));
}

// docs/lua-api.md, Randomness: the ctx.random() calls act makes, in call order, then one
// draw to sample the distribution act returned, by inverse CDF in action order.
TEST(Randomness, DrawOrderIsTheDocumentedOne) {
  auto p = Policy::load(src("return {name='order', act=function(ctx)\n"
                            " local a, b = ctx.random(), ctx.random()\n"
                            " assert(a == 0.25 and b == 0.75, 'act saw ' .. a .. ', ' .. b)\n"
                            " return {N = 1, S = 1} end}"))
               .value();
  auto scripted = [](std::vector<double> values, int* calls) -> Uniform01 {
    return [values, calls] { return values.at(static_cast<std::size_t>((*calls)++)); };
  };
  int calls = 0;
  Decision d = p->act(probe_view(), scripted({0.25, 0.75, 0.6}, &calls));
  EXPECT_EQ(calls, 3);
  EXPECT_TRUE(d.sampled);
  EXPECT_DOUBLE_EQ(d.distribution[static_cast<std::size_t>(Action::kN)], 0.5);
  EXPECT_DOUBLE_EQ(d.distribution[static_cast<std::size_t>(Action::kS)], 0.5);
  EXPECT_EQ(d.action, Action::kS);  // 0.6 is past N's half of the CDF
  calls = 0;
  d = p->act(probe_view(), scripted({0.25, 0.75, 0.4}, &calls));
  EXPECT_EQ(d.action, Action::kN);  // N comes first in action order
  calls = 0;
  d = p->act(probe_view(), scripted({0.25, 0.75, 0.5}, &calls));
  EXPECT_EQ(d.action, Action::kS);  // the CDF's steps are closed on the right: [0, 0.5), [0.5, 1)
  // A plain action takes no draw of its own.
  auto plain =
      Policy::load(
          src("return {name='plain', act=function(ctx) local a = ctx.random() return 'E' end}"))
          .value();
  calls = 0;
  d = plain->act(probe_view(), scripted({0.9}, &calls));
  EXPECT_EQ(calls, 1);
  EXPECT_FALSE(d.sampled);
  EXPECT_EQ(d.action, Action::kE);
}

// The shipped Boltzmann policy draws nothing itself: each decision is exactly one draw of the
// host's stream, turned into an action by the inverse CDF of the distribution, in action order.
TEST(Randomness, BoltzmannTakesOneDrawPerDecisionByInverseCdf) {
  auto p =
      Policy::load(test::lua_file("boltzmann.lua"), parse_params_json(R"({"beta": 3})").value())
          .value();
  Grid g(10, 10);
  g.pursuers = {{3, 3}, {8, 8}};
  g.concentrate({6, 2});
  for (const double u : {0.0, 0.05, 0.35, 0.5, 0.65, 0.95, 0.999}) {
    int calls = 0;
    const Uniform01 scripted = [u, &calls] {
      ++calls;
      return u;
    };
    const Decision d = p->act(g.view(), scripted);
    EXPECT_EQ(calls, 1) << u;
    ASSERT_TRUE(d.sampled);
    double cumulative = 0;
    int expected = -1;
    for (int a = 0; a < kActionCount; ++a) {
      const double pa = d.distribution[static_cast<std::size_t>(a)];
      if (pa <= 0) continue;
      expected = a;
      cumulative += pa;
      if (u < cumulative) break;
    }
    EXPECT_EQ(static_cast<int>(d.action), expected) << u;
  }
}

TEST(Examples, BoltzmannPrefersTheMassAtHighBeta) {
  auto p =
      Policy::load(test::lua_file("boltzmann.lua"), parse_params_json(R"({"beta": 200})").value())
          .value();
  Grid g(10, 10);
  g.pursuers = {{5, 5}, {1, 10}};
  g.concentrate({5, 1});
  const Decision d = p->act(g.view(), probe_uniform());
  EXPECT_EQ(d.action, Action::kN);
  EXPECT_GT(d.distribution[static_cast<std::size_t>(Action::kN)], 0.9);
}

TEST(Reward, WeightsPerCellAndTime) {
  auto r = RewardScript::load(test::lua_file("reward_protect_area.lua")).value();
  EXPECT_EQ(r->name(), "protect-area");
  std::vector<double> w0 = r->weights(6, 6, 0), w10 = r->weights(6, 6, 10);
  EXPECT_DOUBLE_EQ(w0[0], 1.0);
  EXPECT_DOUBLE_EQ(w10[0], 5.0);          // (1,1) inside, fully ramped
  EXPECT_DOUBLE_EQ(w10[3 * 6 + 3], 5.0);  // (4,4) inside
  EXPECT_DOUBLE_EQ(w10[4 * 6 + 4], 1.0);  // (5,5) outside
  auto bad = RewardScript::load(
                 src("return {name='r',\n weight=function(x) return x == 2 and -1 or 1 end}"))
                 .value();
  expect_script_error([&] { bad->weights(3, 3, 0); }, K::kRuntime,
                      "t.lua:2: weight(2, 1, 0) returned -1");
  expect_script_error([] { return RewardScript::load(src("return {name='r'}")); }, K::kApi,
                      "needs a function 'weight'");
}

TEST(Prior, RegionsGetTheirStatedProbability) {
  auto q = PriorScript::load(test::lua_file("prior_last_seen.lua")).value();
  const std::vector<double> uniform(100, 0.01);
  const std::vector<double> b = q->apply(uniform, 10, 10);
  EXPECT_NEAR(std::accumulate(b.begin(), b.end(), 0.0), 1.0, 1e-12);
  Grid g(10, 10);
  g.belief = b;
  const PlannerView v = g.view();
  EXPECT_NEAR(mass_disc(v, {8, 3}, 2), 0.6, 1e-12);
  EXPECT_NEAR(mass_rect(v, {1, 1}, {2, 10}), 0.2, 1e-12);
  // The shape of the belief inside a region is kept.
  std::vector<double> skewed(100, 0.0);
  skewed[0] = 3.0;   // (1,1), in the valley
  skewed[10] = 1.0;  // (1,2), in the valley
  const std::vector<double> s = q->apply(skewed, 10, 10);
  EXPECT_NEAR(s[0], 0.15, 1e-12);
  EXPECT_NEAR(s[10], 0.05, 1e-12);
}

TEST(Prior, RejectsOverlapsAndImpossibleStatements) {
  const std::vector<double> uniform(16, 1.0 / 16);
  auto overlap = PriorScript::load(src("return {name='q', regions=function(g)\n return {{p=0.5, "
                                       "rect={1,1,2,2}}, {p=0.1, cell={2,2}}} end}"))
                     .value();
  expect_script_error([&] { overlap->apply(uniform, 4, 4); }, K::kRuntime,
                      "t.lua:1: regions: entries 1 and 2 overlap at cell (2, 2)");
  auto too_much =
      PriorScript::load(src("return {name='q', regions=function(g) return {{p=0.7, cell={1,1}}, "
                            "{p=0.7, cell={2,2}}} end}"))
          .value();
  expect_script_error([&] { too_much->apply(uniform, 4, 4); }, K::kApi, "sum to 1.4");
  auto whole = PriorScript::load(src("return {name='q', regions=function(g) return {{p=0.5, "
                                     "rect={1,1,g.width,g.height}}} end}"))
                   .value();
  expect_script_error([&] { whole->apply(uniform, 4, 4); }, K::kApi, "cover the whole grid");
  auto shape =
      PriorScript::load(src("return {name='q', regions=function() return {{p=1}} end}")).value();
  expect_script_error([&] { shape->apply(uniform, 4, 4); }, K::kRuntime,
                      "exactly one of rect, disc, cell");
  auto outside = PriorScript::load(
                     src("return {name='q', regions=function() return {{p=0.3, cell={9,9}}} end}"))
                     .value();
  expect_script_error([&] { outside->apply(uniform, 4, 4); }, K::kApi, "lies outside the grid");
}

TEST(Check, ProbeRunReportsTheDecision) {
  const CheckResult r = check_policy(test::lua_file("greedy.lua")).value();
  EXPECT_EQ(r.name, "greedy");
  EXPECT_EQ(std::get<bool>(r.params.at("use_reward")), true);
  EXPECT_GT(r.stats.memory_bytes, 0u);
  const CheckResult b = check_policy(test::lua_file("boltzmann.lua")).value();
  EXPECT_TRUE(b.probe_decision.sampled);
  EXPECT_LT(b.stats.last_call_instructions * kInstructionGranularity, Limits{}.instructions);
}

}  // namespace
}  // namespace fms::script
