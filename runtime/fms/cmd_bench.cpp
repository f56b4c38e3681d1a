// fms bench TARGET [options]: benchmarks that fly in the simulator. Targets dispatch from here.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <sys/resource.h>

#include <nlohmann/json.hpp>

#include "compiler/loader/loader.h"
#include "fms/commands.h"
#include "host/host.h"
#include "host/maneuvers.h"
#include "nmpc/nmpc.h"
#include "nmpc/offset_free.h"
#include "report/report.h"
#include "sim/sim.h"

namespace fms {

namespace {

constexpr const char* kNmpcDescription =
    "Flies hover in gusts, hover in a steady wind with gusts (10 m/s + 2 m/s), a 10 m "
    "hover-to-hover step, a circle (r 10 m, 5 m/s) and a figure eight in the simulator on the "
    "vehicle host with the tracker it flies by default (the state and wind estimator in front "
    "of the NMPC), then the same with a naive configuration (the NMPC alone: cold start, "
    "limited-memory Hessian, Ipopt defaults, no iteration cap), and reports tracking error (RMS, "
    "max, steady state: the mean offset over the second half), solve times, iterations, "
    "deadline misses and fallbacks.";

// fms bench nmpc's options, as declared.
struct NmpcOptions {
  bool json = false, baseline = true, noise = false;
  std::string estimator = "on", hessian = "gn";
  double duration_scale = 1.0, gust = 2.0, wind = 10.0;
  std::string only, telemetry_path;
  nmpc::NmpcConfig cfg;
  sim::WorldConfig world;
  std::FILE* text = stdout;  // the tables: standard error when --telemetry is "-"
};

struct Summary {
  std::string name;
  double rms_m, max_err_m, solve_ms_median, solve_ms_p99, solve_ms_max, iters_median;
  double cpu_ms_median, cpu_ms_p99;
  double steady_err_m, steady_heading_err_deg;
  int deadline_misses, fallbacks, hover_fallbacks, ticks;
  bool inputs_valid;
};

Summary summarise(const host::LoopResult& r) {
  std::vector<double> iters(r.iterations.begin(), r.iterations.end());
  double mx = 0.0;
  for (double v : r.solve_ms) mx = std::max(mx, v);
  return {r.name,
          r.rms_m,
          r.max_err_m,
          host::median(r.solve_ms),
          host::percentile(r.solve_ms, 0.99),
          mx,
          host::median(iters),
          host::median(r.cpu_ms),
          host::percentile(r.cpu_ms, 0.99),
          r.steady_err_m,
          r.steady_heading_err_deg,
          r.deadline_misses,
          r.fallbacks,
          r.hover_fallbacks,
          r.ticks,
          r.inputs_valid};
}

nlohmann::json to_json(const Summary& s) {
  return {{"name", s.name},
          {"rms_m", s.rms_m},
          {"max_err_m", s.max_err_m},
          {"steady_err_m", s.steady_err_m},
          {"steady_heading_err_deg", s.steady_heading_err_deg},
          {"solve_ms_median", s.solve_ms_median},
          {"solve_ms_p99", s.solve_ms_p99},
          {"solve_ms_max", s.solve_ms_max},
          {"iters_median", s.iters_median},
          {"cpu_ms_median", s.cpu_ms_median},
          {"cpu_ms_p99", s.cpu_ms_p99},
          {"deadline_misses", s.deadline_misses},
          {"fallbacks", s.fallbacks},
          {"hover_fallbacks", s.hover_fallbacks},
          {"ticks", s.ticks},
          {"inputs_valid", s.inputs_valid}};
}

const char* hessian_name(nmpc::HessianMode h) {
  switch (h) {
    case nmpc::HessianMode::kGaussNewton:
      return "gauss-newton";
    case nmpc::HessianMode::kExact:
      return "exact";
    case nmpc::HessianMode::kLimitedMemory:
      return "limited-memory";
  }
  return "?";
}

nlohmann::json config_json(const nmpc::NmpcConfig& c, const sim::WorldConfig& w) {
  return {{"horizon", c.horizon},
          {"step_s", c.step_s},
          {"control_hz", 1.0 / c.step_s},
          {"sim_dt_s", w.dt_s},
          {"hessian", hessian_name(c.hessian)},
          {"max_iterations", c.max_iterations},
          {"deadline_ms", c.deadline_ms},
          {"enforce_deadline", c.enforce_deadline},
          {"warm_start", c.warm_start},
          {"warm_start_multipliers", c.warm_start_multipliers},
          {"tuned_options", c.tuned_options},
          {"seed", w.seed}};
}

void print_header(std::FILE* out, const char* title) {
  std::fprintf(out, "%s\n  %-13s %7s %7s %7s %8s %8s %8s %8s %6s %6s %6s\n", title, "maneuver",
               "rms_m", "max_m", "ss_m", "med_ms", "p99_ms", "max_ms", "cpu_med", "iters", "miss",
               "fallb");
}

void print_table(std::FILE* out, const std::vector<Summary>& rows) {
  for (const Summary& s : rows)
    std::fprintf(out, "  %-13s %7.3f %7.3f %7.3f %8.2f %8.2f %8.2f %8.2f %6.1f %6d %6d%s\n",
                 s.name.c_str(), s.rms_m, s.max_err_m, s.steady_err_m, s.solve_ms_median,
                 s.solve_ms_p99, s.solve_ms_max, s.cpu_ms_median, s.iters_median, s.deadline_misses,
                 s.fallbacks + s.hover_fallbacks, s.inputs_valid ? "" : "  INVALID INPUT");
}

double overall_median(const std::vector<host::LoopResult>& runs) {
  std::vector<double> all;
  for (const auto& r : runs) all.insert(all.end(), r.solve_ms.begin(), r.solve_ms.end());
  return host::median(all);
}

int bench_nmpc(NmpcOptions& o) {
  const bool json = o.json, baseline = o.baseline, noise = o.noise, estimator = o.estimator == "on";
  const double duration_scale = o.duration_scale, gust = o.gust, wind = o.wind;
  nmpc::NmpcConfig& cfg = o.cfg;
  sim::WorldConfig& world = o.world;
  cfg.hessian = o.hessian == "exact"   ? nmpc::HessianMode::kExact
                : o.hessian == "lbfgs" ? nmpc::HessianMode::kLimitedMemory
                                       : nmpc::HessianMode::kGaussNewton;
  if (noise) {
    world.noise.position_m = 0.02;
    world.noise.angle_rad = 0.005;
    world.noise.velocity_mps = 0.02;
    world.noise.rate_radps = 0.01;
  }

  const model::Params& p = cfg.params;
  std::vector<host::Maneuver> maneuvers = {
      host::hover_in_gusts(p, 20.0 * duration_scale, gust),
      host::hover_in_wind(p, 30.0 * duration_scale, wind, gust),
      host::hover_step(p, 10.0 * duration_scale, 10.0),
      host::circle(p, 16.0 * duration_scale, 10.0, 5.0),
      host::figure_eight(p, 24.0 * duration_scale, 10.0, 4.0),
  };
  if (!o.only.empty())
    std::erase_if(maneuvers, [&](const host::Maneuver& m) { return m.name != o.only; });

  std::unique_ptr<report::TelemetryObserver> tel;
  if (!o.telemetry_path.empty()) {
    Result<std::unique_ptr<report::TelemetryObserver>> t = report::open_telemetry(o.telemetry_path);
    if (!t) {
      std::fprintf(stderr, "fms bench nmpc: %s\n", t.error().text().c_str());
      return kExitUsage;
    }
    tel = std::move(*t);
  }

  // The naive configuration: what one gets by handing the NLP to Ipopt as it comes.
  nmpc::NmpcConfig naive = cfg;
  naive.warm_start = false;
  naive.warm_start_multipliers = false;
  naive.hessian = nmpc::HessianMode::kLimitedMemory;
  naive.tuned_options = false;
  naive.max_iterations = 0;
  naive.enforce_deadline = false;

  std::vector<host::LoopResult> tuned_runs, naive_runs;
  std::vector<Summary> tuned_rows, naive_rows;
  for (const host::Maneuver& m : maneuvers) {
    auto tuned = [&](std::size_t, std::size_t) -> std::unique_ptr<tracker::Tracker> {
      if (!estimator) return std::make_unique<nmpc::NmpcTracker>(cfg);
      estimate::EstimatorConfig ec;
      if (noise) {  // the filter's sensor noise, matched to the simulator's
        ec.r_position_m = world.noise.position_m;
        ec.r_angle_rad = world.noise.angle_rad;
        ec.r_velocity_mps = world.noise.velocity_mps;
        ec.r_rate_radps = world.noise.rate_radps;
      }
      return std::make_unique<estimate::OffsetFreeTracker>(cfg, ec);
    };
    std::vector<host::Observer*> observers;
    if (tel) observers.push_back(tel.get());
    tuned_runs.push_back(host::fly_maneuver(tuned, m, world, observers));
    tuned_rows.push_back(summarise(tuned_runs.back()));
    if (!json) {
      if (tuned_runs.size() == 1) print_header(o.text, "tuned:");
      print_table(o.text, {tuned_rows.back()});
      std::fflush(o.text);
    }
    if (baseline) {
      auto untuned = [&](std::size_t, std::size_t) {
        return std::make_unique<nmpc::NmpcTracker>(naive);
      };
      naive_runs.push_back(host::fly_maneuver(untuned, m, world));
      naive_rows.push_back(summarise(naive_runs.back()));
    }
  }
  const double tuned_median = overall_median(tuned_runs);
  const double naive_median = baseline ? overall_median(naive_runs) : 0.0;
  const double speedup = baseline && tuned_median > 0 ? naive_median / tuned_median : 0.0;
  std::vector<double> tuned_cpu;
  for (const auto& r : tuned_runs)
    tuned_cpu.insert(tuned_cpu.end(), r.cpu_ms.begin(), r.cpu_ms.end());

  if (json) {
    nlohmann::json j;
    j["config"] = config_json(cfg, world);
    j["config"]["gust_stddev_mps"] = gust;
    j["config"]["sensor_noise"] = noise;
    j["config"]["estimator"] = estimator;
    j["config"]["wind_steady_mps"] = wind;
    j["maneuvers"] = nlohmann::json::array();
    for (const Summary& s : tuned_rows) j["maneuvers"].push_back(to_json(s));
    if (baseline) {
      j["baseline"]["config"] = config_json(naive, world);
      j["baseline"]["maneuvers"] = nlohmann::json::array();
      for (const Summary& s : naive_rows) j["baseline"]["maneuvers"].push_back(to_json(s));
      j["baseline"]["solve_ms_median"] = naive_median;
      j["speedup_median"] = speedup;
    }
    j["solve_ms_median"] = tuned_median;
    j["cpu_ms_median"] = host::median(tuned_cpu);
    std::printf("%s\n", j.dump(2).c_str());
  } else if (baseline) {
    print_header(o.text, "naive (cold start, L-BFGS, Ipopt defaults, no iteration cap):");
    print_table(o.text, naive_rows);
    std::fprintf(o.text, "median solve: tuned %.2f ms, naive %.2f ms, speed-up %.1fx\n",
                 tuned_median, naive_median, speedup);
  }
  for (const Summary& s : tuned_rows)
    if (!s.inputs_valid) return kExitRejected;
  return kExitOk;
}

constexpr const char* kHostDescription =
    "Flies N copies of one mission (default missions/relative.vcl) together on the vehicle host, "
    "the vehicles standing --spacing m apart in a line towards east centred on the origin, with "
    "the host's default "
    "tracker (the estimator and the NMPC with its collision term), once per vehicle count and "
    "thread count, as fast as it computes; then once at real time (--realtime-vehicles at "
    "--realtime-threads). Reports per run how many times faster than real time it flew "
    "(simulated time over wall time), the worst and median control tick (the host's tick_ms: "
    "observers, sequencers, trackers and the world's step) and the ticks over the control "
    "period, and per vehicle count the speed-up of each thread count over the first. Progress "
    "goes to standard error.";

// fms bench host's options, as declared.
struct HostOptions {
  bool json = false;
  std::string mission = "missions/relative.vcl";
  std::vector<int> vehicles = {1, 2, 4, 8, 16};
  std::vector<int> threads = {1, 2};
  double spacing_m = 40.0;
  int realtime_vehicles = 16;
  int realtime_threads = 2;
  double max_time_s = 600.0;
  std::uint64_t seed = 1;
};

// The host's tick times and the solves' outcomes, as a run goes.
// The host's tick times and the solves' outcomes, as a run goes; and the run's critical path
// in CPU time: per tick the busiest lane's solves (thread CPU time, which other processes on
// the machine do not inflate; vehicle i solves on lane i % lanes, docs/host.md) plus the
// sequencers, which run on the control thread.
struct TickWatch : host::Observer {
  explicit TickWatch(std::size_t lanes) : lane_cpu_ms(lanes, 0.0) {}
  std::vector<double> tick_ms;
  int failsafes = 0, fallbacks = 0;
  bool started = false;
  std::vector<double> lane_cpu_ms;  // this tick's, per lane
  double serial_ms = 0.0;           // this tick's sequencers
  double path_ms = 0.0;             // the critical path so far
  void end_tick() {
    path_ms += *std::max_element(lane_cpu_ms.begin(), lane_cpu_ms.end()) + serial_ms;
    std::fill(lane_cpu_ms.begin(), lane_cpu_ms.end(), 0.0);
    serial_ms = 0.0;
  }
  void before_tick(host::VehicleHost& host, double) override {
    if (started) tick_ms.push_back(host.tick_ms());  // the tick before this one
    started = true;
  }
  void after_tick(const host::VehicleHost&) override { end_tick(); }
  void on_event(const host::VehicleHost&, std::size_t, const vm::Event& e) override {
    failsafes += e.kind == vm::EventKind::kFailsafe;
  }
  void on_tick(const host::TickSample& s) override {
    fallbacks += s.output->stats.status != tracker::SolveStatus::kSolved;
    lane_cpu_ms[s.vehicle % lane_cpu_ms.size()] += s.output->stats.cpu_ms;
    serial_ms += s.sequencer_us / 1000.0;
  }
};

double process_cpu_s() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  auto s = [](const timeval& t) { return static_cast<double>(t.tv_sec) + 1e-6 * t.tv_usec; };
  return s(u.ru_utime) + s(u.ru_stime);
}

struct HostRun {
  int vehicles = 0, threads = 0;
  double speed = 0;  // 0: as fast as it computes
  double sim_s = 0, wall_s = 0, times_real_time = 0;
  // What the machine gave: the process's CPU time over the wall time (cores used); and the
  // critical path in CPU time (TickWatch), with the times real time it makes: the speed with
  // each lane on a core of its own, whatever else the machine runs.
  double cpu_s = 0, cores_used = 0, path_cpu_s = 0, times_real_time_cpu = 0;
  double worst_tick_ms = 0, median_tick_ms = 0, p99_tick_ms = 0;
  int ticks = 0, ticks_over_period = 0, failsafes = 0, fallbacks = 0;
  bool completed = false;  // every vehicle's mission finished, no failsafe, before max time
};

nlohmann::json to_json(const HostRun& r) {
  return {{"vehicles", r.vehicles},
          {"threads", r.threads},
          {"speed", r.speed},
          {"sim_s", r.sim_s},
          {"wall_s", r.wall_s},
          {"times_real_time", r.times_real_time},
          {"cpu_s", r.cpu_s},
          {"cores_used", r.cores_used},
          {"path_cpu_s", r.path_cpu_s},
          {"times_real_time_cpu", r.times_real_time_cpu},
          {"worst_tick_ms", r.worst_tick_ms},
          {"median_tick_ms", r.median_tick_ms},
          {"p99_tick_ms", r.p99_tick_ms},
          {"ticks", r.ticks},
          {"ticks_over_period", r.ticks_over_period},
          {"failsafes", r.failsafes},
          {"fallbacks", r.fallbacks},
          {"completed", r.completed}};
}

// One flight of `vehicles` copies of the mission on `threads` threads, at `speed`.
Result<HostRun> fly_copies(const HostOptions& o, int vehicles, int threads, double speed) {
  host::HostConfig hc;
  hc.world.seed = o.seed;
  hc.threads = static_cast<unsigned>(threads);
  hc.enforce_deadline = speed > 0;  // as fms fly --realtime
  host::VehicleHost host(hc);
  for (int i = 0; i < vehicles; ++i) {
    loader::LoadOptions lo;
    lo.start.x = 0.0;
    // A line towards east centred on the origin: 16 vehicles 40 m apart lie within +-300 m.
    lo.start.y = o.spacing_m * (i - 0.5 * (vehicles - 1));
    lo.start.position_given = true;
    loader::LoadedMission m = loader::load_mission_file(o.mission, lo);
    if (!m.ok) {
      std::string why = m.error;
      for (const std::string& line : m.messages()) why += (why.empty() ? "" : "\n") + line;
      return fail(why.empty() ? o.mission + ": rejected" : why);
    }
    host::VehicleSpec spec;
    spec.name = o.mission + "#" + std::to_string(i + 1);
    spec.start = {lo.start.x, lo.start.y};
    spec.program = std::move(m.program);
    if (const Result<std::size_t> added = host.add_vehicle(std::move(spec)); !added)
      return fail(added.error().text());
  }
  TickWatch watch(std::min<std::size_t>(host.threads(), static_cast<std::size_t>(vehicles)));
  host.add_observer(&watch);
  host::RunOptions ro;
  ro.speed = speed;
  ro.max_time_s = o.max_time_s;
  const double cpu0 = process_cpu_s();
  const auto wall0 = std::chrono::steady_clock::now();
  const host::RunEnd end = host.run(ro);
  HostRun r;
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  r.cpu_s = process_cpu_s() - cpu0;
  r.cores_used = r.wall_s > 0 ? r.cpu_s / r.wall_s : 0.0;
  watch.tick_ms.push_back(host.tick_ms());
  r.vehicles = vehicles;
  r.threads = static_cast<int>(host.threads());
  r.speed = speed;
  r.sim_s = host.time_s();
  r.times_real_time = r.wall_s > 0 ? r.sim_s / r.wall_s : 0.0;
  r.path_cpu_s = watch.path_ms / 1000.0;
  r.times_real_time_cpu = r.path_cpu_s > 0 ? r.sim_s / r.path_cpu_s : 0.0;
  r.ticks = static_cast<int>(watch.tick_ms.size());
  for (double ms : watch.tick_ms) {
    r.worst_tick_ms = std::max(r.worst_tick_ms, ms);
    r.ticks_over_period += ms > 1000.0 * host.step_s();
  }
  r.median_tick_ms = host::median(watch.tick_ms);
  r.p99_tick_ms = host::percentile(watch.tick_ms, 0.99);
  r.failsafes = watch.failsafes;
  r.fallbacks = watch.fallbacks;
  r.completed = end == host::RunEnd::kDone && watch.failsafes == 0;
  return r;
}

void print_progress(const HostRun& r) {
  std::fprintf(stderr,
               "fms bench host: %2d vehicles, %d threads%s: %5.2fx real time (%.1f s simulated in "
               "%.1f s, %.2f cores used; %.2fx on the CPU-time critical path), tick median %.1f "
               "ms, worst %.1f ms, %d over the period%s\n",
               r.vehicles, r.threads, r.speed > 0 ? ", at real time" : "", r.times_real_time,
               r.sim_s, r.wall_s, r.cores_used, r.times_real_time_cpu, r.median_tick_ms,
               r.worst_tick_ms, r.ticks_over_period, r.completed ? "" : " (NOT COMPLETED)");
}

int bench_host(const HostOptions& o) {
  nlohmann::json j;
  j["config"] = {{"mission", o.mission},
                 {"spacing_m", o.spacing_m},
                 {"seed", o.seed},
                 {"cores", std::thread::hardware_concurrency()},
                 {"max_time_s", o.max_time_s}};
  j["runs"] = nlohmann::json::array();
  bool all_completed = true;
  nlohmann::json speedup = nlohmann::json::object(), speedup_cpu = nlohmann::json::object();
  for (const int n : o.vehicles) {
    double first = 0.0, first_cpu = 0.0;
    for (const int t : o.threads) {
      Result<HostRun> r = fly_copies(o, n, t, 0.0);
      if (!r) {
        std::fprintf(stderr, "fms bench host: %s\n", r.error().text().c_str());
        return kExitUsage;
      }
      print_progress(*r);
      all_completed = all_completed && r->completed;
      j["runs"].push_back(to_json(*r));
      if (t == o.threads.front()) {
        first = r->times_real_time;
        first_cpu = r->times_real_time_cpu;
      } else {
        const std::string vn = std::to_string(n), tn = std::to_string(t);
        if (first > 0) speedup[vn][tn] = r->times_real_time / first;
        if (first_cpu > 0) speedup_cpu[vn][tn] = r->times_real_time_cpu / first_cpu;
      }
    }
  }
  j["speedup"] = speedup;
  j["speedup_cpu"] = speedup_cpu;
  if (o.realtime_vehicles > 0) {
    Result<HostRun> r = fly_copies(o, o.realtime_vehicles, o.realtime_threads, 1.0);
    if (!r) {
      std::fprintf(stderr, "fms bench host: %s\n", r.error().text().c_str());
      return kExitUsage;
    }
    print_progress(*r);
    all_completed = all_completed && r->completed;
    j["realtime"] = to_json(*r);
  }
  j["solver_copies"] = host::solver_copies();
  j["completed"] = all_completed;
  if (o.json) std::printf("%s\n", j.dump(2).c_str());
  return all_completed ? kExitOk : kExitRejected;
}

// A comma-separated list of whole numbers in 1..hi, for OPTION.
std::vector<int> counts(const std::string& option, const std::string& list, int hi) {
  std::vector<int> out;
  for (const double v : cli::numbers(list)) {
    if (v != std::floor(v) || v < 1 || v > hi)
      cli::usage_error(option, "each must be a whole number from 1 to " + std::to_string(hi));
    out.push_back(static_cast<int>(v));
  }
  return out;
}

// Declares `fms bench host` under `app`; its runner, for when it was the one parsed.
Runner declare_bench_host(CLI::App& app, CLI::App** sub_out) {
  CLI::App* sub = app.add_subcommand(
      "host", "many vehicles on the vehicle host: times real time by vehicles and threads");
  sub->footer(kHostDescription);
  auto o = std::make_shared<HostOptions>();
  auto vehicles = std::make_shared<std::string>("1,2,4,8,16");
  auto threads = std::make_shared<std::string>("1,2");
  sub->add_flag("--json", o->json, "one JSON object on stdout");
  sub->add_option("--mission", o->mission, "the mission every vehicle flies")
      ->type_name("FILE")
      ->capture_default_str();
  sub->add_option("--vehicles", *vehicles, "the vehicle counts to fly")
      ->type_name("N,...")
      ->check(cli::number_list(1, 32, "N,..."))
      ->capture_default_str();
  sub->add_option("--threads", *threads, "the thread counts to fly each vehicle count on")
      ->type_name("T,...")
      ->check(cli::number_list(1, 32, "T,..."))
      ->capture_default_str();
  sub->add_option("--spacing", o->spacing_m, "metres between the vehicles' starts")
      ->type_name("M")
      ->check(cli::kPositive)
      ->capture_default_str();
  sub->add_option("--realtime-vehicles", o->realtime_vehicles,
                  "vehicles of the run at real time (0: none)")
      ->type_name("N")
      ->transform(cli::integer_in(0, 64))
      ->capture_default_str();
  sub->add_option("--realtime-threads", o->realtime_threads, "threads of the run at real time")
      ->type_name("T")
      ->transform(cli::integer_in(1, 256))
      ->capture_default_str();
  sub->add_option("--max-time", o->max_time_s, "give up a flight after S simulated seconds")
      ->type_name("S")
      ->check(cli::kPositive)
      ->capture_default_str();
  sub->add_option("--seed", o->seed, "simulator seed")
      ->type_name("N")
      ->transform(cli::kNonNegativeInteger)
      ->capture_default_str();
  *sub_out = sub;
  return [o, vehicles, threads] {
    o->vehicles = counts("--vehicles", *vehicles, 64);
    o->threads = counts("--threads", *threads, 256);
    return bench_host(*o);
  };
}

}  // namespace

