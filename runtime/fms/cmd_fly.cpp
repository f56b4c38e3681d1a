// fms fly MISSION... : compile (or load and verify) each mission, fly it with the sequencer, the
// flight modes and the NMPC tracker in the simulator, one vehicle per mission in one world, and
// report mode by mode. docs/operator-guide.md explains the output and the SVG.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <limits>
#include <memory>
#include <numbers>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "bytecode.h"
#include "commands.h"
#include "compiler.h"
#include "dynamic.h"
#include "events.h"
#include "mode.h"
#include "model/model.h"
#include "nmpc/nmpc.h"
#include "path/track_metrics.h"
#include "sequencer.h"
#include "sim/sim.h"
#include "vehicle_profile.h"

namespace fms {

namespace {

constexpr const char* kFlyUsage =
    "usage: fms fly MISSION.vcl|MISSION.vclb [MISSION...] [options]\n"
    "\n"
    "Compiles each .vcl (diagnostics as vclc prints them) or loads each .vclb through the\n"
    "verifier, then flies every mission in the simulator, one vehicle per mission in one world,\n"
    "with the NMPC tracker (collision avoidance between vehicles on). Prints one line per mode\n"
    "as it starts and ends, then a summary. Exit status: 0 every mission completed, 1 a mission\n"
    "was rejected or a failsafe ended it, 2 usage or I/O error.\n"
    "\n"
    "options:\n"
    "  --vehicle FILE     vehicle profile (JSON; default: the built-in small helicopter)\n"
    "  --wind N,E[,G]     steady wind blowing towards north at N m/s and east at E m/s, plus\n"
    "                     gusts of standard deviation G m/s (default calm)\n"
    "  --seed N           simulator seed (default 1)\n"
    "  --start X,Y        where the vehicle starts on the ground, one per mission in order\n"
    "                     (default: below the first abs TakeoffTo target, else the origin)\n"
    "  --svg OUT.svg      top view and altitude profile: reference, flown path, waypoints\n"
    "  --log OUT.csv      per-tick telemetry (CSV; JSON lines if the name ends in .jsonl)\n"
    "  --realtime         fly at wall-clock speed (default: as fast as it computes)\n"
    "  --max-time S       give up after S simulated seconds (default 1800)\n"
    "  --at T,[V:]ACTION  dynamic mode: at simulated time T, for vehicle V (default 0): pause,\n"
    "                     resume, abort, or append:VCL, next:VCL, replace:VCL (the VCL is\n"
    "                     compiled against the vehicle's state then; ';' separates commands)\n"
    "  --quiet            no per-mode lines\n"
    "  --json             one JSON object on stdout instead of the text report\n";

// Height above the ground that counts as landed in the final report.
constexpr double kLandedBelowM = 0.2;
// Collision avoidance between vehicles: the potential's weight when several fly together.
constexpr double kCollisionWeight = 200.0;

struct ModeRecord {
  std::uint32_t line = 0;
  std::string command;
  double t_start = 0, t_end = -1;
  std::string status = "running";
  double max_err_m = 0;
  Eigen::Vector3d goal = Eigen::Vector3d::Zero();
};

struct TrackPoint {
  double t;
  Eigen::Vector3d flown, reference;
};

struct Vehicle {
  std::string mission;  // the file as given
  bytecode::Program program;
  Eigen::Vector2d start = Eigen::Vector2d::Zero();
  std::unique_ptr<nmpc::NmpcTracker> tracker;
  std::unique_ptr<vm::Sequencer> seq;
  std::vector<nmpc::ReferencePoint> reference;
  std::vector<flight::Setpoint> setpoints;
  std::vector<Eigen::Vector3d> predicted;  // last plan's positions, for the other vehicles
  std::vector<ModeRecord> modes;
  std::vector<TrackPoint> track;
  std::string failsafe;  // why a failsafe ended the mission, if one did
  bool done = false;
  // Tracker statistics over the flight.
  std::vector<double> solve_ms;
  int fallbacks = 0, deadline_misses = 0;
};

// --at T,[V:]ACTION: a dynamic-mode command for vehicle V (default 0) at simulated time T.
struct Scheduled {
  double t = 0;
  std::size_t vehicle = 0;
  std::string action;  // pause | resume | abort | append:VCL | next:VCL | replace:VCL
  std::string vcl;
  bool done = false;
};

struct Options {
  std::vector<std::string> missions;
  std::string vehicle_file, svg, log;
  sim::WindConfig wind;
  std::uint64_t seed = 1;
  std::vector<Eigen::Vector2d> starts;
  bool realtime = false, json = false, quiet = false;
  double max_time_s = 1800;
  std::vector<Scheduled> commands;  // --at
};

[[noreturn]] void usage_error(const std::string& why) {
  throw std::invalid_argument(why);
}

std::vector<double> parse_numbers(const std::string& text, const char* option) {
  std::vector<double> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    std::size_t used = 0;
    double v = 0;
    try {
      v = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != item.size() || item.empty() || !std::isfinite(v)) {
      usage_error(std::string(option) + ": '" + text + "' is not a list of numbers");
    }
    out.push_back(v);
  }
  return out;
}

Options parse_options(const std::vector<std::string>& args) {
  Options o;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&]() -> const std::string& {
      if (i + 1 >= args.size()) usage_error(a + " needs a value");
      return args[++i];
    };
    if (a == "--vehicle") {
      o.vehicle_file = value();
    } else if (a == "--wind") {
      const auto v = parse_numbers(value(), "--wind");
      if (v.size() < 2 || v.size() > 3) usage_error("--wind takes N,E or N,E,GUST");
      o.wind.steady_ned = {v[0], v[1], 0.0};
      if (v.size() == 3) {
        if (v[2] < 0) usage_error("--wind: the gust level must not be negative");
        o.wind.gust_stddev_mps = v[2];
      }
    } else if (a == "--seed") {
      const auto v = parse_numbers(value(), "--seed");
      if (v.size() != 1 || v[0] < 0 || v[0] != std::floor(v[0])) usage_error("--seed takes N >= 0");
      o.seed = static_cast<std::uint64_t>(v[0]);
    } else if (a == "--start") {
      const auto v = parse_numbers(value(), "--start");
      if (v.size() != 2) usage_error("--start takes X,Y");
      o.starts.emplace_back(v[0], v[1]);
    } else if (a == "--svg") {
      o.svg = value();
    } else if (a == "--log") {
      o.log = value();
    } else if (a == "--max-time") {
      const auto v = parse_numbers(value(), "--max-time");
      if (v.size() != 1 || v[0] <= 0) usage_error("--max-time takes a positive number of s");
      o.max_time_s = v[0];
    } else if (a == "--realtime") {
      o.realtime = true;
    } else if (a == "--json") {
      o.json = true;
    } else if (a == "--at") {
      const std::string& spec = value();
      const std::size_t comma = spec.find(',');
      if (comma == std::string::npos) usage_error("--at takes T,[V:]ACTION");
      const auto tv = parse_numbers(spec.substr(0, comma), "--at");
      if (tv.size() != 1 || tv[0] < 0) usage_error("--at: T must be a time >= 0 s");
      Scheduled c;
      c.t = tv[0];
      std::string rest = spec.substr(comma + 1);
      if (const std::size_t colon = rest.find(':'); colon != std::string::npos && colon > 0 &&
                                                    rest.find_first_not_of("0123456789") == colon) {
        c.vehicle = std::stoul(rest.substr(0, colon));
        rest = rest.substr(colon + 1);
      }
      const std::size_t colon = rest.find(':');
      c.action = rest.substr(0, colon);
      if (colon != std::string::npos) c.vcl = rest.substr(colon + 1);
      const bool vcl_action = c.action == "append" || c.action == "next" || c.action == "replace";
      const bool plain = c.action == "pause" || c.action == "resume" || c.action == "abort";
      if (!(vcl_action && !c.vcl.empty()) && !(plain && colon == std::string::npos)) {
        usage_error("--at: unknown action '" + rest +
                    "' (pause, resume, abort, append:VCL, next:VCL, replace:VCL)");
      }
      // ';' separates statements in VCL, so one argument can carry several commands.
      o.commands.push_back(c);
    } else if (a == "--quiet") {
      o.quiet = true;
    } else if (!a.empty() && a[0] == '-') {
      usage_error("unknown option " + a);
    } else {
      o.missions.push_back(a);
    }
  }
  if (o.missions.empty()) usage_error("no mission given");
  for (const Scheduled& c : o.commands) {
    if (c.vehicle >= o.missions.size()) {
      usage_error("--at: no vehicle " + std::to_string(c.vehicle) + " (vehicles are 0.." +
                  std::to_string(o.missions.size() - 1) + ")");
    }
  }
  if (!o.starts.empty() && o.starts.size() != o.missions.size()) {
    usage_error("--start given " + std::to_string(o.starts.size()) + " times for " +
                std::to_string(o.missions.size()) + " missions (one per mission, in order)");
  }
  return o;
}

