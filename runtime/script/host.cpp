// The host: loading and validating scripts, calling policies, reward and prior scripts, and
// the policy slot's atomic swap. Functions named *_tramp run inside Sandbox::run (protected);
// they follow the no-destructor rule of sandbox.h.
#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <nlohmann/json.hpp>
#include <utility>

#include "io/read_file.h"
#include "peg/filter.h"
#include "peg/rules.h"
#include "script/sandbox.h"

namespace fms::script {

// ---------------------------------------------------------------------------------------------
// Errors, parameters, sources

ScriptError::ScriptError(Kind kind, std::string script, std::string file, int line,
                         std::string message)
    : std::runtime_error("script '" + script + "': " + file +
                         (line > 0 ? ":" + std::to_string(line) : std::string()) + ": " + message),
      kind_(kind),
      script_(std::move(script)),
      file_(std::move(file)),
      line_(line),
      message_(std::move(message)) {}

std::string ScriptError::location() const {
  return file_ + (line_ > 0 ? ":" + std::to_string(line_) : std::string()) + ": " + message_;
}

Error ScriptError::to_error() const {
  Error e(message_, Location(file_, line_ > 0 ? static_cast<std::uint32_t>(line_) : 0));
  e.code = kind_name(kind_);
  return e;
}

const char* ScriptError::kind_name(Kind k) {
  switch (k) {
    case Kind::kSyntax:
      return "syntax";
    case Kind::kApi:
      return "api";
    case Kind::kRuntime:
      return "runtime";
    case Kind::kInstructionBudget:
      return "instruction_budget";
    case Kind::kMemoryBudget:
      return "memory_budget";
    case Kind::kDisabled:
      return "disabled";
  }
  return "unknown";
}

void ScriptError::raise(const Error& error) {
  Kind kind = Kind::kRuntime;
  for (Kind k : {Kind::kSyntax, Kind::kApi, Kind::kRuntime, Kind::kInstructionBudget,
                 Kind::kMemoryBudget, Kind::kDisabled})
    if (error.code == kind_name(k)) kind = k;
  const std::string file = error.where ? error.where->file : std::string();
  throw ScriptError(kind, file, file, error.where ? static_cast<int>(error.where->line) : 0,
                    error.message);
}

Result<Params> parse_params_json(std::string_view text) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    return fail(std::string("parameter file: ") + e.what());
  }
  if (!j.is_object()) return fail("parameter file: expected a JSON object");
  // The file `fms peg search --out` writes: the params are its "params" object, the rest (the
  // game, the search's settings and value) describes where they came from.
  if (const auto wrapped = j.find("params"); wrapped != j.end() && wrapped->is_object()) {
    nlohmann::json inner = *wrapped;
    j = std::move(inner);
  }
  Params out;
  for (const auto& [key, value] : j.items()) {
    if (value.is_boolean()) {
      out[key] = value.get<bool>();
    } else if (value.is_number()) {
      out[key] = value.get<double>();
    } else if (value.is_string()) {
      out[key] = value.get<std::string>();
    } else {
      return fail("parameter file: '" + key + "' must be a number, boolean or string");
    }
  }
  return out;
}

Result<Source> read_source(const std::string& path) {
  Result<std::string> file = io::read_file(path);
  if (!file) return Failure{file.error()};  // "cannot read PATH: Is a directory"
  return Source{path, std::move(*file)};
}

