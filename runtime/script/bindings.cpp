// Bindings: the `fms` table and the read-only ctx object a script sees. The numeric work is
// runtime/peg's (the planner view's geometry, the action table, the features); these functions
// only check arguments and convert. None of them holds
// an object with a destructor (sandbox.h explains why).
#include <array>
#include <cmath>
#include <cstring>
#include <exception>
#include <optional>
#include <stdexcept>
#include <string_view>

#include "peg/features.h"
#include "peg/planner.h"
#include "script/sandbox.h"

namespace fms::script {

namespace {

constexpr lua_Integer kCoordLimit = lua_Integer{1} << 29;  // differences of two stay in int

Sandbox& box_of(lua_State* L) {
  return *static_cast<Sandbox*>(lua_touserdata(L, lua_upvalueindex(1)));
}

const PlannerView& view_of(lua_State* L) {
  const PlannerView* view = box_of(L).call.view;
  if (!view) luaL_error(L, "ctx is only usable during a call from the host");
  return *view;
}

int check_coord(lua_State* L, int index) {
  lua_Integer v = luaL_checkinteger(L, index);
  if (v > kCoordLimit) v = kCoordLimit;
  if (v < -kCoordLimit) v = -kCoordLimit;
  return static_cast<int>(v);
}

Cell check_cell(lua_State* L, int index) {
  return Cell{check_coord(L, index), check_coord(L, index + 1)};
}

Action check_action(lua_State* L, int index) {
  const int a = to_action(L, index);
  if (a < 0) luaL_argerror(L, index, "action expected (0..8 or a name such as \"NE\")");
  return static_cast<Action>(a);
}

int ctx_belief(lua_State* L) {
  lua_pushnumber(L, belief_at(view_of(L), check_cell(L, 1)));
  return 1;
}

int ctx_weight(lua_State* L) {
  lua_pushnumber(L, weight_at(view_of(L), check_cell(L, 1)));
  return 1;
}

int ctx_value(lua_State* L) {
  const PlannerView& view = view_of(L);
  const Cell c = check_cell(L, 1);
  lua_pushnumber(L, belief_at(view, c) * weight_at(view, c));
  return 1;
}

int ctx_mass_rect(lua_State* L) {
  lua_pushnumber(L, mass_rect(view_of(L), check_cell(L, 1), check_cell(L, 3)));
  return 1;
}

int ctx_mass_disc(lua_State* L) {
  const PlannerView& view = view_of(L);
  const Cell c = check_cell(L, 1);
  const lua_Number r = luaL_checknumber(L, 3);
  lua_pushnumber(L, mass_disc(view, c, r));
  return 1;
}

int ctx_visible_mass(lua_State* L) {
  lua_pushnumber(L, visible_mass(view_of(L), check_cell(L, 1)));
  return 1;
}

int ctx_frontier_mass(lua_State* L) {
  lua_pushnumber(L, frontier_mass(view_of(L), check_cell(L, 1), check_cell(L, 3)));
  return 1;
}

// heading_mass allocates: any exception stays in this frame, away from Lua's.
bool heading_mass_noexcept(const PlannerView& view, Cell from, Action a, double gamma,
                           double* out) noexcept {
  try {
    *out = heading_mass(view, from, a, gamma);
    return true;
  } catch (...) {
    return false;
  }
}

int ctx_heading_mass(lua_State* L) {
  const PlannerView& view = view_of(L);
  const Cell from = check_cell(L, 1);
  const Action a = check_action(L, 3);
  const lua_Number gamma = luaL_checknumber(L, 4);
  if (!(gamma >= 0.0 && gamma <= 1.0)) luaL_argerror(L, 4, "gamma must be in [0, 1]");
  double sum = 0.0;
  if (!heading_mass_noexcept(view, from, a, gamma, &sum))
    return luaL_error(L, "ctx.heading_mass: out of host memory");
  lua_pushnumber(L, sum);
  return 1;
}

// peg::features validates and may throw: the exception stays in this frame.
bool features_noexcept(const PlannerView& view, const peg::FeatureSettings& s,
                       std::array<peg::Features, kActionCount>* out) noexcept {
  try {
    *out = peg::features(view, s);
    return true;
  } catch (...) {
    return false;
  }
}

// ctx.features(T, gamma2, gamma3, alpha1 [, weighted]) -> F with F[a] = {f1, f2, f3} for
// every offered action a (0..8); actions that leave the grid have no entry.
int ctx_features(lua_State* L) {
  const PlannerView& view = view_of(L);
  peg::FeatureSettings s;
  const lua_Integer horizon = luaL_checkinteger(L, 1);
  if (horizon < 0 || horizon > 1000) luaL_argerror(L, 1, "T must be in 0..1000");
  s.horizon = static_cast<int>(horizon);
  s.gamma2 = luaL_checknumber(L, 2);
  s.gamma3 = luaL_checknumber(L, 3);
  s.alpha1 = luaL_checknumber(L, 4);
  if (!(s.gamma2 >= 0.0 && s.gamma2 <= 1.0)) luaL_argerror(L, 2, "gamma2 must be in [0, 1]");
  if (!(s.gamma3 >= 0.0 && s.gamma3 <= 1.0)) luaL_argerror(L, 3, "gamma3 must be in [0, 1]");
  if (!(s.alpha1 > -1.0) || !std::isfinite(s.alpha1)) luaL_argerror(L, 4, "alpha1 must be > -1");
  s.weighted = lua_toboolean(L, 5) != 0;
  std::array<peg::Features, kActionCount> f;
  if (!features_noexcept(view, s, &f)) return luaL_error(L, "ctx.features: invalid view");
  lua_createtable(L, kActionCount - 1, 1);
  for (int a = 0; a < kActionCount; ++a) {
    const peg::Features& e = f[static_cast<std::size_t>(a)];
    if (!e.offered) continue;
    lua_createtable(L, 3, 0);
    lua_pushnumber(L, e.f1);
    lua_rawseti(L, -2, 1);
    lua_pushnumber(L, e.f2);
    lua_rawseti(L, -2, 2);
    lua_pushnumber(L, e.f3);
    lua_rawseti(L, -2, 3);
    lua_rawseti(L, -2, a);
  }
  return 1;
}

// Runs f, which may throw; returns false with box.scratch holding the exception's message (or
// `otherwise` for one that is no std::exception) if it did.
template <class F>
bool into_scratch(Sandbox& box, const char* otherwise, F&& f) noexcept {
  try {
    f();
    return true;
  } catch (const std::exception& e) {
    try {
      box.scratch = e.what();
    } catch (...) {
      box.scratch.clear();
    }
  } catch (...) {
    box.scratch = otherwise;
  }
  return false;
}

// peg::plan_action validates and may throw: the exception stays in this frame.
bool plan_noexcept(Sandbox& box, const PlannerView& view, const peg::PlannerSettings& s,
                   int* out) noexcept {
  const Uniform01* uniform = box.call.uniform;
  if (!uniform || !*uniform)
    return into_scratch(box, "", [] { throw std::runtime_error("no random stream in this call"); });
  return into_scratch(box, "failed",
                      [&] { *out = static_cast<int>(peg::plan_action(view, s, *uniform)); });
}

lua_Integer check_range(lua_State* L, int index, lua_Integer def, lua_Integer lo, lua_Integer hi,
                        const char* what) {
  const lua_Integer v = luaL_optinteger(L, index, def);
  if (v < lo || v > hi) luaL_argerror(L, index, what);
  return v;
}

// ctx.plan(simulations [, ms [, depth [, candidates]]]) -> the acting pursuer's action from the
// planner's joint action for this decision (runtime/peg/planner.h; docs/peg.md, "The planner").
int ctx_plan(lua_State* L) {
  const PlannerView& view = view_of(L);
  peg::PlannerSettings s;
  s.simulations = static_cast<int>(
      check_range(L, 1, s.simulations, 0, 10'000'000, "simulations must be in 0..10000000"));
  s.wall_ms = luaL_optnumber(L, 2, 0.0);
  if (!(s.wall_ms >= 0.0) || !std::isfinite(s.wall_ms)) luaL_argerror(L, 2, "ms must be >= 0");
  s.depth = static_cast<int>(check_range(L, 3, 0, 0, 1000, "depth must be in 0..1000"));
  s.candidates =
      static_cast<int>(check_range(L, 4, s.candidates, 1, 1000, "candidates must be in 1..1000"));
  int a = 0;
  if (!plan_noexcept(box_of(L), view, s, &a))
    return luaL_error(L, "ctx.plan: %s", box_of(L).scratch.c_str());
  lua_pushinteger(L, a);
  return 1;
}

// ctx.step(x, y, a): the cell one move away, not clamped (ctx.inside tells if it is offered).
int ctx_step(lua_State* L) {
  const Cell to = step(check_cell(L, 1), check_action(L, 3));
  lua_pushinteger(L, to.x);
  lua_pushinteger(L, to.y);
  return 2;
}

int ctx_visible(lua_State* L) {
  lua_pushboolean(L, visible_from(view_of(L), check_cell(L, 1), check_cell(L, 3)));
  return 1;
}

// A sequence of {x, y} for the grid cells in the visibility region, row by row.
int ctx_visible_cells(lua_State* L) {
  const PlannerView& view = view_of(L);
  const Cell from = check_cell(L, 1);
  const int r = static_cast<int>(std::ceil(view.visibility_radius));
  lua_newtable(L);
  lua_Integer n = 0;
  for (int y = from.y - r; y <= from.y + r; ++y) {
    for (int x = from.x - r; x <= from.x + r; ++x) {
      const Cell c{x, y};
      if (!inside(view, c) || !visible_from(view, from, c)) continue;
      lua_createtable(L, 2, 0);
      lua_pushinteger(L, x);
      lua_rawseti(L, -2, 1);
      lua_pushinteger(L, y);
      lua_rawseti(L, -2, 2);
      lua_rawseti(L, -2, ++n);
    }
  }
  return 1;
}

int ctx_dist(lua_State* L) {
  lua_pushinteger(L, chebyshev(check_cell(L, 1), check_cell(L, 3)));
  return 1;
}

int ctx_euclid(lua_State* L) {
  lua_pushnumber(L, euclidean(check_cell(L, 1), check_cell(L, 3)));
  return 1;
}

int ctx_pursuer(lua_State* L) {
  const PlannerView& view = view_of(L);
  const lua_Integer i = luaL_checkinteger(L, 1);
  if (i < 1 || i > static_cast<lua_Integer>(view.pursuers.size()))
    return luaL_error(L, "ctx.pursuer: index %I out of range 1..%I", static_cast<lua_Integer>(i),
                      static_cast<lua_Integer>(view.pursuers.size()));
  const Cell c = view.pursuers[static_cast<std::size_t>(i - 1)];
  lua_pushinteger(L, c.x);
  lua_pushinteger(L, c.y);
  return 2;
}

int ctx_move(lua_State* L) {
  const PlannerView& view = view_of(L);
  const Cell from = check_cell(L, 1);
  const Cell to = move_clamped(view, from, check_action(L, 3));
  lua_pushinteger(L, to.x);
  lua_pushinteger(L, to.y);
  return 2;
}

int ctx_inside(lua_State* L) {
  const PlannerView& view = view_of(L);
  lua_pushboolean(L, inside(view, check_cell(L, 1)));
  return 1;
}

int ctx_best_cell(lua_State* L) {
  const PlannerView& view = view_of(L);
  std::size_t best = 0;
  for (std::size_t i = 1; i < view.belief.size(); ++i)
    if (view.belief[i] > view.belief[best]) best = i;
  const Cell c = peg::cell_of_index(view.width, best);
  lua_pushinteger(L, c.x);
  lua_pushinteger(L, c.y);
  lua_pushnumber(L, view.belief.empty() ? 0.0 : view.belief[best]);
  return 3;
}

bool draw_uniform(const Uniform01& uniform, double* out) noexcept {
  try {
    *out = uniform();
    return true;
  } catch (...) {
    return false;
  }
}

int ctx_random(lua_State* L) {
  const Uniform01* uniform = box_of(L).call.uniform;
  if (!uniform || !*uniform) return luaL_error(L, "ctx.random: no random stream in this call");
  double u = 0.0;
  if (!draw_uniform(*uniform, &u)) return luaL_error(L, "ctx.random: the host's stream failed");
  if (!(u >= 0.0 && u < 1.0)) return luaL_error(L, "ctx.random: the host's stream left [0, 1)");
  lua_pushnumber(L, u);
  return 1;
}

int ctx_read_only(lua_State* L) {
  return luaL_error(L, "ctx is read-only");
}

// Returns false with box.scratch holding the diagnostic when the handler rejects the text.
bool send_vcl(Sandbox& box, const char* text, std::size_t len) noexcept {
  return into_scratch(box, "rejected", [&] { box.hooks.vcl(std::string_view(text, len)); });
}

int fms_vcl(lua_State* L) {
  Sandbox& box = box_of(L);
  std::size_t len = 0;
  const char* text = luaL_checklstring(L, 1, &len);
  if (!box.hooks.vcl) return luaL_error(L, "fms.vcl: no vehicle link in this context");
  if (!send_vcl(box, text, len)) return luaL_error(L, "fms.vcl: %s", box.scratch.c_str());
  return 0;
}

void log_text(Sandbox& box, const char* text, std::size_t len) noexcept {
  if (!box.hooks.log) return;
  try {
    box.hooks.log(std::string_view(text, len));
  } catch (...) {
    // a failing sink is the host's problem, not the script's
  }
}

int fms_log(lua_State* L) {
  std::size_t len = 0;
  const char* text = luaL_tolstring(L, 1, &len);
  log_text(box_of(L), text, len);
  return 0;
}

void set_closure(lua_State* L, Sandbox* box, const char* name, lua_CFunction fn) {
  lua_pushlightuserdata(L, box);
  lua_pushcclosure(L, fn, 1);
  lua_setfield(L, -2, name);
}

}  // namespace

int to_action(lua_State* L, int index) {
  if (lua_type(L, index) == LUA_TNUMBER) {
    int is_int = 0;
    const lua_Integer a = lua_tointegerx(L, index, &is_int);
    return is_int && a >= 0 && a < kActionCount ? static_cast<int>(a) : -1;
  }
  if (lua_type(L, index) == LUA_TSTRING) {
    std::size_t len = 0;
    const char* s = lua_tolstring(L, index, &len);
    if (const std::optional<Action> a = action_from_name(std::string_view(s, len)))
      return static_cast<int>(*a);
  }
  return -1;
}

void open_fms_library(lua_State* L, Sandbox* box) {
  lua_createtable(L, 0, 16);
  lua_createtable(L, kActionCount, 0);
  for (int a = 0; a < kActionCount; ++a) {
    const std::string_view name = action_name(static_cast<Action>(a));
    lua_pushlstring(L, name.data(), name.size());
    lua_pushinteger(L, a);
    lua_rawset(L, -4);  // fms[name] = a
    lua_pushlstring(L, name.data(), name.size());
    lua_rawseti(L, -2, a + 1);  // fms.ACTIONS[a + 1] = name
  }
  lua_setfield(L, -2, "ACTIONS");
  set_closure(L, box, "vcl", fms_vcl);
  set_closure(L, box, "log", fms_log);
  lua_setglobal(L, "fms");
}

void push_ctx(lua_State* L, Sandbox* box) {
  lua_newuserdatauv(L, 0, 0);
  lua_createtable(L, 0, 32);
  static const luaL_Reg kHelpers[] = {
      {"belief", ctx_belief},
      {"weight", ctx_weight},
      {"value", ctx_value},
      {"mass_rect", ctx_mass_rect},
      {"mass_disc", ctx_mass_disc},
      {"visible_mass", ctx_visible_mass},
      {"frontier_mass", ctx_frontier_mass},
      {"heading_mass", ctx_heading_mass},
      {"features", ctx_features},
      {"plan", ctx_plan},
      {"step", ctx_step},
      {"visible", ctx_visible},
      {"visible_cells", ctx_visible_cells},
      {"dist", ctx_dist},
      {"euclid", ctx_euclid},
      {"pursuer", ctx_pursuer},
      {"move", ctx_move},
      {"inside", ctx_inside},
      {"best_cell", ctx_best_cell},
      {"random", ctx_random},
      {nullptr, nullptr},
  };
  for (const luaL_Reg* r = kHelpers; r->name; ++r) set_closure(L, box, r->name, r->func);
  lua_createtable(L, 0, 3);
  lua_pushvalue(L, -2);
  lua_setfield(L, -2, "__index");
  lua_pushcfunction(L, ctx_read_only);
  lua_setfield(L, -2, "__newindex");
  lua_pushliteral(L, "ctx");
  lua_setfield(L, -2, "__metatable");
  lua_setmetatable(L, -3);
}

void refresh_ctx_fields(lua_State* L, int index, const PlannerView& view) {
  index = lua_absindex(L, index);
  lua_pushinteger(L, view.width);
  lua_setfield(L, index, "width");
  lua_pushinteger(L, view.height);
  lua_setfield(L, index, "height");
  lua_pushinteger(L, view.time_step);
  lua_setfield(L, index, "t");
  lua_pushinteger(L, view.acting_pursuer + 1);
  lua_setfield(L, index, "me");
  lua_pushinteger(L, static_cast<lua_Integer>(view.pursuers.size()));
  lua_setfield(L, index, "n_pursuers");
  lua_pushnumber(L, view.visibility_radius);
  lua_setfield(L, index, "radius");
}

}  // namespace fms::script
