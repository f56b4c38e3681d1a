// PolicySlot: validated swap, rollback, and swapping while another thread decides.
#include <atomic>
#include <chrono>
#include <thread>

#include "test_util.h"

namespace fms::script {
namespace {

using test::expect_script_error;
using test::src;
using K = ScriptError::Kind;

Source constant(const std::string& name, const std::string& action) {
  return src("return {name='" + name + "', act=function() return '" + action + "' end}",
             name + ".lua");
}

TEST(PolicySlot, SwapValidatesFirstAndKeepsTheRunningPolicyOnFailure) {
  PolicySlot slot;
  EXPECT_THROW(slot.act(probe_view(), probe_uniform()), std::logic_error);
  ASSERT_TRUE(slot.swap(constant("north", "N")));
  EXPECT_EQ(slot.act(probe_view(), probe_uniform()).action, Action::kN);
  const std::uint64_t generation = slot.generation();

  struct Bad {
    std::string text;
    K kind;
    std::string needle;
  };
  const Bad bad[] = {
      {"return {name='x', act=function( end}", K::kSyntax, "bad.lua:1:"},
      {"return {name='x'}", K::kApi, "needs a function 'act'"},
      {"return 7", K::kApi, "must return a table"},
      {"return {name='x', act=function(ctx)\n return ctx.nothing.here end}", K::kRuntime,
       "bad.lua:2: attempt to index a nil value (field 'nothing')"},
      {"return {name='x', act=function() return 'UP' end}", K::kRuntime, "act returned 'UP'"},
      {"return {name='x', init=function() while true do end end, act=print}", K::kInstructionBudget,
       "instruction budget exceeded"},
      {"return {name='x', act=function() local s = string.rep('m', 1 << 28) return 0 end}",
       K::kMemoryBudget, "memory budget exceeded"},
  };
  for (const Bad& b : bad) {
    expect_script_error([&] { return slot.swap(src(b.text, "bad.lua")); }, b.kind, b.needle);
    EXPECT_EQ(slot.running_name(), "north");
    EXPECT_EQ(slot.act(probe_view(), probe_uniform()).action, Action::kN);
  }
  EXPECT_EQ(slot.generation(), generation);
  expect_script_error(
      [&] { return slot.swap(constant("p", "N"), parse_params_json(R"({"z": 1})").value()); },
      K::kApi, "declares no parameter 'z'");
}

TEST(PolicySlot, TheDryRunChecksVclButNeverSendsIt) {
  std::vector<std::string> sent, checked;
  HostHooks hooks;
  hooks.vcl = [&sent](std::string_view t) { sent.emplace_back(t); };
  hooks.vcl_check = [&checked](std::string_view t) {
    if (t.find("Land") == std::string_view::npos)
      throw std::runtime_error("1:1: error: expected a command");
    checked.emplace_back(t);
  };
  PolicySlot slot({}, hooks);
  ASSERT_TRUE(
      slot.swap(src("return {name='lander', act=function() fms.vcl('Land') return 0 end}")));
  EXPECT_TRUE(sent.empty());  // validation did not reach the vehicle
  EXPECT_EQ(checked.size(), 1u);
  slot.act(probe_view(), probe_uniform());
  ASSERT_EQ(sent.size(), 1u);
  EXPECT_EQ(sent[0], "Land");
  expect_script_error(
      [&] { return slot.swap(src("return {name='x', act=function()\n fms.vcl('Jump') end}")); },
      K::kRuntime, "t.lua:2: fms.vcl: 1:1: error: expected a command");
  EXPECT_EQ(slot.running_name(), "lander");
  EXPECT_EQ(sent.size(), 1u);
  const CheckResult r =
      check_policy(src("return {name='v', act=function() fms.vcl('Hover') return 0 end}")).value();
  ASSERT_EQ(r.probe_vcl.size(), 1u);  // no checker: accepted, recorded, not sent
  EXPECT_EQ(r.probe_vcl[0], "Hover");
}

TEST(PolicySlot, RollbackRestoresThePreviousPolicy) {
  PolicySlot slot;
  EXPECT_FALSE(slot.rollback());
  ASSERT_TRUE(slot.swap(constant("north", "N")));
  EXPECT_FALSE(slot.rollback());  // nothing before it
  ASSERT_TRUE(slot.swap(constant("south", "S")));
  EXPECT_EQ(slot.running_name(), "south");
  EXPECT_EQ(slot.previous_name(), "north");
  EXPECT_EQ(slot.act(probe_view(), probe_uniform()).action, Action::kS);
  EXPECT_TRUE(slot.rollback());
  EXPECT_EQ(slot.act(probe_view(), probe_uniform()).action, Action::kN);
  EXPECT_TRUE(slot.rollback());  // and forth again
  EXPECT_EQ(slot.act(probe_view(), probe_uniform()).action, Action::kS);
}

// docs/lua-api.md: init runs before the first act after a policy is loaded, swapped in or
// rolled back to. The policy returns how many times its init ran, as an action number.
TEST(PolicySlot, RollbackRunsInitAgain) {
  PolicySlot slot;
  ASSERT_TRUE(slot.swap(
      src("local inits = 0\nreturn {name='counted', init=function() inits = inits + 1 end,"
          " act=function() return inits end}",
          "counted.lua")));
  EXPECT_EQ(slot.act(probe_view(), probe_uniform()).action, Action::kN);  // init ran once
  EXPECT_EQ(slot.act(probe_view(), probe_uniform()).action, Action::kN);  // and not again
  ASSERT_TRUE(slot.swap(constant("south", "S")));
  EXPECT_EQ(slot.act(probe_view(), probe_uniform()).action, Action::kS);
  ASSERT_TRUE(slot.rollback());
  EXPECT_EQ(slot.running_name(), "counted");
  EXPECT_EQ(slot.act(probe_view(), probe_uniform()).action, Action::kNE);  // init ran again
  EXPECT_EQ(slot.act(probe_view(), probe_uniform()).action, Action::kNE);
  ASSERT_TRUE(slot.rollback());
  EXPECT_EQ(slot.act(probe_view(), probe_uniform()).action, Action::kS);
  ASSERT_TRUE(slot.rollback());
  EXPECT_EQ(slot.act(probe_view(), probe_uniform()).action, Action::kE);  // and a third time
}

// A failed swap changes nothing: neither the running policy nor the one rollback returns to.
TEST(PolicySlot, PreviousSurvivesFailedSwaps) {
  PolicySlot slot;
  ASSERT_TRUE(slot.swap(constant("north", "N")));
  ASSERT_TRUE(slot.swap(constant("south", "S")));
  const std::uint64_t generation = slot.generation();
  const char* bad[] = {
      "return {name='x', act=function( end}",
      "return {name='x'}",
      "return {name='x', act=function() return 'UP' end}",
      "return {name='x', init=function() while true do end end, act=print}",
  };
  for (const char* text : bad) {
    EXPECT_FALSE(slot.swap(src(text, "bad.lua"))) << text;
    EXPECT_EQ(slot.running_name(), "south") << text;
    EXPECT_EQ(slot.previous_name(), "north") << text;
  }
  EXPECT_EQ(slot.generation(), generation);
  ASSERT_TRUE(slot.rollback());
  EXPECT_EQ(slot.act(probe_view(), probe_uniform()).action, Action::kN);
  EXPECT_EQ(slot.previous_name(), "south");
}

TEST(PolicySlot, TheProbeRunLeavesNoStateAndInitRunsOnSwapIn) {
  PolicySlot slot;
  ASSERT_TRUE(slot.swap(src(R"(
    local calls, inits = 0, 0
    return { name = 'counter', init = function() inits = inits + 1 end,
             act = function() calls = calls + 1
               return (calls == 1 and inits == 1) and 'N' or 'S' end })")));
  EXPECT_EQ(slot.act(probe_view(), probe_uniform()).action, Action::kN);  // probe ran elsewhere
  EXPECT_EQ(slot.act(probe_view(), probe_uniform()).action, Action::kS);
}

TEST(PolicySlot, ADisabledPolicyCanBeRolledBackFrom) {
  PolicySlot slot;
  ASSERT_TRUE(slot.swap(constant("north", "N")));
  ASSERT_TRUE(
      slot.swap(src("local n = 0\nreturn {name='late', act=function()\n n = n + 1\n"
                    " if n > 1 then while true do end end return 'E' end}")));
  EXPECT_EQ(slot.act(probe_view(), probe_uniform()).action, Action::kE);
  expect_script_error([&] { slot.act(probe_view(), probe_uniform()); }, K::kInstructionBudget,
                      "instruction budget exceeded");
  expect_script_error([&] { slot.act(probe_view(), probe_uniform()); }, K::kDisabled, "disabled");
  EXPECT_TRUE(slot.rollback());
  EXPECT_EQ(slot.act(probe_view(), probe_uniform()).action, Action::kN);
  EXPECT_FALSE(slot.rollback());  // the disabled one is not brought back
}

// One thread decides as fast as it can while another swaps and rolls back. Every decision
// must come from exactly one complete policy: each policy returns its own action and also
// checks that its own module state was initialised in its own lua_State.
TEST(PolicySlot, SwapUnderLoadFromAnotherThread) {
  PolicySlot slot;
  auto policy = [](const std::string& name, const std::string& action) {
    return src("local mine = '" + action + "'\nlocal ready = false\nreturn {name='" + name +
                   "', init=function() ready = true end, act=function(ctx)\n"
                   " assert(ready and ctx.width == 10)\n local s = 0\n"
                   " for i = 1, 50 do s = s + ctx.belief(1 + i % 10, 1) end\n return mine end}",
               name + ".lua");
  };
  ASSERT_TRUE(slot.swap(policy("a", "N")));
  std::atomic<bool> stop{false};
  std::atomic<long> decisions{0}, errors{0}, seen_n{0}, seen_s{0}, seen_other{0};
  std::thread decider([&] {
    auto uniform = probe_uniform();
    while (!stop.load()) {
      try {
        const Decision d = slot.act(probe_view(), uniform);
        if (d.action == Action::kN)
          ++seen_n;
        else if (d.action == Action::kS)
          ++seen_s;
        else
          ++seen_other;
        ++decisions;
      } catch (...) {
        ++errors;
      }
    }
  });
  for (int i = 0; i < 40; ++i) {
    ASSERT_TRUE(slot.swap(policy(i % 2 ? "a" : "b", i % 2 ? "N" : "S")));
    if (i % 5 == 0) {
      EXPECT_TRUE(slot.rollback());
    }
    expect_script_error([&] { return slot.swap(src("return {name='x', act=3}", "x.lua")); },
                        K::kApi, "needs a function 'act'");
    // Let some decisions happen on this generation; a decider that stopped deciding (hung in
    // the slot's lock, or died) fails here instead of spinning until CTest's timeout.
    const long before = decisions.load();
    const auto limit = std::chrono::steady_clock::now() + std::chrono::seconds(30);
    while (decisions.load() < before + 3 && std::chrono::steady_clock::now() < limit)
      std::this_thread::yield();
    if (decisions.load() < before + 3) {
      stop = true;
      decider.join();
      FAIL() << "no decision for 30 s after swap " << i << " (" << errors.load() << " errors)";
    }
  }
  stop = true;
  decider.join();
  EXPECT_EQ(errors.load(), 0);
  EXPECT_EQ(seen_other.load(), 0);
  EXPECT_GT(seen_n.load(), 0);
  EXPECT_GT(seen_s.load(), 0);
  EXPECT_EQ(slot.generation(), 1u + 40u + 8u);
}

// Several slots (one per vehicle or worker) run in parallel in separate states.
TEST(PolicySlot, IndependentSlotsRunInParallel) {
  std::vector<std::thread> workers;
  std::atomic<int> failures{0};
  for (int w = 0; w < 4; ++w) {
    workers.emplace_back([w, &failures] {
      PolicySlot slot;
      ASSERT_TRUE(slot.swap(test::lua_file("boltzmann.lua")));
      auto uniform = probe_uniform(static_cast<std::uint64_t>(w + 1));
      for (int t = 0; t < 20; ++t) {
        const Decision d = slot.act(probe_view(), uniform);
        if (!d.sampled) ++failures;
      }
    });
  }
  for (auto& t : workers) t.join();
  EXPECT_EQ(failures.load(), 0);
}

}  // namespace
}  // namespace fms::script
