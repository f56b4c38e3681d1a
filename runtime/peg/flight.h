// The pursuit-evasion game flown: the pursuers are helicopters on the vehicle host
// (runtime/host), the evader moves on the grid by the game's model. Every decision of the
// policy (the same Decider as `fms peg eval`) becomes a dynamic-VCL FlyTo to the chosen cell's
// centre through VehicleHost::submit_vcl, so it passes the same compiler checks and envelope
// gate as any mission; a refused fragment stops the game and is reported, never flown.
// Capture, the readings and the map's "no capture" information are taken from the FLOWN
// positions. `fms peg fly` and the console's `peg` commands both drive a FlightGame
// (docs/peg.md, "Flying the game").
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "host/host.h"
#include "peg/game.h"
#include "peg/game_flags.h"
#include "peg/script_policy.h"

namespace fms::peg {

struct FlightSettings {
  GameConfig game;           // game.cell is metres on the ground (the flying default is 10)
  double altitude_m = 10.0;  // the pursuers fly at this height
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();  // the grid's centre, north/east m
  double speed_mps = 0.0;                            // FlyTo speed; 0: the profile's cruise speed
  // 0: the next decision once every pursuer has arrived (its FlyTo done, or within
  // arrive_radius_m of the cell centre and slower than arrive_speed_mps), or max_leg_s after the
  // decision, whichever is first. > 0: a decision every step_period_s seconds, wherever the
  // pursuers are then.
  double step_period_s = 0.0;
  double arrive_radius_m = -1.0;  // < 0: 0.35 cell (two avoiding each other on one cell fit)
  double arrive_speed_mps = 0.5;
  double max_leg_s = 60.0;
  int max_steps = 40;
  std::uint64_t seed = 1;  // the scenario stream (seed, scenario 0): the same draws as eval
};

// A malformed flag (unknown, missing or non-numeric value, out of range): a usage error.
using FlightUsageError = FlagError;

// A command line of game flags, shared by `fms peg fly` and the console's `peg start`.
struct FlightArgs {
  FlightSettings settings;
  ScriptSetup scripts;      // policy (default lua_dir/greedy.lua), params, reward, prior
  std::string params_file;  // --params FILE, already read into scripts.overrides
  std::optional<std::string> params_text;  // its text, when it was given (FlagFiles)
  bool capture_given = false;
  std::string svg;  // --svg OUT (the CLI only)
  bool json = false;
};
// The flags as declared on a command line (add_flight_flags), before flight_args takes them.
struct FlightFlags {
  FlightFlags();  // the flying defaults: 10 m cells, capture 1.5 cells
  FlightSettings settings;
  GameFlags flags;
  std::string centre;  // --centre N,E as typed
  std::string svg;     // --svg OUT (the CLI only)
  bool json = false;
};
// Declares the flown game's flags on `app` (CLI11), parsed into `typed` (which outlives the
// parse; the defaults its help shows are those of a FlightFlags{}); `allow_output`: --svg and
// --json too.
void add_flight_flags(CLI::App& app, FlightFlags& typed, bool allow_output);
// The parsed flags checked and their files read, as parse_flight_args does after parsing.
FlightArgs flight_args(const FlightFlags& typed, const std::string& lua_dir,
                       const FlagFiles* files = nullptr);
// Parses `args` with add_flight_flags, then flight_args.
// Throws FlightUsageError naming the flag; a bad parameter file throws std::invalid_argument
// (std::runtime_error if it cannot be read). `allow_output`: --svg and --json accepted.
// With `files` (the console's peg start: the files read where the operator is), the files the
// flags name are taken from there and none is opened; a flag whose file is not among them (or
// under another name) is a FlightUsageError. The default policy, in lua_dir, is the caller's.
FlightArgs parse_flight_args(const std::vector<std::string>& args, const std::string& lua_dir,
                             bool allow_output, const FlagFiles* files = nullptr);

enum class FlightPhase { kTakeoff, kPlaying, kCaptured, kCapped, kRefused, kStopped, kFailed };
const char* to_string(FlightPhase phase);

// What happened, at any moment (FlightGame::snapshot) and at the end.
struct FlightResult {
  FlightPhase phase = FlightPhase::kTakeoff;
  int step = 0;                     // decisions made (the capture step once captured)
  double t_start_s = 0.0;           // host time of the first decision
  double time_flown_s = 0.0;        // from the first decision to now or to the end
  double min_separation_m = 0;      // least 3D distance between two pursuers during the game
  std::vector<double> distance_m;   // per pursuer, path flown during the game (3D)
  std::vector<std::string> names;   // the pursuers' vehicle names
  std::vector<Cell> pursuer_cells;  // the cells below the pursuers at the last decision
  Cell evader{};
  int captured_by = -1;  // pursuer index
  std::string message;   // why it was refused, stopped or failed
  int late_legs = 0;     // legs cut short by max_leg_s
};

// A cell's centre (north, east) on the ground for these settings: the grid is centred on
// settings.centre, row 1 on its north edge, column 1 on its west edge.
Eigen::Vector2d cell_centre(const FlightSettings& settings, Cell c);
// The cell nearest a point (north, east), clamped into the grid.
Cell cell_below(const FlightSettings& settings, const Eigen::Vector2d& north_east);

// The record for the SVG: flown tracks, the evader's cells, the final map.
struct FlightTrace {
  int grid = 0;
  double cell = 1.0;
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  std::vector<std::vector<Eigen::Vector2d>> tracks;  // per pursuer, north/east, every 0.5 s
  std::vector<Cell> evader;                          // per step, from t = 0
  std::vector<std::vector<Cell>> decisions;          // per step: the chosen cells
  std::vector<double> final_map;                     // the posterior at the end
};

// Plays one game on `vehicles` of the host (one per pursuer). Attach it as an observer (or
// forward the observer calls to it) before the host ticks; it issues its commands from
// before_tick on the control thread. Not thread-safe: callers that read it from another thread
// hold their own lock around it and the forwarded calls.
class FlightGame : public host::Observer {
 public:
  // `start_cells` empty: the cell below each vehicle (nearest, clamped into the grid). Throws
  // std::invalid_argument if the settings are invalid or there are too few vehicles.
  FlightGame(const FlightSettings& settings, std::unique_ptr<Decider> decider,
             std::vector<std::size_t> vehicles, std::vector<double> prior = {},
             std::vector<Cell> start_cells = {});

