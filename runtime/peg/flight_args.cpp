// The flags of the flown game (fms peg fly, the console's peg start), its JSON and its text.
#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "cli/cli.h"
#include "peg/flight.h"

namespace fms::peg {

FlightFlags::FlightFlags() {
  flags.game = settings.game;
  flags.game.cell = 10.0;
  flags.game.capture = 1.5 * flags.game.cell;  // unless given, 1.5 of the cells flown
}

void add_flight_flags(CLI::App& app, FlightFlags& t, bool allow_output) {
  FlightSettings& s = t.settings;
  add_game_flags(app, t.flags);
  app.get_option("--cell")->description("cell size in metres on the ground");
  app.get_option("--capture")->description("capture distance in metres (default 1.5 cells)");
  app.get_option("--capture")->default_str("");
  app.add_option("--altitude", s.altitude_m, "the pursuers fly at this height, m")
      ->type_name("M")
      ->check(cli::kPositive)
      ->capture_default_str();
  app.add_option("--centre,--center", t.centre,
                 "the grid's centre in local NED metres (default 0,0)")
      ->type_name("N,E")
      ->check(cli::number_list(2, 2, "N,E"));
  app.add_option("--speed", s.speed_mps, "FlyTo speed (0: the profile's cruise speed)")
      ->type_name("MPS")
      ->check(cli::kNonNegative)
      ->capture_default_str();
  app.add_option("--step-period", s.step_period_s,
                 "0: decide when every pursuer has arrived; > 0: a decision every S seconds")
      ->type_name("S")
      ->check(cli::kNonNegative)
      ->capture_default_str();
  app.add_option("--max-leg", s.max_leg_s, "a leg not arrived after S seconds is cut short")
      ->type_name("S")
      ->check(cli::kPositive)
      ->capture_default_str();
  app.add_option("--max-steps", s.max_steps, "decisions before the game counts as not captured")
      ->type_name("K")
      ->transform(cli::integer_in(1, 100000))
      ->capture_default_str();
  app.add_option("--seed", s.seed, "the scenario stream")
      ->type_name("S")
      ->transform(cli::kNonNegativeInteger)
      ->capture_default_str();
  app.get_option("--policy")->description("the Lua policy (default lua/greedy.lua)");
  if (allow_output) {
    app.add_option("--svg", t.svg,
                   "the game drawn: tracks, cells, the final map (- for standard output)")
        ->type_name("OUT");
    app.add_flag("--json", t.json, "one JSON object on standard output");
  }
}

FlightArgs flight_args(const FlightFlags& t, const std::string& lua_dir, const FlagFiles* files) {
  FlightArgs o;
  o.settings = t.settings;
  FlightSettings& s = o.settings;
  const GameFlags& flags = t.flags;
  if (!t.centre.empty()) {
    const std::vector<double> v = cli::numbers(t.centre);
    s.centre = {v[0], v[1]};
  }
  o.svg = t.svg;
  o.json = t.json;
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

FlightArgs parse_flight_args(const std::vector<std::string>& args, const std::string& lua_dir,
                             bool allow_output, const FlagFiles* files) {
  FlightFlags t;
  CLI::App app;
  app.allow_extras();
  add_flight_flags(app, t, allow_output);
  try {
    app.parse(std::vector<std::string>(args.rbegin(), args.rend()));
  } catch (const CLI::ParseError& e) {
    throw FlightUsageError(e.what());
  }
  if (!app.remaining().empty())
    throw FlightUsageError("unknown option '" + app.remaining()[0] + "'");
  return flight_args(t, lua_dir, files);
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