namespace {

std::string stem(const std::string& file) {
  const auto slash = file.find_last_of('/');
  return slash == std::string::npos ? file : file.substr(slash + 1);
}

// ---------------------------------------------------------------------------------------------
// Loading a script table (shared by the three script kinds)

struct LoadArgs {
  Sandbox* box = nullptr;
  const char* text = nullptr;
  std::size_t len = 0;
  const char* chunk_name = nullptr;  // "@file"
  const char* short_file = nullptr;
  const Params* overrides = nullptr;
  const char* entry = nullptr;  // the required function: act, weight or regions
  bool with_init = false;
  bool with_ctx = false;
  // results
  bool syntax = false;
  bool api = false;
  int table_ref = LUA_NOREF, entry_ref = LUA_NOREF, init_ref = LUA_NOREF;
  int ctx_ref = LUA_NOREF, ctx_fields_ref = LUA_NOREF, params_ref = LUA_NOREF;
  const char* name = nullptr;  // anchored by the script table
};

// Raises an API error positioned at `line` of the script.
[[noreturn]] void api_error(lua_State* L, LoadArgs* args, int line, const char* fmt, ...) {
  args->api = true;
  va_list ap;
  va_start(ap, fmt);
  lua_pushfstring(L, "%s:%d: ", args->short_file, line);
  lua_pushvfstring(L, fmt, ap);
  va_end(ap);
  lua_concat(L, 2);
  lua_error(L);
  std::abort();  // lua_error does not return
}

// Line where the function at `index` is defined, or the script's last line.
int function_line(lua_State* L, int index, int fallback) {
  if (lua_type(L, index) != LUA_TFUNCTION) return fallback;
  lua_Debug ar;
  lua_pushvalue(L, index);
  lua_getinfo(L, ">S", &ar);
  return ar.linedefined > 0 ? ar.linedefined : fallback;
}

bool param_type_ok(int lua_type_id) {
  return lua_type_id == LUA_TNUMBER || lua_type_id == LUA_TBOOLEAN || lua_type_id == LUA_TSTRING;
}

void apply_overrides(lua_State* L, LoadArgs* a, int params, int last_line) {
  for (const auto& [key, value] : *a->overrides) {
    lua_pushstring(L, key.c_str());
    const int t = lua_rawget(L, params);
    lua_pop(L, 1);
    if (t == LUA_TNIL)
      api_error(L, a, last_line, "params: the script declares no parameter '%s'", key.c_str());
    const bool ok = (t == LUA_TNUMBER && std::holds_alternative<double>(value)) ||
                    (t == LUA_TBOOLEAN && std::holds_alternative<bool>(value)) ||
                    (t == LUA_TSTRING && std::holds_alternative<std::string>(value));
    if (!ok)
      api_error(L, a, last_line, "params: '%s' must be a %s like its default", key.c_str(),
                lua_typename(L, t));
    lua_pushstring(L, key.c_str());
    if (const double* d = std::get_if<double>(&value)) {
      if (std::nearbyint(*d) == *d && std::fabs(*d) < 9e15)
        lua_pushinteger(L, static_cast<lua_Integer>(*d));
      else
        lua_pushnumber(L, *d);
    } else if (const bool* b = std::get_if<bool>(&value)) {
      lua_pushboolean(L, *b);
    } else {
      lua_pushstring(L, std::get<std::string>(value).c_str());
    }
    lua_rawset(L, params);
  }
}

// Reads t[name] without metamethods: no script code runs while the host takes the table
// apart, so nothing it has read (the name string) can be changed or collected meanwhile.
int raw_field(lua_State* L, int table, const char* name) {
  lua_pushstring(L, name);
  return lua_rawget(L, table);
}

int load_tramp(lua_State* L) {
  auto* a = static_cast<LoadArgs*>(lua_touserdata(L, 1));
  const int last_line = a->box->whole_script_line();
  if (luaL_loadbufferx(L, a->text, a->len, a->chunk_name, "t") != LUA_OK) {
    a->syntax = true;
    lua_error(L);
  }
  lua_call(L, 0, 1);
  const int table = lua_gettop(L);
  if (lua_type(L, table) != LUA_TTABLE)
    api_error(L, a, last_line, "the script must return a table (it returned %s)",
              luaL_typename(L, table));

  if (raw_field(L, table, "name") != LUA_TSTRING || lua_rawlen(L, -1) == 0)
    api_error(L, a, last_line, "the returned table needs a non-empty string 'name'");
  a->name = lua_tostring(L, -1);
  lua_pop(L, 1);

  if (raw_field(L, table, a->entry) != LUA_TFUNCTION)
    api_error(L, a, last_line, "the returned table needs a function '%s' (it is %s)", a->entry,
              luaL_typename(L, -1));
  lua_pop(L, 1);

  if (a->with_init) {
    const int t = raw_field(L, table, "init");
    if (t != LUA_TNIL && t != LUA_TFUNCTION)
      api_error(L, a, last_line, "'init' must be a function or absent (it is %s)",
                luaL_typename(L, -1));
    lua_pop(L, 1);
  }

  // params: a table of number/boolean/string defaults, created if absent so that the script
  // and the host always share one table.
  int t = raw_field(L, table, "params");
  if (t == LUA_TNIL) {
    lua_pop(L, 1);
    lua_newtable(L);
    lua_pushliteral(L, "params");
    lua_pushvalue(L, -2);
    lua_rawset(L, table);
  } else if (t != LUA_TTABLE) {
    api_error(L, a, last_line, "'params' must be a table (it is %s)", luaL_typename(L, -1));
  }
  const int params = lua_gettop(L);
  lua_pushnil(L);
  while (lua_next(L, params)) {
    if (lua_type(L, -2) != LUA_TSTRING) api_error(L, a, last_line, "params: keys must be strings");
    if (!param_type_ok(lua_type(L, -1)))
      api_error(L, a, last_line, "params.%s must be a number, boolean or string (it is %s)",
                lua_tostring(L, -2), luaL_typename(L, -1));
    lua_pop(L, 1);
  }
  apply_overrides(L, a, params, last_line);

  // Everything the host calls later is pinned in the registry: the script cannot swap it.
  lua_pushvalue(L, params);
  a->params_ref = luaL_ref(L, LUA_REGISTRYINDEX);
  raw_field(L, table, a->entry);
  a->entry_ref = luaL_ref(L, LUA_REGISTRYINDEX);
  if (a->with_init) {
    raw_field(L, table, "init");
    a->init_ref = lua_isnil(L, -1) ? LUA_NOREF : luaL_ref(L, LUA_REGISTRYINDEX);
    if (a->init_ref == LUA_NOREF) lua_pop(L, 1);
  }
  if (a->with_ctx) {
    push_ctx(L, a->box);
    lua_pushvalue(L, params);
    lua_setfield(L, -2, "params");
    a->ctx_fields_ref = luaL_ref(L, LUA_REGISTRYINDEX);
    a->ctx_ref = luaL_ref(L, LUA_REGISTRYINDEX);
  }
  lua_pushvalue(L, table);
  a->table_ref = luaL_ref(L, LUA_REGISTRYINDEX);
  return 0;
}

// Copies params into a C++ map; noexcept so that a bad_alloc never crosses Lua frames.
bool add_param(Params* out, const char* key, int type, double number, bool boolean,
               const char* text) noexcept {
  try {
    if (type == LUA_TNUMBER)
      (*out)[key] = number;
    else if (type == LUA_TBOOLEAN)
      (*out)[key] = boolean;
    else
      (*out)[key] = std::string(text);
    return true;
  } catch (...) {
    return false;
  }
}

struct CollectArgs {
  int params_ref;
  Params* out;
};

int collect_params_tramp(lua_State* L) {
  auto* a = static_cast<CollectArgs*>(lua_touserdata(L, 1));
  lua_rawgeti(L, LUA_REGISTRYINDEX, a->params_ref);
  const int params = lua_gettop(L);
  lua_pushnil(L);
  while (lua_next(L, params)) {
    const int type = lua_type(L, -1);
    if (lua_type(L, -2) == LUA_TSTRING && param_type_ok(type)) {
      const bool ok = add_param(
          a->out, lua_tostring(L, -2), type, type == LUA_TNUMBER ? lua_tonumber(L, -1) : 0.0,
          lua_toboolean(L, -1) != 0, type == LUA_TSTRING ? lua_tostring(L, -1) : nullptr);
      if (!ok) return luaL_error(L, "out of host memory while reading params");
    }
    lua_pop(L, 1);
  }
  return 0;
}

ScriptError::Kind load_failure_kind(const LoadArgs& a) {
  if (a.syntax) return ScriptError::Kind::kSyntax;
  if (a.api) return ScriptError::Kind::kApi;
  return ScriptError::Kind::kRuntime;
}

// A script read and run in a sandbox of its own, its table checked: the box and what loading
// found (the entry point's reference, a policy's init, ctx and params).
struct LoadedScript {
  std::unique_ptr<Sandbox> box;
  LoadArgs args;
};

// The one loading path of every kind of script (a policy, its `act` with init and ctx; a
// reward script, its `weight`; a prior script, its `regions`): a sandbox named after the file,
// the source run there as a script table with the given entry point; throws ScriptError.
LoadedScript load_script(const Source& source, const Params& overrides, Limits limits,
                         HostHooks hooks, const char* entry, bool policy) {
  const std::string short_file = stem(source.file);
  const std::string chunk = "@" + short_file;
  LoadedScript loaded{std::make_unique<Sandbox>(short_file, source.file, limits, std::move(hooks)),
                      {}};
  Sandbox& box = *loaded.box;
  box.set_source_lines(source.text);
  LoadArgs& a = loaded.args;
  a.box = &box;
  a.text = source.text.data();
  a.len = source.text.size();
  a.chunk_name = chunk.c_str();
  a.short_file = short_file.c_str();
  a.overrides = &overrides;
  a.entry = entry;
  a.with_init = policy;
  a.with_ctx = policy;
  if (!box.run(load_tramp, &a)) throw box.error(load_failure_kind(a));
  box.set_name(a.name);
  return loaded;
}

// ---------------------------------------------------------------------------------------------
// Policy calls

struct ActArgs {
  Sandbox* box = nullptr;
  int act_ref = LUA_NOREF, init_ref = LUA_NOREF, ctx_ref = LUA_NOREF, fields_ref = LUA_NOREF;
  bool call_init = false;
  bool initialised = false;
  const char* short_file = nullptr;
  int action = 0;
  bool is_distribution = false;
  double p[kActionCount] = {};
};

[[noreturn]] void act_error(lua_State* L, ActArgs* a, const char* fmt, ...) {
  lua_rawgeti(L, LUA_REGISTRYINDEX, a->act_ref);
  const int line = function_line(L, -1, 1);
  va_list ap;
  va_start(ap, fmt);
  lua_pushfstring(L, "%s:%d: act returned ", a->short_file, line);
  lua_pushvfstring(L, fmt, ap);
  va_end(ap);
  lua_concat(L, 2);
  lua_error(L);
  std::abort();
}

int act_tramp(lua_State* L) {
  auto* a = static_cast<ActArgs*>(lua_touserdata(L, 1));
  lua_rawgeti(L, LUA_REGISTRYINDEX, a->fields_ref);
  refresh_ctx_fields(L, -1, *a->box->call.view);
  lua_pop(L, 1);
  if (a->call_init && a->init_ref != LUA_NOREF) {
    lua_rawgeti(L, LUA_REGISTRYINDEX, a->init_ref);
    lua_rawgeti(L, LUA_REGISTRYINDEX, a->ctx_ref);
    lua_call(L, 1, 0);
  }
  a->initialised = true;
  lua_rawgeti(L, LUA_REGISTRYINDEX, a->act_ref);
  lua_rawgeti(L, LUA_REGISTRYINDEX, a->ctx_ref);
  lua_call(L, 1, 1);
  const int result = lua_gettop(L);
  if (lua_type(L, result) != LUA_TTABLE) {
    a->action = to_action(L, result);
    if (a->action < 0) {
      if (lua_type(L, result) == LUA_TNUMBER || lua_type(L, result) == LUA_TSTRING)
        act_error(L, a, "'%s', which is not an action (0..8 or a name such as \"NE\")",
                  luaL_tolstring(L, result, nullptr));
      act_error(L, a, "%s; expected an action or a distribution over actions",
                luaL_typename(L, result));
    }
    return 0;
  }
  a->is_distribution = true;
  bool seen[kActionCount] = {};
  lua_pushnil(L);
  while (lua_next(L, result)) {
    const int action = to_action(L, -2);
    if (action < 0) act_error(L, a, "a distribution with a key that is not an action");
    if (seen[action]) act_error(L, a, "a distribution giving action %d twice", action);
    seen[action] = true;
    if (lua_type(L, -1) != LUA_TNUMBER) act_error(L, a, "a distribution with a non-number");
    const double p = lua_tonumber(L, -1);
    if (!std::isfinite(p) || p < 0.0)
      act_error(L, a, "a distribution with a probability that is negative or not finite");
    a->p[action] = p;
    lua_pop(L, 1);
  }
  double sum = 0.0;
  for (double p : a->p) sum += p;
  if (!(sum > 0.0) || !std::isfinite(sum)) act_error(L, a, "a distribution with no mass");
  return 0;
}

// Clears the view pointers when the call ends, however it ends.
struct CallScope {
  Sandbox& box;
  CallScope(Sandbox& b, const PlannerView& view, const Uniform01& uniform) : box(b) {
    box.call.view = &view;
    box.call.uniform = &uniform;
  }
  ~CallScope() { box.call = CallContext{}; }
  CallScope(const CallScope&) = delete;
  CallScope& operator=(const CallScope&) = delete;
};

}  // namespace

