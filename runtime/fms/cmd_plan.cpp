// fms plan MISSION: what a mission will do before it flies. The mission goes through the one
// loader (and so the compiler's or the gate's checks, which fly the same reference), then its
// reference flight (vm/reference_flight.h: the sequencer and the flight modes, without the NMPC,
// the vehicle exactly on its reference) gives each command's start and end and the path; the
// SVG is drawn by the flight's own picture (report::write_svg). docs/operator-guide.md.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "compiler/loader/loader.h"
#include "fms/commands.h"
#include "report/report.h"
#include "report/svg_draw.h"
#include "vm/reference_flight.h"

namespace fms {

namespace {

constexpr const char* kPlanDescription =
    "Loads the mission as fms fly does (the same checks), then flies its reference: the path "
    "and timings the flight modes plan, without the NMPC, the vehicle exactly where its "
    "reference says. Prints each command's start and end (s), its goal, and the totals; it "
    "takes well under a second where a flight takes the whole simulated time. Exit status: 0 "
    "planned, 1 the mission was rejected, 2 usage or I/O error.";

struct Options {
  std::string mission, vehicle_file, svg;
  bool json = false;
  std::optional<Eigen::Vector2d> start;
  std::string start_text;    // --start as typed
  std::FILE* text = stdout;  // the text report: standard error when --svg is "-"
};

using report::fixed;

struct PlannedMode {
  std::uint32_t line = 0;
  std::string command;
  double t_start = 0, t_end = -1;
  Eigen::Vector3d goal = Eigen::Vector3d::Zero();
  double length_m = 0;
};

int plan(const Options& opt) {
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
    const char* outcome = r.completed ? "completed" : "failsafe";
    nlohmann::json summary = {
        {"completed", r.completed}, {"outcome", outcome}, {"flight_time_s", r.duration_s}};
    summary["vehicles"] = nlohmann::json::array({{{"name", opt.mission}, {"outcome", outcome}}});
    report::RunInfo run;
    run.finished = {r.completed};
    report::FlightContext context = report::flight_context({opt.mission}, profile);
    context.title = "fms plan";
    if (const Result<> w = report::write_svg(opt.svg, recorder, summary, run, context); !w) {
      std::fprintf(stderr, "fms plan: error: %s\n", w.error().text().c_str());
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
    std::fprintf(opt.text, "%s: %zu commands planned on the reference (no NMPC)\n",
                 opt.mission.c_str(), modes.size());
    for (const PlannedMode& pm : modes) {
      std::ostringstream goal;
      goal << "(" << fixed(pm.goal.x(), 1) << ", " << fixed(pm.goal.y(), 1) << ", "
           << fixed(pm.goal.z(), 1) << ")";
      std::fprintf(opt.text, "  %-8s %-10s %8s s -> %8s s  %7s m  goal %s\n",
                   source.line_label(pm.line).c_str(), pm.command.c_str(),
                   fixed(pm.t_start, 2).c_str(), pm.t_end < 0 ? "-" : fixed(pm.t_end, 2).c_str(),
                   fixed(pm.length_m, 1).c_str(), goal.str().c_str());
    }
    std::fprintf(
        opt.text, "%s in %s s, %s m flown, up to %s m altitude and %s m/s (planned in %s s)\n",
        r.completed ? "mission complete" : "mission NOT complete", fixed(r.duration_s, 2).c_str(),
        fixed(distance_m, 1).c_str(), fixed(max_alt_m, 1).c_str(), fixed(max_speed_mps, 1).c_str(),
        fixed(wall_s, 3).c_str());
    if (!r.completed) std::fprintf(opt.text, "failsafe: %s\n", r.failsafe_message.c_str());
  }
  return r.completed ? kExitOk : kExitRejected;
}

}  // namespace

Runner declare_plan(CLI::App& app) {
  auto o = std::make_shared<Options>();
  app.footer(kPlanDescription);
  app.add_option("MISSION", o->mission, "a .vcl, .vclb, .plan or .waypoints file")
      ->required()
      ->type_name("");
  add_vehicle_option(app, o->vehicle_file);
  app.add_option("--start", o->start_text,
                 "where the vehicle starts on the ground (default: below the first abs "
                 "TakeoffTo target, else the origin)")
      ->type_name("X,Y")
      ->check(cli::number_list(2, 2, "X,Y"));
  app.add_option("--svg", o->svg,
                 "the planned path in the picture fms fly draws (- for standard output)")
      ->type_name("OUT.svg");
  app.add_flag("--json", o->json, "one JSON object on standard output");
  return [o] {
    if (cli::takes_stdout({{"--svg", o->svg}}, o->json)) o->text = stderr;
    if (!o->start_text.empty()) {
      const std::vector<double> v = cli::numbers(o->start_text);
      o->start = Eigen::Vector2d(v[0], v[1]);
    }
    return plan(*o);
  };
}

}  // namespace fms
