// Internal: one sandboxed lua_State with its memory and instruction budgets.
//
// Debian's liblua5.4 is C, so a Lua error is a longjmp. The rule in runtime/script is therefore:
// C++ code calls exactly three raising-safe things on a state (push a light C function, push a
// light userdata, lua_pcall); everything else runs inside a "trampoline" lua_CFunction started
// by Sandbox::run. Trampolines and bindings hold no object with a destructor in their frames;
// anything needing C++ (strings, maps, user callbacks) goes through a small noexcept helper
// that returns before the trampoline calls Lua again.
#pragma once

#include <lua.hpp>

#include <cstddef>
#include <cstdint>
#include <string>

#include "script/script_host.h"

namespace fms::script {

// What the ctx helpers may read during one call; null between calls.
struct CallContext {
  const PlannerView* view = nullptr;
  const Uniform01* uniform = nullptr;
};

class Sandbox {
 public:
  // Creates the state with the curated environment. Throws ScriptError if the budget is too
  // small for even that.
  Sandbox(std::string script_name, std::string file, Limits limits, HostHooks hooks);
  ~Sandbox();
  Sandbox(const Sandbox&) = delete;
  Sandbox& operator=(const Sandbox&) = delete;

  lua_State* state() const { return L_; }

  // Runs fn with one light userdata argument in protected mode under a fresh instruction
  // budget. Returns false on failure; error() then describes it. A budget failure disables
  // the sandbox: every later run fails at once.
  bool run(lua_CFunction fn, void* arg);

  // The last failure; `fallback` is the kind for an ordinary Lua error (syntax, API, runtime).
  ScriptError error(ScriptError::Kind fallback) const;
  // Line used for errors about the script as a whole (its last non-blank line, where its
  // `return` statement usually is).
  int whole_script_line() const { return last_line_; }
  void set_source_lines(const std::string& text);

  void set_name(std::string name) { name_ = std::move(name); }
  const std::string& name() const { return name_; }
  const std::string& file() const { return file_; }
  bool disabled() const { return disabled_; }
  const Limits& limits() const { return limits_; }
  ScriptStats stats() const;

  CallContext call;
  HostHooks hooks;
  std::string scratch;  // message buffer for noexcept helpers (e.g. a VCL diagnostic)

  // Used by the C callbacks (allocator, count hook).
  std::size_t memory_used = 0;
  std::size_t memory_peak = 0;
  std::int64_t hook_ticks = 0;  // count-hook firings in this call
  std::int64_t hook_tick_limit = 0;
  int hook_count = kInstructionGranularity;
  bool tripped = false;  // the instruction budget ran out in this call

 private:
  lua_State* L_ = nullptr;
  std::string name_, file_;
  Limits limits_;
  bool disabled_ = false;
  bool refused_ = false;  // the last run was refused because the sandbox is disabled
  int last_status_ = LUA_OK;
  std::string last_message_;
  int last_line_ = 1;
};

// The Sandbox that owns a state (its allocator's user data).
Sandbox& sandbox_of(lua_State* L);

// bindings.cpp: the global `fms` table and the ctx object, created inside a trampoline.
void open_fms_library(lua_State* L, Sandbox* box);
// Pushes a new read-only ctx userdata; its field table is left at the top above it.
void push_ctx(lua_State* L, Sandbox* box);
// Refreshes the per-decision fields of a ctx field table at `index` from box->call.view.
void refresh_ctx_fields(lua_State* L, int index, const PlannerView& view);

// Parses an action value at `index` (integer 0..8 or name). Returns -1 if it is not one.
int to_action(lua_State* L, int index);

}  // namespace fms::script
