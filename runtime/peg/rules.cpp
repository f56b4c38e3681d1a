// The game's rules: its numbers, the random streams, the starts, the evader's move, the
// sensor's readings, capture and a policy's move (docs/peg.md, "The game, exactly").
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "peg/require.h"
#include "peg/rules.h"

namespace fms::peg {

std::uint64_t mix64(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

std::uint64_t splitmix64(std::uint64_t& state) {
  const std::uint64_t z = mix64(state);
  state += 0x9e3779b97f4a7c15ULL;
  return z;
}

double unit_uniform(std::uint64_t bits) {
  return static_cast<double>(bits >> 11) * 0x1.0p-53;
}

int pick(double u, int count) {
  return std::min(count - 1, static_cast<int>(u * count));
}

void validate(const GameConfig& c) {
  require(c.grid >= 2 && c.grid <= 1000, "--grid must be in 2..1000");
  require(std::isfinite(c.cell) && c.cell > 0.0, "--cell must be > 0");
  require(c.pursuers >= 1 && c.pursuers <= 16, "--pursuers must be in 1..16");
  // A view wider than the grid sees all of it (every scan is clipped to the grid).
  require(c.view >= 0 && c.view <= 1000, "--view must be in 0..1000");
  require(std::isfinite(c.capture) && c.capture >= 0.0, "--capture must be >= 0");
  require(c.evader_stay >= 0.0 && c.evader_stay <= 1.0, "--evader-stay must be in [0, 1]");
  require(c.p_miss >= 0.0 && c.p_miss < 1.0, "--p-miss must be in [0, 1)");
  require(c.p_false >= 0.0 && c.p_false < 1.0, "--p-false must be in [0, 1)");
}

ScenarioStream::ScenarioStream(std::uint64_t seed, std::uint64_t scenario)
    : key_(mix64(mix64(seed) ^ mix64(scenario + 0x632be59bd9b4e019ULL))) {}

double ScenarioStream::uniform(Draw kind, std::uint64_t t, std::uint64_t i, std::uint64_t j) const {
  std::uint64_t h = mix64(key_ ^ (static_cast<std::uint64_t>(kind) << 56) ^ t);
  h = mix64(h ^ (i << 40) ^ j);
  return unit_uniform(h);
}

bool in_view(const GameConfig& c, Cell p, Cell e) {
  return chebyshev(p, e) <= c.view;
}

bool captures(const GameConfig& c, Cell p, Cell e, double distance_sq_m2) {
  return in_view(c, p, e) && distance_sq_m2 <= c.capture * c.capture;
}

bool in_capture(const GameConfig& c, Cell p, Cell e) {
  const double dx = (p.x - e.x) * c.cell, dy = (p.y - e.y) * c.cell;
  return captures(c, p, e, dx * dx + dy * dy);
}

Cell draw_evader_start(const ScenarioStream& stream, int n, std::span<const double> start_map) {
  const double u = stream.uniform(Draw::kStart, 0, 0, 0);
  const std::size_t cells = static_cast<std::size_t>(n) * static_cast<std::size_t>(n);
  require(start_map.size() == cells, "the start map does not match the grid");
  double c = 0.0;
  std::size_t i = 0;
  for (; i + 1 < cells; ++i) {
    c += start_map[i];
    if (u < c) break;
  }
  return cell_of_index(n, i);
}

Cell draw_pursuer_start(const ScenarioStream& stream, int n, std::size_t k) {
  const int i = pick(stream.uniform(Draw::kStart, 0, k + 1, 0), n * n);
  return {i % n + 1, i / n + 1};
}

Cell move_evader(const GameConfig& g, const ScenarioStream& stream, int t, Cell e) {
  const double u = stream.uniform(Draw::kEvader, static_cast<std::uint64_t>(t), 0, 0);
  if (u < g.evader_stay) return e;
  Cell options[8];
  int count = 0;
  for (int a = 1; a < kActionCount; ++a) {
    const Cell c = step(e, static_cast<Action>(a));
    if (inside(g.grid, g.grid, c)) options[count++] = c;
  }
  if (count == 0) return e;
  const double s = g.evader_stay;
  return options[pick(s < 1.0 ? (u - s) / (1.0 - s) : 0.0, count)];
}

void read_sensor(const GameConfig& g, const ScenarioStream& stream, int t, std::size_t k, Cell at,
                 Cell evader, std::span<std::uint8_t> z) {
  const int n = g.grid;
  const double q = g.p_miss, p = g.p_false;
  for_each_in_view(g, at, [&](Cell c) {
    const bool here = c == evader;
    bool z_c = here;
    if ((here && q > 0.0) || (!here && p > 0.0)) {
      const double v =
          stream.uniform(Draw::kSensor, static_cast<std::uint64_t>(t), k, index_of(n, c));
      z_c = here ? v >= q : v < p;
    }
    z[index_of(n, c)] = z_c ? 1 : 0;
  });
}

Cell policy_move(const GameConfig& g, Cell from, Action a) {
  const Cell to = step(from, a);
  if (!inside(g.grid, g.grid, to))
    throw std::runtime_error("policy chose " + std::string(action_name(a)) + " at (" +
                             std::to_string(from.x) + ", " + std::to_string(from.y) +
                             "), which leaves the grid");
  return to;
}

}  // namespace fms::peg
