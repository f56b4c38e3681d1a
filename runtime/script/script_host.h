// The Lua host's public face: the planner view a policy reads, the sandboxed script kinds
// (policy, reward, prior) and the policy slot that swaps policies atomically.
// The Lua side of this contract is documented in docs/lua-api.md.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "peg/features.h"
#include "peg/grid.h"
#include "result/result.h"

namespace fms::script {

// The grid, action and planner-view types live in runtime/peg; the script host keeps their
// old names so that bindings and embedders read the same.
using peg::Action;
using peg::action_from_name;
using peg::action_name;
using peg::belief_at;
using peg::Cell;
using peg::chebyshev;
using peg::euclidean;
using peg::frontier_mass;
using peg::heading_mass;
using peg::kActionCount;
using peg::mass_disc;
using peg::mass_rect;
using peg::move_clamped;
using peg::PlannerView;
using peg::step;
using peg::validate;
using peg::VisibilityShape;
using peg::visible_from;
using peg::visible_mass;
using peg::weight_at;

// The host's uniform random stream in [0, 1). Policies draw from it through ctx.random() and
// the host samples stochastic decisions from it; a policy never owns a generator.
using Uniform01 = std::function<double()>;

// Per-script budgets. Instructions are counted per call (load, init, act, weight, ...), checked
// every kInstructionGranularity VM instructions.
struct Limits {
  std::size_t memory_bytes = std::size_t{4} << 20;
  std::int64_t instructions = 1'000'000;
};
inline constexpr int kInstructionGranularity = 1000;

// A failure of a script, never of the host. what() is "script 'NAME': FILE:LINE: message"
// (":LINE" is left out when the error has no position, e.g. memory exhaustion).
// Loading a script (and the dry run of a swap) returns it as a Result's Error (to_error());
// a script that fails later, inside act/weights/apply (deep in a game, a search or a flight),
// throws it, and the game's boundary (peg::ScriptPolicy, the console's service) reports it.
class ScriptError : public std::runtime_error {
 public:
  enum class Kind { kSyntax, kApi, kRuntime, kInstructionBudget, kMemoryBudget, kDisabled };
  ScriptError(Kind kind, std::string script, std::string file, int line, std::string message);
  Kind kind() const { return kind_; }
  const std::string& script() const { return script_; }
  const std::string& file() const { return file_; }
  int line() const { return line_; }  // 0 when unknown
  const std::string& message() const { return message_; }
  std::string location() const;  // "FILE:LINE: message" as the check tool prints it
  // As the one result type carries it: the message at FILE:LINE, `code` kind_name(kind()).
  Error to_error() const;
  // "syntax", "api", "runtime", "instruction_budget", "memory_budget", "disabled".
  static const char* kind_name(Kind kind);
  // A loader's error thrown again, for code that reports scripts by exception (the game's
  // boundary): what() as the loader's ScriptError said it (a failed load's script is named
  // after its file).
  [[noreturn]] static void raise(const Error& error);

 private:
  Kind kind_;
  std::string script_, file_;
  int line_;
  std::string message_;
};

// Parameter overrides from the host (a parameter file). Only keys the script declares in its
// `params` table may be overridden, with a value of the same Lua type.
using ParamValue = std::variant<double, bool, std::string>;
using Params = std::map<std::string, ParamValue>;
// Parses a parameter file: a JSON object of numbers, booleans and strings, or an object whose
// "params" member is one (the file `fms peg search --out` writes; its other members are not
// parameters). Every command that takes --params reads it here. The error says what is wrong.
Result<Params> parse_params_json(std::string_view text);

// The script's text and the file name used in its messages (the chunk name).
struct Source {
  std::string file;
  std::string text;
};
// Reads a file (an I/O error: "cannot read PATH: why").
Result<Source> read_source(const std::string& path);

// Services the embedding code offers to scripts. With no vcl handler, fms.vcl raises
// "fms.vcl: no vehicle link in this context". The vcl handler reports a rejected command by
// throwing std::runtime_error with the compiler's diagnostic; the script sees a Lua error.
// Dry runs (check_policy, and so every swap) never call vcl: they call vcl_check (compile
// and check only, same error convention) if set, and otherwise accept the text unchecked.
struct HostHooks {
  std::function<void(std::string_view)> vcl;
  std::function<void(std::string_view)> vcl_check;
  std::function<void(std::string_view)> log;  // print() and fms.log(); null discards
};

struct Decision {
  Action action = Action::kStay;
  bool sampled = false;  // act returned a distribution; the host drew one uniform to sample it
  std::array<double, kActionCount> distribution{};  // normalised; one-hot for a plain action
};

struct ScriptStats {
  std::int64_t last_call_instructions = 0;  // in units of kInstructionGranularity
  std::size_t memory_bytes = 0;             // currently allocated by the script's state
  std::size_t peak_memory_bytes = 0;
};

class Sandbox;
struct CheckResult;

// A policy script loaded into its own lua_State. Not thread-safe: one thread at a time (the
// PolicySlot serialises). A policy that exhausts a budget is disabled: every later act throws.
class Policy {
 public:
  static Result<std::unique_ptr<Policy>> load(const Source& source, const Params& overrides = {},
                                              Limits limits = {}, HostHooks hooks = {});
  ~Policy();
  Policy(const Policy&) = delete;
  Policy& operator=(const Policy&) = delete;

