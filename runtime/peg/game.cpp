// One run of the game driven by a policy, and the totals of many.
#include <algorithm>
#include <cmath>
#include <functional>
#include <string>

#include "peg/game.h"

namespace fms::peg {

Game::Game(const GameConfig& config, std::vector<double> prior)
    : config_(config), prior_(std::move(prior)), map_(config) {
  const auto cells = static_cast<std::size_t>(config_.grid) * config_.grid;
  if (!prior_.empty()) map_.reset(prior_);  // validates it once
  weights_.assign(cells, 1.0);
  pursuers_.resize(static_cast<std::size_t>(config_.pursuers));
  next_.resize(pursuers_.size());
  detected_.assign(pursuers_.size() * cells, 0);
}

PlannerView decision_view(const GameConfig& g, int t, std::span<const Cell> pursuers,
                          std::span<const double> predicted, std::span<const double> weights,
                          Forecast& forecast) {
  forecast.reset(g.grid, g.evader_stay, predicted);
  PlannerView view;
  view.width = g.grid;
  view.height = g.grid;
  view.belief = predicted;
  view.pursuers = pursuers;
  view.reward_weights = weights;
  view.time_step = t;
  view.visibility_radius = g.view;
  view.visibility_shape = VisibilityShape::kSquare;
  view.evader_stay = g.evader_stay;
  view.forecast = &forecast;
  view.game = &g;
  return view;
}

Outcome Game::run(Decider& decider, const ScenarioStream& stream, int cap, Trace* trace) {
  const int n = config_.grid;
  const std::size_t cells = detected_.size() / pursuers_.size();
  map_.reset(prior_);
  decider.start();
  // Initial state: the evader from the initial map (uniform, or the prior), pursuers uniform.
  Cell evader = draw_evader_start(stream, n, map_.posterior());
  for (std::size_t k = 0; k < pursuers_.size(); ++k)
    pursuers_[k] = draw_pursuer_start(stream, n, k);
  if (trace) {
    trace->pursuers.assign(1, pursuers_);
    trace->evader.assign(1, evader);
  }

  DecisionDraws draws{&stream};
  const Uniform01 uniform = std::ref(draws);

  Outcome out;
  for (int t = 1; t <= cap; ++t) {
    // Decide from p_e(x_e(t) | Z^{t-1}) and the positions at t-1, all pursuers at once.
    const bool has_weights = decider.reward(n, t, weights_);
    PlannerView view = decision_view(
        config_, t, pursuers_, map_.predicted(),
        has_weights ? std::span<const double>(weights_) : std::span<const double>(), forecast_);
    for (std::size_t k = 0; k < pursuers_.size(); ++k) {
      view.acting_pursuer = static_cast<int>(k);
      draws.start(t, k);
      next_[k] = policy_move(config_, pursuers_[k], decider.decide(view, uniform));
    }
    std::copy(next_.begin(), next_.end(), pursuers_.begin());
    evader = move_evader(config_, stream, t, evader);
    if (trace) {
      trace->pursuers.push_back(pursuers_);
      trace->evader.push_back(evader);
    }
    for (const Cell p : pursuers_) {
      if (out.first_sight == 0 && in_view(config_, p, evader)) out.first_sight = t;
      if (in_capture(config_, p, evader)) out.captured = true;
    }
    if (out.captured) {
      out.steps = t;
      break;
    }
    // Readings: each pursuer reads every cell of its visibility region.
    for (std::size_t k = 0; k < pursuers_.size(); ++k)
      read_sensor(config_, stream, t, k, pursuers_[k], evader,
                  std::span<std::uint8_t>(detected_).subspan(k * cells, cells));
    map_.update(pursuers_, detected_);
    out.steps = t;
  }
  if (out.first_sight == 0) out.first_sight = out.steps;
  if (trace) trace->final_map.assign(map_.posterior().begin(), map_.posterior().end());
  return out;
}

void Totals::add(const Outcome& o) {
  const std::int64_t steps = o.steps;
  ++runs;
  captured += o.captured ? 1 : 0;
  sum += steps;
  sum_sq += steps * steps;
  max = std::max(max, steps);
  first_sight_sum += o.first_sight;
}

void Totals::merge(const Totals& o) {
  runs += o.runs;
  captured += o.captured;
  sum += o.sum;
  sum_sq += o.sum_sq;
  max = std::max(max, o.max);
  first_sight_sum += o.first_sight_sum;
}

double Totals::mean() const {
  return runs > 0 ? static_cast<double>(sum) / static_cast<double>(runs) : 0.0;
}

double Totals::mean_first_sight() const {
  return runs > 0 ? static_cast<double>(first_sight_sum) / static_cast<double>(runs) : 0.0;
}

double Totals::std() const {
  if (runs < 2) return 0.0;
  const double r = static_cast<double>(runs);
  const double var = (static_cast<double>(sum_sq) - static_cast<double>(sum) * sum / r) / (r - 1);
  return std::sqrt(std::max(0.0, var));
}

}  // namespace fms::peg
