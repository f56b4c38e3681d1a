// fms fly MISSION... : compile (or load and verify) each mission, fly it with the sequencer, the
// flight modes and the NMPC tracker in the simulator, one vehicle per mission in one world, and
// report mode by mode. docs/operator-guide.md explains the output and the SVG.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "compiler/compiler.h"
#include "compiler/diagnostics_json.h"
#include "compiler/loader/loader.h"
#include "fms/commands.h"
#include "host/host.h"
#include "host/schedule.h"
#include "report/report.h"

namespace fms {

namespace {

constexpr const char* kFlyDescription =
    "Compiles each .vcl (diagnostics as vclc prints them), loads each .vclb through the "
    "verifier, or imports each QGroundControl .plan or QGC WPL 110 .waypoints file "
    "(docs/mission-exchange.md), then flies every mission in the simulator, one vehicle per "
    "mission in one world, "
    "with the NMPC tracker (collision avoidance between vehicles on). Warns on stderr before "
    "take-off when the wind (steady plus gust level) exceeds the profile's max_wind_mps; in the "
    "air a wind above it, or a tracker that keeps failing, lands the vehicle (a failsafe). "
    "Prints one line per mode as it starts and ends, then a summary that judges each flight "
    "against its plan: the worst waypoint miss (tolerance: the profile's pass_radius_m) and the "
    "worst cross-track distance (cross_track_tolerance_m); beyond either the outcome is "
    "'deviated', with a line naming the worst point and its mission line. Exit status: 0 every "
    "mission completed within both tolerances, 1 a mission was rejected, deviated, or a failsafe "
    "ended it, 2 usage or I/O error.";

struct Options {
  std::vector<std::string> missions;
  std::string vehicle_file, svg, log;
  std::string geojson, kml;  // --geojson, --kml
  sim::WindConfig wind;
  std::uint64_t seed = 1;
  std::vector<Eigen::Vector2d> starts;
  bool realtime = false, json = false, quiet = false, estimator = true;
  double max_time_s = 1800;
  unsigned threads = 0;                          // --threads: 0, the machine's cores
  std::vector<host::ScheduledCommand> commands;  // --at
  // Where the per-mode lines and the summary go: standard error when an output is "-".
  std::FILE* text = stdout;
};

// The command line as typed, before the values are taken into Options.
struct Typed {
  std::string wind, estimator = "on";
  std::vector<std::string> starts, at;
};

// The values the declarations checked, into Options; what only the whole line can tell
// (a vehicle --at names, one --start per mission) is a usage error here.
void take(const Typed& typed, Options& o) {
  if (!typed.wind.empty()) {
    const std::vector<double> v = cli::numbers(typed.wind);
    o.wind.steady_ned = {v[0], v[1], 0.0};
    if (v.size() == 3) {
      if (v[2] < 0) cli::usage_error("--wind", "the gust level must not be negative");
      o.wind.gust_stddev_mps = v[2];
    }
  }
  o.estimator = typed.estimator == "on";
  for (const std::string& s : typed.starts) {
    const std::vector<double> v = cli::numbers(s);
    o.starts.emplace_back(v[0], v[1]);
  }
  for (const std::string& spec : typed.at)
    o.commands.push_back(host::parse_scheduled_command(spec).value());
  for (const host::ScheduledCommand& c : o.commands) {
    if (c.vehicle >= o.missions.size()) {
      cli::usage_error("--at", "no vehicle " + std::to_string(c.vehicle) + " (vehicles are 0.." +
                                   std::to_string(o.missions.size() - 1) + ")");
    }
  }
  if (cli::takes_stdout(
          {{"--svg", o.svg}, {"--geojson", o.geojson}, {"--kml", o.kml}, {"--log", o.log}}, o.json))
    o.text = stderr;
  if (!o.starts.empty() && o.starts.size() != o.missions.size()) {
    cli::usage_error("--start", "given " + std::to_string(o.starts.size()) + " times for " +
                                    std::to_string(o.missions.size()) +
                                    " missions (one per mission, in order)");
  }
}

int fly(const Options& opt) {
  int status = kExitOk;
  const std::optional<profile::VehicleProfile> vehicle = vehicle_profile(opt.vehicle_file, &status);
  if (!vehicle) return status;
  const profile::VehicleProfile& profile = *vehicle;

  // Every mission is compiled or verified before anything flies.
  std::vector<host::VehicleSpec> specs(opt.missions.size());
  nlohmann::json loads = nlohmann::json::array();  // each mission's load, for --json
  int worst = kExitOk;
  for (std::size_t i = 0; i < opt.missions.size(); ++i) {
    std::optional<Eigen::Vector2d> start;
    if (!opt.starts.empty()) start = opt.starts[i];
    loader::LoadOptions lo;
    lo.profile = profile;
    if (start) {
      lo.start.x = start->x();
      lo.start.y = start->y();
      lo.start.position_given = true;
    }
    loader::LoadedMission m = loader::load_mission_file(opt.missions[i], lo);
    for (const std::string& line : m.messages())
      std::fprintf(stderr, m.io_error ? "fms fly: error: %s\n" : "%s\n", line.c_str());
    nlohmann::json loaded = {{"mission", opt.missions[i]},
                             {"ok", m.ok},
                             {"diagnostics", compiler::diagnostics_json(m.all_diagnostics())}};
    if (!m.error.empty()) loaded["error"] = m.error;
    loads.push_back(std::move(loaded));
    if (!m.ok) {
      worst = std::max(worst, m.io_error ? kExitUsage : kExitRejected);
      continue;
    }
    specs[i].name = opt.missions[i];
    specs[i].start = start ? *start : loader::default_start(m.program);
    specs[i].profile = profile;
    specs[i].program = std::move(m.program);
  }
  if (worst != kExitOk) {
    // Nothing flies; with --json standard output still gets its one object, saying why.
    if (opt.json)
      std::printf("%s\n",
                  nlohmann::json({{"ok", false}, {"outcome", "rejected"}, {"missions", loads}})
                      .dump(2)
                      .c_str());
    else
      std::fprintf(stderr, "fms fly: nothing flown\n");
    return worst;
  }

  host::HostConfig hc;
  hc.world.seed = opt.seed;
  hc.world.wind = opt.wind;
  hc.enforce_deadline = opt.realtime;
  hc.estimator = opt.estimator;  // the host's default tracker; no factory holding references
  hc.threads = opt.threads;
  const double wind_mps = opt.wind.steady_ned.norm() + opt.wind.gust_stddev_mps;
  if (wind_mps > profile.max_wind_mps) {
    std::fprintf(stderr,
                 "fms fly: warning: the wind (steady %.1f m/s plus gusts %.1f m/s = %.1f m/s) "
                 "exceeds the vehicle's limit max_wind_mps %.1f m/s; in the air an estimated wind "
                 "that stays above it (averaged, 15 %% margin) lands the vehicle (failsafe)\n",
                 opt.wind.steady_ned.norm(), opt.wind.gust_stddev_mps, wind_mps,
                 profile.max_wind_mps);
  }
  host::VehicleHost host(hc);
  for (host::VehicleSpec& s : specs) {
    if (const Result<std::size_t> added = host.add_vehicle(std::move(s)); !added) {
      std::fprintf(stderr, "%s\n", added.error().text().c_str());
      return kExitRejected;
    }
  }

  std::unique_ptr<report::TelemetryObserver> telemetry;
  if (!opt.log.empty()) {
    Result<std::unique_ptr<report::TelemetryObserver>> t = report::open_telemetry(opt.log);
    if (!t) {
      std::fprintf(stderr, "fms fly: error: %s\n", t.error().text().c_str());
      return kExitUsage;
    }
    telemetry = std::move(*t);
    host.add_observer(telemetry.get());
  }
  host::CommandSchedule scheduler(opt.commands, opt.json ? nullptr : opt.text, stderr, "fms fly");
  report::EventPrinter printer(opt.text, stderr, !opt.json && !opt.quiet, !opt.json,
                               specs.size() > 1);
  report::FlightRecorder recorder;
  host.add_observer(&scheduler);
  host.add_observer(&printer);
  host.add_observer(&recorder);

  host::RunOptions ro;
  ro.speed = opt.realtime ? 1.0 : 0.0;
  ro.max_time_s = opt.max_time_s;
  const auto wall0 = std::chrono::steady_clock::now();
  const host::RunEnd end = host.run(ro);

  report::RunInfo run;
  run.timed_out = end == host::RunEnd::kMaxTime;
  run.commands_rejected = scheduler.rejected();
  run.max_time_s = opt.max_time_s;
  run.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  for (std::size_t i = 0; i < host.vehicle_count(); ++i) {
    run.finished.push_back(host.sequencer(i)->finished() && !scheduler.pending_for(i));
  }
  const Result<nlohmann::json> summary =
      report::report_flight(host, recorder, run, opt.missions, profile,
                            {opt.svg, opt.geojson, opt.kml, opt.json, opt.text, opt.max_time_s});
  if (!summary) {
    std::fprintf(stderr, "fms fly: error: %s\n", summary.error().text().c_str());
    return kExitUsage;
  }
  // "completed" within both tolerances; deviated, rejected, aborted, a failsafe: 1.
  return (*summary)["outcome"] == "completed" ? kExitOk : kExitRejected;
}

}  // namespace

Runner declare_fly(CLI::App& app) {
  auto o = std::make_shared<Options>();
  auto typed = std::make_shared<Typed>();
  app.footer(kFlyDescription);
  app.add_option("MISSION", o->missions,
                 "the missions (.vcl, .vclb, .plan or .waypoints), one vehicle each")
      ->required()
      ->type_name("");
  add_vehicle_option(app, o->vehicle_file);
  app.add_option("--wind", typed->wind,
                 "steady wind blowing towards north at N m/s and east at E m/s, plus gusts of "
                 "standard deviation G m/s (default calm)")
      ->type_name("N,E[,G]")
      ->check(cli::number_list(2, 3, "N,E or N,E,GUST"));
  app.add_option("--seed", o->seed, "simulator seed")
      ->type_name("N")
      ->transform(cli::kNonNegativeInteger)
      ->capture_default_str();
  app.add_option("--start", typed->starts,
                 "where the vehicle starts on the ground, one per mission in order (default: "
                 "below the first abs TakeoffTo target, else the origin)")
      ->type_name("X,Y")
      ->check(cli::number_list(2, 2, "X,Y"));
  app.add_option("--svg", o->svg,
                 "top view and altitude profile: reference, flown path, waypoints, time and "
                 "heading ticks, geofence, failsafes (- for standard output)")
      ->type_name("OUT.svg");
  app.add_option("--geojson", o->geojson,
                 "the flown tracks, waypoints, failsafe and end points in WGS84 "
                 "latitude/longitude through the profile's home (an imported mission's own), as "
                 "a GeoJSON FeatureCollection (QGIS, geojson.io; - for standard output)")
      ->type_name("OUT");
  app.add_option("--kml", o->kml,
                 "the same as KML (Google Earth; altitudes absolute, AMSL; - for standard output)")
      ->type_name("OUT");
  app.add_option("--log", o->log,
                 "per-tick telemetry (CSV; JSON lines if the name ends in .jsonl; - for CSV on "
                 "standard output)")
      ->type_name("OUT.csv");
  app.add_flag("--realtime", o->realtime,
               "fly at wall-clock speed (default: as fast as it computes)");
  app.add_option("--estimator", typed->estimator,
                 "the state and wind estimator in front of the NMPC (offset-free tracking in "
                 "wind, docs/nmpc.md); off: the NMPC alone on the measured state, for comparison")
      ->type_name("on|off")
      ->check(cli::one_of({"on", "off"}))
      ->capture_default_str();
  app.add_option("--max-time", o->max_time_s, "give up after S simulated seconds")
      ->type_name("S")
      ->check(cli::kPositive)
      ->capture_default_str();
  app.add_option("--threads", o->threads,
                 "threads that solve the vehicles' trackers each tick (default 0: the machine's "
                 "cores); the flight is the same whatever the number")
      ->type_name("N")
      ->transform(cli::integer_in(0, 256))
      ->capture_default_str();
  app.add_option("--at", typed->at,
                 "dynamic mode: at simulated time T, for vehicle V (default 0): pause, resume, "
                 "abort, or append:VCL, next:VCL, replace:VCL (the VCL is compiled against the "
                 "vehicle's state then; ';' separates commands)")
      ->type_name("T,[V:]ACTION")
      ->check(CLI::Validator(
          [](std::string& spec) {
            const Result<host::ScheduledCommand> c = host::parse_scheduled_command(spec);
            return c ? std::string() : c.error().text();
          },
          ""));
  app.add_flag("--quiet", o->quiet, "no per-mode lines");
  app.add_flag("--json", o->json, "one JSON object on stdout instead of the text report");
  return [o, typed] {
    take(*typed, *o);
    return fly(*o);
  };
}

}  // namespace fms
