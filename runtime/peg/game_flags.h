// The game's command-line flags, parsed alike by `fms peg eval|search|table1`, `fms peg fly`
// and the console's `peg start` (docs/peg.md lists them).
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "peg/game.h"
#include "peg/script_policy.h"

namespace CLI {
class App;
}

namespace fms::peg {

// A malformed flag (unknown, missing or non-numeric value, out of range): a usage error.
struct FlagError : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

// FLAG's value as a finite number, an integer (|v| <= 1e9) or a seed (an integer >= 0); a
// FlagError names FLAG and what it got.
double flag_number(const std::string& flag, const std::string& text);
int flag_integer(const std::string& flag, const std::string& text);
std::uint64_t flag_seed(const std::string& flag, const std::string& text);

// What the game flags set: the rules of the game and the scripts that play it.
struct GameFlags {
  GameConfig game;
  ScriptSetup scripts;  // policy, reward and prior files (the overrides: parameter_overrides)
  std::string params_file;
  std::vector<std::string> sets;  // --set NAME=VALUE, in the order given
  bool capture_given = false;
};
// Declares the game flags (--grid --cell --pursuers --view --capture --evader-stay --p-miss
// --p-false --policy --params --set --reward --prior) on the command line `app` (CLI11), in
// the help group "game flags", parsed into `flags` (which outlives the parse; its values
// before the parse are the defaults the help shows). The ranges are validate()'s.
void add_game_flags(CLI::App& app, GameFlags& flags);
// The parameter file (none if empty), then each NAME=VALUE over it (true, false or a number).
script::Params parameter_overrides(const std::string& params_file,
                                   const std::vector<std::string>& sets);
// Each NAME=VALUE over `params` (parameters read already).
script::Params with_sets(script::Params params, const std::vector<std::string>& sets);

// The flags that name a file: --policy, --params, --reward, --prior.
const std::vector<std::string>& file_flags();
// The files those flags name, read by the caller where the operator is (the console sends them
// over the link), by flag without its dashes ("policy", "params", "reward", "prior"): the name
// the flag gave and the text. A parser given them opens no file a flag names.
using FlagFiles = std::map<std::string, script::Source>;

}  // namespace fms::peg
