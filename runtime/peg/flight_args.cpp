// The flags of the flown game (fms peg fly, the console's peg start), its JSON and its text.
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "peg/flight.h"

namespace fms::peg {

const char* const kFlightFlagsHelp =
    "  --grid N (10)  --cell M (10 m)  --altitude M (10 m)  --centre N,E (0,0)\n"
    "  --policy FILE (lua/greedy.lua)  --params FILE  --set NAME=VALUE  --reward FILE\n"
    "  --prior FILE  --seed S (1)  --max-steps K (40)  --speed MPS (cruise)\n"
    "  --step-period S (0: decide when both pursuers have arrived)  --max-leg S (60)\n"
    "  --pursuers K (2)  --view CELLS (4)  --capture M (1.5 cells)  --evader-stay P (0.2)\n"
    "  --p-miss Q (0.2)  --p-false P (0.1)\n";

FlightArgs parse_flight_args(const std::vector<std::string>& args, const std::string& lua_dir,
                             bool allow_output, const FlagFiles* files) {
  FlightArgs o;
  FlightSettings& s = o.settings;
  GameFlags flags;
  flags.game = s.game;
  flags.game.cell = 10.0;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& f = args[i];
    auto value = [&]() -> const std::string& {
      if (i + 1 >= args.size()) throw FlightUsageError(f + " needs a value");
      return args[++i];
    };
    if (parse_game_flag(args, i, flags)) continue;
    if (f == "--altitude")
      s.altitude_m = flag_number(f, value());
    else if (f == "--centre" || f == "--center") {
      const std::string& v = value();
      const auto comma = v.find(',');
      if (comma == std::string::npos) throw FlightUsageError(f + " expects N,E");
      s.centre = {flag_number(f, v.substr(0, comma)), flag_number(f, v.substr(comma + 1))};
    } else if (f == "--speed")
      s.speed_mps = flag_number(f, value());
    else if (f == "--step-period")
      s.step_period_s = flag_number(f, value());
    else if (f == "--max-leg")
      s.max_leg_s = flag_number(f, value());
    else if (f == "--max-steps")
      s.max_steps = flag_integer(f, value());
    else if (f == "--seed")
      s.seed = flag_seed(f, value());
    else if (allow_output && f == "--svg")
      o.svg = value();
    else if (allow_output && f == "--json")
      o.json = true;
    else
      throw FlightUsageError("unknown option '" + f + "'");
  }
  s.game = flags.game;
  GameConfig& g = s.game;
  o.scripts = flags.scripts;
  o.capture_given = flags.capture_given;
  if (!o.capture_given) g.capture = 1.5 * g.cell;  // the 3x3 block, as in the game
  try {
    validate(g);
  } catch (const std::invalid_argument& e) {
    throw FlightUsageError(e.what());
  }
  if (!(s.altitude_m > 0.0)) throw FlightUsageError("--altitude must be > 0");
  if (s.speed_mps < 0.0) throw FlightUsageError("--speed must be >= 0");
  if (s.step_period_s < 0.0) throw FlightUsageError("--step-period must be >= 0");
  if (!(s.max_leg_s > 0.0)) throw FlightUsageError("--max-leg must be > 0");
  if (s.max_steps < 1 || s.max_steps > 100000)
    throw FlightUsageError("--max-steps must be in 1..100000");
  o.params_file = flags.params_file;
  if (files) {
    // Every file a flag names was read by the caller: take its text, open nothing.
    const auto sent = [&](const std::string& kind, const std::string& path) {
      const auto it = files->find(kind);
      if (it == files->end() || it->second.file != path)
        throw FlightUsageError("--" + kind + " " + path +
                               ": the file's contents were not sent (the console reads the files "
                               "the flags name and sends them; the server opens no path)");
      return it->second.text;
    };
    if (!o.scripts.policy_file.empty())
      o.scripts.policy_text = sent("policy", o.scripts.policy_file);
    if (!o.scripts.reward_file.empty())
      o.scripts.reward_text = sent("reward", o.scripts.reward_file);
    if (!o.scripts.prior_file.empty()) o.scripts.prior_text = sent("prior", o.scripts.prior_file);
    script::Params params;
    if (!o.params_file.empty()) {
      o.params_text = sent("params", o.params_file);
      params = read_param_text(o.params_file, *o.params_text);
    }
    o.scripts.overrides = with_sets(std::move(params), flags.sets);
  } else {
    o.scripts.overrides = parameter_overrides(flags.params_file, flags.sets);
  }
  if (o.scripts.policy_file.empty()) o.scripts.policy_file = lua_dir + "/greedy.lua";
  return o;
}