// ---------------------------------------------------------------------------------------------
// Policy

namespace {

// The loaders' one way from a ScriptError to a Result.
template <class Make>
auto script_result(Make&& make) -> Result<decltype(make())> {
  try {
    return make();
  } catch (const ScriptError& e) {
    return fail(e.to_error());
  }
}

}  // namespace

Result<std::unique_ptr<Policy>> Policy::load(const Source& source, const Params& overrides,
                                             Limits limits, HostHooks hooks) {
  return script_result([&] { return load_unchecked(source, overrides, limits, std::move(hooks)); });
}

std::unique_ptr<Policy> Policy::load_unchecked(const Source& source, const Params& overrides,
                                               Limits limits, HostHooks hooks) {
  LoadedScript loaded = load_script(source, overrides, limits, std::move(hooks), "act", true);
  const LoadArgs& a = loaded.args;
  std::unique_ptr<Policy> p(new Policy);
  p->box_ = std::move(loaded.box);
  p->name_ = p->box_->name();
  p->act_ref_ = a.entry_ref;
  p->init_ref_ = a.init_ref;
  p->ctx_ref_ = a.ctx_ref;
  p->fields_ref_ = a.ctx_fields_ref;
  CollectArgs c{a.params_ref, &p->params_};
  if (!p->box_->run(collect_params_tramp, &c)) throw p->box_->error(ScriptError::Kind::kRuntime);
  return p;
}

