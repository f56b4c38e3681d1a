// fms peg eval|search|table1: the pursuit-evasion game of the paper's Section 4 (docs/peg.md).
// This file only parses options and prints; the game and the search are runtime/peg.
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <stop_token>
#include <string>
#include <variant>
#include <vector>

#include "fms/commands.h"
#include "peg/flight.h"
#include "peg/game_flags.h"
#include "peg/script_policy.h"

#ifndef FMS_LUA_DIR
#define FMS_LUA_DIR "lua"
#endif

namespace fms {

namespace {

const char* kUsage =
    "usage: fms peg eval --grid N --policy FILE [--params FILE] [--set NAME=VALUE]... [--runs R]\n"
    "                    [--seed S] [--max-steps C] [--threads T] [game flags] [--json]\n"
    "       fms peg search --grid N [--samples M] [--horizon H] [--max-evals E] [--seed S]\n"
    "                    [--threads T] [--T LOOKAHEAD] [--start FILE] --out FILE [game flags]\n"
    "                    [--json]\n"
    "       fms peg table1 [--search] [--runs R] [--seed S] [--threads T] [--max-evals E]\n"
    "                    [--lua-dir DIR] [--json]\n"
    "       fms peg fly [--grid N] [--cell M] [--policy FILE] [--params FILE] [--seed S]\n"
    "                    [--svg OUT] [--json] [--max-steps K] [flight flags] (fms peg fly --help)\n"
    "  game flags: --cell M (1) --pursuers K (2) --view CELLS (4) --capture M (1.5)\n"
    "              --evader-stay P (0.2) --p-miss Q (0.2) --p-false P (0.1)\n"
    "              --reward FILE --prior FILE (Lua reward and prior scripts)\n"
    "  search plays lua/boltzmann.lua (eq. 6-7) on M scenarios of seed S; under mpirun the\n"
    "  scenarios are split over the ranks. exit 0 ok, 1 input rejected, 2 usage or I/O\n";

using UsageError = peg::FlagError;

struct Options {
  std::string mode;
  peg::GameFlags flags;  // the game, the scripts, --params and --set
  std::string start_file, out, lua_dir = FMS_LUA_DIR;
  int runs = 100, max_steps = 1000, threads = 1, samples = 1000, horizon = 40, max_evals = 300;
  int T = 5;
  std::uint64_t seed = 1;
  bool seed_given = false, json = false, search = false;
  std::string command;  // as typed, recorded in --out
};

Options parse(const std::vector<std::string>& args) {
  Options o;
  if (args.empty()) throw UsageError("missing eval, search, table1 or fly");
  o.mode = args[0];
  if (o.mode != "eval" && o.mode != "search" && o.mode != "table1")
    throw UsageError("unknown mode '" + o.mode + "'");
  o.command = "fms peg";
  for (const auto& a : args) o.command += " " + a;
  for (std::size_t i = 1; i < args.size(); ++i) {
    const std::string& f = args[i];
    auto value = [&]() -> const std::string& {
      if (i + 1 >= args.size()) throw UsageError(f + " needs a value");
      return args[++i];
    };
    if (peg::parse_game_flag(args, i, o.flags)) continue;
    if (f == "--json")
      o.json = true;
    else if (f == "--search")
      o.search = true;
    else if (f == "--start")
      o.start_file = value();
    else if (f == "--runs")
      o.runs = peg::flag_integer(f, value());
    else if (f == "--max-steps")
      o.max_steps = peg::flag_integer(f, value());
    else if (f == "--threads")
      o.threads = peg::flag_integer(f, value());
    else if (f == "--samples")
      o.samples = peg::flag_integer(f, value());
    else if (f == "--horizon")
      o.horizon = peg::flag_integer(f, value());
    else if (f == "--max-evals")
      o.max_evals = peg::flag_integer(f, value());
    else if (f == "--T")
      o.T = peg::flag_integer(f, value());
    else if (f == "--out")
      o.out = value();
    else if (f == "--lua-dir")
      o.lua_dir = value();
    else if (f == "--seed") {
      o.seed = peg::flag_seed(f, value());
      o.seed_given = true;
    } else {
      throw UsageError("unknown option '" + f + "'");
    }
  }
  if (o.runs < 1) throw UsageError("--runs must be >= 1");
  if (o.max_steps < 1) throw UsageError("--max-steps must be >= 1");
  if (o.T < 0 || o.T > 50) throw UsageError("--T must be in 0..50");
  if (o.mode == "eval" && o.flags.scripts.policy_file.empty())
    throw UsageError("eval needs --policy FILE");
  if (o.mode == "search" && o.out.empty()) throw UsageError("search needs --out FILE");
  return o;
}

nlohmann::json stats_json(const peg::Totals& t) {
  const double half = t.runs > 1 ? 1.96 * t.std() / std::sqrt(static_cast<double>(t.runs)) : 0.0;
  return {{"mean", t.mean()},
          {"std", t.std()},
          {"ci95", {t.mean() - half, t.mean() + half}},
          {"max", t.max},
          {"runs", t.runs},
          {"capped", t.runs - t.captured},
          {"first_sight", t.mean_first_sight()}};
}

// A parameter file searched on another game still plays, but the operator should know.
void warn_if_searched_on_another_game(const std::string& params_file, const peg::GameConfig& game) {
  if (params_file.empty()) return;
  const std::string differences = peg::param_file_game_differences(params_file, game);
  if (!differences.empty())
    std::fprintf(stderr, "fms peg: warning: %s was searched on another game: %s\n",
                 params_file.c_str(), differences.c_str());
}

peg::Totals evaluate(const Options& o, const peg::GameConfig& game, const peg::ScriptSetup& s,
                     const peg::ParamSet& theta = {}) {
  peg::Evaluator ev(game, peg::script_factory(s), o.threads, peg::script_prior(s, game.grid));
  return ev.run(theta, o.seed, 0, o.runs, o.max_steps);
}

int run_eval(const Options& o) {
  peg::ScriptSetup s = o.flags.scripts;
  s.overrides = peg::parameter_overrides(o.flags.params_file, o.flags.sets);
  warn_if_searched_on_another_game(o.flags.params_file, o.flags.game);
  const peg::Totals t = evaluate(o, o.flags.game, s);
  const nlohmann::json j = stats_json(t);
  if (o.json) {
    std::printf("%s\n", j.dump().c_str());
  } else {
    std::printf(
        "%s on %dx%d, %lld runs (seed %llu): capture time mean %.2f std %.2f, 95%% CI "
        "[%.2f, %.2f], max %lld, %lld reached the cap of %d steps; the evader first in view "
        "at step %.2f on average\n",
        s.policy_file.c_str(), o.flags.game.grid, o.flags.game.grid, static_cast<long long>(t.runs),
        static_cast<unsigned long long>(o.seed), t.mean(), t.std(), j["ci95"][0].get<double>(),
        j["ci95"][1].get<double>(), static_cast<long long>(t.max),
        static_cast<long long>(t.runs - t.captured), o.max_steps, t.mean_first_sight());
  }
  return kExitOk;
}

// Runs the search; rank 0 writes `out` (atomically) and returns the result for printing.
peg::SearchResult search(const Options& o, const peg::GameConfig& game, const std::string& out,
                         const peg::Cluster& cluster) {
  peg::ScriptSetup s = o.flags.scripts;
  s.policy_file = o.lua_dir + "/boltzmann.lua";
  s.overrides = peg::parameter_overrides(o.flags.params_file, o.flags.sets);
  peg::Evaluator ev(game, peg::script_factory(s), o.threads, peg::script_prior(s, game.grid));
  peg::SearchSettings st;
  st.samples = o.samples;
  st.horizon = o.horizon;
  st.max_evals = o.max_evals;
  st.seed = o.seed;
  st.T = o.T;
  st.heldout_cap = o.max_steps;
  if (!o.start_file.empty()) {
    for (const auto& [k, v] : peg::read_param_file(o.start_file))
      if (const double* d = std::get_if<double>(&v)) st.start[k] = *d;
    if (cluster.rank() == 0) warn_if_searched_on_another_game(o.start_file, game);
  }
  if (cluster.rank() == 0)
    st.progress = [&](int evals, double best, double elapsed) {
      const double left = elapsed / evals * (o.max_evals - evals);
      std::fprintf(stderr,
                   "\rpeg search %dx%d: %d/%d evals, best %.3f, %.0f s elapsed, ~%.0f s left  ",
                   game.grid, game.grid, evals, o.max_evals, best, elapsed, std::max(0.0, left));
      std::fflush(stderr);
    };
  const peg::SearchResult r = peg::pegasus_search(ev, st, &cluster);
  if (cluster.rank() == 0) {
    std::fprintf(stderr, "\n");
    peg::write_param_file(out, r, st, game, cluster.size(), o.threads, o.command);
  }
  return r;
}

int run_search(const Options& o) {
  peg::Cluster cluster;
  const peg::SearchResult r = search(o, o.flags.game, o.out, cluster);
  if (cluster.rank() != 0) return kExitOk;
  if (o.json) {
    const nlohmann::json j = {{"theta", r.theta},
                              {"value", r.value},
                              {"evals", r.evals},
                              {"heldout", {{"mean", r.heldout.mean()}, {"std", r.heldout.std()}}},
                              {"ranks", cluster.size()},
                              {"threads", o.threads},
                              {"seconds", r.seconds}};
    std::printf("%s\n", j.dump().c_str());
  } else {
    std::printf(
        "best value %.4f after %d evals (%s) in %.1f s on %d rank(s) x %d thread(s)\n"
        "held out (%lld runs): mean %.2f std %.2f; written to %s\n",
        r.value, r.evals, r.algorithm.c_str(), r.seconds, cluster.size(), o.threads,
        static_cast<long long>(r.heldout.runs), r.heldout.mean(), r.heldout.std(), o.out.c_str());
  }
  return kExitOk;
}

int run_table1(Options o) {
  struct Paper {
    int grid;
    double greedy_mean, greedy_std, ps_mean, ps_std;
  };
  const Paper paper[] = {{10, 7.3, 4.8, 5.1, 2.7}, {20, 42.3, 19.2, 12.3, 4.3}};
  if (!o.seed_given) o.seed = 2026;  // the search trains on seed 1: keep these runs apart
  peg::Cluster cluster;
  nlohmann::json rows = nlohmann::json::array();
  for (const Paper& p : paper) {
    peg::GameConfig game = o.flags.game;
    game.grid = p.grid;
    const std::string params =
        o.lua_dir + "/boltzmann_" + std::to_string(p.grid) + "x" + std::to_string(p.grid) + ".json";
    if (o.search) {
      Options so = o;
      so.seed = 1;
      search(so, game, params, cluster);
    }
    peg::ScriptSetup greedy = o.flags.scripts;
    greedy.policy_file = o.lua_dir + "/greedy.lua";
    const peg::Totals g = evaluate(o, game, greedy);
    peg::ScriptSetup ps = o.flags.scripts;
    ps.policy_file = o.lua_dir + "/boltzmann.lua";
    ps.overrides = peg::read_param_file(params);
    if (cluster.rank() == 0) warn_if_searched_on_another_game(params, game);
    const peg::Totals s = evaluate(o, game, ps);
    rows.push_back(
        {{"grid", p.grid},
         {"greedy", {{"mean", g.mean()}, {"std", g.std()}, {"capped", g.runs - g.captured}}},
         {"policy_search", {{"mean", s.mean()}, {"std", s.std()}, {"capped", s.runs - s.captured}}},
         {"paper",
          {{"greedy", {{"mean", p.greedy_mean}, {"std", p.greedy_std}}},
           {"policy_search", {{"mean", p.ps_mean}, {"std", p.ps_std}}}}},
         {"params", params}});
  }
  if (cluster.rank() != 0) return kExitOk;
  if (o.json) {
    std::printf("%s\n",
                nlohmann::json{{"rows", rows}, {"runs", o.runs}, {"seed", o.seed}}.dump().c_str());
    return kExitOk;
  }
  std::printf("Table 1: capture time, mean (std) over %d runs, n_p = %d (seed %llu)\n", o.runs,
              o.flags.game.pursuers, static_cast<unsigned long long>(o.seed));
  std::printf("%-6s | %-14s %-14s | %-14s %-14s\n", "grid", "greedy (ours)", "greedy (paper)",
              "search (ours)", "search (paper)");
  for (const auto& r : rows) {
    auto cell = [](const nlohmann::json& j) {
      char b[32];
      std::snprintf(b, sizeof b, "%.1f (%.1f)", j["mean"].get<double>(), j["std"].get<double>());
      return std::string(b);
    };
    const std::string g = std::to_string(r["grid"].get<int>());
    std::printf("%-6s | %-14s %-14s | %-14s %-14s\n", (g + "x" + g).c_str(),
                cell(r["greedy"]).c_str(), cell(r["paper"]["greedy"]).c_str(),
                cell(r["policy_search"]).c_str(), cell(r["paper"]["policy_search"]).c_str());
  }
  return kExitOk;
}

const char* kFlyUsage =
    "usage: fms peg fly [--grid N] [--cell M] [--policy FILE] [--params FILE] [--seed S]\n"
    "                   [--svg OUT] [--json] [--max-steps K] [flags]\n"
    "  The game with the pursuers as simulated helicopters on the vehicle host (NMPC, collision\n"
    "  avoidance): each decision is a dynamic-VCL FlyTo to the chosen cell's centre, checked by\n"
    "  the envelope gate; capture is judged from the flown positions (docs/peg.md).\n"
    "  flags (default):\n";

int run_fly(const std::vector<std::string>& args) {
  peg::FlightArgs a;
  try {
    a = peg::parse_flight_args(args, FMS_LUA_DIR, true);
  } catch (const peg::FlightUsageError& e) {
    std::fprintf(stderr, "fms peg fly: %s\n%s%s", e.what(), kFlyUsage, peg::kFlightFlagsHelp);
    return kExitUsage;
  }
  const peg::GameConfig& game = a.settings.game;
  warn_if_searched_on_another_game(a.params_file, game);
  const std::vector<double> prior = peg::script_prior(a.scripts, game.grid);
  const peg::DeciderFactory factory = peg::script_factory(a.scripts);
  // The pursuers stand on their start cells as `fms peg eval` draws them for this seed (two
  // on one cell stand a third of a cell apart).
  const std::vector<peg::Cell> start = peg::FlightGame::start_cells(game, a.settings.seed, prior);
  std::vector<std::size_t> vehicles;
  for (std::size_t k = 0; k < start.size(); ++k) vehicles.push_back(k);
  peg::FlightGame g(a.settings, factory(), vehicles, prior, start);
  host::VehicleHost host;
  for (std::size_t k = 0; k < start.size(); ++k) {
    host::VehicleSpec spec;
    spec.name = "pursuer" + std::to_string(k + 1);
    spec.start = g.centre_of(start[k]);
    for (std::size_t j = 0; j < k; ++j)
      if (start[j] == start[k]) spec.start.y() += game.cell / 3.0;
    if (host.add_vehicle(std::move(spec)) != k) throw std::logic_error("vehicle index");
  }
  const bool json = a.json;
  std::stop_source over;  // the run ends with the game
  g.set_progress([&](const peg::FlightGame& fg) {
    const peg::FlightResult& r = fg.result();
    std::FILE* out = json ? stderr : stdout;
    if (fg.finished()) {
      over.request_stop();
      return;
    }
    char b[256];
    std::snprintf(b, sizeof b, "step %d at %.1f s:", r.step, host.time_s());
    std::string line = b;
    for (std::size_t k = 0; k < r.names.size(); ++k) {
      std::snprintf(b, sizeof b, " %s (%d,%d) -> (%d,%d)", r.names[k].c_str(), r.pursuer_cells[k].x,
                    r.pursuer_cells[k].y, fg.targets()[k].x, fg.targets()[k].y);
      line += b;
    }
    std::snprintf(b, sizeof b, "; evader (%d,%d)", r.evader.x, r.evader.y);
    std::fprintf(out, "%s%s\n", line.c_str(), b);
    std::fflush(out);
  });
  host.add_observer(&g);
  host::RunOptions run;
  run.max_time_s =
      300.0 + a.settings.max_steps * std::max(a.settings.max_leg_s, a.settings.step_period_s);
  host.run(run, over.get_token());
  if (!g.finished()) g.stop(host, "the host stopped at its time limit");
  if (!a.svg.empty()) peg::write_flight_svg(a.svg, g.trace(), g.result());
  const peg::FlightResult& r = g.result();
  if (json) {
    nlohmann::json j = peg::flight_json(g);
    j["svg"] = a.svg.empty() ? nlohmann::json() : nlohmann::json(a.svg);
    std::printf("%s\n", j.dump().c_str());
  } else {
    std::printf("%s\n", peg::flight_text(g).c_str());
    if (!a.svg.empty()) std::printf("wrote %s\n", a.svg.c_str());
  }
  const bool ok = r.phase == peg::FlightPhase::kCaptured || r.phase == peg::FlightPhase::kCapped;
  return ok ? kExitOk : kExitRejected;
}

}  // namespace

int cmd_peg(const std::vector<std::string>& args) {
  if (!args.empty() && args[0] == "fly") {
    const std::vector<std::string> rest(args.begin() + 1, args.end());
    for (const auto& a : rest)
      if (a == "--help" || a == "-h") {
        std::printf("%s%s", kFlyUsage, peg::kFlightFlagsHelp);
        return kExitOk;
      }
    try {
      return run_fly(rest);
    } catch (const script::ScriptError& e) {
      std::fprintf(stderr, "fms peg fly: %s\n", e.what());
      return kExitRejected;
    } catch (const std::invalid_argument& e) {
      std::fprintf(stderr, "fms peg fly: %s\n", e.what());
      return kExitRejected;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "fms peg fly: %s\n", e.what());
      return kExitUsage;
    }
  }
  for (const auto& a : args)
    if (a == "--help" || a == "-h") {
      std::printf("%s", kUsage);
      return kExitOk;
    }
  try {
    const Options o = parse(args);
    if (o.mode == "eval") return run_eval(o);
    if (o.mode == "search") return run_search(o);
    return run_table1(o);
  } catch (const UsageError& e) {
    std::fprintf(stderr, "fms peg: %s\n%s", e.what(), kUsage);
    return kExitUsage;
  } catch (const script::ScriptError& e) {
    std::fprintf(stderr, "fms peg: %s\n", e.what());
    return kExitRejected;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "fms peg: %s\n", e.what());
    return kExitRejected;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fms peg: %s\n", e.what());
    return kExitUsage;
  }
}

}  // namespace fms
