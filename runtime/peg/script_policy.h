// The game played by Lua scripts: a policy (with its parameter file and overrides), and
// optionally an operator's reward script (weights the maps the policy reads) and prior script
// (the initial evader map, from which the evader's start is also drawn).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "peg/search.h"
#include "script/script_host.h"

namespace fms::peg {

struct ScriptSetup {
  std::string policy_file;
  script::Params overrides;  // the parameter file, then --set NAME=VALUE
  std::string reward_file;   // empty: none
  std::string prior_file;    // empty: uniform
  // A script's text when the caller has it already (the console reads its files where the
  // operator is and sends them): then no file is opened, and the *_file is only its name.
  std::optional<std::string> policy_text, reward_text, prior_text;
};

// Loads and dry-runs every script once (throws script::ScriptError or std::runtime_error), then
// returns a factory making one independent set of Lua states per worker.
DeciderFactory script_factory(const ScriptSetup& setup);
// The initial map of an N x N game: the prior script applied to the uniform map, or empty.
std::vector<double> script_prior(const ScriptSetup& setup, int n);
// A parameter file: a JSON object of numbers, booleans and strings, or an object whose
// "params" member is one (the files `fms peg search --out` writes). Throws on bad input.
script::Params read_param_file(const std::string& path);
// The same, of a parameter file's text (`name` for the messages).
script::Params read_param_text(const std::string& name, const std::string& text);
// A search's start point from a parameter file (an earlier --out): its numeric params. Throws
// as read_param_file does.
ParamSet start_point(const std::string& path);
// How the game a parameter file was searched on (the "game" member `fms peg search --out`
// writes) differs from `game`, as flags: "--p-false 0.05 (here 0.1)". Capture is compared in
// cells (the flown game scales it with the cell). Empty when they agree, or when the file
// records no game. Throws as read_param_file does.
std::string param_file_game_differences(const std::string& path, const GameConfig& game);
std::string param_text_game_differences(const std::string& name, const std::string& text,
                                        const GameConfig& game);
// The file `fms peg search --out` writes, atomically (a temporary beside it, then renamed): the
// params found and their value, the search's settings and game, and the command that found them.
void write_param_file(const std::string& path, const SearchResult& result,
                      const SearchSettings& settings, const GameConfig& game, int ranks,
                      int threads, const std::string& command);

}  // namespace fms::peg
