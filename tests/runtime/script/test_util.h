// Shared helpers for the Lua host tests.
#pragma once

#include <gtest/gtest.h>

#include <string>
#include <type_traits>
#include <vector>

#include "script/script_host.h"

namespace fms::script::test {

inline Source src(std::string text, std::string file = "t.lua") {
  return Source{std::move(file), std::move(text)};
}

inline Source lua_file(const std::string& name) {
  return read_source(std::string(FMS_SOURCE_DIR) + "/lua/" + name).value();
}

// A small grid with an owned belief, for tests that need something other than the probe.
struct Grid {
  int width, height;
  std::vector<double> belief;
  std::vector<Cell> pursuers;
  std::vector<double> weights;
  Grid(int w, int h) : width(w), height(h), belief(static_cast<std::size_t>(w * h), 1.0 / (w * h)) {
    pursuers = {{1, 1}};
  }
  void concentrate(Cell c) {
    for (double& b : belief) b = 0.0;
    belief[static_cast<std::size_t>((c.y - 1) * width + (c.x - 1))] = 1.0;
  }
  PlannerView view(int acting = 0, int t = 0) const {
    PlannerView v;
    v.width = width;
    v.height = height;
    v.belief = belief;
    v.pursuers = pursuers;
    v.acting_pursuer = acting;
    v.time_step = t;
    v.reward_weights = weights;
    v.visibility_radius = 1.5;
    return v;
  }
};

// Expects a script error of the given kind whose what() contains `needle`: the failed Result
// `f` returns (a loader's), or the ScriptError it throws (a script failing as it runs).
template <typename F>
ScriptError expect_script_error(F&& f, ScriptError::Kind kind, const std::string& needle) {
  const auto check = [&](const ScriptError& e) {
    EXPECT_EQ(static_cast<int>(e.kind()), static_cast<int>(kind)) << e.what();
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    return e;
  };
  try {
    if constexpr (std::is_void_v<decltype(f())>) {
      f();
    } else {
      const auto r = f();
      if (!r) ScriptError::raise(r.error());
    }
  } catch (const ScriptError& e) {
    return check(e);
  }
  ADD_FAILURE() << "expected a ScriptError containing '" << needle << "'";
  return ScriptError(ScriptError::Kind::kRuntime, "", "", 0, "none");
}

}  // namespace fms::script::test
