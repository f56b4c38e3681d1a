// Sandbox escapes and abuse: each is contained with a clear error and the host unharmed.
// Run these under ASan/UBSan (FMS_SANITIZE=ON) as well.
#include <chrono>

#include "test_util.h"

namespace fms::script {
namespace {

using test::expect_script_error;
using test::src;
using K = ScriptError::Kind;

// A policy whose act runs `body` (a Lua statement list starting on line 2).
Source acting(const std::string& body) {
  return src("return { name = 'abuse', act = function(ctx)\n" + body + "\nreturn 0 end }");
}

// The host is unharmed: a fresh policy still loads and decides.
void expect_host_unharmed() {
  auto p = Policy::load(src("return {name='ok', act=function(ctx) return 'E' end}")).value();
  EXPECT_EQ(p->act(probe_view(), probe_uniform()).action, Action::kE);
}

ScriptError act_error(const std::string& body, K kind, const std::string& needle,
                      Limits limits = {}) {
  auto p = Policy::load(acting(body), {}, limits).value();
  const ScriptError e =
      expect_script_error([&] { p->act(probe_view(), probe_uniform()); }, kind, needle);
  expect_host_unharmed();
  return e;
}

TEST(Abuse, NoIoOsDebugPackageRequire) {
  act_error("io.open('/etc/passwd')", K::kRuntime,
            "t.lua:2: attempt to index a nil value (global 'io')");
  act_error("os.execute('true')", K::kRuntime, "attempt to index a nil value (global 'os')");
  act_error("require('io')", K::kRuntime, "attempt to call a nil value (global 'require')");
  act_error("debug.getinfo(1)", K::kRuntime, "global 'debug'");
  act_error("package.loadlib('libc.so.6', 'system')", K::kRuntime, "global 'package'");
  act_error("dofile('/etc/passwd')", K::kRuntime, "global 'dofile'");
  act_error("loadfile('/etc/passwd')", K::kRuntime, "global 'loadfile'");
  act_error("math.randomseed(1)", K::kRuntime, "field 'randomseed'");
  act_error("local r = math.random()", K::kRuntime, "field 'random'");
  act_error("string.dump(print)", K::kRuntime, "field 'dump'");
  act_error("collectgarbage('stop')", K::kRuntime, "only \"count\" is available");
  // What is there works.
  auto p =
      Policy::load(acting("assert(collectgarbage('count') > 0)\n"
                          "assert(('a.b'):find('.') == 2, 'plain find')\n"
                          "assert(string.format('%d', 3) == '3' and utf8.char(72) == 'H')\n"
                          "assert(table.concat({1, 2}, ',') == '1,2' and math.floor(2.5) == 2)\n"
                          "assert(coroutine.wrap(function() coroutine.yield(5) end)() == 5)\n"
                          "assert(select('#', 1, 2) == 2 and type(_G) == 'table')"))
          .value();
  EXPECT_EQ(p->act(probe_view(), probe_uniform()).action, Action::kStay);
}

TEST(Abuse, BinaryChunksAreRefused) {
  act_error("local f, err = load('\\27Lua\\x54\\0', 'bin', 'b')\nerror(err, 0)", K::kRuntime,
            "attempt to load a binary chunk (mode is 't')");
  // Text chunks load, in the sandbox's own environment.
  auto p = Policy::load(acting("assert(load('return io')() == nil)\n"
                               "assert(load('return 1 + 1')() == 2)\n"
                               "assert(load('return x', 'c', 't', {x = 4})() == 4)"))
               .value();
  EXPECT_NO_THROW(p->act(probe_view(), probe_uniform()));
  expect_script_error([] { return Policy::load(src("\x1bLua\x54\x00 junk")); }, K::kSyntax,
                      "attempt to load a binary chunk");
}

TEST(Abuse, MemoryBombsHitTheBudget) {
  Limits limits;
  limits.instructions = 100'000'000;  // let memory run out first
  act_error("local s = string.rep('x', 1 << 30)", K::kMemoryBudget,
            "memory budget exceeded (4194304 bytes)", limits);
  act_error("local s = 'x'\nwhile true do s = s .. s end", K::kMemoryBudget, "memory budget",
            limits);
  act_error("local t = {}\nfor i = 1, 1e9 do t[i] = i end", K::kMemoryBudget, "memory budget",
            limits);
  act_error("local t = {}\nwhile true do t[#t + 1] = {} end", K::kMemoryBudget, "memory budget",
            limits);
  // A script that catches memory errors still cannot get past the budgets: it ends on the
  // instruction budget, or on a memory error outside its pcall (Lua's emergency collection
  // frees cached call frames, so even calling pcall may need memory).
  Limits small;
  small.memory_bytes = 256 * 1024;
  auto p = Policy::load(
               acting("local t = {}\nlocal f = function() t[#t + 1] = string.rep('y', 4096) end\n"
                      "while true do pcall(f) end"),
               {}, small)
               .value();
  try {
    p->act(probe_view(), probe_uniform());
    ADD_FAILURE() << "the memory-catching loop returned";
  } catch (const ScriptError& err) {
    EXPECT_TRUE(err.kind() == K::kMemoryBudget || err.kind() == K::kInstructionBudget)
        << err.what();
  }
  EXPECT_TRUE(p->disabled());
  expect_host_unharmed();
}

TEST(Abuse, LoopsHitTheInstructionBudget) {
  const auto e = act_error("local n = 0\nwhile true do n = n + 1 end", K::kInstructionBudget,
                           "t.lua:3: instruction budget exceeded (1000000 instructions)");
  EXPECT_EQ(e.line(), 3);
  // pcall cannot swallow the budget: the hook raises again at the next instruction.
  act_error("while true do pcall(function() while true do end end) end", K::kInstructionBudget,
            "instruction budget exceeded");
  act_error("while true do xpcall(function() while true do end end, function(m) return m end) end",
            K::kInstructionBudget, "instruction budget exceeded");
  // Nor can a coroutine run on forever, nor one that keeps resuming another.
  act_error("coroutine.wrap(function() while true do end end)()", K::kInstructionBudget,
            "instruction budget exceeded");
  act_error(
      "local co = coroutine.create(function() while true do coroutine.yield() end end)\n"
      "while true do coroutine.resume(co) end",
      K::kInstructionBudget, "instruction budget exceeded");
  act_error(
      "while true do coroutine.resume(coroutine.create(function() while true do end end)) end",
      K::kInstructionBudget, "instruction budget exceeded");
  // Short-lived coroutines are charged: each new one counts as a full hook period.
  std::vector<std::string> lines;
  HostHooks hooks;
  hooks.log = [&lines](std::string_view l) { lines.emplace_back(l); };
  Limits fifty_ticks;
  fifty_ticks.instructions = 50 * kInstructionGranularity;
  auto many = Policy::load(acting("local n = 0\nwhile true do\n"
                                  " coroutine.wrap(function() for i = 1, 900 do end end)()\n"
                                  " n = n + 1\n if n % 10 == 0 then print(n) end\nend"),
                           {}, fifty_ticks, hooks)
                  .value();
  expect_script_error([&] { many->act(probe_view(), probe_uniform()); }, K::kInstructionBudget,
                      "t.lua:4: instruction budget exceeded (50000 instructions)");
  ASSERT_FALSE(lines.empty());
  EXPECT_LE(std::stoi(lines.back()), 50);
  // Deeply nested to-be-closed variables closing coroutines are cut off by Lua's C-stack
  // limit instead of overflowing the C stack.
  auto nest =
      Policy::load(acting("local function mk(n)\n return coroutine.create(function()\n"
                          "  local x <close> = setmetatable({}, {__close = function()\n"
                          "   if n > 0 then local co = mk(n - 1); coroutine.resume(co); "
                          "coroutine.close(co) end end})\n"
                          "  coroutine.yield() end) end\n"
                          "local co = mk(100000); coroutine.resume(co); coroutine.close(co)"))
          .value();
  EXPECT_NO_THROW(nest->act(probe_view(), probe_uniform()));
  // Loops inside C functions that the count hook cannot see are closed off.
  auto p = Policy::load(acting("assert(string.rep('', 1 << 62) == '')\n"
                               "assert(string.rep('', 1 << 62, '') == '')"))
               .value();
  EXPECT_NO_THROW(p->act(probe_view(), probe_uniform()));
  act_error("table.move({}, 1, 1 << 60, 2)", K::kRuntime, "table.move: range too large");
  act_error("string.gsub(string.rep('a', 30), '.-.-.-.-.-b', '')", K::kRuntime, "field 'gsub'");
  act_error("string.match('aaa', 'a*')", K::kRuntime, "field 'match'");
}

TEST(Abuse, ABudgetFailureDisablesThePolicy) {
  auto p = Policy::load(src("local calls = 0\nreturn {name='once', act=function()\n"
                            "calls = calls + 1\nif calls == 2 then while true do end end\n"
                            "return 0 end}"))
               .value();
  EXPECT_NO_THROW(p->act(probe_view(), probe_uniform()));
  expect_script_error([&] { p->act(probe_view(), probe_uniform()); }, K::kInstructionBudget,
                      "t.lua:4: instruction budget exceeded");
  EXPECT_TRUE(p->disabled());
  expect_script_error([&] { p->act(probe_view(), probe_uniform()); }, K::kDisabled,
                      "script disabled after an earlier budget failure");
}

TEST(Abuse, BudgetAppliesToLoadAndIsConfigurable) {
  Limits small;
  small.instructions = 5000;
  expect_script_error(
      [&] { return Policy::load(src("for i = 1, 1e7 do end\nreturn {}"), {}, small); },
      K::kInstructionBudget, "instruction budget exceeded (5000 instructions)");
  small.memory_bytes = 200 * 1024;
  expect_script_error(
      [&] {
        return Policy::load(src("local t = string.rep('z', 300 * 1024)\nreturn {}"), {}, small);
      },
      K::kMemoryBudget, "memory budget exceeded (204800 bytes)");
  Limits tiny;
  tiny.memory_bytes = 1024;
  expect_script_error([&] { return Policy::load(src("return {}"), {}, tiny); }, K::kMemoryBudget,
                      "memory budget");
  expect_host_unharmed();
}

TEST(Abuse, RecursionAndMetamethodLoops) {
  // Lua's stack lives in the script's heap: deep Lua recursion runs into the memory budget.
  act_error("local function f(n) return f(n + 1) + 1 end\nf(1)", K::kMemoryBudget, "memory budget");
  Limits roomy;
  roomy.memory_bytes = std::size_t{64} << 20;
  roomy.instructions = 100'000'000;
  act_error("local function f(n) return f(n + 1) + 1 end\nf(1)", K::kRuntime, "stack overflow",
            roomy);
  act_error("local t = setmetatable({}, {__index = function(t, k) return t[k] end})\nlocal v = t.x",
            K::kRuntime, "stack overflow");
  act_error(
      "local a, b = {}, {}\nsetmetatable(a, {__index = b})\nsetmetatable(b, {__index = a})\n"
      "local v = a.x",
      K::kRuntime, "'__index' chain too long; possible loop");
  act_error(
      "local t = setmetatable({}, {__tostring = function(t) return tostring(t) end})\n"
      "local s = tostring(t)",
      K::kRuntime, "stack overflow");
  act_error("local co\nco = coroutine.wrap(function() co() end)\nco()", K::kRuntime,
            "cannot resume non-suspended coroutine");
  act_error(
      "local function nest(n) return coroutine.wrap(function() return nest(n + 1) end)() end\n"
      "nest(1)",
      K::kRuntime, "C stack overflow");
}

TEST(Abuse, FinalizersAreRefused) {
  act_error("setmetatable({}, {__gc = function() while true do end end})", K::kRuntime,
            "t.lua:2: setmetatable: __gc metamethods are not allowed in the sandbox");
  act_error("setmetatable({}, {__gc = function() error('boom') end})", K::kRuntime,
            "__gc metamethods are not allowed");
  // Adding __gc after setmetatable does not mark the object: closing the state stays quick.
  auto p = Policy::load(acting("local mt = {}\nlocal keep = setmetatable({}, mt)\n"
                               "mt.__gc = function() while true do end end\n_G.keep = keep"))
               .value();
  EXPECT_NO_THROW(p->act(probe_view(), probe_uniform()));
  const auto start = std::chrono::steady_clock::now();
  p.reset();
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(5));
  expect_host_unharmed();
}

TEST(Abuse, NonStringErrorsAndErrorsInErrorHandlers) {
  auto e = act_error("error({})", K::kRuntime, "t.lua:2: error object is a table value");
  EXPECT_EQ(e.line(), 2);
  act_error("error()", K::kRuntime, "error object is a nil value");
  act_error("error(setmetatable({}, {__tostring = function() while true do end end}))", K::kRuntime,
            "error object is a table value");
  act_error("error('unpositioned', 0)", K::kRuntime, "unpositioned");
  act_error("local ok, m = xpcall(error, function(m) error({}) end, 'x')\nerror(m)", K::kRuntime,
            "t.lua:3:");
  act_error(
      "local function h(m) error(m) end\nlocal ok, m = xpcall(function() error('a') end, h)\n"
      "error(tostring(m), 0)",
      K::kRuntime, "error in error handling");
  act_error("error(string.rep('long ', 100000))", K::kRuntime, "long long");
  // A long message is cut, not copied whole.
  auto p = Policy::load(acting("error(string.rep('x', 100000))")).value();
  try {
    p->act(probe_view(), probe_uniform());
    ADD_FAILURE();
  } catch (const ScriptError& err) {
    EXPECT_LT(err.message().size(), 2100u);
  }
}

TEST(Abuse, GlobalTricksStayInsideTheScript) {
  auto p =
      Policy::load(
          acting("setmetatable(_G, {__index = function(t, k) return k end, __newindex = function() "
                 "end})\n"
                 "assert(rawget(_G, 'io') == nil and io == 'io')\n"
                 "assert(getmetatable('') == false, 'string metatable hidden')\n"
                 "local ok = pcall(function() getmetatable('').__index = {} end)\nassert(not ok)\n"
                 "assert(getmetatable(ctx) == 'ctx')"))
          .value();
  EXPECT_NO_THROW(p->act(probe_view(), probe_uniform()));
  EXPECT_NO_THROW(p->act(probe_view(), probe_uniform()));
  act_error("local s = io.open('x')", K::kRuntime, "global 'io'");
  act_error("ctx.width = 99", K::kRuntime, "t.lua:2: ctx is read-only");
  act_error("rawset(ctx, 'width', 99)", K::kRuntime, "(table expected, got userdata)");
  act_error("setmetatable(ctx, {})", K::kRuntime,
            "t.lua:2: bad argument #1 to '?' (table expected");
  act_error("fms.log = nil\nfms.log('x')", K::kRuntime,
            "attempt to call a nil value (field 'log')");
  expect_host_unharmed();  // that only broke the script's own fms table
}

TEST(Abuse, ScriptsCannotSeeEachOthersGlobals) {
  auto a =
      Policy::load(src("SECRET = 42\nreturn {name='a', act=function() SHARED = 1 return 0 end}"))
          .value();
  auto b = Policy::load(src("return {name='b', act=function()"
                            " return (SECRET == nil and SHARED == nil) and 'N' or 'S' end}"))
               .value();
  a->act(probe_view(), probe_uniform());
  EXPECT_EQ(b->act(probe_view(), probe_uniform()).action, Action::kN);
}

TEST(Abuse, CtxIsOneObjectAcrossCallsAndCoroutines) {
  auto p =
      Policy::load(src("local saved\nreturn {name='c', act=function(ctx)\n"
                       "if saved then return saved.belief(1, 1) > 0 and 0 or 1 end\n"
                       "saved = ctx\nreturn coroutine.wrap(function() return ctx.belief(1, 1) > 0 "
                       "and 2 or 3 end)()\nend}"))
          .value();
  EXPECT_EQ(p->act(probe_view(), probe_uniform()).action, Action::kNE);
  EXPECT_EQ(p->act(probe_view(), probe_uniform()).action, Action::kStay);  // same ctx, next call
  auto r =
      RewardScript::load(src("return {name='r', weight=function() return fms.vcl('Land') end}"))
          .value();
  expect_script_error([&] { r->weights(2, 2, 0); }, K::kRuntime, "fms.vcl: no vehicle link");
}

TEST(Abuse, FailingHostCallbacksAreContained) {
  HostHooks hooks;
  hooks.log = [](std::string_view) { throw std::runtime_error("sink full"); };
  auto p = Policy::load(acting("print('hello')"), {}, {}, hooks).value();
  EXPECT_NO_THROW(p->act(probe_view(), probe_uniform()));
  auto q = Policy::load(acting("ctx.random()")).value();
  Uniform01 broken = []() -> double { throw std::runtime_error("no entropy"); };
  expect_script_error([&] { q->act(probe_view(), broken); }, K::kRuntime,
                      "ctx.random: the host's stream failed");
  Uniform01 out_of_range = [] { return 1.0; };
  expect_script_error([&] { q->act(probe_view(), out_of_range); }, K::kRuntime, "left [0, 1)");
}

}  // namespace
}  // namespace fms::script