// The program for one mission file, or why not (returned exit status in *status).
std::optional<bytecode::Program> load_mission(const std::string& path,
                                              const profile::VehicleProfile& profile,
                                              const std::optional<Eigen::Vector2d>& start,
                                              int* status) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    std::fprintf(stderr, "fms fly: error: cannot read %s\n", path.c_str());
    *status = kExitUsage;
    return std::nullopt;
  }
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto* bytes = reinterpret_cast<const std::uint8_t*>(text.data());
  if (bytecode::looks_like_bytecode({bytes, text.size()})) {
    bytecode::LoadResult r = bytecode::load({bytes, text.size()}, path);
    if (!r.ok) {
      std::fprintf(stderr, "%s\n", r.error.c_str());
      *status = kExitRejected;
      return std::nullopt;
    }
    return std::move(r.program);
  }
  compiler::CompileOptions options;
  options.file_name = path;
  options.profile = profile;
  if (start) {
    options.start.x = start->x();
    options.start.y = start->y();
    options.start.position_given = true;
  }
  compiler::CompileResult r = compiler::compile(text, options);
  for (const compiler::Diagnostic& d : r.diagnostics) {
    std::fprintf(stderr, "%s\n", compiler::format_diagnostic(d, text).c_str());
  }
  if (!r.ok) {
    *status = kExitRejected;
    return std::nullopt;
  }
  return std::move(r.program);
}

