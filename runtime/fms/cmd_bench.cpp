// fms bench TARGET [options]: benchmarks that fly in the simulator. Targets dispatch from here.
#include <cstdio>
#include <fstream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "fms/commands.h"
#include "host/maneuvers.h"
#include "nmpc/nmpc.h"
#include "report/report.h"
#include "sim/sim.h"

namespace fms {

namespace {

constexpr const char* kBenchUsage =
    "usage: fms bench nmpc [--json] [options]\n"
    "\n"
    "Flies hover in gusts, a 10 m hover-to-hover step, a circle (r 10 m, 5 m/s) and a figure\n"
    "eight in the simulator with the NMPC tracker, then the same with a naive configuration\n"
    "(cold start, limited-memory Hessian, Ipopt defaults, no iteration cap), and reports\n"
    "tracking error, solve times, iterations, deadline misses and fallbacks.\n"
    "\n"
    "options:\n"
    "  --json                 one JSON object on stdout\n"
    "  --horizon N            horizon steps (default 20)\n"
    "  --step S               controller step in s (default 0.05, i.e. 20 Hz)\n"
    "  --hessian gn|exact|lbfgs  Hessian of the tuned configuration (default gn)\n"
    "  --max-iter K           Ipopt iterations per control step, 0 = no cap (default 2)\n"
    "  --deadline-ms D        real-time deadline per solve (default 40)\n"
    "  --warm-multipliers     also warm-start Ipopt's multipliers\n"
    "  --multiplier-init      let Ipopt estimate the initial multipliers (least squares)\n"
    "  --mumps-mem-percent P  MUMPS workspace head-room, percent (default 10)\n"
    "  --gust S               gust standard deviation in m/s for the hover (default 2)\n"
    "  --noise                add sensor noise (2 cm, 0.3 deg, 2 cm/s, 0.5 deg/s)\n"
    "  --duration-scale F     scale every manoeuvre's duration (default 1)\n"
    "  --maneuver NAME        only this one (hover_gusts, step_10m, circle, figure_eight)\n"
    "  --no-baseline          skip the naive configuration\n"
    "  --seed N               simulator seed (default 1)\n"
    "  --telemetry FILE       per-tick records of the tuned runs (CSV, or JSON lines if the\n"
    "                         name ends in .jsonl)\n";

struct Summary {
  std::string name;
  double rms_m, max_err_m, solve_ms_median, solve_ms_p99, solve_ms_max, iters_median;
  double cpu_ms_median, cpu_ms_p99;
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

void print_header(const char* title) {
  std::printf("%s\n  %-13s %7s %7s %8s %8s %8s %8s %6s %6s %6s\n", title, "maneuver", "rms_m",
              "max_m", "med_ms", "p99_ms", "max_ms", "cpu_med", "iters", "miss", "fallb");
}

void print_table(const std::vector<Summary>& rows) {
  for (const Summary& s : rows)
    std::printf("  %-13s %7.3f %7.3f %8.2f %8.2f %8.2f %8.2f %6.1f %6d %6d%s\n", s.name.c_str(),
                s.rms_m, s.max_err_m, s.solve_ms_median, s.solve_ms_p99, s.solve_ms_max,
                s.cpu_ms_median, s.iters_median, s.deadline_misses, s.fallbacks + s.hover_fallbacks,
                s.inputs_valid ? "" : "  INVALID INPUT");
}

double overall_median(const std::vector<host::LoopResult>& runs) {
  std::vector<double> all;
  for (const auto& r : runs) all.insert(all.end(), r.solve_ms.begin(), r.solve_ms.end());
  return host::median(all);
}

int bench_nmpc(const std::vector<std::string>& args) {
  bool json = false, baseline = true, noise = false;
  double duration_scale = 1.0, gust = 2.0;
  std::optional<std::string> only, telemetry_path;
  nmpc::NmpcConfig cfg;
  sim::WorldConfig world;
  auto value = [&](std::size_t& i) -> const std::string& {
    if (i + 1 >= args.size()) throw std::invalid_argument("missing value after " + args[i]);
    return args[++i];
  };
  for (std::size_t i = 1; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--json") {
      json = true;
    } else if (a == "--horizon") {
      cfg.horizon = std::stoi(value(i));
    } else if (a == "--step") {
      cfg.step_s = std::stod(value(i));
    } else if (a == "--hessian") {
      const std::string& h = value(i);
      if (h == "gn")
        cfg.hessian = nmpc::HessianMode::kGaussNewton;
      else if (h == "exact")
        cfg.hessian = nmpc::HessianMode::kExact;
      else if (h == "lbfgs")
        cfg.hessian = nmpc::HessianMode::kLimitedMemory;
      else
        throw std::invalid_argument("--hessian takes gn, exact or lbfgs");
    } else if (a == "--max-iter") {
      cfg.max_iterations = std::stoi(value(i));
    } else if (a == "--deadline-ms") {
      cfg.deadline_ms = std::stod(value(i));
    } else if (a == "--mumps-mem-percent") {
      cfg.mumps_mem_percent = std::stoi(value(i));
    } else if (a == "--multiplier-init") {
      cfg.skip_multiplier_init = false;
    } else if (a == "--warm-multipliers") {
      cfg.warm_start_multipliers = true;
    } else if (a == "--gust") {
      gust = std::stod(value(i));
    } else if (a == "--noise") {
      noise = true;
    } else if (a == "--duration-scale") {
      duration_scale = std::stod(value(i));
    } else if (a == "--maneuver") {
      only = value(i);
    } else if (a == "--no-baseline") {
      baseline = false;
    } else if (a == "--seed") {
      world.seed = std::stoull(value(i));
    } else if (a == "--telemetry") {
      telemetry_path = value(i);
    } else if (a == "--help" || a == "-h") {
      std::fputs(kBenchUsage, stdout);
      return kExitOk;
    } else {
      std::fprintf(stderr, "fms bench nmpc: unknown option '%s'\n\n%s", a.c_str(), kBenchUsage);
      return kExitUsage;
    }
  }
  if (cfg.horizon < 2 || !(cfg.step_s > 0.0) || !(duration_scale > 0.0)) {
    std::fprintf(stderr, "fms bench nmpc: horizon >= 2, step > 0, duration scale > 0\n");
    return kExitUsage;
  }
  if (noise) {
    world.noise.position_m = 0.02;
    world.noise.angle_rad = 0.005;
    world.noise.velocity_mps = 0.02;
    world.noise.rate_radps = 0.01;
  }