Policy::~Policy() = default;

const std::string& Policy::file() const {
  return box_->file();
}

bool Policy::disabled() const {
  return box_->disabled();
}

ScriptStats Policy::stats() const {
  return box_->stats();
}

Decision Policy::act(const PlannerView& view, const Uniform01& uniform) {
  validate(view);
  const std::string short_file = stem(box_->file());
  ActArgs a;
  a.box = box_.get();
  a.act_ref = act_ref_;
  a.init_ref = init_ref_;
  a.ctx_ref = ctx_ref_;
  a.fields_ref = fields_ref_;
  a.call_init = !initialised_;
  a.short_file = short_file.c_str();
  bool ok = false;
  {
    CallScope scope(*box_, view, uniform);
    ok = box_->run(act_tramp, &a);
  }
  if (a.initialised) initialised_ = true;
  if (!ok) throw box_->error(ScriptError::Kind::kRuntime);
  Decision d;
  if (!a.is_distribution) {
    d.action = static_cast<Action>(a.action);
    d.distribution[static_cast<std::size_t>(a.action)] = 1.0;
    return d;
  }
  double sum = 0.0;
  for (double p : a.p) sum += p;
  for (int i = 0; i < kActionCount; ++i) d.distribution[static_cast<std::size_t>(i)] = a.p[i] / sum;
  if (!uniform) throw std::invalid_argument("Policy::act: a distribution needs a random stream");
  const double u = uniform();
  if (!(u >= 0.0 && u < 1.0))
    throw std::invalid_argument("Policy::act: uniform draw outside [0, 1)");
  // Inverse CDF in action order; the last action with mass absorbs rounding at the top.
  double cumulative = 0.0;
  int chosen = -1;
  for (int i = 0; i < kActionCount; ++i) {
    if (a.p[i] <= 0.0) continue;
    chosen = i;
    cumulative += a.p[i] / sum;
    if (u < cumulative) break;
  }
  d.action = static_cast<Action>(chosen);
  d.sampled = true;
  return d;
}

