#include "peg/game_flags.h"

#include <cmath>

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

bool parse_game_flag(const std::vector<std::string>& args, std::size_t& i, GameFlags& flags) {
  const std::string& f = args[i];
  auto value = [&]() -> const std::string& {
    if (i + 1 >= args.size()) throw FlagError(f + " needs a value");
    return args[++i];
  };
  GameConfig& g = flags.game;
  if (f == "--grid")
    g.grid = flag_integer(f, value());
  else if (f == "--cell")
    g.cell = flag_number(f, value());
  else if (f == "--pursuers")
    g.pursuers = flag_integer(f, value());
  else if (f == "--view")
    g.view = flag_integer(f, value());
  else if (f == "--capture") {
    g.capture = flag_number(f, value());
    flags.capture_given = true;
  } else if (f == "--evader-stay")
    g.evader_stay = flag_number(f, value());
  else if (f == "--p-miss")
    g.p_miss = flag_number(f, value());
  else if (f == "--p-false")
    g.p_false = flag_number(f, value());
  else if (f == "--policy")
    flags.scripts.policy_file = value();
  else if (f == "--params")
    flags.params_file = value();
  else if (f == "--set")
    flags.sets.push_back(value());
  else if (f == "--reward")
    flags.scripts.reward_file = value();
  else if (f == "--prior")
    flags.scripts.prior_file = value();
  else
    return false;
  return true;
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
