// The planner view's geometry: cells, king moves, regions, visibility. Pure C++, no Lua.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <string>

#include "peg/grid.h"

namespace fms::peg {

namespace {

constexpr std::string_view kNames[kActionCount] = {"STAY", "N",  "NE", "E", "SE",
                                                   "S",    "SW", "W",  "NW"};
// Rows grow southwards, so north is dy = -1.
constexpr int kDx[kActionCount] = {0, 0, 1, 1, 1, 0, -1, -1, -1};
constexpr int kDy[kActionCount] = {0, -1, -1, 0, 1, 1, 1, 0, -1};

}  // namespace

bool inside(int width, int height, Cell c) {
  return c.x >= 1 && c.y >= 1 && c.x <= width && c.y <= height;
}

std::size_t index_of(int width, Cell c) {
  return static_cast<std::size_t>(c.y - 1) * static_cast<std::size_t>(width) +
         static_cast<std::size_t>(c.x - 1);
}

Cell cell_of_index(int width, std::size_t index) {
  const auto w = static_cast<std::size_t>(width);
  return {static_cast<int>(index % w) + 1, static_cast<int>(index / w) + 1};
}

bool inside(const PlannerView& v, Cell c) {
  return inside(v.width, v.height, c);
}

std::size_t index_of(const PlannerView& v, Cell c) {
  return index_of(v.width, c);
}

std::string_view action_name(Action a) {
  const int i = static_cast<int>(a);
  return i >= 0 && i < kActionCount ? kNames[i] : std::string_view("?");
}

std::optional<Action> action_from_name(std::string_view name) {
  for (int i = 0; i < kActionCount; ++i)
    if (kNames[i] == name) return static_cast<Action>(i);
  return std::nullopt;
}

Cell offset(Action a) {
  const int i = static_cast<int>(a);
  return Cell{kDx[i], kDy[i]};
}

Cell step(Cell from, Action a) {
  const Cell d = offset(a);
  return Cell{from.x + d.x, from.y + d.y};
}

void validate(const PlannerView& v) {
  if (v.width < 1 || v.height < 1 || v.width > 100000 || v.height > 100000)
    throw std::invalid_argument("planner view: grid size out of range");
  const std::size_t cells = static_cast<std::size_t>(v.width) * static_cast<std::size_t>(v.height);
  if (v.belief.size() != cells)
    throw std::invalid_argument("planner view: belief has " + std::to_string(v.belief.size()) +
                                " cells, grid has " + std::to_string(cells));
  if (!v.reward_weights.empty() && v.reward_weights.size() != cells)
    throw std::invalid_argument("planner view: reward weights do not match the grid");
  if (v.pursuers.empty() || v.acting_pursuer < 0 ||
      static_cast<std::size_t>(v.acting_pursuer) >= v.pursuers.size())
    throw std::invalid_argument("planner view: acting pursuer out of range");
  for (const Cell& p : v.pursuers)
    if (!inside(v, p)) throw std::invalid_argument("planner view: a pursuer is off the grid");
  if (!(v.visibility_radius >= 0.0) || !std::isfinite(v.visibility_radius))
    throw std::invalid_argument("planner view: visibility radius must be finite and >= 0");
}

double belief_at(const PlannerView& v, Cell c) {
  return inside(v, c) ? v.belief[index_of(v, c)] : 0.0;
}

double weight_at(const PlannerView& v, Cell c) {
  if (!inside(v, c)) return 0.0;
  return v.reward_weights.empty() ? 1.0 : v.reward_weights[index_of(v, c)];
}

double mass_rect(const PlannerView& v, Cell a, Cell b) {
  const int x0 = std::max(1, std::min(a.x, b.x)), x1 = std::min(v.width, std::max(a.x, b.x));
  const int y0 = std::max(1, std::min(a.y, b.y)), y1 = std::min(v.height, std::max(a.y, b.y));
  double sum = 0.0;
  for (int y = y0; y <= y1; ++y) {
    const double* row =
        v.belief.data() + static_cast<std::size_t>(y - 1) * static_cast<std::size_t>(v.width);
    for (int x = x0; x <= x1; ++x) sum += row[x - 1];
  }
  return sum;
}

double mass_disc(const PlannerView& v, Cell centre, double radius) {
  if (!(radius >= 0.0)) return 0.0;
  const double r = std::min(radius, static_cast<double>(v.width + v.height));
  const int ri = static_cast<int>(std::floor(r));
  const double r2 = r * r;
  const int y0 = std::max(1, centre.y - ri), y1 = std::min(v.height, centre.y + ri);
  const int x0 = std::max(1, centre.x - ri), x1 = std::min(v.width, centre.x + ri);
  double sum = 0.0;
  for (int y = y0; y <= y1; ++y) {
    const double dy = y - centre.y;
    for (int x = x0; x <= x1; ++x) {
      const double dx = x - centre.x;
      if (dx * dx + dy * dy <= r2) sum += v.belief[index_of(v, Cell{x, y})];
    }
  }
  return sum;
}

bool visible_from(const PlannerView& v, Cell from, Cell c) {
  if (!inside(v, c)) return false;
  if (v.visibility_shape == VisibilityShape::kSquare)
    return chebyshev(from, c) <= static_cast<int>(std::floor(v.visibility_radius));
  const double dx = c.x - from.x, dy = c.y - from.y;
  return dx * dx + dy * dy <= v.visibility_radius * v.visibility_radius;
}

double visible_mass(const PlannerView& v, Cell from) {
  if (v.visibility_shape == VisibilityShape::kDisc) return mass_disc(v, from, v.visibility_radius);
  const int r = static_cast<int>(std::floor(std::min(v.visibility_radius, 1e6)));
  return mass_rect(v, Cell{from.x - r, from.y - r}, Cell{from.x + r, from.y + r});
}

double frontier_mass(const PlannerView& v, Cell from, Cell to) {
  const int r = static_cast<int>(std::ceil(std::min(v.visibility_radius, 1e6)));
  const int y0 = std::max(1, to.y - r), y1 = std::min(v.height, to.y + r);
  const int x0 = std::max(1, to.x - r), x1 = std::min(v.width, to.x + r);
  double sum = 0.0;
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x) {
      const Cell c{x, y};
      if (visible_from(v, to, c) && !visible_from(v, from, c)) sum += v.belief[index_of(v, c)];
    }
  return sum;
}

int chebyshev(Cell a, Cell b) {
  return std::max(std::abs(a.x - b.x), std::abs(a.y - b.y));
}

double euclidean(Cell a, Cell b) {
  const double dx = a.x - b.x, dy = a.y - b.y;
  return std::sqrt(dx * dx + dy * dy);
}

Cell move_clamped(const PlannerView& v, Cell from, Action a) {
  const Cell to = step(from, a);
  return inside(v, to) ? to : from;
}

}  // namespace fms::peg