Runner declare_bench(CLI::App& app) {
  app.require_subcommand(1);
  CLI::App* sub =
      app.add_subcommand("nmpc", "the NMPC tracker on five manoeuvres, tuned and naive");
  sub->footer(kNmpcDescription);
  auto o = std::make_shared<NmpcOptions>();
  sub->add_flag("--json", o->json, "one JSON object on stdout");
  sub->add_option("--horizon", o->cfg.horizon, "horizon steps")
      ->type_name("N")
      ->transform(cli::integer_in(2, 1000))
      ->capture_default_str();
  sub->add_option("--step", o->cfg.step_s, "controller step in s (0.05: 20 Hz)")
      ->type_name("S")
      ->check(cli::kPositive)
      ->capture_default_str();
  sub->add_option("--hessian", o->hessian, "Hessian of the tuned configuration")
      ->type_name("gn|exact|lbfgs")
      ->check(cli::one_of({"gn", "exact", "lbfgs"}))
      ->capture_default_str();
  sub->add_option("--max-iter", o->cfg.max_iterations,
                  "Ipopt iterations per control step, 0 = no cap")
      ->type_name("K")
      ->transform(cli::integer_in(0, 100000))
      ->capture_default_str();
  sub->add_option("--deadline-ms", o->cfg.deadline_ms, "real-time deadline per solve")
      ->type_name("D")
      ->check(cli::kPositive)
      ->capture_default_str();
  sub->add_flag("--warm-multipliers", o->cfg.warm_start_multipliers,
                "also warm-start Ipopt's multipliers");
  sub->add_flag_callback(
      "--multiplier-init", [o] { o->cfg.skip_multiplier_init = false; },
      "let Ipopt estimate the initial multipliers (least squares)");
  sub->add_option("--mumps-mem-percent", o->cfg.mumps_mem_percent,
                  "MUMPS workspace head-room, percent")
      ->type_name("P")
      ->transform(cli::integer_in(0, 10000))
      ->capture_default_str();
  sub->add_option("--gust", o->gust, "gust standard deviation in m/s for both hovers")
      ->type_name("S")
      ->check(cli::kNonNegative)
      ->capture_default_str();
  sub->add_option("--wind", o->wind, "steady wind of hover_wind, m/s towards north")
      ->type_name("S")
      ->check(cli::kFinite)
      ->capture_default_str();
  sub->add_option("--estimator", o->estimator, "the estimator in front of the tuned NMPC")
      ->type_name("on|off")
      ->check(cli::one_of({"on", "off"}))
      ->capture_default_str();
  sub->add_flag("--noise", o->noise, "add sensor noise (2 cm, 0.3 deg, 2 cm/s, 0.5 deg/s)");
  sub->add_option("--duration-scale", o->duration_scale, "scale every manoeuvre's duration")
      ->type_name("F")
      ->check(cli::kPositive)
      ->capture_default_str();
  sub->add_option("--maneuver", o->only, "only this one")
      ->type_name("NAME")
      ->check(cli::one_of({"hover_gusts", "hover_wind", "step_10m", "circle", "figure_eight"}));
  sub->add_flag_callback(
      "--no-baseline", [o] { o->baseline = false; }, "skip the naive configuration");
  sub->add_option("--seed", o->world.seed, "simulator seed")
      ->type_name("N")
      ->transform(cli::kNonNegativeInteger)
      ->capture_default_str();
  sub->add_option("--telemetry", o->telemetry_path,
                  "per-tick records of the tuned runs (CSV, or JSON lines if the name ends in "
                  ".jsonl; - for CSV on standard output)")
      ->type_name("FILE");
  CLI::App* host_sub = nullptr;
  Runner host = declare_bench_host(app, &host_sub);
  return [o, host, host_sub] {
    if (host_sub->parsed()) return host();
    if (cli::takes_stdout({{"--telemetry", o->telemetry_path}}, o->json)) o->text = stderr;
    return bench_nmpc(*o);
  };
}

}  // namespace fms
