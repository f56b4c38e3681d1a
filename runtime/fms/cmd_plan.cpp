// fms plan MISSION: what a mission will do before it flies. The mission goes through the one
// loader (and so the compiler's or the gate's checks, which fly the same reference), then its
// reference flight (vm/reference_flight.h: the sequencer and the flight modes, without the NMPC,
// the vehicle exactly on its reference) gives each command's start and end and the path; the
// SVG is drawn by the flight's own picture (report::write_svg). docs/operator-guide.md.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "compiler/loader/loader.h"
#include "fms/commands.h"
#include "report/report.h"
#include "vm/reference_flight.h"

namespace fms {

namespace {

constexpr const char* kPlanUsage =
    "usage: fms plan MISSION.vcl|.vclb|.plan|.waypoints [options]\n"
    "\n"
    "Loads the mission as fms fly does (the same checks), then flies its reference: the path\n"
    "and timings the flight modes plan, without the NMPC, the vehicle exactly where its\n"
    "reference says. Prints each command's start and end (s), its goal, and the totals; it\n"
    "takes well under a second where a flight takes the whole simulated time. Exit status: 0\n"
    "planned, 1 the mission was rejected, 2 usage or I/O error.\n"
    "\n"
    "options:\n"
    "  --vehicle FILE     vehicle profile (JSON; default: the built-in small helicopter)\n"
    "  --start X,Y        where the vehicle starts on the ground (default: below the first abs\n"
    "                     TakeoffTo target, else the origin)\n"
    "  --svg OUT.svg      the planned path in the picture fms fly draws\n"
    "  --json             one JSON object on standard output\n"
    "  -h, --help         this text\n";

struct Options {
  std::string mission, vehicle_file, svg;
  bool json = false;
  std::optional<Eigen::Vector2d> start;
};

[[noreturn]] void usage_error(const std::string& why) {
  throw std::invalid_argument(why);
}

double parse_number(const std::string& text, const std::string& option) {
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (text.empty() || used != text.size() || !std::isfinite(v))
    usage_error(option + ": '" + text + "' is not a number");
  return v;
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
    } else if (a == "--svg") {
      o.svg = value();
    } else if (a == "--json") {
      o.json = true;
    } else if (a == "--start") {
      const std::string& v = value();
      const std::size_t comma = v.find(',');
      if (comma == std::string::npos) usage_error("--start takes X,Y");
      o.start = Eigen::Vector2d(parse_number(v.substr(0, comma), "--start"),
                                parse_number(v.substr(comma + 1), "--start"));
    } else if (!a.empty() && a[0] == '-') {
      usage_error("unknown option '" + a + "'");
    } else if (o.mission.empty()) {
      o.mission = a;
    } else {
      usage_error("one mission at a time (got '" + o.mission + "' and '" + a + "')");
    }
  }
  if (o.mission.empty()) usage_error("no mission given");
  return o;
}

// "12.5" as the reports write numbers: 3 decimals at most, no "-0".
std::string fixed(double v, int decimals) {
  if (std::fabs(v) < 0.5 * std::pow(10.0, -decimals)) v = 0;
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

struct PlannedMode {
  std::uint32_t line = 0;
  std::string command;
  double t_start = 0, t_end = -1;
  Eigen::Vector3d goal = Eigen::Vector3d::Zero();
  double length_m = 0;
};

}  // namespace

