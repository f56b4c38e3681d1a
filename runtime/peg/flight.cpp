// The flown game: the step of Game::run with the pursuers' moves flown on the vehicle host.
// The draws are Game::run's (start, evader, sensor, decision streams of (seed, scenario 0)), so
// a flight whose pursuers reach their cells plays the same game as `fms peg eval` would.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <stdexcept>

#include "peg/flight.h"
#include "peg/require.h"

namespace fms::peg {

namespace {

std::string metres(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.2f", std::abs(v) < 0.005 ? 0.0 : v);
  return b;
}

}  // namespace

const char* to_string(FlightPhase p) {
  switch (p) {
    case FlightPhase::kTakeoff:
      return "taking off";
    case FlightPhase::kPlaying:
      return "playing";
    case FlightPhase::kCaptured:
      return "captured";
    case FlightPhase::kCapped:
      return "capped";
    case FlightPhase::kRefused:
      return "refused";
    case FlightPhase::kStopped:
      return "stopped";
    case FlightPhase::kFailed:
      return "failed";
  }
  return "?";
}

std::vector<Cell> FlightGame::start_cells(const GameConfig& config, std::uint64_t seed,
                                          std::span<const double>) {
  const ScenarioStream stream(seed, 0);
  std::vector<Cell> cells;
  for (int k = 0; k < config.pursuers; ++k)
    cells.push_back(draw_pursuer_start(stream, config.grid, static_cast<std::size_t>(k)));
  return cells;
}

FlightGame::FlightGame(const FlightSettings& settings, std::unique_ptr<Decider> decider,
                       std::vector<std::size_t> vehicles, std::vector<double> prior,
                       std::vector<Cell> start_cells)
    : settings_(settings),
      decider_(std::move(decider)),
      vehicles_(std::move(vehicles)),
      prior_(std::move(prior)),
      start_(std::move(start_cells)),
      stream_(settings.seed, 0),
      map_(settings.game) {
  const GameConfig& g = settings_.game;
  require(decider_ != nullptr, "peg fly: no policy");
  require(vehicles_.size() == static_cast<std::size_t>(g.pursuers),
          "peg fly: " + std::to_string(g.pursuers) + " pursuers need as many vehicles");
  require(std::isfinite(settings_.altitude_m) && settings_.altitude_m > 0.0,
          "--altitude must be > 0");
  require(settings_.speed_mps >= 0.0 && std::isfinite(settings_.speed_mps), "--speed must be >= 0");
  require(settings_.step_period_s >= 0.0 && std::isfinite(settings_.step_period_s),
          "--step-period must be >= 0");
  require(settings_.max_leg_s > 0.0 && std::isfinite(settings_.max_leg_s), "--max-leg must be > 0");
  require(settings_.max_steps >= 1, "--max-steps must be >= 1");
  require(start_.empty() || start_.size() == vehicles_.size(),
          "peg fly: one start cell per pursuer");
  if (settings_.arrive_radius_m < 0.0) settings_.arrive_radius_m = 0.35 * g.cell;
  for (const Cell c : start_)
    require(inside(g.grid, g.grid, c), "peg fly: a start cell is off the grid");
  const auto cells = static_cast<std::size_t>(g.grid) * static_cast<std::size_t>(g.grid);
  map_.reset(prior_);  // validates the prior
  weights_.assign(cells, 1.0);
  detected_.assign(vehicles_.size() * cells, 0);
  cleared_.assign(cells, 0);
  position_.assign(vehicles_.size(), Eigen::Vector3d::Zero());
  last_position_ = position_;
  has_last_.assign(vehicles_.size(), false);
  cells_.assign(vehicles_.size(), Cell{});
  targets_ = cells_;
  flying_ = cells_;
  result_.distance_m.assign(vehicles_.size(), 0.0);
  result_.min_separation_m = std::numeric_limits<double>::infinity();
  trace_.grid = g.grid;
  trace_.cell = g.cell;
  trace_.centre = settings_.centre;
  trace_.tracks.assign(vehicles_.size(), {});
  // The evader's start, drawn from the initial map as Game::run draws it.
  result_.evader = draw_evader_start(stream_, g.grid, map_.posterior());
  trace_.evader.push_back(result_.evader);
  decider_->start();
}

Eigen::Vector2d cell_centre(const FlightSettings& s, Cell c) {
  const double mid = 0.5 * (s.game.grid + 1);
  return s.centre + s.game.cell * Eigen::Vector2d(mid - c.y, c.x - mid);
}

Eigen::Vector2d FlightGame::centre_of(Cell c) const {
  return cell_centre(settings_, c);
}

Cell FlightGame::cell_at(const Eigen::Vector2d& ne) const {
  return cell_below(settings_, ne);
}

Cell cell_below(const FlightSettings& s, const Eigen::Vector2d& ne) {
  const int n = s.game.grid;
  const double mid = 0.5 * (n + 1);
  const Eigen::Vector2d d = (ne - s.centre) / s.game.cell;
  const auto clamp = [n](double v) {
    return static_cast<int>(std::clamp(std::round(v), 1.0, static_cast<double>(n)));
  };
  return {clamp(mid + d.y()), clamp(mid - d.x())};
}

bool FlightGame::finished() const {
  return result_.phase != FlightPhase::kTakeoff && result_.phase != FlightPhase::kPlaying;
}

void FlightGame::fail(FlightPhase phase, const std::string& why) {
  result_.phase = phase;
  result_.message = why;
  result_.time_flown_s = result_.step > 0 ? now_s_ - result_.t_start_s : 0.0;
  trace_.final_map.assign(map_.posterior().begin(), map_.posterior().end());
  if (progress_) progress_(*this);
}

void FlightGame::stop(host::VehicleHost& host, const std::string& why) {
  if (finished()) return;
  for (const std::size_t v : vehicles_) host.abort(v);
  fail(FlightPhase::kStopped, why);
}

// One FlyTo per pursuer to its target cell's centre (after a take-off from the ground). The
// first refusal stops the game: the pursuers given a leg already are told to hold.
bool FlightGame::submit_legs(host::VehicleHost& host, bool takeoff) {
  const double z = -settings_.altitude_m;
  std::string speed;
  if (settings_.speed_mps > 0.0) speed = " vel " + metres(settings_.speed_mps) + " mps";
  for (std::size_t k = 0; k < vehicles_.size(); ++k) {
    // A pursuer still flying to the cell it is sent to again keeps its leg (a periodic step
    // shorter than a leg would otherwise restart it from rest every time).
    if (!takeoff && targets_[k] == flying_[k] &&
        host.status(vehicles_[k]).state == vm::RunState::kRunning)
      continue;
    flying_[k] = targets_[k];
    const Eigen::Vector2d to = centre_of(targets_[k]);
    std::string text;
    if (takeoff && host.status(vehicles_[k]).on_ground_after_current) {
      const Eigen::Vector3d& at = position_[k];
      text = "TakeoffTo (" + metres(at.x()) + ", " + metres(at.y()) + ", " + metres(z) + ") abs; ";
    }
    text += "FlyTo (" + metres(to.x()) + ", " + metres(to.y()) + ", " + metres(z) + ") abs" +
            speed + " stopover";
    const std::string source = "<peg step " + std::to_string(result_.step) + ">";
    const host::CommandResult r =
        host.submit_vcl(vehicles_[k], text, vm::Placement::kReplaceRest, source);
    if (!r.ok) {
      std::string why = r.error;
      for (const compiler::Diagnostic& d : r.diagnostics)
        if (d.severity == compiler::Severity::kError) {
          why = compiler::format_diagnostic(d);
          why = why.substr(0, why.find('\n'));  // the message, not the caret lines
          break;
        }
      for (std::size_t j = 0; j < k; ++j) host.abort(vehicles_[j]);
      fail(FlightPhase::kRefused, host.name(vehicles_[k]) + ": " + text + ": " + why);
      return false;
    }
  }
  leg_tick_ = ticks_;
  leg_start_s_ = now_s_;
  return true;
}

bool FlightGame::arrived(const host::VehicleHost& host) const {
  for (std::size_t k = 0; k < vehicles_.size(); ++k) {
    const vm::Status s = host.status(vehicles_[k]);
    const bool done =
        s.queued_instructions == 0 &&
        (s.state == vm::RunState::kIdle ||
         (s.state == vm::RunState::kHolding && s.last_failsafe == vm::Failsafe::kModeTimeout));
    const Eigen::Vector2d off = position_[k].head<2>() - centre_of(targets_[k]);
    const bool near = off.norm() <= settings_.arrive_radius_m &&
                      s.velocity.norm() <= settings_.arrive_speed_mps &&
                      std::abs(-position_[k].z() - settings_.altitude_m) <= 1.0;
    if (!done && !near) return false;
  }
  return true;
}

void FlightGame::before_tick(host::VehicleHost& host, double t_s) {
  now_s_ = t_s;
  ++ticks_;
  if (finished()) return;
  // The vehicles have joined once each has been seen on a tick.
  for (bool seen : has_last_)
    if (!seen) return;
  for (std::size_t k = 0; k < vehicles_.size(); ++k) {
    const std::size_t v = vehicles_[k];
    position_[k] = host.true_state(v).segment<3>(model::kX);
    if (host.crashed(v)) {
      fail(FlightPhase::kFailed, host.name(v) + " crashed");
      return;
    }
    const vm::Status s = host.status(v);
    if (started_ && ticks_ > leg_tick_ + 2 && s.state == vm::RunState::kHolding &&
        s.last_failsafe != vm::Failsafe::kModeTimeout) {
      fail(FlightPhase::kFailed, host.name(v) + " is holding (an abort or a failsafe)");
      return;
    }
  }
  record();
  if (!started_) {
    started_ = true;
    for (std::size_t k = 0; k < vehicles_.size(); ++k) {
      result_.names.push_back(host.name(vehicles_[k]));
      targets_[k] = start_.empty() ? cell_at(position_[k].head<2>()) : start_[k];
    }
    submit_legs(host, true);
    return;
  }
  // A command applies at the vehicle's next tick: judge a leg only after that.
  if (ticks_ < leg_tick_ + 3) return;
  const double leg = t_s - leg_start_s_;
  const bool periodic = settings_.step_period_s > 0.0 && result_.phase == FlightPhase::kPlaying;
  bool ready = periodic ? leg >= settings_.step_period_s - 1e-9 : arrived(host);
  if (!ready && !periodic && leg >= settings_.max_leg_s) {
    ready = true;
    ++result_.late_legs;
  }
  if (!ready) return;
  if (result_.phase == FlightPhase::kTakeoff) {
    result_.phase = FlightPhase::kPlaying;
    result_.t_start_s = t_s;
    for (std::size_t k = 0; k < vehicles_.size(); ++k) cells_[k] = cell_at(position_[k].head<2>());
    result_.pursuer_cells = cells_;
    decide_and_fly(host);
    return;
  }
  judge(host);
  if (finished()) return;
  if (result_.step >= settings_.max_steps) {
    fail(FlightPhase::kCapped, "not captured in " + std::to_string(settings_.max_steps) + " steps");
    return;
  }
  decide_and_fly(host);
}

void FlightGame::on_tick(const host::TickSample& s) {
  for (std::size_t k = 0; k < vehicles_.size(); ++k)
    if (vehicles_[k] == s.vehicle) has_last_[k] = true;
}

// Distances, the separation and the tracks, from the positions of one moment.
void FlightGame::record() {
  if (result_.phase == FlightPhase::kPlaying) {
    for (std::size_t k = 0; k < vehicles_.size(); ++k)
      result_.distance_m[k] += (position_[k] - last_position_[k]).norm();
    for (std::size_t i = 0; i < vehicles_.size(); ++i)
      for (std::size_t j = i + 1; j < vehicles_.size(); ++j)
        result_.min_separation_m =
            std::min(result_.min_separation_m, (position_[i] - position_[j]).norm());
    result_.time_flown_s = now_s_ - result_.t_start_s;
  }
  last_position_ = position_;
  if (now_s_ - last_sample_s_ >= 0.5 - 1e-9) {
    last_sample_s_ = now_s_;
    for (std::size_t k = 0; k < vehicles_.size(); ++k)
      trace_.tracks[k].push_back(position_[k].head<2>());
  }
}

void FlightGame::decide_and_fly(host::VehicleHost& host) {
  const GameConfig& g = settings_.game;
  const int t = result_.step + 1;
  has_weights_ = decider_->reward(g.grid, t, weights_);
  PlannerView view = decision_view(
      g, t, cells_, map_.predicted(),
      has_weights_ ? std::span<const double>(weights_) : std::span<const double>(), forecast_);
  DecisionDraws draws{&stream_};
  const Uniform01 uniform = std::ref(draws);
  for (std::size_t k = 0; k < vehicles_.size(); ++k) {
    view.acting_pursuer = static_cast<int>(k);
    draws.start(t, k);
    Action a = Action::kStay;
    try {
      a = decider_->decide(view, uniform);
    } catch (const std::exception& e) {
      fail(FlightPhase::kFailed, std::string("the policy failed: ") + e.what());
      return;
    }
    try {
      targets_[k] = policy_move(g, cells_[k], a);
    } catch (const std::runtime_error& e) {
      fail(FlightPhase::kFailed, e.what());
      return;
    }
  }
  result_.step = t;
  trace_.decisions.push_back(targets_);
  if (submit_legs(host, false) && progress_) progress_(*this);
}

void FlightGame::judge(host::VehicleHost&) {
  const GameConfig& g = settings_.game;
  const int t = result_.step;
  // The evader moves, as in Game::run.
  Cell& e = result_.evader;
  e = move_evader(g, stream_, t, e);
  trace_.evader.push_back(e);
  // Capture from the flown positions: the horizontal distance from where the pursuer IS to the
  // evader's cell centre, the evader inside the view region of the cell below the pursuer.
  const auto captured = [&](std::size_t k, Cell c) {
    return captures(g, cells_[k], c, (position_[k].head<2>() - centre_of(c)).squaredNorm());
  };
  for (std::size_t k = 0; k < vehicles_.size(); ++k) cells_[k] = cell_at(position_[k].head<2>());
  result_.pursuer_cells = cells_;
  for (std::size_t k = 0; k < vehicles_.size(); ++k)
    if (captured(k, e)) {
      result_.captured_by = static_cast<int>(k);
      result_.phase = FlightPhase::kCaptured;
      result_.time_flown_s = now_s_ - result_.t_start_s;
      trace_.final_map.assign(map_.posterior().begin(), map_.posterior().end());
      if (progress_) progress_(*this);
      return;
    }
  // The readings, from the cells below the pursuers, and what the flown positions cleared.
  const std::size_t cells = cleared_.size();
  std::fill(cleared_.begin(), cleared_.end(), 0);
  for (std::size_t k = 0; k < vehicles_.size(); ++k) {
    read_sensor(g, stream_, t, k, cells_[k], e,
                std::span<std::uint8_t>(detected_).subspan(k * cells, cells));
    for_each_in_view(g, cells_[k], [&](Cell c) {
      if (captured(k, c)) cleared_[index_of(g.grid, c)] = 1;
    });
  }
  try {
    map_.update(cells_, detected_, cleared_);
  } catch (const std::invalid_argument& ex) {
    fail(FlightPhase::kFailed, ex.what());
    return;
  }
  trace_.final_map.assign(map_.posterior().begin(), map_.posterior().end());
}

}  // namespace fms::peg