const PlannerView& probe_view() {
  static const std::vector<double> belief(100, 0.01);
  static const std::vector<Cell> pursuers{{1, 1}, {10, 10}};
  static const PlannerView view = [] {
    PlannerView v;
    v.width = 10;
    v.height = 10;
    v.belief = belief;
    v.pursuers = pursuers;
    v.acting_pursuer = 0;
    v.time_step = 0;
    v.visibility_radius = 1.5;
    return v;
  }();
  return view;
}

Uniform01 probe_uniform(std::uint64_t seed) {
  return [state = seed]() mutable { return peg::unit_uniform(peg::splitmix64(state)); };
}

Result<CheckResult> check_policy(const Source& source, const Params& overrides, Limits limits,
                                 HostHooks hooks) {
  return script_result([&] {
    CheckResult r;
    // The dry run must never command the vehicle: fms.vcl only checks and records.
    HostHooks dry;
    dry.log = std::move(hooks.log);
    dry.vcl = [&r, check = std::move(hooks.vcl_check)](std::string_view text) {
      if (check) check(text);
      r.probe_vcl.emplace_back(text);
    };
    std::unique_ptr<Policy> p = Policy::load_unchecked(source, overrides, limits, std::move(dry));
    r.name = p->name();
    r.params = p->params();
    r.probe_decision = p->act(probe_view(), probe_uniform());
    r.stats = p->stats();
    return r;
  });
}