int cmd_plan(const std::vector<std::string>& args) {
  if (asks_for_help(args)) {
    std::fputs(kPlanUsage, stdout);
    return kExitOk;
  }
  Options opt;
  try {
    opt = parse_options(args);
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "fms plan: error: %s\n\n%s", e.what(), kPlanUsage);
    return kExitUsage;
  }
  const auto wall0 = std::chrono::steady_clock::now();

  int status = kExitOk;
  const std::optional<profile::VehicleProfile> vehicle = vehicle_profile(opt.vehicle_file, &status);
  if (!vehicle) return status;
  const profile::VehicleProfile& profile = *vehicle;
  loader::LoadOptions lo(profile);
  if (opt.start) {
    lo.start.x = opt.start->x();
    lo.start.y = opt.start->y();
    lo.start.position_given = true;
  }
  loader::LoadedMission m = loader::load_mission_file(opt.mission, lo);
  for (const std::string& line : m.messages())
    std::fprintf(stderr, m.io_error ? "fms plan: error: %s\n" : "%s\n", line.c_str());
  if (!m.ok) {
    if (opt.json) {
      nlohmann::json j = {{"ok", false}, {"mission", opt.mission}};
      j["errors"] = m.messages(false);
      std::printf("%s\n", j.dump().c_str());
    }
    return m.io_error ? kExitUsage : kExitRejected;
  }

  // The reference flight, recorded as the flight recorder records a flight.
  const Eigen::Vector2d at = opt.start ? *opt.start : loader::default_start(m.program);
  flight::Kinematics start;
  start.position = {at.x(), at.y(), 0};
  start.on_ground = true;
  vm::ReferenceOptions ro;
  ro.profile = profile;
  report::FlightRecorder recorder;
  std::vector<PlannedMode> modes;
  double distance_m = 0, max_alt_m = 0, max_speed_mps = 0;
  Eigen::Vector3d previous = start.position;
  const vm::ReferenceResult r = vm::fly_reference(
      m.program, start, ro,
      [&](const vm::ReferenceSample& s) {
        const Eigen::Vector3d& p = s.vehicle.position;
        const double step = (p - previous).norm();
        distance_m += step;
        if (!modes.empty() && modes.back().t_end < 0) modes.back().length_m += step;
        previous = p;
        max_alt_m = std::max(max_alt_m, -p.z());
        max_speed_mps = std::max(max_speed_mps, s.vehicle.velocity.norm());
        recorder.record_track(0, s.t, p, s.setpoint.position, s.vehicle.heading);
      },
      [&](const vm::Event& e) {
        recorder.record_event(0, opt.mission, e, previous);
        if (e.kind == vm::EventKind::kModeStarted) {
          modes.push_back({e.line, e.command, e.t, -1, e.goal, 0});
        } else if (e.kind == vm::EventKind::kModeFinished && !modes.empty()) {
          modes.back().t_end = e.t;
        }
      });
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  const report::MissionSource source = report::describe_mission(opt.mission, profile);

  if (!opt.svg.empty()) {
    nlohmann::json summary = {{"completed", r.completed}, {"flight_time_s", r.duration_s}};
    summary["vehicles"] = nlohmann::json::array(
        {{{"name", opt.mission}, {"outcome", r.completed ? "completed" : "failsafe"}}});
    report::RunInfo run;
    run.finished = {r.completed};
    report::FlightContext context = report::flight_context({opt.mission}, profile);
    context.title = "fms plan";
    try {
      report::write_svg(opt.svg, recorder, summary, run, context);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "fms plan: error: %s\n", e.what());
      return kExitUsage;
    }
  }

  if (opt.json) {
    nlohmann::json j = {{"ok", true},
                        {"mission", opt.mission},
                        {"completed", r.completed},
                        {"duration_s", r.duration_s},
                        {"distance_m", distance_m},
                        {"max_altitude_m", max_alt_m},
                        {"max_speed_mps", max_speed_mps},
                        {"wall_time_s", wall_s}};
    if (!r.completed) j["failsafe"] = r.failsafe_message;
    nlohmann::json list = nlohmann::json::array();
    for (const PlannedMode& pm : modes) {
      nlohmann::json e = {{"line", pm.line},
                          {"label", source.line_label(pm.line)},
                          {"command", pm.command},
                          {"t_start_s", pm.t_start},
                          {"t_end_s", pm.t_end},
                          {"length_m", pm.length_m},
                          {"goal", {pm.goal.x(), pm.goal.y(), pm.goal.z()}}};
      list.push_back(std::move(e));
    }
    j["modes"] = std::move(list);
    std::printf("%s\n", j.dump().c_str());
  } else {
    std::printf("%s: %zu commands planned on the reference (no NMPC)\n", opt.mission.c_str(),
                modes.size());
    for (const PlannedMode& pm : modes) {
      std::ostringstream goal;
      goal << "(" << fixed(pm.goal.x(), 1) << ", " << fixed(pm.goal.y(), 1) << ", "
           << fixed(pm.goal.z(), 1) << ")";
      std::printf("  %-8s %-10s %8s s -> %8s s  %7s m  goal %s\n",
                  source.line_label(pm.line).c_str(), pm.command.c_str(),
                  fixed(pm.t_start, 2).c_str(), pm.t_end < 0 ? "-" : fixed(pm.t_end, 2).c_str(),
                  fixed(pm.length_m, 1).c_str(), goal.str().c_str());
    }
    std::printf("%s in %s s, %s m flown, up to %s m altitude and %s m/s (planned in %s s)\n",
                r.completed ? "mission complete" : "mission NOT complete",
                fixed(r.duration_s, 2).c_str(), fixed(distance_m, 1).c_str(),
                fixed(max_alt_m, 1).c_str(), fixed(max_speed_mps, 1).c_str(),
                fixed(wall_s, 3).c_str());
    if (!r.completed) std::printf("failsafe: %s\n", r.failsafe_message.c_str());
  }
  return r.completed ? kExitOk : kExitRejected;
}

}  // namespace fms