// The rule: on the ground below the first abs TakeoffTo target, else at the origin.
Eigen::Vector2d default_start(const bytecode::Program& program) {
  for (const bytecode::Instruction& ins : program.code) {
    if (!bytecode::is_flight(ins.op)) continue;
    if (ins.op == bytecode::Opcode::kTakeoffTo && ins.frame == bytecode::Frame::kAbs) {
      return {ins.x, ins.y};
    }
    break;
  }
  return Eigen::Vector2d::Zero();
}

flight::Kinematics kinematics(const model::State& x) {
  return {model::position_ned(x), model::velocity_ned(x), model::heading(x)};
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const auto k = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size()))) - 1;
  return v[std::min(k, v.size() - 1)];
}

std::string fmt(const char* format, double a) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, a);
  return buf;
}

// --svg: a top view (north up, east right) and the altitude over time, reference dashed, flown
// path solid, each mode's goal marked with its mission line.
void write_svg(const std::string& path, const std::vector<Vehicle>& vehicles, bool completed,
               double flight_time_s) {
  const char* colours[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b"};
  double n_min = 1e300, n_max = -1e300, e_min = 1e300, e_max = -1e300, alt_max = 1;
  for (const Vehicle& v : vehicles) {
    for (const TrackPoint& p : v.track) {
      for (const Eigen::Vector3d& q : {p.flown, p.reference}) {
        n_min = std::min(n_min, q.x());
        n_max = std::max(n_max, q.x());
        e_min = std::min(e_min, q.y());
        e_max = std::max(e_max, q.y());
        alt_max = std::max(alt_max, -q.z());
      }
    }
  }
  if (n_min > n_max) n_min = n_max = e_min = e_max = 0;
  // Square metres: one scale for both axes, with a margin.
  const double span = std::max({n_max - n_min, e_max - e_min, 10.0}) * 1.15;
  const double n_mid = 0.5 * (n_min + n_max), e_mid = 0.5 * (e_min + e_max);
  const double map = 560, pad = 50, prof_h = 220;
  const double width = map + 2 * pad, height = pad + map + pad + prof_h + pad;
  auto sx = [&](double east) { return pad + (east - e_mid) / span * map + map / 2; };
  auto sy = [&](double north) { return pad + map / 2 - (north - n_mid) / span * map; };
  const double t_max = std::max(flight_time_s, 1.0);
  const double py0 = pad + map + pad;  // top of the altitude panel
  auto px = [&](double t) { return pad + t / t_max * map; };
  auto pz = [&](double alt) { return py0 + prof_h - alt / (alt_max * 1.1) * prof_h; };

  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write " + path);
  out << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width << "\" height=\"" << height
      << "\" font-family=\"sans-serif\" font-size=\"12\">\n"
      << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  std::string title;
  for (const Vehicle& v : vehicles) title += (title.empty() ? "" : ", ") + v.mission;
  out << "<text x=\"" << pad << "\" y=\"22\" font-size=\"15\" font-weight=\"bold\">fms fly "
      << title << " — " << (completed ? "completed" : "NOT completed") << ", "
      << fmt("%.1f", flight_time_s) << " s</text>\n";
  // Top view frame, a grid every `grid` metres, and the axes' meaning.
  const double grid = span > 200 ? 50 : span > 80 ? 20 : span > 30 ? 10 : 5;
  out << "<rect x=\"" << pad << "\" y=\"" << pad << "\" width=\"" << map << "\" height=\"" << map
      << "\" fill=\"none\" stroke=\"#888\"/>\n";
  for (double e = std::ceil((e_mid - span / 2) / grid) * grid; e <= e_mid + span / 2; e += grid) {
    out << "<line x1=\"" << sx(e) << "\" y1=\"" << pad << "\" x2=\"" << sx(e) << "\" y2=\""
        << pad + map << "\" stroke=\"#eee\"/><text x=\"" << sx(e) + 2 << "\" y=\"" << pad + map - 4
        << "\" fill=\"#999\" font-size=\"10\">" << fmt("%g", e) << "</text>\n";
  }
  for (double n = std::ceil((n_mid - span / 2) / grid) * grid; n <= n_mid + span / 2; n += grid) {
    out << "<line x1=\"" << pad << "\" y1=\"" << sy(n) << "\" x2=\"" << pad + map << "\" y2=\""
        << sy(n) << "\" stroke=\"#eee\"/><text x=\"" << pad + 2 << "\" y=\"" << sy(n) - 2
        << "\" fill=\"#999\" font-size=\"10\">" << fmt("%g", n) << "</text>\n";
  }
  out << "<text x=\"" << pad + map - 150 << "\" y=\"" << pad - 6
      << "\" fill=\"#555\">top view: north up, east right (m)</text>\n";
  // Altitude panel frame.
  out << "<rect x=\"" << pad << "\" y=\"" << py0 << "\" width=\"" << map << "\" height=\"" << prof_h
      << "\" fill=\"none\" stroke=\"#888\"/>\n"
      << "<text x=\"" << pad << "\" y=\"" << py0 - 6
      << "\" fill=\"#555\">altitude (m) over time (s)</text>\n"
      << "<text x=\"" << pad - 4 << "\" y=\"" << pz(alt_max)
      << "\" text-anchor=\"end\" fill=\"#999\""
      << " font-size=\"10\">" << fmt("%.0f", alt_max) << "</text>\n"
      << "<text x=\"" << pad - 4 << "\" y=\"" << pz(0) << "\" text-anchor=\"end\" fill=\"#999\""
      << " font-size=\"10\">0</text>\n"
      << "<text x=\"" << pad + map << "\" y=\"" << py0 + prof_h + 14
      << "\" text-anchor=\"end\" fill=\"#999\" font-size=\"10\">" << fmt("%.0f s", t_max)
      << "</text>\n";

  for (std::size_t i = 0; i < vehicles.size(); ++i) {
    const Vehicle& v = vehicles[i];
    const char* c = colours[i % std::size(colours)];
    auto polyline = [&](auto point, const char* extra) {
      out << "<polyline fill=\"none\" stroke=\"" << c << "\" " << extra << " points=\"";
      // At most ~2000 points per line: every tick is more than a picture needs.
      const std::size_t stride = std::max<std::size_t>(1, v.track.size() / 2000);
      for (std::size_t k = 0; k < v.track.size(); k += stride) {
        const auto [x, y] = point(v.track[k]);
        out << fmt("%.1f", x) << ',' << fmt("%.1f", y) << ' ';
      }
      out << "\"/>\n";
    };
    const auto top_ref = [&](const TrackPoint& p) {
      return std::pair{sx(p.reference.y()), sy(p.reference.x())};
    };
    const auto top_flown = [&](const TrackPoint& p) {
      return std::pair{sx(p.flown.y()), sy(p.flown.x())};
    };
    // The reference goes on top, thin and dashed, over a broad pale flown path: where tracking
    // is good the two coincide, and the reference would vanish underneath it.
    polyline(top_flown, "stroke-width=\"3.5\" opacity=\"0.35\"");
    polyline(top_ref, "stroke-width=\"1.2\" stroke-dasharray=\"4,3\"");
    polyline(
        [&](const TrackPoint& p) {
          return std::pair{px(p.t), pz(-p.reference.z())};
        },
        "stroke-width=\"1.2\" stroke-dasharray=\"5,4\" opacity=\"0.7\"");
    polyline(
        [&](const TrackPoint& p) {
          return std::pair{px(p.t), pz(-p.flown.z())};
        },
        "stroke-width=\"2\"");
    // Waypoints: each mode's goal, labelled with its line; the failed one in red. Goals that
    // coincide (take-off, hover and land over one spot; every lap of a repeat) share one
    // circle and one label, so their labels do not print over each other.
    struct GoalMark {
      Eigen::Vector2d at;
      std::string label;
      bool bad = false;
    };
    std::vector<GoalMark> marks;
    for (const ModeRecord& m : v.modes) {
      const Eigen::Vector2d at(m.goal.x(), m.goal.y());
      const std::string name = "L" + std::to_string(m.line) + " " + m.command;
      auto same = std::find_if(marks.begin(), marks.end(),
                               [&](const GoalMark& g) { return (g.at - at).norm() < 1.0; });
      if (same == marks.end()) {
        marks.push_back({at, name, m.status != "done"});
      } else {
        if (same->label.find(name) == std::string::npos) same->label += ", " + name;
        same->bad = same->bad || m.status != "done";
      }
    }
    for (const GoalMark& g : marks) {
      out << "<circle cx=\"" << sx(g.at.y()) << "\" cy=\"" << sy(g.at.x()) << "\" r=\"4\" fill=\""
          << (g.bad ? "#e00" : "white") << "\" stroke=\"" << c << "\"/>"
          << "<text x=\"" << sx(g.at.y()) + 6 << "\" y=\"" << sy(g.at.x()) - 6
          << "\" font-size=\"10\" fill=\"" << c << "\">" << g.label << "</text>\n";
    }
    for (const ModeRecord& m : v.modes) {
      out << "<line x1=\"" << px(m.t_start) << "\" y1=\"" << py0 << "\" x2=\"" << px(m.t_start)
          << "\" y2=\"" << py0 + prof_h << "\" stroke=\"" << c
          << "\" stroke-opacity=\"0.15\"/><text x=\"" << px(m.t_start) + 2 << "\" y=\""
          << py0 + 12 + 11 * static_cast<double>(i) << "\" font-size=\"9\" fill=\"" << c << "\">L"
          << m.line << "</text>\n";
    }
    if (!v.track.empty()) {
      const Eigen::Vector3d& s = v.track.front().flown;
      out << "<rect x=\"" << sx(s.y()) - 4 << "\" y=\"" << sy(s.x()) - 4
          << "\" width=\"8\" height=\"8\" fill=\"" << c << "\"/>\n";
    }
    // Legend.
    const double ly = height - pad + 18 + 0 * static_cast<double>(i);
    const double lx = pad + static_cast<double>(i) * 190;
    out << "<line x1=\"" << lx << "\" y1=\"" << ly - 4 << "\" x2=\"" << lx + 20 << "\" y2=\""
        << ly - 4 << "\" stroke=\"" << c << "\" stroke-width=\"2\"/><text x=\"" << lx + 24
        << "\" y=\"" << ly << "\">" << v.mission << (v.done ? "" : " (failed)") << "</text>\n";
  }
  out << "<text x=\"" << pad << "\" y=\"" << height - 8
      << "\" fill=\"#555\" font-size=\"11\">solid: flown; dashed: reference; square: start; "
         "circles: mode goals labelled with mission lines</text>\n</svg>\n";
}

}  // namespace