// ---------------------------------------------------------------------------------------------
// PolicySlot

PolicySlot::PolicySlot(Limits limits, HostHooks hooks)
    : limits_(limits), hooks_(std::move(hooks)) {}

PolicySlot::~PolicySlot() = default;

Result<> PolicySlot::swap(const Source& source, const Params& overrides) {
  // Validation and loading use their own states, so decisions go on meanwhile. The dry run
  // happens in a throw-away instance: the probe context never leaves state in the policy
  // that will fly.
  if (Result<CheckResult> checked = check_policy(source, overrides, limits_, hooks_); !checked)
    return Failure{checked.error()};
  Result<std::unique_ptr<Policy>> loaded = Policy::load(source, overrides, limits_, hooks_);
  if (!loaded) return Failure{loaded.error()};
  std::shared_ptr<Policy> fresh = std::move(*loaded);
  std::shared_ptr<Policy> retired;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    retired = std::move(previous_);
    previous_ = std::move(running_);
    running_ = std::move(fresh);
    ++generation_;
  }
  return {};  // `retired` is closed here, outside the lock
}

bool PolicySlot::rollback() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!previous_ || previous_->disabled()) return false;
  std::swap(running_, previous_);
  running_->reset();
  ++generation_;
  return true;
}

Decision PolicySlot::act(const PlannerView& view, const Uniform01& uniform) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!running_) throw std::logic_error("PolicySlot::act: no policy loaded");
  return running_->act(view, uniform);
}

std::string PolicySlot::running_name() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return running_ ? running_->name() : std::string();
}

std::string PolicySlot::previous_name() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return previous_ ? previous_->name() : std::string();
}

std::uint64_t PolicySlot::generation() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return generation_;
}

// ---------------------------------------------------------------------------------------------
// RewardScript

namespace {

struct WeightArgs {
  int fn_ref;
  int width, height, t;
  double* out;
  const char* short_file;
};

int weights_tramp(lua_State* L) {
  auto* a = static_cast<WeightArgs*>(lua_touserdata(L, 1));
  lua_rawgeti(L, LUA_REGISTRYINDEX, a->fn_ref);
  const int fn = lua_gettop(L);
  for (int y = 1; y <= a->height; ++y) {
    for (int x = 1; x <= a->width; ++x) {
      lua_pushvalue(L, fn);
      lua_pushinteger(L, x);
      lua_pushinteger(L, y);
      lua_pushinteger(L, a->t);
      lua_call(L, 3, 1);
      const double w = lua_type(L, -1) == LUA_TNUMBER ? lua_tonumber(L, -1) : -1.0;
      if (!std::isfinite(w) || w < 0.0)
        return luaL_error(L, "%s:%d: weight(%d, %d, %d) returned %s; expected a finite number >= 0",
                          a->short_file, function_line(L, fn, 1), x, y, a->t,
                          luaL_tolstring(L, -1, nullptr));
      a->out[static_cast<std::size_t>(y - 1) * static_cast<std::size_t>(a->width) +
             static_cast<std::size_t>(x - 1)] = w;
      lua_pop(L, 1);
    }
  }
  return 0;
}

}  // namespace

Result<std::unique_ptr<RewardScript>> RewardScript::load(const Source& source,
                                                         const Params& overrides, Limits limits,
                                                         HostHooks hooks) {
  return script_result([&] {
    LoadedScript loaded = load_script(source, overrides, limits, std::move(hooks), "weight", false);
    std::unique_ptr<RewardScript> r(new RewardScript);
    r->box_ = std::move(loaded.box);
    r->name_ = r->box_->name();
    r->weight_ref_ = loaded.args.entry_ref;
    return r;
  });
}