  const model::Params& p = cfg.params;
  std::vector<host::Maneuver> maneuvers = {
      host::hover_in_gusts(p, 20.0 * duration_scale, gust),
      host::hover_step(p, 10.0 * duration_scale, 10.0),
      host::circle(p, 16.0 * duration_scale, 10.0, 5.0),
      host::figure_eight(p, 24.0 * duration_scale, 10.0, 4.0),
  };
  if (only) {
    std::erase_if(maneuvers, [&](const host::Maneuver& m) { return m.name != *only; });
    if (maneuvers.empty()) {
      std::fprintf(stderr, "fms bench nmpc: unknown manoeuvre '%s'\n", only->c_str());
      return kExitUsage;
    }
  }

  std::ofstream tel_file;
  std::unique_ptr<report::TelemetryObserver> tel;
  if (telemetry_path) {
    tel_file.open(*telemetry_path);
    if (!tel_file) {
      std::fprintf(stderr, "fms bench nmpc: cannot write %s\n", telemetry_path->c_str());
      return kExitUsage;
    }
    tel = std::make_unique<report::TelemetryObserver>(
        tel_file, report::telemetry_format_for(*telemetry_path));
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
    auto tuned = [&](std::size_t, std::size_t) { return std::make_unique<nmpc::NmpcTracker>(cfg); };
    std::vector<host::Observer*> observers;
    if (tel) observers.push_back(tel.get());
    tuned_runs.push_back(host::fly_maneuver(tuned, m, world, observers));
    tuned_rows.push_back(summarise(tuned_runs.back()));
    if (!json) {
      if (tuned_runs.size() == 1) print_header("tuned:");
      print_table({tuned_rows.back()});
      std::fflush(stdout);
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
    print_header("naive (cold start, L-BFGS, Ipopt defaults, no iteration cap):");
    print_table(naive_rows);
    std::printf("median solve: tuned %.2f ms, naive %.2f ms, speed-up %.1fx\n", tuned_median,
                naive_median, speedup);
  }
  for (const Summary& s : tuned_rows)
    if (!s.inputs_valid) return kExitRejected;
  return kExitOk;
}

}  // namespace

int cmd_bench(const std::vector<std::string>& args) {
  if (args.empty() || args[0] == "--help" || args[0] == "-h") {
    std::fputs(kBenchUsage, args.empty() ? stderr : stdout);
    return args.empty() ? kExitUsage : kExitOk;
  }
  if (args[0] == "nmpc") return bench_nmpc(args);
  std::fprintf(stderr, "fms bench: unknown target '%s'\n\n%s", args[0].c_str(), kBenchUsage);
  return kExitUsage;
}

}  // namespace fms