namespace {

// Hands one --at command to the sequencer, as an operator's console would; false if its VCL
// was rejected (it then changes nothing, and its diagnostics are printed).
// How closely the flight followed its waypoints (path/track_metrics.h): each mode's goal with
// its closest approach, and the largest horizontal distance from the waypoint polyline.
nlohmann::json path_report(const Vehicle& v) {
  std::vector<path::TrackSample> track;
  track.reserve(v.track.size());
  for (const TrackPoint& p : v.track) track.push_back({p.t, p.flown});
  std::vector<path::TrackWaypoint> waypoints;
  for (const ModeRecord& m : v.modes)
    waypoints.push_back({m.goal, m.t_start, m.t_end, m.command != "BankToTurn"});
  const path::TrackMetrics metrics = path::track_metrics(track, waypoints);
  nlohmann::json wps = nlohmann::json::array();
  for (std::size_t k = 0; k < v.modes.size(); ++k) {
    const double d = metrics.waypoints[k].closest_m;
    wps.push_back({{"line", v.modes[k].line},
                   {"command", v.modes[k].command},
                   {"x", v.modes[k].goal.x()},
                   {"y", v.modes[k].goal.y()},
                   {"z", v.modes[k].goal.z()},
                   {"closest_m", std::isfinite(d) ? nlohmann::json(d) : nlohmann::json(nullptr)}});
  }
  return {{"waypoints", wps}, {"max_cross_track_m", metrics.max_cross_track_m}};
}

bool run_scheduled(const Scheduled& c, vm::Sequencer& seq, const profile::VehicleProfile& profile,
                   std::size_t vehicle, bool json) {
  if (!json)
    std::printf("          --at %.2f s, vehicle %zu: %s%s%s\n", c.t, vehicle, c.action.c_str(),
                c.vcl.empty() ? "" : ": ", c.vcl.c_str());
  if (c.action == "pause") {
    seq.pause();
  } else if (c.action == "resume") {
    seq.resume();
  } else if (c.action == "abort") {
    seq.abort();
  } else {
    const vm::Placement placement = c.action == "append" ? vm::Placement::kAppend
                                    : c.action == "next" ? vm::Placement::kInsertNext
                                                         : vm::Placement::kReplaceRest;
    const std::string name = "--at " + fmt("%g", c.t);
    const vm::DynamicResult r = vm::submit_vcl(seq, c.vcl, placement, profile, name);
    for (const compiler::Diagnostic& d : r.diagnostics) {
      std::fprintf(stderr, "%s\n", compiler::format_diagnostic(d, c.vcl).c_str());
    }
    if (!r.ok) {
      std::fprintf(stderr, "fms fly: %s\n", r.error.c_str());
      return false;
    }
  }
  return true;
}

}  // namespace