  // host::Observer
  void before_tick(host::VehicleHost& host, double t_s) override;
  void on_tick(const host::TickSample& sample) override;
  bool pending() const override { return !finished(); }

  bool finished() const;
  // Ends the game (the pursuers hold where they are); a finished game is left as it is.
  void stop(host::VehicleHost& host, const std::string& why);
  const FlightResult& result() const { return result_; }
  const FlightTrace& trace() const { return trace_; }
  const std::vector<Cell>& targets() const { return targets_; }  // the cells flown to now
  const FlightSettings& settings() const { return settings_; }
  const GameConfig& config() const { return settings_.game; }
  // Called after every decision and once at the end (on the control thread).
  void set_progress(std::function<void(const FlightGame&)> progress) {
    progress_ = std::move(progress);
  }

  // The grid geometry: a cell's centre (north, east) and the cell nearest a point.
  Eigen::Vector2d centre_of(Cell c) const;
  Cell cell_at(const Eigen::Vector2d& north_east) const;
  // The evader's start cell and each pursuer's start cell as `fms peg eval` draws them for
  // (seed, scenario 0), so a flight and an eval run start alike.
  static std::vector<Cell> start_cells(const GameConfig& config, std::uint64_t seed,
                                       std::span<const double> prior = {});

 private:
  bool submit_legs(host::VehicleHost& host, bool takeoff);
  bool arrived(const host::VehicleHost& host) const;
  void decide_and_fly(host::VehicleHost& host);
  void judge(host::VehicleHost& host);  // capture, readings, map update after a leg
  void record();
  void fail(FlightPhase phase, const std::string& why);

  FlightSettings settings_;
  std::unique_ptr<Decider> decider_;
  std::vector<std::size_t> vehicles_;
  std::vector<double> prior_, weights_;
  std::vector<Cell> start_;
  ScenarioStream stream_;
  EvaderMap map_;
  Forecast forecast_;
  std::vector<Cell> cells_, targets_, flying_;  // below, chosen, last sent
  std::vector<std::uint8_t> detected_, cleared_;
  std::vector<Eigen::Vector3d> position_, last_position_;
  std::vector<bool> has_last_;
  bool started_ = false, has_weights_ = false;
  std::uint64_t ticks_ = 0, leg_tick_ = 0;
  double leg_start_s_ = 0.0, last_sample_s_ = -1e9, now_s_ = 0.0;
  FlightResult result_;
  FlightTrace trace_;
  std::function<void(const FlightGame&)> progress_;
};

// The game as JSON with stable keys (fms peg fly --json, the console's peg replies):
// result, captured, step, time_flown_s, takeoff_s, min_separation_m (null before two pursuers
// have flown), pursuers [{name, distance_m, cell, target}], evader, captured_by, late_legs,
// message, grid, cell_m, seed, max_steps.
nlohmann::json flight_json(const FlightGame& game);
// One line: the phase, the step, time flown, where everyone is, separation, distances.
std::string flight_text(const FlightGame& game);

// The progress line of a decision at host time `time_s`: "step 3 at 22.8 s: pursuer1 (3,5) ->
// (3,4) pursuer2 (3,2) -> (3,3); evader (6,4)" (the cells below, the cells chosen).
std::string flight_step_text(const FlightGame& game, double time_s);

// `fms peg fly`'s game on a host of its own: one vehicle per pursuer ("pursuer1", ...) spawned
// on its start cell as `fms peg eval` draws it for the seed (two on one cell stand a third of a
// cell apart), flown until the game ends or the host's time limit (300 s + max_steps legs; the
// game is then stopped, "the host stopped at its time limit"). `on_step` gets each decision's
// flight_step_text. Throws as script_prior and script_factory do (a script, a parameter file).
struct FlownGame {
  std::unique_ptr<FlightGame> game;
  std::unique_ptr<host::VehicleHost> host;  // destroyed first: it holds the game as an observer
};
FlownGame fly_alone(const FlightArgs& args, const std::function<void(const std::string&)>& on_step);

// The SVG of a flown game: a title (how it ended, at which step, by whom), the cell grid
// numbered along its edges and shaded by the final map, each pursuer's track with its start
// (hollow square) and end (dot), the evader's cells with its start (hollow diamond) and end
// (square), the capture (a star on the evader's cell), and a legend for each pursuer and the
// evader. Throws std::ios_base::failure if the file cannot be written.
void write_flight_svg(const std::string& path, const FlightTrace& trace,
                      const FlightResult& result);

}  // namespace fms::peg
