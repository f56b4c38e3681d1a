#include "peg/game_flags.h"

#include <CLI/CLI.hpp>

#include <cmath>

#include "cli/cli.h"

namespace fms::peg {

double flag_number(const std::string& flag, const std::string& text) {
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || !std::isfinite(v))
    throw FlagError(flag + " expects a number, got '" + text + "'");
  return v;
}

int flag_integer(const std::string& flag, const std::string& text) {
  const double v = flag_number(flag, text);
  if (v != std::floor(v) || std::fabs(v) > 1e9)
    throw FlagError(flag + " expects an integer, got '" + text + "'");
  return static_cast<int>(v);
}

std::uint64_t flag_seed(const std::string& flag, const std::string& text) {
  const double v = flag_number(flag, text);
  if (v < 0 || v != std::floor(v) || v > 9e15) throw FlagError(flag + " expects an integer >= 0");
  return static_cast<std::uint64_t>(v);
}

void add_game_flags(CLI::App& app, GameFlags& flags) {
  const std::string group = "game flags";
  GameConfig& g = flags.game;
  const CLI::Validator integer = cli::integer_in(-1'000'000'000, 1'000'000'000);
  app.add_option("--grid", g.grid, "the field is N x N cells")
      ->type_name("N")
      ->transform(integer)
      ->capture_default_str()
      ->group(group);
  app.add_option("--cell", g.cell, "cell size in metres")
      ->type_name("M")
      ->check(cli::kFinite)
      ->capture_default_str()
      ->group(group);
  app.add_option("--pursuers", g.pursuers, "n_p")
      ->type_name("K")
      ->transform(integer)
      ->capture_default_str()
      ->group(group);
  app.add_option("--view", g.view, "visibility: the cells within Chebyshev distance CELLS")
      ->type_name("CELLS")
      ->transform(integer)
      ->capture_default_str()
      ->group(group);
  app.add_option("--capture", g.capture, "capture distance in metres")
      ->type_name("M")
      ->check(cli::kFinite)
      ->capture_default_str()
      ->each([&flags](const std::string&) { flags.capture_given = true; })
      ->group(group);
  app.add_option("--evader-stay", g.evader_stay, "the evader stays with probability P")
      ->type_name("P")
      ->check(cli::kFinite)
      ->capture_default_str()
      ->group(group);
  app.add_option("--p-miss", g.p_miss, "false-negative rate of the sensor")
      ->type_name("Q")
      ->check(cli::kFinite)
      ->capture_default_str()
      ->group(group);
  app.add_option("--p-false", g.p_false, "false-positive rate of the sensor")
      ->type_name("P")
      ->check(cli::kFinite)
      ->capture_default_str()
      ->group(group);
  app.add_option("--policy", flags.scripts.policy_file, "the Lua policy")
      ->type_name("FILE")
      ->group(group);
  app.add_option("--params", flags.params_file, "a parameter file over the script's params")
      ->type_name("FILE")
      ->group(group);
  app.add_option("--set", flags.sets,
                 "a parameter over the file's (repeatable; true, false or a number)")
      ->type_name("NAME=VALUE")
      ->group(group);
  app.add_option("--reward", flags.scripts.reward_file, "an operator's reward script")
      ->type_name("FILE")
      ->group(group);
  app.add_option("--prior", flags.scripts.prior_file, "a prior script (the initial map)")
      ->type_name("FILE")
      ->group(group);
}

const std::vector<std::string>& file_flags() {
  static const std::vector<std::string> kFlags = {"--policy", "--params", "--reward", "--prior"};
  return kFlags;
}

script::Params parameter_overrides(const std::string& params_file,
                                   const std::vector<std::string>& sets) {
  return with_sets(params_file.empty() ? script::Params{} : read_param_file(params_file), sets);
}

script::Params with_sets(script::Params p, const std::vector<std::string>& sets) {
  for (const std::string& set : sets) {
    const auto eq = set.find('=');
    if (eq == std::string::npos || eq == 0)
      throw FlagError("--set expects NAME=VALUE, got '" + set + "'");
    const std::string name = set.substr(0, eq), text = set.substr(eq + 1);
    if (text == "true" || text == "false")
      p[name] = text == "true";
    else
      p[name] = flag_number("--set " + name, text);
  }
  return p;
}

}  // namespace fms::peg