  const std::string& name() const { return name_; }
  const std::string& file() const;
  Params params() const { return params_; }  // effective values after overrides
  // Calls init(ctx) first if the policy has not been initialised since load or reset().
  Decision act(const PlannerView& view, const Uniform01& uniform);
  void reset() { initialised_ = false; }
  bool disabled() const;
  ScriptStats stats() const;

 private:
  Policy() = default;
  // load() and the dry run's, throwing ScriptError.
  static std::unique_ptr<Policy> load_unchecked(const Source& source, const Params& overrides,
                                                Limits limits, HostHooks hooks);
  friend Result<CheckResult> check_policy(const Source&, const Params&, Limits, HostHooks);
  std::unique_ptr<Sandbox> box_;
  std::string name_;
  Params params_;
  int act_ref_ = 0, init_ref_ = 0, ctx_ref_ = 0, fields_ref_ = 0;
  bool initialised_ = false;
};

// The probe context used for dry runs: a 10x10 grid, uniform belief, two pursuers.
const PlannerView& probe_view();
// A fixed-seed uniform stream for dry runs (deterministic).
Uniform01 probe_uniform(std::uint64_t seed = 1);

// The validation every swap performs: load, check the API, init + act on the probe context
// within budget. Returns the probe decision, or the script's error (ScriptError::to_error).
struct CheckResult {
  std::string name;
  Params params;
  Decision probe_decision;
  ScriptStats stats;
  std::vector<std::string> probe_vcl;  // what the dry run passed to fms.vcl (not sent)
};
Result<CheckResult> check_policy(const Source& source, const Params& overrides = {},
                                 Limits limits = {}, HostHooks hooks = {});

// The running policy of one vehicle (or one planner worker). act() and swap()/rollback() may be
// called from different threads: a swap validates the new script without blocking decisions,
// then replaces the running policy between two decisions.
class PolicySlot {
 public:
  explicit PolicySlot(Limits limits = {}, HostHooks hooks = {});
  ~PolicySlot();
  // On failure the script's error, and the running policy stays.
  Result<> swap(const Source& source, const Params& overrides = {});
  // Makes the previous policy the running one again (and the running one the previous).
  // Returns false if there is no previous policy.
  bool rollback();
  // Throws std::logic_error if no policy is loaded, ScriptError if the policy fails.
  Decision act(const PlannerView& view, const Uniform01& uniform);
  std::string running_name() const;
  std::string previous_name() const;
  std::uint64_t generation() const;  // increments on every successful swap or rollback

 private:
  Limits limits_;
  HostHooks hooks_;
  mutable std::mutex mutex_;  // guards the pointers and serialises calls into the running state
  std::shared_ptr<Policy> running_, previous_;
  std::uint64_t generation_ = 0;
};

// An operator objective as a weight per cell, optionally time-varying: the script returns
// { name, params, weight = function(x, y, t) -> number >= 0 }.
class RewardScript {
 public:
  static Result<std::unique_ptr<RewardScript>> load(const Source& source,
                                                    const Params& overrides = {},
                                                    Limits limits = {}, HostHooks hooks = {});
  ~RewardScript();
  const std::string& name() const { return name_; }
  // Row-major weights for every cell at time step t (one budget for the whole map).
  std::vector<double> weights(int width, int height, int t);

 private:
  RewardScript() = default;
  std::unique_ptr<Sandbox> box_;
  std::string name_;
  int weight_ref_ = 0;
};

// A priori knowledge: the script returns { name, params, regions = function(grid) -> list }
// where each entry is { p = prob, rect = {x1,y1,x2,y2} | disc = {x,y,r} | cell = {x,y} }.
// apply() rescales the belief so that each (disjoint) region holds its stated probability and
// the rest of the grid holds 1 - sum(p), keeping the shape of the belief inside each part.
class PriorScript {
 public:
  static Result<std::unique_ptr<PriorScript>> load(const Source& source,
                                                   const Params& overrides = {}, Limits limits = {},
                                                   HostHooks hooks = {});
  ~PriorScript();
  const std::string& name() const { return name_; }
  std::vector<double> apply(std::span<const double> belief, int width, int height);

 private:
  PriorScript() = default;
  std::unique_ptr<Sandbox> box_;
  std::string name_;
  int regions_ref_ = 0;
};

inline constexpr int kMaxPriorStatements = 256;

}  // namespace fms::script