nlohmann::json flight_json(const FlightGame& g) {
  const FlightResult& r = g.result();
  nlohmann::json pursuers = nlohmann::json::array();
  for (std::size_t k = 0; k < r.names.size(); ++k) {
    nlohmann::json p = {{"name", r.names[k]}, {"distance_m", r.distance_m[k]}};
    if (k < r.pursuer_cells.size()) p["cell"] = {r.pursuer_cells[k].x, r.pursuer_cells[k].y};
    if (k < g.targets().size()) p["target"] = {g.targets()[k].x, g.targets()[k].y};
    pursuers.push_back(p);
  }
  const GameConfig& c = g.config();
  const bool sep = std::isfinite(r.min_separation_m);
  return {{"result", to_string(r.phase)},
          {"captured", r.phase == FlightPhase::kCaptured},
          {"step", r.step},
          {"time_flown_s", r.time_flown_s},
          {"takeoff_s", r.t_start_s},
          {"min_separation_m", sep ? nlohmann::json(r.min_separation_m) : nlohmann::json()},
          {"pursuers", pursuers},
          {"evader", {r.evader.x, r.evader.y}},
          {"captured_by", r.captured_by >= 0
                              ? nlohmann::json(r.names[static_cast<std::size_t>(r.captured_by)])
                              : nlohmann::json()},
          {"late_legs", r.late_legs},
          {"message", r.message},
          {"grid", c.grid},
          {"cell_m", c.cell},
          {"seed", g.settings().seed},
          {"max_steps", g.settings().max_steps}};
}

std::string flight_text(const FlightGame& g) {
  const FlightResult& r = g.result();
  char b[256];
  std::string s = to_string(r.phase);
  if (r.phase == FlightPhase::kTakeoff) {
    s += " to the start cells";
  } else {
    std::snprintf(b, sizeof b, " at step %d of %d, %.1f s flown", r.step, g.settings().max_steps,
                  r.time_flown_s);
    s += b;
  }
  if (r.captured_by >= 0) s += " by " + r.names[static_cast<std::size_t>(r.captured_by)];
  for (std::size_t k = 0; k < r.names.size(); ++k) {
    s += (k == 0 ? "; " : ", ") + r.names[k];
    if (k < r.pursuer_cells.size() && r.phase != FlightPhase::kTakeoff) {
      std::snprintf(b, sizeof b, " at (%d,%d)", r.pursuer_cells[k].x, r.pursuer_cells[k].y);
      s += b;
    }
    if (!g.finished() && k < g.targets().size()) {
      std::snprintf(b, sizeof b, " to (%d,%d)", g.targets()[k].x, g.targets()[k].y);
      s += b;
    }
    std::snprintf(b, sizeof b, " flew %.1f m", r.distance_m[k]);
    s += b;
  }
  std::snprintf(b, sizeof b, "; evader at (%d,%d)", r.evader.x, r.evader.y);
  s += b;
  if (std::isfinite(r.min_separation_m)) {
    std::snprintf(b, sizeof b, "; min separation %.1f m", r.min_separation_m);
    s += b;
  }
  if (r.late_legs > 0) s += "; " + std::to_string(r.late_legs) + " legs cut short";
  if (!r.message.empty()) s += ": " + r.message;
  return s;
}

}  // namespace fms::peg