RewardScript::~RewardScript() = default;

std::vector<double> RewardScript::weights(int width, int height, int t) {
  if (width < 1 || height < 1 || width > 100000 || height > 100000)
    throw std::invalid_argument("RewardScript::weights: grid size out of range");
  std::vector<double> out(static_cast<std::size_t>(width) * static_cast<std::size_t>(height));
  const std::string short_file = stem(box_->file());
  WeightArgs a{weight_ref_, width, height, t, out.data(), short_file.c_str()};
  if (!box_->run(weights_tramp, &a)) throw box_->error(ScriptError::Kind::kRuntime);
  return out;
}

// ---------------------------------------------------------------------------------------------
// PriorScript

namespace {

struct PriorArgs {
  int fn_ref;
  int width, height;
  int* owner;  // per cell: index of the statement claiming it, or -1
  double p[kMaxPriorStatements];
  int count;
  const char* short_file;
};

[[noreturn]] void prior_error(lua_State* L, PriorArgs* a, int fn, const char* fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  lua_pushfstring(L, "%s:%d: regions: ", a->short_file, function_line(L, fn, 1));
  lua_pushvfstring(L, fmt, ap);
  va_end(ap);
  lua_concat(L, 2);
  lua_error(L);
  std::abort();
}

lua_Integer int_at(lua_State* L, int table, int i, bool* ok) {
  lua_rawgeti(L, table, i);
  int is_int = 0;
  const lua_Integer v = lua_tointegerx(L, -1, &is_int);
  if (!is_int || lua_type(L, -1) != LUA_TNUMBER || v < -(1 << 29) || v > (1 << 29)) *ok = false;
  lua_pop(L, 1);
  return v;
}

void claim(lua_State* L, PriorArgs* a, int fn, int s, int x, int y) {
  if (x < 1 || y < 1 || x > a->width || y > a->height) return;
  int& o = a->owner[static_cast<std::size_t>(y - 1) * static_cast<std::size_t>(a->width) +
                    static_cast<std::size_t>(x - 1)];
  if (o >= 0 && o != s)
    prior_error(L, a, fn, "entries %d and %d overlap at cell (%d, %d)", o + 1, s + 1, x, y);
  o = s;
}

int prior_tramp(lua_State* L) {
  auto* a = static_cast<PriorArgs*>(lua_touserdata(L, 1));
  lua_rawgeti(L, LUA_REGISTRYINDEX, a->fn_ref);
  const int fn = lua_gettop(L);
  lua_pushvalue(L, fn);
  lua_createtable(L, 0, 2);
  lua_pushinteger(L, a->width);
  lua_setfield(L, -2, "width");
  lua_pushinteger(L, a->height);
  lua_setfield(L, -2, "height");
  lua_call(L, 1, 1);
  const int list = lua_gettop(L);
  if (lua_type(L, list) != LUA_TTABLE) prior_error(L, a, fn, "expected a list of regions");
  const lua_Unsigned n = lua_rawlen(L, list);
  if (n > static_cast<lua_Unsigned>(kMaxPriorStatements))
    prior_error(L, a, fn, "more than %d entries", kMaxPriorStatements);
  a->count = static_cast<int>(n);
  for (int s = 0; s < a->count; ++s) {
    if (lua_rawgeti(L, list, s + 1) != LUA_TTABLE)
      prior_error(L, a, fn, "entry %d is not a table", s + 1);
    const int e = lua_gettop(L);
    lua_getfield(L, e, "p");
    const double p = lua_type(L, -1) == LUA_TNUMBER ? lua_tonumber(L, -1) : -1.0;
    if (!(p >= 0.0 && p <= 1.0)) prior_error(L, a, fn, "entry %d needs p in [0, 1]", s + 1);
    a->p[s] = p;
    lua_pop(L, 1);
    int shapes = 0;
    bool ok = true;
    if (lua_getfield(L, e, "rect") == LUA_TTABLE) {
      ++shapes;
      const int r = lua_gettop(L);
      const int x1 = static_cast<int>(int_at(L, r, 1, &ok)),
                y1 = static_cast<int>(int_at(L, r, 2, &ok));
      const int x2 = static_cast<int>(int_at(L, r, 3, &ok)),
                y2 = static_cast<int>(int_at(L, r, 4, &ok));
      if (!ok) prior_error(L, a, fn, "entry %d: rect = {x1, y1, x2, y2} needs integers", s + 1);
      for (int y = std::max(1, std::min(y1, y2)); y <= std::min(a->height, std::max(y1, y2)); ++y)
        for (int x = std::max(1, std::min(x1, x2)); x <= std::min(a->width, std::max(x1, x2)); ++x)
          claim(L, a, fn, s, x, y);
    }
    lua_pop(L, 1);
    if (lua_getfield(L, e, "disc") == LUA_TTABLE) {
      ++shapes;
      const int d = lua_gettop(L);
      const int cx = static_cast<int>(int_at(L, d, 1, &ok)),
                cy = static_cast<int>(int_at(L, d, 2, &ok));
      lua_rawgeti(L, d, 3);
      const double r = lua_type(L, -1) == LUA_TNUMBER ? lua_tonumber(L, -1) : -1.0;
      lua_pop(L, 1);
      if (!ok || !(r >= 0.0) || !std::isfinite(r))
        prior_error(L, a, fn, "entry %d: disc = {x, y, r} needs integers x, y and r >= 0", s + 1);
      const int ri = static_cast<int>(std::min(r, 200000.0));
      for (int y = std::max(1, cy - ri); y <= std::min(a->height, cy + ri); ++y)
        for (int x = std::max(1, cx - ri); x <= std::min(a->width, cx + ri); ++x) {
          const double dx = x - cx, dy = y - cy;
          if (dx * dx + dy * dy <= r * r) claim(L, a, fn, s, x, y);
        }
    }
    lua_pop(L, 1);
    if (lua_getfield(L, e, "cell") == LUA_TTABLE) {
      ++shapes;
      const int c = lua_gettop(L);
      const int x = static_cast<int>(int_at(L, c, 1, &ok)),
                y = static_cast<int>(int_at(L, c, 2, &ok));
      if (!ok) prior_error(L, a, fn, "entry %d: cell = {x, y} needs integers", s + 1);
      claim(L, a, fn, s, x, y);
    }
    lua_pop(L, 1);
    if (shapes != 1) prior_error(L, a, fn, "entry %d needs exactly one of rect, disc, cell", s + 1);
    lua_pop(L, 1);
  }
  return 0;
}

}  // namespace

