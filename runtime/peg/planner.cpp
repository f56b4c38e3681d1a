// The online planner: a base policy scored on prefix sums of the map, and the rollout search
// over particles of the belief that races the best joint actions by successive halving. Every
// buffer is sized once per planner; a rollout allocates nothing.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <numeric>
#include <string>

#include "peg/planner.h"
#include "peg/require.h"

namespace fms::peg {

namespace {

std::size_t cell_count(const GameConfig& g) {
  return static_cast<std::size_t>(g.grid) * static_cast<std::size_t>(g.grid);
}

bool offered(const GameConfig& g, Cell from, Action a) {
  return inside(g.grid, g.grid, step(from, a));
}

}  // namespace

void validate(const PlannerSettings& s) {
  require(s.simulations >= 0 && s.simulations <= 10'000'000,
          "planner: simulations must be in 0..10000000");
  require(std::isfinite(s.wall_ms) && s.wall_ms >= 0.0, "planner: ms must be >= 0");
  require(s.depth >= 0 && s.depth <= 1000, "planner: depth must be in 0..1000 (0: grid / 2 + 2)");
  require(s.candidates >= 1 && s.candidates <= 1000, "planner: candidates must be in 1..1000");
}

Planner::Planner(const GameConfig& game) : game_(game), sim_(game) {
  // The widest square of cells around a pursuer that the capture rule captures entirely (the
  // 3x3 block, r = 1, with the defaults): read from the rule, cell by cell.
  for (int r = 1; r <= game_.grid; ++r) {
    bool all = true;
    for (int dy = -r; dy <= r && all; ++dy)
      for (int dx = -r; dx <= r && all; ++dx) all = in_capture(game_, Cell{0, 0}, Cell{dx, dy});
    if (!all) break;
    capture_r_ = r;
  }
  const auto side = static_cast<std::size_t>(game_.grid) + 1;
  prefix_.assign(side * side, 0.0);
}

void Planner::prefix_sums(std::span<const double> map) {
  // prefix_[y * (n + 1) + x]: the mass of rows 1..y, columns 1..x.
  const int n = game_.grid;
  const auto side = static_cast<std::size_t>(n) + 1;
  for (int y = 1; y <= n; ++y) {
    double row = 0.0;
    const double* m = map.data() + static_cast<std::size_t>(y - 1) * static_cast<std::size_t>(n);
    double* p = prefix_.data() + static_cast<std::size_t>(y) * side;
    const double* up = p - side;
    for (int x = 1; x <= n; ++x) {
      row += m[x - 1];
      p[x] = up[x] + row;
    }
  }
}

namespace {

// The mass of the rectangle [x0, x1] x [y0, y1] (clipped to the grid) from the prefix sums.
double rect(const std::vector<double>& prefix, int n, int x0, int y0, int x1, int y1) {
  x0 = std::max(x0, 1);
  y0 = std::max(y0, 1);
  x1 = std::min(x1, n);
  y1 = std::min(y1, n);
  if (x0 > x1 || y0 > y1) return 0.0;
  const auto side = static_cast<std::size_t>(n) + 1;
  const auto at = [&](int y, int x) {
    return prefix[static_cast<std::size_t>(y) * side + static_cast<std::size_t>(x)];
  };
  return at(y1, x1) - at(y0 - 1, x1) - at(y1, x0 - 1) + at(y0 - 1, x0 - 1);
}

}  // namespace

double Planner::square_mass(Cell c, int r) const {
  return rect(prefix_, game_.grid, c.x - r, c.y - r, c.x + r, c.y + r);
}

double Planner::union_mass(std::span<const Cell> at, int r) const {
  // Inclusion-exclusion to the pairs: exact for two pursuers, a lower bound beyond.
  double sum = 0.0;
  for (std::size_t i = 0; i < at.size(); ++i) {
    sum += square_mass(at[i], r);
    for (std::size_t j = i + 1; j < at.size(); ++j)
      sum -=
          rect(prefix_, game_.grid, std::max(at[i].x, at[j].x) - r, std::max(at[i].y, at[j].y) - r,
               std::min(at[i].x, at[j].x) + r, std::min(at[i].y, at[j].y) + r);
  }
  return sum;
}

double Planner::joint_score(std::span<const Cell> at) const {
  return union_mass(at, capture_r_) + view_weight_ * union_mass(at, game_.view) +
         far_weight_ * union_mass(at, far_r_ * game_.view);
}

double Planner::score(std::span<const double> map, std::span<const Cell> at) {
  prefix_sums(map);
  return joint_score(at);
}

// The joint actions worth searching, best score first: every offered combination for one or
// two pursuers; beyond, the coordinate-wise best and each single pursuer's deviation from it.
void Planner::enumerate(std::span<const double> map, std::span<const Cell> from) {
  prefix_sums(map);
  const std::size_t k = from.size();
  const auto scored = [&](const std::vector<Action>& actions) {
    Candidate c;
    c.actions = actions;
    c.cells.resize(k);
    for (std::size_t i = 0; i < k; ++i) c.cells[i] = step(from[i], actions[i]);
    c.score = joint_score(c.cells);
    return c;
  };
  candidates_.clear();
  std::vector<Action> a(k, Action::kStay);
  if (k <= 2) {
    const int combos = k == 1 ? kActionCount : kActionCount * kActionCount;
    for (int i = 0; i < combos; ++i) {
      a[0] = static_cast<Action>(k == 1 ? i : i / kActionCount);
      if (k == 2) a[1] = static_cast<Action>(i % kActionCount);
      bool ok = true;
      for (std::size_t j = 0; j < k; ++j) ok = ok && offered(game_, from[j], a[j]);
      if (ok) candidates_.push_back(scored(a));
    }
  } else {
    coordinate_best(from, a);
    candidates_.push_back(scored(a));
    for (std::size_t i = 0; i < k; ++i)
      for (int m = 0; m < kActionCount; ++m) {
        std::vector<Action> d = a;
        d[i] = static_cast<Action>(m);
        if (d[i] != a[i] && offered(game_, from[i], d[i])) candidates_.push_back(scored(d));
      }
  }
  std::stable_sort(candidates_.begin(), candidates_.end(),
                   [](const Candidate& x, const Candidate& y) { return x.score > y.score; });
  for (std::size_t i = 0; i < candidates_.size(); ++i) candidates_[i].rank = static_cast<int>(i);
}

// Beyond two pursuers: each pursuer in turn takes its best move given the others' cells (those
// before it moved, those after it where they are). Reads the prefix sums of the map.
void Planner::coordinate_best(std::span<const Cell> from, std::vector<Action>& out) {
  next_.assign(from.begin(), from.end());
  out.assign(from.size(), Action::kStay);
  for (std::size_t i = 0; i < from.size(); ++i) {
    double best = -1.0;
    for (int m = 0; m < kActionCount; ++m) {
      if (!offered(game_, from[i], static_cast<Action>(m))) continue;
      next_[i] = step(from[i], static_cast<Action>(m));
      const double s = joint_score(next_);
      if (s > best) {
        best = s;
        out[i] = static_cast<Action>(m);
      }
    }
    next_[i] = step(from[i], out[i]);
  }
}

void Planner::base_policy(std::span<const double> map, std::span<const Cell> from,
                          std::vector<Action>& out) {
  const std::size_t k = from.size();
  prefix_sums(map);
  if (k > 2) {
    coordinate_best(from, out);
    return;
  }
  out.assign(k, Action::kStay);
  Cell at[2];
  double best = -1.0;
  const std::span<const Cell> cells(at, k);
  const auto consider = [&](Action a0, Action a1) {
    const double s = joint_score(cells);
    if (s > best) {
      best = s;
      out[0] = a0;
      if (k == 2) out[1] = a1;
    }
  };
  for (int m0 = 0; m0 < kActionCount; ++m0) {
    const auto a0 = static_cast<Action>(m0);
    if (!offered(game_, from[0], a0)) continue;
    at[0] = step(from[0], a0);
    if (k == 1) {
      consider(a0, Action::kStay);
      continue;
    }
    for (int m1 = 0; m1 < kActionCount; ++m1) {
      const auto a1 = static_cast<Action>(m1);
      if (!offered(game_, from[1], a1)) continue;
      at[1] = step(from[1], a1);
      consider(a0, a1);
    }
  }
}

// The steps to capture beyond the last simulated one, estimated from the map: the expected
// distance from the evader to the nearest pursuer's capture square.
double Planner::terminal(std::span<const double> map, std::span<const Cell> at) const {
  const int n = game_.grid;
  double sum = 0.0;
  for (int y = 1; y <= n; ++y)
    for (int x = 1; x <= n; ++x) {
      const double m = map[index_of(n, Cell{x, y})];
      if (m == 0.0) continue;
      int d = n;
      for (const Cell p : at) d = std::min(d, chebyshev(p, Cell{x, y}));
      sum += m * std::max(0, d - capture_r_);
    }
  return sum;
}

double Planner::capture_mass(std::span<const double> map, std::span<const Cell> at) {
  // The cells some pursuer captures, each counted once (marked in mask_).
  const int n = game_.grid, c = capture_r_ + 1 + static_cast<int>(game_.capture / game_.cell);
  double sum = 0.0;
  touched_.clear();
  for (const Cell p : at)
    for (int y = std::max(1, p.y - c); y <= std::min(n, p.y + c); ++y)
      for (int x = std::max(1, p.x - c); x <= std::min(n, p.x + c); ++x) {
        const std::size_t i = index_of(n, Cell{x, y});
        if (mask_[i] || !in_capture(game_, p, Cell{x, y})) continue;
        mask_[i] = 1;
        touched_.push_back(i);
        sum += map[i];
      }
  return sum;
}

// One simulation of the belief MDP from the decision on (a Rao-Blackwellised rollout): the state
// is the exact Bayes map. At step s the pursuers stand on their cells (the candidate's first,
// then the base policy's on the simulated map); the map gives the probability c_s that they
// capture now, which is added into the survival S (P(T > s)) instead of being drawn; the game
// goes on with the evader drawn from the map outside the capture cells, the pursuers' readings
// drawn by the game's sensor (read_sensor) and the map updated by the game's filter
// (EvaderMap::update: the likelihoods, the capture cells cleared, the evader's move). Returns
// E[min(T, depth)] + S_depth x the terminal estimate, T the steps to capture (1: at this step).
double Planner::rollout(const Candidate& c, std::uint64_t seed, std::uint64_t scenario, int depth,
                        std::span<const double> predicted) {
  const int n = game_.grid;
  const std::size_t cells = cell_count(game_);
  cells_ = c.cells;
  sim_.assume_predicted(predicted);
  double survive = 1.0, value = 0.0;
  for (int s = 1; s <= depth; ++s) {
    value += survive;  // P(T >= s)
    const std::span<const double> map = sim_.predicted();
    const double caught = std::min(1.0, capture_mass(map, cells_));
    survive *= 1.0 - caught;
    if (survive < 1e-4 || s == depth || caught >= 1.0 - 1e-12) {
      for (const std::size_t i : touched_) mask_[i] = 0;
      break;
    }
    // The evader where the game goes on: the map outside the capture cells, normalised.
    const double keep = 1.0 / (1.0 - caught);
    for (std::size_t i = 0; i < cells; ++i) draw_[i] = mask_[i] ? 0.0 : map[i] * keep;
    for (const std::size_t i : touched_) mask_[i] = 0;
    const ScenarioStream stream(seed ^ scenario, static_cast<std::uint64_t>(s));
    const Cell e = draw_evader_start(stream, n, draw_);
    for (std::size_t k = 0; k < cells_.size(); ++k)
      read_sensor(game_, stream, s, k, cells_[k], e,
                  std::span<std::uint8_t>(readings_).subspan(k * cells, cells));
    sim_.update(cells_, readings_);
    base_policy(sim_.predicted(), cells_, base_);
    for (std::size_t k = 0; k < cells_.size(); ++k) cells_[k] = step(cells_[k], base_[k]);
  }
  return value + survive * terminal(sim_.predicted(), cells_);
}

const std::vector<Action>& Planner::plan(std::span<const double> predicted,
                                         std::span<const Cell> pursuers,
                                         const PlannerSettings& settings, std::uint64_t seed) {
  validate(settings);
  view_weight_ = settings.view_weight;
  far_weight_ = settings.far_weight;
  far_r_ = settings.far_radius;
  const std::size_t cells = cell_count(game_);
  require(predicted.size() == cells, "planner: the map does not match the grid");
  require(!pursuers.empty(), "planner: no pursuers");
  for (const Cell p : pursuers)
    require(inside(game_.grid, game_.grid, p), "planner: a pursuer is off the grid");
  const auto start = std::chrono::steady_clock::now();
  const auto elapsed_ms = [&] {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
        .count();
  };
  readings_.assign(pursuers.size() * cells, 0);
  draw_.assign(cells, 0.0);
  mask_.assign(cells, 0);
  enumerate(predicted, pursuers);
  if (candidates_.size() > static_cast<std::size_t>(settings.candidates))
    candidates_.resize(static_cast<std::size_t>(settings.candidates));
  stats_ = PlanStats{};
  stats_.candidates = static_cast<int>(candidates_.size());
  // The search: successive halving. Every candidate still in the race plays the same scenarios
  // (common random numbers: the same evader start, moves and sensor draws), a round's share of
  // the budget split among them; after each round the better half (by mean steps to capture,
  // ties to the higher score) goes on. Only whole scenarios count.
  std::vector<std::size_t> race(candidates_.size());
  std::iota(race.begin(), race.end(), std::size_t{0});
  const int depth = settings.depth > 0 ? settings.depth : game_.grid / 2 + 2;
  const auto mean = [&](std::size_t i) {
    const Candidate& c = candidates_[i];
    return c.runs > 0 ? c.sum / c.runs : 0.0;
  };
  const auto better = [&](std::size_t i, std::size_t j) {
    const double a = mean(i), b = mean(j);
    return a != b ? a < b : candidates_[i].rank < candidates_[j].rank;
  };
  const int rounds = race.size() > 1 ? static_cast<int>(std::ceil(std::log2(race.size()))) : 0;
  std::uint64_t scenario = 0;
  bool out_of_budget = settings.simulations == 0;
  std::vector<double> values(race.size());
  for (int round = 0; round < rounds && !out_of_budget && race.size() > 1; ++round) {
    const int left = settings.simulations - stats_.simulations;
    const int per = std::max(1, left / (rounds - round) / static_cast<int>(race.size()));
    for (int j = 0; j < per; ++j) {
      if (stats_.simulations + static_cast<int>(race.size()) > settings.simulations ||
          (settings.wall_ms > 0.0 && elapsed_ms() >= settings.wall_ms)) {
        out_of_budget = true;
        break;
      }
      for (std::size_t r = 0; r < race.size(); ++r)
        values[r] = rollout(candidates_[race[r]], seed, scenario, depth, predicted);
      for (std::size_t r = 0; r < race.size(); ++r) {
        candidates_[race[r]].sum += values[r];
        ++candidates_[race[r]].runs;
      }
      stats_.simulations += static_cast<int>(race.size());
      ++scenario;
    }
    if (candidates_[race.front()].runs == 0) break;
    std::stable_sort(race.begin(), race.end(), better);
    if (!out_of_budget) race.resize((race.size() + 1) / 2);
  }
  const std::size_t best = candidates_[race.front()].runs > 0
                               ? *std::min_element(race.begin(), race.end(), better)
                               : std::size_t{0};
  chosen_ = candidates_[best].actions;
  stats_.scenarios = candidates_[best].runs;
  stats_.value = mean(best);
  stats_.wall_ms = elapsed_ms();
  return chosen_;
}

namespace {

// One thread's planner and its last plan (the other pursuers' calls at a decision reuse it).
struct PlanCache {
  std::unique_ptr<Planner> planner;
  bool valid = false;
  int t = 0;
  PlannerSettings settings;
  std::vector<Cell> pursuers;
  std::vector<double> belief;
  std::vector<Action> joint;
  PlanStats stats;
};
thread_local PlanCache cache;

GameConfig game_of(const PlannerView& view) {
  if (view.game) return *view.game;
  require(view.width == view.height, "planner: the grid must be square");
  GameConfig g;
  g.grid = view.width;
  g.view = static_cast<int>(std::floor(std::min(view.visibility_radius, 1000.0)));
  g.evader_stay = view.evader_stay;
  g.pursuers = static_cast<int>(view.pursuers.size());
  return g;
}

}  // namespace

Action plan_action(const PlannerView& view, const PlannerSettings& settings,
                   const std::function<double()>& uniform) {
  validate(view);
  validate(settings);
  const GameConfig g = game_of(view);
  if (!cache.planner || !(cache.planner->game() == g)) {
    cache.planner = std::make_unique<Planner>(g);
    cache.valid = false;
  }
  const bool same =
      cache.valid && cache.t == view.time_step && cache.settings == settings &&
      std::equal(cache.pursuers.begin(), cache.pursuers.end(), view.pursuers.begin(),
                 view.pursuers.end()) &&
      std::equal(cache.belief.begin(), cache.belief.end(), view.belief.begin(), view.belief.end());
  if (!same) {
    const auto bits = [&] { return static_cast<std::uint64_t>(uniform() * 0x1p53); };
    const std::uint64_t a = bits(), b = bits();
    cache.valid = false;
    cache.joint = cache.planner->plan(view.belief, view.pursuers, settings, mix64(a ^ mix64(b)));
    cache.stats = cache.planner->stats();
    cache.t = view.time_step;
    cache.settings = settings;
    cache.pursuers.assign(view.pursuers.begin(), view.pursuers.end());
    cache.belief.assign(view.belief.begin(), view.belief.end());
    cache.valid = true;
  }
  return cache.joint[static_cast<std::size_t>(view.acting_pursuer)];
}

PlanStats last_plan_stats() {
  return cache.stats;
}

}  // namespace fms::peg
