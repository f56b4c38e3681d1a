// HostService::game_view (service.h): the pursuit-evasion game as a live display draws it (the
// web station's status, docs/station.md "The game in the status").
#include <algorithm>

#include "console/service.h"
#include "peg/flight.h"
#include "peg/rules.h"

namespace fms::console {

using nlohmann::json;

json HostService::game_view() {
  std::lock_guard lock(peg_mutex_);
  if (!peg_) return nullptr;
  json j = peg::flight_json(*peg_);
  const peg::GameConfig& g = peg_->config();
  const peg::FlightResult& r = peg_->result();
  const std::vector<double>& map = peg_->trace().final_map;  // empty before the first reading
  j["map"] = map.empty() ? json(nullptr) : json(map);
  const Eigen::Vector2d first = peg_->centre_of(peg::Cell{1, 1});  // the north-west cell
  j["north_west_m"] = {first.x() + g.cell / 2, first.y() - g.cell / 2};
  j["view"] = g.view;
  json views = json::array();
  bool seen = false;
  for (const peg::Cell& p : r.pursuer_cells) {
    views.push_back({{std::max(1, p.x - g.view), std::max(1, p.y - g.view)},
                     {std::min(g.grid, p.x + g.view), std::min(g.grid, p.y + g.view)}});
    seen = seen || peg::in_view(g, p, r.evader);
  }
  j["views"] = std::move(views);
  j["seen"] = seen;
  return j;
}

}  // namespace fms::console