int cmd_fly(const std::vector<std::string>& args) {
  for (const std::string& a : args) {
    if (a == "--help" || a == "-h") {
      std::fputs(kFlyUsage, stdout);
      return kExitOk;
    }
  }
  Options opt;
  try {
    opt = parse_options(args);
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "fms fly: error: %s\n\n%s", e.what(), kFlyUsage);
    return kExitUsage;
  }

  profile::VehicleProfile profile;
  if (!opt.vehicle_file.empty()) {
    profile::ProfileResult p = profile::load_profile(opt.vehicle_file);
    if (!p.ok) {
      std::fprintf(stderr, "%s\n", p.error.c_str());
      return p.io_error ? kExitUsage : kExitRejected;
    }
    profile = p.profile;
  }

  // Every mission is compiled or verified before anything flies.
  std::vector<Vehicle> vehicles(opt.missions.size());
  int worst = kExitOk;
  for (std::size_t i = 0; i < opt.missions.size(); ++i) {
    std::optional<Eigen::Vector2d> start;
    if (!opt.starts.empty()) start = opt.starts[i];
    int status = kExitOk;
    auto program = load_mission(opt.missions[i], profile, start, &status);
    if (!program) {
      worst = std::max(worst, status);
      continue;
    }
    vehicles[i].mission = opt.missions[i];
    vehicles[i].program = std::move(*program);
    vehicles[i].start = start ? *start : default_start(vehicles[i].program);
  }
  if (worst != kExitOk) {
    std::fprintf(stderr, "fms fly: nothing flown\n");
    return worst;
  }

  sim::WorldConfig wc;
  wc.seed = opt.seed;
  wc.wind = opt.wind;
  sim::World world(wc);
  const model::Params& params = wc.params;
  nmpc::NmpcConfig nc;
  nc.params = params;
  if (vehicles.size() > 1) nc.collision_weight = kCollisionWeight;
  // Faster than real time the solver's wall-clock deadline would make a flight depend on the
  // machine's load (and fail under sanitizers): it is enforced only with --realtime. Misses are
  // still counted, and each solve is bounded by the iteration cap either way.
  nc.enforce_deadline = opt.realtime;
  const model::Trim hover = model::trim_hover(params, 0.0);
  for (Vehicle& v : vehicles) {
    model::State x0 = hover.x;
    x0[model::kX] = v.start.x();
    x0[model::kY] = v.start.y();
    x0[model::kZ] = flight::kGroundZ;
    world.add_vehicle(x0, hover.u);
    v.tracker = std::make_unique<nmpc::NmpcTracker>(nc);
    v.tracker->reset(x0);
    vm::SequencerOptions so;
    so.profile = profile;
    v.seq = std::make_unique<vm::Sequencer>(so);
    if (std::string why = v.seq->load(v.program); !why.empty()) {
      std::fprintf(stderr, "%s: bad bytecode (%s)\n", v.mission.c_str(), why.c_str());
      return kExitRejected;
    }
    const auto n = static_cast<std::size_t>(v.tracker->horizon()) + 1;
    v.reference.resize(n);
    v.setpoints.resize(n);
    v.predicted.assign(n, x0.segment<3>(model::kX));
  }

  std::ofstream log_file;
  std::unique_ptr<sim::TelemetryWriter> telemetry;
  if (!opt.log.empty()) {
    log_file.open(opt.log);
    if (!log_file) {
      std::fprintf(stderr, "fms fly: error: cannot write %s\n", opt.log.c_str());
      return kExitUsage;
    }
    const bool jsonl = opt.log.size() > 6 && opt.log.substr(opt.log.size() - 6) == ".jsonl";
    telemetry = std::make_unique<sim::TelemetryWriter>(
        log_file, jsonl ? sim::TelemetryFormat::kJsonLines : sim::TelemetryFormat::kCsv);
  }

  const bool text = !opt.json && !opt.quiet;
  const bool many = vehicles.size() > 1;
  const double dt = vehicles.front().tracker->step_s();
  double min_separation = std::numeric_limits<double>::infinity();
  bool timed_out = false;
  bool dynamic_rejected = false;  // an --at fragment failed to compile
  // The sequencer's own time per tick (tick + reference). The median is the honest figure: a
  // mean on a loaded machine is dominated by the rare tick the scheduler preempts.
  std::vector<double> vm_us;
  const auto wall0 = std::chrono::steady_clock::now();
  std::vector<nmpc::NeighbourPrediction> neighbours(vehicles.size() - 1);

  double t = 0;
  for (;; t = world.time_s()) {
    bool all_done = true;
    for (std::size_t i = 0; i < vehicles.size(); ++i) {
      Vehicle& v = vehicles[i];
      const model::State& x = world.observed_state(static_cast<int>(i));
      const auto c0 = std::chrono::steady_clock::now();
      for (Scheduled& c : opt.commands) {
        if (c.done || c.vehicle != i || t < c.t) continue;
        c.done = true;
        if (!run_scheduled(c, *v.seq, profile, i, opt.json)) dynamic_rejected = true;
      }
      v.seq->tick(kinematics(x), t);
      v.seq->reference(t, dt, v.setpoints);
      vm_us.push_back(
          std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - c0).count());
      for (vm::Event& e : v.seq->take_events()) {
        using vm::EventKind;
        const std::string who = many ? "[" + std::to_string(i) + "] " : "";
        switch (e.kind) {
          case EventKind::kModeStarted:
            v.modes.push_back({e.line, e.command, e.t, -1, "running", 0, e.goal});
            if (text) {
              std::printf("%s%7.2f s  line %-3u %-10s started\n", who.c_str(), e.t, e.line,
                          e.command.c_str());
            }
            break;
          case EventKind::kModeFinished:
          case EventKind::kModeFailed:
          case EventKind::kModeTimedOut:
          case EventKind::kModePreempted:
            if (!v.modes.empty()) {
              ModeRecord& m = v.modes.back();
              m.t_end = e.t;
              m.status = vm::to_string(e.kind);
              m.max_err_m = e.max_err_m;
            }
            if (text) {
              std::printf("%s%7.2f s  line %-3u %-10s %-8s after %.2f s, max error %.2f m\n",
                          who.c_str(), e.t, e.line, e.command.c_str(), vm::to_string(e.kind),
                          v.modes.empty() ? 0.0 : e.t - v.modes.back().t_start, e.max_err_m);
            }
            break;
          case EventKind::kFailsafe:
            v.failsafe = e.message;
            if (!opt.json) {
              std::fprintf(stderr, "%s%s: line %u: failsafe: %s\n", who.c_str(), v.mission.c_str(),
                           e.line, e.message.c_str());
            }
            break;
          case EventKind::kPaused:
          case EventKind::kResumed:
          case EventKind::kAborted:
          case EventKind::kCommandsQueued:
            if (text) {
              std::printf("%s%7.2f s  %s%s%s\n", who.c_str(), e.t, vm::to_string(e.kind),
                          e.message.empty() ? "" : " ", e.message.c_str());
            }
            break;
          case EventKind::kMissionComplete:
            break;
        }
      }
      // A vehicle waiting for an --at command still to come is not done.
      const bool waiting =
          std::any_of(opt.commands.begin(), opt.commands.end(),
                      [&](const Scheduled& c) { return !c.done && c.vehicle == i; });
      v.done = v.seq->finished() && !waiting;
      all_done = all_done && v.done;
    }
    if (all_done) break;
    if (t >= opt.max_time_s) {
      timed_out = true;
      break;
    }

    for (std::size_t i = 0; i < vehicles.size(); ++i) {
      Vehicle& v = vehicles[i];
      for (std::size_t k = 0; k < v.setpoints.size(); ++k) {
        const flight::Setpoint& s = v.setpoints[k];
        v.reference[k] = {s.position.x(), s.position.y(), s.position.z(), s.heading};
      }
      // The others' last plans, shifted one step to line up with this tick's horizon.
      for (std::size_t j = 0, n = 0; j < vehicles.size(); ++j) {
        if (j == i) continue;
        auto& positions = neighbours[n++].positions;
        const auto& p = vehicles[j].predicted;
        positions.resize(p.size());
        for (std::size_t k = 0; k < p.size(); ++k) positions[k] = p[std::min(k + 1, p.size() - 1)];
      }
      const model::State& x = world.observed_state(static_cast<int>(i));
      const nmpc::TrackerOutput out = v.tracker->step(x, v.reference, neighbours);
      v.seq->report_tracker(out.stats, t);
      world.set_input(static_cast<int>(i), out.input);
      v.solve_ms.push_back(out.stats.solve_ms);
      v.fallbacks += out.stats.status != nmpc::SolveStatus::kSolved;
      v.deadline_misses += out.stats.deadline_missed;
      for (std::size_t k = 0; k < v.predicted.size() && k < out.predicted.size(); ++k) {
        v.predicted[k] = out.predicted[k].segment<3>(model::kX);
      }
      const model::State& truth = world.true_state(static_cast<int>(i));
      v.track.push_back({t, model::position_ned(truth), v.setpoints[0].position});
      if (telemetry) {
        sim::TelemetryRecord r;
        r.t_s = t;
        r.vehicle = static_cast<int>(i);
        r.x = truth;
        r.u = out.input;
        r.reference << v.reference[0].x, v.reference[0].y, v.reference[0].z, v.reference[0].psi;
        r.solve_ms = out.stats.solve_ms;
        r.iterations = out.stats.iterations;
        r.status = nmpc::to_string(out.stats.status);
        telemetry->write(r);
      }
    }
    for (std::size_t i = 0; i < vehicles.size(); ++i) {
      for (std::size_t j = i + 1; j < vehicles.size(); ++j) {
        const double d = (model::position_ned(world.true_state(static_cast<int>(i))) -
                          model::position_ned(world.true_state(static_cast<int>(j))))
                             .norm();
        min_separation = std::min(min_separation, d);
      }
    }
    world.step(dt);
    if (opt.realtime) {
      std::this_thread::sleep_until(wall0 + std::chrono::duration<double>(world.time_s()));
    }
  }
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();

  bool all_completed = !timed_out && !dynamic_rejected;
  nlohmann::json jv = nlohmann::json::array();
  for (std::size_t i = 0; i < vehicles.size(); ++i) {
    Vehicle& v = vehicles[i];
    const bool completed = v.seq->completed();
    all_completed = all_completed && completed;
    nlohmann::json modes = nlohmann::json::array();
    for (const ModeRecord& m : v.modes) {
      modes.push_back({{"line", m.line},
                       {"command", m.command},
                       {"t_start", m.t_start},
                       {"t_end", m.t_end < 0 ? nlohmann::json(nullptr) : nlohmann::json(m.t_end)},
                       {"status", m.status},
                       {"max_err_m", m.max_err_m}});
    }
    const nlohmann::json path = path_report(v);
    const model::State& x = world.true_state(static_cast<int>(i));
    const bool landed = flight::kGroundZ - x[model::kZ] < kLandedBelowM && !v.modes.empty() &&
                        v.modes.back().command == "Land" && v.modes.back().status == "done";
    jv.push_back(
        {{"mission", v.mission},
         {"completed", completed},
         {"failsafe", v.failsafe.empty() ? nlohmann::json(nullptr) : nlohmann::json(v.failsafe)},
         {"modes", modes},
         {"path", path},
         {"final",
          {{"x", x[model::kX]},
           {"y", x[model::kY]},
           {"z", x[model::kZ]},
           {"psi", x[model::kPsi]},
           {"landed", landed}}},
         {"tracker",
          {{"solve_ms_median", percentile(v.solve_ms, 0.5)},
           {"solve_ms_p99", percentile(v.solve_ms, 0.99)},
           {"fallbacks", v.fallbacks},
           {"deadline_misses", v.deadline_misses}}}});
  }
  const double flight_time = world.time_s();
  const double vm_us_per_tick = percentile(vm_us, 0.5);

  if (!opt.svg.empty()) {
    try {
      write_svg(opt.svg, vehicles, all_completed, flight_time);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "fms fly: error: %s\n", e.what());
      return kExitUsage;
    }
  }

  if (opt.json) {
    nlohmann::json j = {
        {"completed", all_completed},
        {"vehicles", jv},
        {"min_separation_m",
         std::isfinite(min_separation) ? nlohmann::json(min_separation) : nlohmann::json(nullptr)},
        {"flight_time_s", flight_time},
        {"wall_time_s", wall_s},
        {"realtime_factor", wall_s > 0 ? flight_time / wall_s : 0.0},
        {"vm_us_per_tick_median", vm_us_per_tick},
        {"timed_out", timed_out}};
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    std::printf("\n");
    for (const auto& v : jv) {
      const auto& f = v["final"];
      std::printf(
          "%s: %s; final (%.2f, %.2f, %.2f) m, heading %.1f deg%s; NMPC solve %.1f ms "
          "median, %.1f ms p99, %d fallbacks\n",
          v["mission"].get<std::string>().c_str(),
          v["completed"].get<bool>() ? "completed" : "NOT completed", f["x"].get<double>(),
          f["y"].get<double>(), f["z"].get<double>(),
          f["psi"].get<double>() * 180 / std::numbers::pi,
          f["landed"].get<bool>() ? ", landed" : "", v["tracker"]["solve_ms_median"].get<double>(),
          v["tracker"]["solve_ms_p99"].get<double>(), v["tracker"]["fallbacks"].get<int>());
    }
    if (std::isfinite(min_separation)) {
      std::printf("closest approach between vehicles: %.2f m\n", min_separation);
    }
    if (timed_out) std::printf("stopped at the --max-time limit of %.0f s\n", opt.max_time_s);
    std::printf(
        "flew %.1f s in %.2f s wall time (%.1fx real time); sequencer %.2f us/tick (median)\n",
        flight_time, wall_s, wall_s > 0 ? flight_time / wall_s : 0.0, vm_us_per_tick);
    if (!opt.svg.empty()) std::printf("wrote %s\n", opt.svg.c_str());
  }
  return all_completed ? kExitOk : kExitRejected;
}

}  // namespace fms
