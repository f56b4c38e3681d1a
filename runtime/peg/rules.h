// The pursuit-evasion game's rules (the paper's Section 4; docs/peg.md, "The game, exactly"):
// its numbers, the random streams a scenario draws from, the starts, the evader's move, the
// sensor's readings, capture and a policy's move. The grid game (game.h) and the game flown on
// the vehicle host (flight.h) both play by these functions.
#pragma once

#include <algorithm>
#include <cstdint>
#include <span>

#include "peg/grid.h"

namespace fms::peg {

// Every number of the game; each is a flag of `fms peg` with this default.
struct GameConfig {
  int grid = 10;             // N: the field is N x N cells
  double cell = 1.0;         // cell size, metres
  int pursuers = 2;          // n_p
  int view = 4;              // visibility region: Chebyshev half-width in cells
  double capture = 1.5;      // capture distance, metres (1.5 with 1 m cells: the 3x3 block)
  double evader_stay = 0.2;  // probability that the evader stays; else a uniform 8-neighbour
  double p_miss = 0.2;       // false-negative rate q of a visible cell holding the evader
  double p_false = 0.1;      // false-positive rate p of a visible empty cell
  friend bool operator==(const GameConfig&, const GameConfig&) = default;
};
// Throws std::invalid_argument naming the flag ("--p-miss must be in [0, 1)").
void validate(const GameConfig& config);

// The game's one random mixer: the splitmix64 finalizer of z + 0x9e3779b97f4a7c15 (Steele,
// Lea and Flood 2014). splitmix64 is the sequence it makes: the mix of state, then state
// advances by that constant. unit_uniform turns a mixed word into [0, 1) (its top 53 bits).
std::uint64_t mix64(std::uint64_t z);
std::uint64_t splitmix64(std::uint64_t& state);
double unit_uniform(std::uint64_t bits);
// A draw u in [0, 1) turned into one of `count` choices, 0 .. count - 1.
int pick(double u, int count);

// A uniform stream in [0, 1) for one scenario, fixed by (seed, scenario): draw j of kind k at
// step t for pursuer (or cell) i. Counter-based, so a draw never depends on how many draws
// came before it: the evader's path in a scenario is the same for every policy.
enum class Draw : std::uint64_t { kStart = 1, kEvader, kSensor, kDecision };
class ScenarioStream {
 public:
  ScenarioStream(std::uint64_t seed, std::uint64_t scenario);
  double uniform(Draw kind, std::uint64_t t, std::uint64_t i, std::uint64_t j) const;

 private:
  std::uint64_t key_;
};

// The decision draws of pursuer k at step t: (kDecision, t, k, 0), (t, k, 1), ... in the
// order the policy asks. Handed to a policy as std::ref(draws), so no draw allocates.
struct DecisionDraws {
  const ScenarioStream* stream = nullptr;
  std::uint64_t t = 0, k = 0, j = 0;
  void start(int step, std::size_t pursuer) {
    t = static_cast<std::uint64_t>(step);
    k = pursuer;
    j = 0;
  }
  double operator()() { return stream->uniform(Draw::kDecision, t, k, j++); }
};
// True if c is in the visibility region of a pursuer at p, and if it would be captured there.
bool in_view(const GameConfig& config, Cell p, Cell c);
bool in_capture(const GameConfig& config, Cell p, Cell c);
// The capture rule: the evader's cell e is in the view region of the pursuer's cell p and the
// pursuer is within `capture` metres of it, distance_sq_m2 being the squared horizontal
// distance (in_capture: between the cells' centres; the flown game: from where it flies).
bool captures(const GameConfig& config, Cell p, Cell e, double distance_sq_m2);
// Calls f(c) for every cell c of the visibility region of a pursuer at p, row by row.
template <class F>
void for_each_in_view(const GameConfig& config, Cell p, F&& f) {
  const int n = config.grid, r = config.view;
  for (int y = std::max(1, p.y - r); y <= std::min(n, p.y + r); ++y)
    for (int x = std::max(1, p.x - r); x <= std::min(n, p.x + r); ++x) f(Cell{x, y});
}

// The rules of one run, drawn from the scenario's stream (docs/peg.md, "The game"):
// - the evader's start: the cell where the draw (kStart, 0, 0, 0) falls in the cumulative
//   start map (row-major, N x N; the uniform map or the prior);
Cell draw_evader_start(const ScenarioStream& stream, int n, std::span<const double> start_map);
// - pursuer k's start: uniform over the N x N cells, draw (kStart, 0, k + 1, 0);
Cell draw_pursuer_start(const ScenarioStream& stream, int n, std::size_t k);
// - the evader's move at step t: it stays with probability evader_stay (draw (kEvader, t, 0,
//   0)), else it moves to one of its in-grid king neighbours, uniformly (the same draw);
Cell move_evader(const GameConfig& config, const ScenarioStream& stream, int t, Cell evader);
// - pursuer k's readings at step t from the cell `at`: z[cell] for every cell of its view
//   region (the others are left as they are), 1 for a detection; the evader's cell is missed
//   with probability p_miss, an empty cell detected with p_false (draw (kSensor, t, k, cell));
void read_sensor(const GameConfig& config, const ScenarioStream& stream, int t, std::size_t k,
                 Cell at, Cell evader, std::span<std::uint8_t> z);
// - the cell a policy's action takes a pursuer to; throws std::runtime_error ("policy chose N
//   at (3, 1), which leaves the grid") if the move leaves the grid.
Cell policy_move(const GameConfig& config, Cell from, Action a);

}  // namespace fms::peg
