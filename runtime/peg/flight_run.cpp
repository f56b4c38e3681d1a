// `fms peg fly`'s game on a host of its own: the pursuers spawned on their start cells, flown
// to the end of the game, a progress line per decision.
#include <algorithm>
#include <cstdio>
#include <stdexcept>
#include <stop_token>
#include <string>

#include "peg/flight.h"

namespace fms::peg {

std::string flight_step_text(const FlightGame& game, double time_s) {
  const FlightResult& r = game.result();
  char b[256];
  std::snprintf(b, sizeof b, "step %d at %.1f s:", r.step, time_s);
  std::string line = b;
  for (std::size_t k = 0; k < r.names.size(); ++k) {
    std::snprintf(b, sizeof b, " %s (%d,%d) -> (%d,%d)", r.names[k].c_str(), r.pursuer_cells[k].x,
                  r.pursuer_cells[k].y, game.targets()[k].x, game.targets()[k].y);
    line += b;
  }
  std::snprintf(b, sizeof b, "; evader (%d,%d)", r.evader.x, r.evader.y);
  return line + b;
}

FlownGame fly_alone(const FlightArgs& args,
                    const std::function<void(const std::string&)>& on_step) {
  const GameConfig& game = args.settings.game;
  const std::vector<double> prior = script_prior(args.scripts, game.grid);
  const DeciderFactory factory = script_factory(args.scripts);
  // The pursuers stand on their start cells as `fms peg eval` draws them for this seed (two
  // on one cell stand a third of a cell apart).
  const std::vector<Cell> start = FlightGame::start_cells(game, args.settings.seed, prior);
  std::vector<std::size_t> vehicles;
  for (std::size_t k = 0; k < start.size(); ++k) vehicles.push_back(k);
  FlownGame flown;
  flown.game = std::make_unique<FlightGame>(args.settings, factory(), vehicles, prior, start);
  flown.host = std::make_unique<host::VehicleHost>();
  FlightGame& g = *flown.game;
  host::VehicleHost& host = *flown.host;
  for (std::size_t k = 0; k < start.size(); ++k) {
    host::VehicleSpec spec;
    spec.name = "pursuer" + std::to_string(k + 1);
    spec.start = g.centre_of(start[k]);
    for (std::size_t j = 0; j < k; ++j)
      if (start[j] == start[k]) spec.start.y() += game.cell / 3.0;
    const Result<std::size_t> added = host.add_vehicle(std::move(spec));
    if (!added) throw std::invalid_argument(added.error().text());
    if (*added != k) throw std::logic_error("vehicle index");
  }
  std::stop_source over;  // the run ends with the game
  g.set_progress([&](const FlightGame& fg) {
    if (fg.finished()) {
      over.request_stop();
      return;
    }
    if (on_step) on_step(flight_step_text(fg, host.time_s()));
  });
  host.add_observer(&g);
  host::RunOptions run;
  run.max_time_s = 300.0 + args.settings.max_steps *
                               std::max(args.settings.max_leg_s, args.settings.step_period_s);
  host.run(run, over.get_token());
  if (!g.finished()) g.stop(host, "the host stopped at its time limit");
  g.set_progress(nullptr);  // it refers to this frame
  return flown;
}

}  // namespace fms::peg
