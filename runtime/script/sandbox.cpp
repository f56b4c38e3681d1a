// The sandbox: allocator with a budget, instruction-count hook, curated environment, protected
// calls and error shaping. See sandbox.h for the longjmp rule every function here follows.
#include "script/sandbox.h"

#include <cstdlib>
#include <cstring>

namespace fms::script {

namespace {

// Ranges larger than this make table.move loop in C where the count hook cannot stop it
// (moving nils allocates nothing, so the memory budget does not stop it either).
constexpr lua_Integer kMaxMoveRange = lua_Integer{1} << 24;

void* budget_alloc(void* ud, void* ptr, std::size_t osize, std::size_t nsize) {
  auto* box = static_cast<Sandbox*>(ud);
  // For a new block Lua passes the object type in osize, not a size.
  const std::size_t old_size = ptr ? osize : 0;
  if (nsize == 0) {
    std::free(ptr);
    box->memory_used -= old_size;
    return nullptr;
  }
  if (nsize > old_size && box->memory_used - old_size + nsize > box->limits().memory_bytes)
    return nullptr;  // Lua turns this into a memory error (after an emergency collection)
  void* block = std::realloc(ptr, nsize);
  if (!block) return nullptr;
  box->memory_used = box->memory_used - old_size + nsize;
  if (box->memory_used > box->memory_peak) box->memory_peak = box->memory_used;
  return block;
}

// Fires every hook_count instructions on every coroutine of the state. Once the budget is
// spent it re-arms itself at 1 so that a script catching the error with pcall is interrupted
// again at its very next instruction and cannot run on.
void count_hook(lua_State* L, lua_Debug* ar) {
  Sandbox& box = sandbox_of(L);
  if (!box.tripped) {
    if (++box.hook_ticks < box.hook_tick_limit) return;
    box.tripped = true;
  }
  lua_sethook(L, count_hook, LUA_MASKCOUNT, 1);
  // Inside a hook, ar describes the interrupted (Lua) function.
  lua_getinfo(L, "Sl", ar);
  lua_pushfstring(L, "%s:%d: instruction budget exceeded (%I instructions)", ar->short_src,
                  ar->currentline, static_cast<lua_Integer>(box.limits().instructions));
  lua_error(L);
}

// Does the message start with "source:line: "?
bool has_position(const char* m) {
  const char* colon = std::strchr(m, ':');
  if (!colon || colon == m) return false;
  const char* p = colon + 1;
  if (*p < '0' || *p > '9') return false;
  while (*p >= '0' && *p <= '9') ++p;
  return p[0] == ':' && p[1] == ' ';
}

// Message handler: every error leaves with the position of the nearest Lua frame (errors
// raised by C functions, e.g. a bad argument to a wrapped library function, have none), and
// error values that are not strings (a table, nil, ...) are described by their type. It never
// calls __tostring: that would run script code while an error is being handled.
int message_handler(lua_State* L) {
  const bool is_string = lua_type(L, 1) == LUA_TSTRING;
  if (is_string && has_position(lua_tostring(L, 1))) return 1;
  if (!is_string)
    lua_pushfstring(L, "error object is a %s value", luaL_typename(L, 1));
  else
    lua_pushvalue(L, 1);
  lua_Debug ar;
  for (int level = 1; lua_getstack(L, level, &ar); ++level) {
    lua_getinfo(L, "Sl", &ar);
    if (ar.currentline > 0) {
      lua_pushfstring(L, "%s:%d: ", ar.short_src, ar.currentline);
      lua_insert(L, -2);
      lua_concat(L, 2);
      return 1;
    }
  }
  return 1;
}

void log_line(Sandbox& box, const char* text, std::size_t len) noexcept {
  if (!box.hooks.log) return;
  try {
    box.hooks.log(std::string_view(text, len));
  } catch (...) {
    // A failing log sink must not take the script (or the host) down.
  }
}

// print(...) goes to the host's log sink, tab-separated like the standard print.
int sandbox_print(lua_State* L) {
  const int n = lua_gettop(L);
  luaL_Buffer b;
  luaL_buffinit(L, &b);
  for (int i = 1; i <= n; ++i) {
    if (i > 1) luaL_addchar(&b, '\t');
    luaL_tolstring(L, i, nullptr);
    luaL_addvalue(&b);
  }
  luaL_pushresult(&b);
  std::size_t len = 0;
  const char* text = lua_tolstring(L, -1, &len);
  log_line(sandbox_of(L), text, len);
  return 0;
}

// load(chunk [, name [, mode [, env]]]) with mode forced to text: no binary chunks, whatever
// the script asks for.
int sandbox_load(lua_State* L) {
  int n = lua_gettop(L);
  if (n < 1) return luaL_error(L, "bad argument #1 to 'load' (value expected)");
  while (n < 3) {
    lua_pushnil(L);
    ++n;
  }
  if (n > 4) {
    lua_settop(L, 4);
    n = 4;
  }
  if (lua_isnil(L, 2)) {
    lua_pushliteral(L, "=(load)");
    lua_replace(L, 2);
  }
  lua_pushliteral(L, "t");
  lua_replace(L, 3);
  lua_pushvalue(L, lua_upvalueindex(1));
  lua_insert(L, 1);
  lua_call(L, n, LUA_MULTRET);
  return lua_gettop(L);
}

int sandbox_collectgarbage(lua_State* L) {
  const char* option = luaL_optstring(L, 1, "collect");
  if (std::strcmp(option, "count") != 0)
    return luaL_error(L, "collectgarbage: only \"count\" is available in the sandbox");
  lua_pushnumber(L, static_cast<lua_Number>(lua_gc(L, LUA_GCCOUNT, 0)) +
                        static_cast<lua_Number>(lua_gc(L, LUA_GCCOUNTB, 0)) / 1024.0);
  return 1;
}

// Finalizers run with hooks disabled (Lua stops debug hooks during GC metamethods), so a
// looping __gc could never be interrupted: the sandbox refuses to mark objects for
// finalization. Lua only marks an object when its metatable has __gc at setmetatable time.
int sandbox_setmetatable(lua_State* L) {
  if (lua_type(L, 2) == LUA_TTABLE) {
    lua_pushliteral(L, "__gc");
    if (lua_rawget(L, 2) != LUA_TNIL)
      return luaL_error(L, "setmetatable: __gc metamethods are not allowed in the sandbox");
    lua_pop(L, 1);
  }
  lua_pushvalue(L, lua_upvalueindex(1));
  lua_insert(L, 1);
  lua_call(L, lua_gettop(L) - 1, 1);
  return 1;
}

// string.rep of an empty string with a huge count loops in C for as long as the count says.
int sandbox_string_rep(lua_State* L) {
  std::size_t len = 0, sep_len = 0;
  luaL_checklstring(L, 1, &len);
  luaL_checkinteger(L, 2);
  luaL_optlstring(L, 3, "", &sep_len);
  if (len + sep_len == 0) {
    lua_pushliteral(L, "");
    return 1;
  }
  lua_pushvalue(L, lua_upvalueindex(1));
  lua_insert(L, 1);
  lua_call(L, lua_gettop(L) - 1, 1);
  return 1;
}

// Plain search only: Lua patterns can backtrack for exponential time inside C.
int sandbox_string_find(lua_State* L) {
  luaL_checkstring(L, 1);
  luaL_checkstring(L, 2);
  const lua_Integer init = luaL_optinteger(L, 3, 1);
  lua_settop(L, 2);
  lua_pushinteger(L, init);
  lua_pushboolean(L, 1);
  lua_pushvalue(L, lua_upvalueindex(1));
  lua_insert(L, 1);
  lua_call(L, 4, LUA_MULTRET);
  return lua_gettop(L);
}

int sandbox_table_move(lua_State* L) {
  const lua_Integer first = luaL_checkinteger(L, 2);
  const lua_Integer last = luaL_checkinteger(L, 3);
  if (last >= first && (last - first >= kMaxMoveRange || last - first < 0))
    return luaL_error(L, "table.move: range too large for the sandbox");
  lua_pushvalue(L, lua_upvalueindex(1));
  lua_insert(L, 1);
  lua_call(L, lua_gettop(L) - 1, 1);
  return 1;
}

// A new coroutine starts its own hook countdown, so up to hook_count - 1 of its instructions
// would never be seen if it finishes early; charging one tick per coroutine keeps the count
// an upper bound.
int sandbox_coroutine_new(lua_State* L) {
  Sandbox& box = sandbox_of(L);
  if (box.tripped || ++box.hook_ticks >= box.hook_tick_limit) {
    box.tripped = true;
    lua_sethook(L, count_hook, LUA_MASKCOUNT, 1);
    return luaL_error(L, "instruction budget exceeded (%I instructions)",
                      static_cast<lua_Integer>(box.limits().instructions));
  }
  lua_pushvalue(L, lua_upvalueindex(1));
  lua_insert(L, 1);
  lua_call(L, lua_gettop(L) - 1, 1);
  return 1;
}

// Replaces lib[name] (lib at the top of the stack) by fn with the original as its upvalue.
void wrap_field(lua_State* L, const char* name, lua_CFunction fn) {
  lua_getfield(L, -1, name);
  lua_pushcclosure(L, fn, 1);
  lua_setfield(L, -2, name);
}

void remove_field(lua_State* L, const char* name) {
  lua_pushnil(L);
  lua_setfield(L, -2, name);
}

struct OpenArgs {
  Sandbox* box;
};

int open_environment(lua_State* L) {
  auto* args = static_cast<OpenArgs*>(lua_touserdata(L, 1));
  luaL_requiref(L, LUA_GNAME, luaopen_base, 1);
  luaL_requiref(L, LUA_COLIBNAME, luaopen_coroutine, 1);
  luaL_requiref(L, LUA_TABLIBNAME, luaopen_table, 1);
  luaL_requiref(L, LUA_STRLIBNAME, luaopen_string, 1);
  luaL_requiref(L, LUA_MATHLIBNAME, luaopen_math, 1);
  luaL_requiref(L, LUA_UTF8LIBNAME, luaopen_utf8, 1);
  lua_settop(L, 1);

  lua_pushglobaltable(L);
  remove_field(L, "dofile");
  remove_field(L, "loadfile");
  remove_field(L, "warn");
  wrap_field(L, "load", sandbox_load);
  wrap_field(L, "collectgarbage", sandbox_collectgarbage);
  wrap_field(L, "setmetatable", sandbox_setmetatable);
  lua_pushcfunction(L, sandbox_print);
  lua_setfield(L, -2, "print");

  lua_getfield(L, -1, LUA_MATHLIBNAME);
  remove_field(L, "random");
  remove_field(L, "randomseed");
  lua_pop(L, 1);

  lua_getfield(L, -1, LUA_STRLIBNAME);
  remove_field(L, "dump");
  remove_field(L, "match");
  remove_field(L, "gmatch");
  remove_field(L, "gsub");
  wrap_field(L, "find", sandbox_string_find);
  wrap_field(L, "rep", sandbox_string_rep);
  lua_pop(L, 1);

  lua_getfield(L, -1, LUA_COLIBNAME);
  wrap_field(L, "create", sandbox_coroutine_new);
  wrap_field(L, "wrap", sandbox_coroutine_new);
  lua_pop(L, 1);

  lua_getfield(L, -1, LUA_TABLIBNAME);
  wrap_field(L, "move", sandbox_table_move);
  lua_pop(L, 1);

  // The string metatable is reachable from every string; hide it so a script cannot rewire
  // string methods behind the host's back.
  lua_pushliteral(L, "");
  lua_getmetatable(L, -1);
  lua_pushboolean(L, 0);
  lua_setfield(L, -2, "__metatable");
  lua_pop(L, 2);

  lua_pop(L, 1);  // globals
  open_fms_library(L, args->box);
  return 0;
}

// Warnings (e.g. from a failing finalizer of the host's own objects) go to the log sink.
void warn_to_log(void* ud, const char* message, int /*tocont*/) {
  auto* box = static_cast<Sandbox*>(ud);
  log_line(*box, message, std::strlen(message));
}

std::string stem_of(const std::string& file) {
  const auto slash = file.find_last_of('/');
  return slash == std::string::npos ? file : file.substr(slash + 1);
}

}  // namespace

Sandbox& sandbox_of(lua_State* L) {
  void* ud = nullptr;
  lua_getallocf(L, &ud);
  return *static_cast<Sandbox*>(ud);
}

Sandbox::Sandbox(std::string script_name, std::string file, Limits limits, HostHooks host_hooks)
    : hooks(std::move(host_hooks)),
      name_(std::move(script_name)),
      file_(std::move(file)),
      limits_(limits) {
  if (limits_.instructions < 1) limits_.instructions = 1;
  hook_count = limits_.instructions < kInstructionGranularity
                   ? static_cast<int>(limits_.instructions)
                   : kInstructionGranularity;
  hook_tick_limit = (limits_.instructions + hook_count - 1) / hook_count;
  L_ = lua_newstate(budget_alloc, this);
  if (!L_)
    throw ScriptError(ScriptError::Kind::kMemoryBudget, name_, stem_of(file_), 0,
                      "memory budget too small to create a Lua state");
  lua_setwarnf(L_, warn_to_log, this);
  OpenArgs args{this};
  if (!run(open_environment, &args)) {
    const ScriptError e = error(ScriptError::Kind::kRuntime);
    lua_close(L_);
    L_ = nullptr;
    throw e;
  }
}

Sandbox::~Sandbox() {
  if (L_) lua_close(L_);
}

bool Sandbox::run(lua_CFunction fn, void* arg) {
  refused_ = disabled_;
  if (disabled_) return false;
  hook_ticks = 0;
  tripped = false;
  lua_settop(L_, 0);
  lua_sethook(L_, count_hook, LUA_MASKCOUNT, hook_count);
  lua_pushcfunction(L_, message_handler);
  lua_pushcfunction(L_, fn);
  lua_pushlightuserdata(L_, arg);
  last_status_ = lua_pcall(L_, 1, 0, 1);
  if (last_status_ == LUA_OK) {
    lua_settop(L_, 0);
    return true;
  }
  std::size_t len = 0;
  const char* message = lua_type(L_, -1) == LUA_TSTRING ? lua_tolstring(L_, -1, &len) : nullptr;
  constexpr std::size_t kMaxMessage = 2000;  // a script may raise a megabyte-long error
  if (message) {
    last_message_.assign(message, len < kMaxMessage ? len : kMaxMessage);
  } else {
    last_message_ = "error object is not a string";
  }
  lua_settop(L_, 0);
  if (tripped || last_status_ == LUA_ERRMEM) disabled_ = true;
  if (last_status_ == LUA_ERRMEM) lua_gc(L_, LUA_GCCOLLECT);
  return false;
}

ScriptError Sandbox::error(ScriptError::Kind fallback) const {
  const std::string short_file = stem_of(file_);
  ScriptError::Kind kind = fallback;
  std::string message = last_message_;
  if (refused_) {
    // reported below
  } else if (last_status_ == LUA_ERRMEM) {
    kind = ScriptError::Kind::kMemoryBudget;
    message = "memory budget exceeded (" + std::to_string(limits_.memory_bytes) + " bytes)";
  } else if (tripped) {
    kind = ScriptError::Kind::kInstructionBudget;
  } else if (last_status_ == LUA_ERRERR) {
    message = "error while handling an error: " + message;
  }
  if (refused_) {
    kind = ScriptError::Kind::kDisabled;
    message = "script disabled after an earlier budget failure (" + last_message_ + ")";
  }
  // Lua positions messages as "short_src:line: text"; take the position apart when it names
  // this script, so the check tool can print it with the path the operator typed.
  int line = 0;
  const std::string prefix = short_file + ":";
  if (message.compare(0, prefix.size(), prefix) == 0) {
    std::size_t i = prefix.size();
    int parsed = 0;
    bool digits = false;
    while (i < message.size() && message[i] >= '0' && message[i] <= '9' && parsed < 100000000) {
      parsed = parsed * 10 + (message[i] - '0');
      digits = true;
      ++i;
    }
    if (digits && i + 1 < message.size() && message[i] == ':' && message[i + 1] == ' ') {
      line = parsed;
      message = message.substr(i + 2);
    }
  }
  return ScriptError(kind, name_, short_file, line, message);
}

void Sandbox::set_source_lines(const std::string& text) {
  int line = 1;
  last_line_ = 1;
  bool blank = true;
  for (char c : text) {
    if (c == '\n') {
      if (!blank) last_line_ = line;
      ++line;
      blank = true;
    } else if (c != ' ' && c != '\t' && c != '\r') {
      blank = false;
    }
  }
  if (!blank) last_line_ = line;
}

ScriptStats Sandbox::stats() const {
  ScriptStats s;
  s.last_call_instructions = hook_ticks;
  s.memory_bytes = memory_used;
  s.peak_memory_bytes = memory_peak;
  return s;
}

}  // namespace fms::script