Result<std::unique_ptr<PriorScript>> PriorScript::load(const Source& source,
                                                       const Params& overrides, Limits limits,
                                                       HostHooks hooks) {
  return script_result([&] {
    LoadedScript loaded =
        load_script(source, overrides, limits, std::move(hooks), "regions", false);
    std::unique_ptr<PriorScript> p(new PriorScript);
    p->box_ = std::move(loaded.box);
    p->name_ = p->box_->name();
    p->regions_ref_ = loaded.args.entry_ref;
    return p;
  });
}

PriorScript::~PriorScript() = default;

std::vector<double> PriorScript::apply(std::span<const double> belief, int width, int height) {
  if (width < 1 || height < 1 || width > 100000 || height > 100000 ||
      belief.size() != static_cast<std::size_t>(width) * static_cast<std::size_t>(height))
    throw std::invalid_argument("PriorScript::apply: belief does not match the grid");
  for (double b : belief)
    if (!std::isfinite(b) || b < 0.0)
      throw std::invalid_argument("PriorScript::apply: belief must be finite and >= 0");
  const std::size_t cells = belief.size();
  std::vector<int> owner(cells, -1);
  const std::string short_file = stem(box_->file());
  auto args = std::make_unique<PriorArgs>();
  args->fn_ref = regions_ref_;
  args->width = width;
  args->height = height;
  args->owner = owner.data();
  args->count = 0;
  args->short_file = short_file.c_str();
  if (!box_->run(prior_tramp, args.get())) throw box_->error(ScriptError::Kind::kRuntime);
  // The regions' probabilities by Jeffrey's rule: the evader map's business (peg/filter.h).
  try {
    return peg::region_prior(belief, owner,
                             std::span<const double>(args->p, args->p + args->count));
  } catch (const std::invalid_argument& e) {
    throw ScriptError(ScriptError::Kind::kApi, name_, short_file, 0,
                      std::string("regions: ") + e.what());
  }
}

}  // namespace fms::script
