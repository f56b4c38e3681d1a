// The pursuit-evasion game's grid: cells, the nine actions, the visibility region and the
// read-only planner view a policy decides from, with its geometric helpers. Pure C++, no Lua.
#pragma once

#include <cstddef>
#include <optional>
#include <span>
#include <stdexcept>
#include <string_view>

namespace fms::peg {

class Forecast;     // filter.h: the predicted maps p_e(. , t+1+tau | Z^t)
struct GameConfig;  // rules.h: every number of the game

// A grid cell, 1-based as Lua counts: x is the column (growing east), y the row (growing
// south; row 1 is the north edge). The belief map is row-major: index (y-1)*width + (x-1).
struct Cell {
  int x = 1;
  int y = 1;
  friend bool operator==(const Cell&, const Cell&) = default;
};

// The nine moves of the paper's Section 4, clockwise from north. The integer values are the
// Lua values (fms.STAY = 0 ... fms.NW = 8).
enum class Action : int { kStay = 0, kN, kNE, kE, kSE, kS, kSW, kW, kNW };
inline constexpr int kActionCount = 9;

// The one table of the actions' names ("STAY", "N", ... "NW") and king moves: the game, the
// features and the Lua bindings all read it.
std::string_view action_name(Action a);  // "?" for a value outside 0..8
std::optional<Action> action_from_name(std::string_view name);
// The king move of a as an offset (dx, dy): (0, 0) for STAY, (0, -1) for N (rows grow south).
Cell offset(Action a);
// The cell one king move away in direction a (not clamped to any grid).
Cell step(Cell from, Action a);

// A grid `width` cells wide and `height` high: c on it, its row-major index and back.
bool inside(int width, int height, Cell c);
std::size_t index_of(int width, Cell c);
Cell cell_of_index(int width, std::size_t index);

// Visibility region of a pursuer at p: the cells c with dist(p, c) <= radius, where dist is
// Euclidean (a disc) or Chebyshev (a square of king moves).
enum class VisibilityShape { kDisc, kSquare };

// What the planner knows at one decision, read-only for the script. The spans must stay valid
// for the duration of the call that receives the view.
struct PlannerView {
  int width = 0;
  int height = 0;
  std::span<const double> belief;  // evader map, row-major, width*height, sums to 1
  std::span<const Cell> pursuers;  // every pursuer's position
  int acting_pursuer = 0;          // 0-based index into pursuers (ctx.me is 1-based)
  int time_step = 0;
  std::span<const double> reward_weights;  // row-major like belief; empty means all 1
  double visibility_radius = 1.5;
  VisibilityShape visibility_shape = VisibilityShape::kDisc;
  // The evader model the features predict with, and the game's forecast of the map (null:
  // the features predict from belief themselves).
  double evader_stay = 0.2;
  Forecast* forecast = nullptr;
  // The game's numbers (null: not given, as in a dry run); the planner simulates by them.
  const GameConfig* game = nullptr;
};

bool inside(const PlannerView& view, Cell c);
std::size_t index_of(const PlannerView& view, Cell c);

// Throws std::invalid_argument if the view is inconsistent (sizes, indices, positions).
void validate(const PlannerView& view);

// The C++ helpers behind ctx (bindings.cpp calls these). Cells outside the grid hold 0.
double belief_at(const PlannerView& view, Cell c);
double weight_at(const PlannerView& view, Cell c);
double mass_rect(const PlannerView& view, Cell a, Cell b);  // inclusive, corners in any order
double mass_disc(const PlannerView& view, Cell centre, double radius);  // Euclidean <= radius
bool visible_from(const PlannerView& view, Cell from, Cell c);
double visible_mass(const PlannerView& view, Cell from);
// Mass that comes into view by moving from `from` to `to`: visible from to, not from from
// (the paper's "frontier" cells of f2).
double frontier_mass(const PlannerView& view, Cell from, Cell to);
int chebyshev(Cell a, Cell b);  // number of king moves: the distance of the action set
double euclidean(Cell a, Cell b);
Cell move_clamped(const PlannerView& view, Cell from, Action a);  // off-grid moves stay put

}  // namespace fms::peg
