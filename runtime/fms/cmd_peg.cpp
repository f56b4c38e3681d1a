// fms peg eval|search|table1: the pursuit-evasion game of the paper's Section 4 (docs/peg.md).
// This file only parses options and prints; the game and the search are runtime/peg.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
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

using UsageError = peg::FlagError;

struct Options {
  peg::GameFlags flags;  // the game, the scripts, --params and --set
  std::string start_file, out, lua_dir = FMS_LUA_DIR;
  int runs = 100, max_steps = 1000, threads = 1;
  int planner_sims = -1;       // table1's planner: simulations per decision (-1: planner.lua's)
  peg::SearchSettings tuning;  // --samples --horizon --max-evals --T; search() sets the rest
  std::uint64_t seed = 1;
  bool seed_given = false, json = false, search = false;
  std::string command;       // as typed, recorded in --out
  std::FILE* text = stdout;  // search's text: standard error when --out is "-"
};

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
  peg::SearchSettings st = o.tuning;
  st.seed = o.seed;
  st.heldout_cap = o.max_steps;
  st.heldout_runs = o.runs;  // the held-out check after the search plays --runs games
  if (!o.start_file.empty()) {
    st.start = peg::start_point(o.start_file);
    if (cluster.rank() == 0) warn_if_searched_on_another_game(o.start_file, game);
  }
  // The progress line redraws itself with '\r': on a terminal only, so a log gets none of it.
  if (cluster.rank() == 0 && cli::is_terminal(stderr))
    st.progress = [&](int evals, double best, double elapsed) {
      const std::string line =
          peg::search_progress_text(game.grid, evals, st.max_evals, best, elapsed);
      std::fprintf(stderr, "\r%s  ", line.c_str());
      std::fflush(stderr);
    };
  const peg::SearchResult r = peg::pegasus_search(ev, st, &cluster);
  if (st.progress) std::fprintf(stderr, "\n");
  if (cluster.rank() == 0) {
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
    std::fprintf(o.text,
                 "best value %.4f after %d evals (%s) in %.1f s on %d rank(s) x %d thread(s)\n"
                 "held out (%lld runs): mean %.2f std %.2f; written to %s\n",
                 r.value, r.evals, r.algorithm.c_str(), r.seconds, cluster.size(), o.threads,
                 static_cast<long long>(r.heldout.runs), r.heldout.mean(), r.heldout.std(),
                 cli::is_stdout(o.out) ? "standard output" : o.out.c_str());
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
    // The planner, and its CPU time per decision (both pursuers): the process's CPU time over
    // the decisions made (one per step of every run).
    peg::ScriptSetup pl = o.flags.scripts;
    pl.policy_file = o.lua_dir + "/planner.lua";
    if (o.planner_sims >= 0) pl.overrides["sims"] = static_cast<double>(o.planner_sims);
    const std::clock_t cpu = std::clock();
    const peg::Totals pt = evaluate(o, game, pl);
    const double decision_ms = 1000.0 * static_cast<double>(std::clock() - cpu) / CLOCKS_PER_SEC /
                               static_cast<double>(std::max<std::int64_t>(1, pt.sum));
    rows.push_back(
        {{"grid", p.grid},
         {"greedy", {{"mean", g.mean()}, {"std", g.std()}, {"capped", g.runs - g.captured}}},
         {"policy_search", {{"mean", s.mean()}, {"std", s.std()}, {"capped", s.runs - s.captured}}},
         {"planner",
          {{"mean", pt.mean()},
           {"std", pt.std()},
           {"capped", pt.runs - pt.captured},
           {"decision_ms", decision_ms}}},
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
  std::printf("%-6s | %-14s %-14s | %-14s %-14s | %-14s %s\n", "grid", "greedy (ours)",
              "greedy (paper)", "search (ours)", "search (paper)", "planner (ours)", "ms/decision");
  for (const auto& r : rows) {
    auto cell = [](const nlohmann::json& j) {
      char b[32];
      std::snprintf(b, sizeof b, "%.1f (%.1f)", j["mean"].get<double>(), j["std"].get<double>());
      return std::string(b);
    };
    const std::string g = std::to_string(r["grid"].get<int>());
    std::printf("%-6s | %-14s %-14s | %-14s %-14s | %-14s %.2f\n", (g + "x" + g).c_str(),
                cell(r["greedy"]).c_str(), cell(r["paper"]["greedy"]).c_str(),
                cell(r["policy_search"]).c_str(), cell(r["paper"]["policy_search"]).c_str(),
                cell(r["planner"]).c_str(), r["planner"]["decision_ms"].get<double>());
  }
  return kExitOk;
}

constexpr const char* kFlyDescription =
    "The game with the pursuers as simulated helicopters on the vehicle host (NMPC, collision "
    "avoidance): each decision is a dynamic-VCL FlyTo to the chosen cell's centre, checked by "
    "the envelope gate; capture is judged from the flown positions (docs/peg.md).";

int run_fly(const peg::FlightFlags& typed) {
  peg::FlightArgs a;
  try {
    a = peg::flight_args(typed, FMS_LUA_DIR);
  } catch (const peg::FlightUsageError& e) {
    cli::usage_error(e.what());
  }
  // The text (the steps, the result) goes to standard error when --svg is "-", or with --json.
  std::FILE* const text = cli::takes_stdout({{"--svg", a.svg}}, a.json) || a.json ? stderr : stdout;
  warn_if_searched_on_another_game(a.params_file, a.settings.game);
  const peg::FlownGame flown = peg::fly_alone(a, [text](const std::string& line) {
    std::fprintf(text, "%s\n", line.c_str());
    std::fflush(text);
  });
  const peg::FlightGame& g = *flown.game;
  if (!a.svg.empty()) peg::write_flight_svg(a.svg, g.trace(), g.result());  // throws: exit 2
  const peg::FlightResult& r = g.result();
  if (a.json) {
    nlohmann::json j = peg::flight_json(g);
    j["svg"] = a.svg.empty() ? nlohmann::json() : nlohmann::json(a.svg);
    std::printf("%s\n", j.dump().c_str());
  } else {
    std::fprintf(text, "%s\n", peg::flight_text(g).c_str());
    if (!a.svg.empty() && !cli::is_stdout(a.svg)) std::fprintf(text, "wrote %s\n", a.svg.c_str());
  }
  const bool ok = r.phase == peg::FlightPhase::kCaptured || r.phase == peg::FlightPhase::kCapped;
  return ok ? kExitOk : kExitRejected;
}

// The errors of a game: a script's or a parameter file's (1), anything else (2).
int played(const std::string& name, const std::function<int()>& play) {
  try {
    return play();
  } catch (const CLI::ParseError&) {
    throw;
  } catch (const UsageError& e) {
    cli::usage_error(e.what());
  } catch (const script::ScriptError& e) {
    std::fprintf(stderr, "%s: %s\n", name.c_str(), e.what());
    return kExitRejected;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "%s: %s\n", name.c_str(), e.what());
    return kExitRejected;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", name.c_str(), e.what());
    return kExitUsage;
  }
}

// The options eval, search and table1 share: the runs played, their seed, the game.
void add_play_options(CLI::App& app, Options& o) {
  peg::add_game_flags(app, o.flags);
  app.add_option("--runs", o.runs, "games played")
      ->type_name("R")
      ->transform(cli::integer_in(1, 1'000'000'000))
      ->capture_default_str();
  app.add_option("--max-steps", o.max_steps, "a game not captured after C steps is capped")
      ->type_name("C")
      ->transform(cli::integer_in(1, 1'000'000'000))
      ->capture_default_str();
  app.add_option("--threads", o.threads, "worker threads")
      ->type_name("T")
      ->transform(cli::integer_in(-1'000'000'000, 1'000'000'000))
      ->capture_default_str();
  app.add_option_function<std::uint64_t>(
         "--seed",
         [&o](std::uint64_t s) {
           o.seed = s;
           o.seed_given = true;
         },
         "the scenario stream")
      ->type_name("S")
      ->transform(cli::kNonNegativeInteger)
      ->default_str("1");
  app.add_flag("--json", o.json, "one JSON object on standard output");
}

// search's own options (table1 --search takes them too).
void add_search_options(CLI::App& app, Options& o) {
  const CLI::Validator integer = cli::integer_in(-1'000'000'000, 1'000'000'000);
  app.add_option("--samples", o.tuning.samples, "scenarios M")
      ->type_name("M")
      ->transform(integer)
      ->capture_default_str();
  app.add_option("--horizon", o.tuning.horizon, "steps H of a scenario")
      ->type_name("H")
      ->transform(integer)
      ->capture_default_str();
  app.add_option("--max-evals", o.tuning.max_evals, "evaluations of the value")
      ->type_name("E")
      ->transform(integer)
      ->capture_default_str();
  app.add_option("--T", o.tuning.T, "the features' lookahead")
      ->type_name("LOOKAHEAD")
      ->transform(cli::integer_in(0, 50))
      ->capture_default_str();
  app.add_option("--lua-dir", o.lua_dir,
                 "where boltzmann.lua, greedy.lua and the parameter files are (default: the "
                 "source tree's lua/)")
      ->type_name("DIR");
}

}  // namespace

Runner declare_peg(CLI::App& app) {
  app.require_subcommand(1);
  app.footer(
      "search plays lua/boltzmann.lua (eq. 6-7) on M scenarios of seed S; under mpirun the "
      "scenarios are split over the ranks. Exit status: 0 ok, 1 input rejected, 2 usage or I/O "
      "error.");
  auto o = std::make_shared<Options>();
  o->command = "fms peg";

  CLI::App* eval =
      app.add_subcommand("eval", "play a policy on many games: capture time statistics");
  add_play_options(*eval, *o);
  eval->get_option("--policy")->required();
  eval->footer("");

  CLI::App* search = app.add_subcommand("search", "PEGASUS: search boltzmann.lua's parameters");
  add_play_options(*search, *o);
  add_search_options(*search, *o);
  search->add_option("--start", o->start_file, "a parameter file to start from (an earlier --out)")
      ->type_name("FILE");
  search
      ->add_option("--out", o->out,
                   "the parameter file written (atomically; - for standard output)")
      ->type_name("FILE")
      ->required();
  search->footer("");

  CLI::App* table1 = app.add_subcommand(
      "table1", "the paper's Table 1: greedy, searched and our planner, 10x10 and 20x20");
  add_play_options(*table1, *o);
  add_search_options(*table1, *o);
  table1->add_flag("--search", o->search,
                   "search afresh first (seed 1), writing the parameter files in --lua-dir");
  table1
      ->add_option("--planner-sims", o->planner_sims,
                   "the planner's simulations per decision (default: lua/planner.lua's sims)")
      ->type_name("S")
      ->transform(cli::integer_in(0, 10'000'000));
  table1->footer("");

  CLI::App* fly = app.add_subcommand("fly", "the game flown by simulated helicopters");
  fly->footer(kFlyDescription);
  auto typed = std::make_shared<peg::FlightFlags>();
  peg::add_flight_flags(*fly, *typed, true);

  return [=] {
    o->command = typed_command();
    if (eval->parsed()) return played("fms peg eval", [&] { return run_eval(*o); });
    if (search->parsed()) {
      if (cli::takes_stdout({{"--out", o->out}}, o->json)) o->text = stderr;
      return played("fms peg search", [&] { return run_search(*o); });
    }
    if (table1->parsed()) return played("fms peg table1", [&] { return run_table1(*o); });
    return played("fms peg fly", [&] { return run_fly(*typed); });
  };
}

}  // namespace fms
