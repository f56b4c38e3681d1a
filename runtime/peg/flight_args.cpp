// The flags of the flown game (fms peg fly, the console's peg start) and its SVG.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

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

void write_flight_svg(const std::string& path, const FlightTrace& t, const FlightResult& r) {
  // Map north/east to the page: east right, north up, 10 px margin, about 600 px wide.
  const int n = t.grid;
  const double side = n * t.cell;
  const double scale = 600.0 / side, margin = 20.0;
  const double north0 = t.centre.x() + 0.5 * side, east0 = t.centre.y() - 0.5 * side;
  // Page coordinates of a point (north, east), and as "x,y" for a polyline.
  const auto page = [&](const Eigen::Vector2d& ne) {
    return Eigen::Vector2d(margin + (ne.y() - east0) * scale, margin + (north0 - ne.x()) * scale);
  };
  const auto px = [&](const Eigen::Vector2d& ne) {
    const Eigen::Vector2d p = page(ne);
    char b[64];
    std::snprintf(b, sizeof b, "%.1f,%.1f", p.x(), p.y());
    return std::string(b);
  };
  const auto centre = [&](Cell c) {
    const double mid = 0.5 * (n + 1);
    return Eigen::Vector2d(t.centre.x() + t.cell * (mid - c.y),
                           t.centre.y() + t.cell * (c.x - mid));
  };
  std::ostringstream o;
  const double w = 600.0 + 2 * margin;
  o << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << w << "\" height=\"" << w + 40
    << "\" viewBox=\"0 0 " << w << " " << w + 40 << "\">\n";
  o << "<title>fms peg fly: " << to_string(r.phase) << " at step " << r.step << "</title>\n";
  o << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  double top = 0.0;
  for (double p : t.final_map) top = std::max(top, p);
  const double cpx = t.cell * scale;
  o << "<g id=\"map\" stroke=\"#ccc\" stroke-width=\"0.5\">\n";
  for (int y = 1; y <= n; ++y)
    for (int x = 1; x <= n; ++x) {
      const std::size_t i = static_cast<std::size_t>(y - 1) * n + static_cast<std::size_t>(x - 1);
      // sqrt: a map after a detection is sharply peaked; the rest should still show.
      const double p = i < t.final_map.size() && top > 0 ? std::sqrt(t.final_map[i] / top) : 0.0;
      char fill[16];
      const int shade = static_cast<int>(std::lround(255 - 200 * p));
      std::snprintf(fill, sizeof fill, "#%02x%02xff", shade, shade);
      o << "<rect x=\"" << margin + (x - 1) * cpx << "\" y=\"" << margin + (y - 1) * cpx
        << "\" width=\"" << cpx << "\" height=\"" << cpx << "\" fill=\"" << fill << "\"/>\n";
    }
  o << "</g>\n";
  const char* colours[] = {"#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2"};
  for (std::size_t k = 0; k < t.tracks.size(); ++k) {
    const char* c = colours[k % 6];
    o << "<polyline id=\"track" << k + 1 << "\" fill=\"none\" stroke=\"" << c
      << "\" stroke-width=\"2\" points=\"";
    for (const Eigen::Vector2d& p : t.tracks[k]) o << px(p) << " ";
    o << "\"/>\n";
    if (!t.tracks[k].empty()) {
      const Eigen::Vector2d end = page(t.tracks[k].back());
      o << "<circle cx=\"" << end.x() << "\" cy=\"" << end.y() << "\" r=\"5\" fill=\"" << c
        << "\"/>\n";
    }
  }
  o << "<polyline id=\"evader\" fill=\"none\" stroke=\"black\" stroke-width=\"1.5\" "
       "stroke-dasharray=\"4,3\" points=\"";
  for (const Cell c : t.evader) o << px(centre(c)) << " ";
  o << "\"/>\n";
  if (!t.evader.empty()) {
    const Eigen::Vector2d end = page(centre(t.evader.back()));
    o << "<rect x=\"" << end.x() - 5 << "\" y=\"" << end.y() - 5
      << "\" width=\"10\" height=\"10\" fill=\"black\"/>\n";
  }
  char caption[256];
  std::snprintf(caption, sizeof caption,
                "%dx%d cells of %.0f m: %s at step %d, %.1f s flown, min separation %.1f m", n, n,
                t.cell, to_string(r.phase), r.step, r.time_flown_s,
                std::isfinite(r.min_separation_m) ? r.min_separation_m : 0.0);
  o << "<text x=\"" << margin << "\" y=\"" << w + 5
    << "\" font-family=\"sans-serif\" font-size=\"13\">" << caption << "</text>\n";
  o << "<text x=\"" << margin << "\" y=\"" << w + 25
    << "\" font-family=\"sans-serif\" font-size=\"13\">pursuers: tracks (dot: end); "
       "evader: dashed (square: end); blue: final evader map (sqrt)</text>\n";
  o << "</svg>\n";
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!(f << o.str())) throw std::ios_base::failure("cannot write " + path);
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0)
    throw std::ios_base::failure("cannot write " + path);
}

}  // namespace fms::peg
