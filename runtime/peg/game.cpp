// The game's rules, the Bayes filter and the features. Hot paths (predict, update, features)
// reuse their buffers: nothing is allocated per step once the first step has run.
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>

#include "peg/game.h"

namespace fms::peg {

namespace {

void require(bool ok, const std::string& message) {
  if (!ok) throw std::invalid_argument(message);
}

}  // namespace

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

void predict(int n, double stay, std::span<const double> in, std::span<double> out) {
  // out(y) = stay in(y) + sum over the in-grid neighbours x of y of q(x), q = (1 - stay) in / n(x):
  // the 3x3 box sum of q minus q(y), the box sum done separably (a row pass, then columns).
  // The row sums live in a per-thread buffer sized once.
  thread_local std::vector<double> rows;
  const auto nn = static_cast<std::size_t>(n);
  if (rows.size() < nn * nn) rows.resize(nn * nn);
  const double move = 1.0 - stay;
  const double edge = move / 5.0, corner = move / 3.0, inner = move / 8.0;
  for (std::size_t y = 0; y < nn; ++y) {
    const bool rim_y = y == 0 || y + 1 == nn;
    const double* p = in.data() + y * nn;
    double* h = rows.data() + y * nn;
    double* q = out.data() + y * nn;  // q first, in out
    for (std::size_t x = 0; x < nn; ++x) {
      const bool rim_x = x == 0 || x + 1 == nn;
      q[x] = p[x] * (rim_x ? (rim_y ? corner : edge) : (rim_y ? edge : inner));
    }
    h[0] = q[0] + q[1];
    for (std::size_t x = 1; x + 1 < nn; ++x) h[x] = q[x - 1] + q[x] + q[x + 1];
    h[nn - 1] = q[nn - 2] + q[nn - 1];
  }
  for (std::size_t y = 0; y < nn; ++y) {
    const double* up = rows.data() + (y > 0 ? y - 1 : y) * nn;
    const double* mid = rows.data() + y * nn;
    const double* down = rows.data() + (y + 1 < nn ? y + 1 : y) * nn;
    const double w_up = y > 0 ? 1.0 : 0.0, w_down = y + 1 < nn ? 1.0 : 0.0;
    const double* p = in.data() + y * nn;
    double* o = out.data() + y * nn;
    for (std::size_t x = 0; x < nn; ++x)
      o[x] = stay * p[x] + (w_up * up[x] + mid[x] + w_down * down[x]) - o[x];
  }
}

void Forecast::reset(int n, double stay, std::span<const double> next) {
  n_ = n;
  stay_ = stay;
  next_ = next;
  ready_ = 0;
}

std::span<const double> Forecast::at(int tau) {
  if (tau <= 0) return next_;
  const auto cells = static_cast<std::size_t>(n_) * static_cast<std::size_t>(n_);
  while (ready_ < tau) {
    if (maps_.size() <= static_cast<std::size_t>(ready_)) maps_.emplace_back();
    std::vector<double>& m = maps_[static_cast<std::size_t>(ready_)];
    m.resize(cells);
    predict(n_, stay_, ready_ == 0 ? next_ : std::span<const double>(maps_[ready_ - 1u]), m);
    ++ready_;
  }
  return maps_[static_cast<std::size_t>(tau - 1)];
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

EvaderMap::EvaderMap(const GameConfig& config) : config_(config) {
  validate(config_);
  const auto cells = static_cast<std::size_t>(config_.grid) * config_.grid;
  posterior_.assign(cells, 1.0 / static_cast<double>(cells));
  predicted_.assign(cells, 0.0);
  reset();
}

void EvaderMap::reset(std::span<const double> prior) {
  const std::size_t cells = posterior_.size();
  if (prior.empty()) {
    std::fill(posterior_.begin(), posterior_.end(), 1.0 / static_cast<double>(cells));
  } else {
    require(prior.size() == cells, "evader map: the prior does not match the grid");
    double sum = 0.0;
    for (double p : prior) {
      require(std::isfinite(p) && p >= 0.0, "evader map: the prior must be finite and >= 0");
      sum += p;
    }
    require(sum > 0.0, "evader map: the prior has no mass");
    for (std::size_t i = 0; i < cells; ++i) posterior_[i] = prior[i] / sum;
  }
  predict(config_.grid, config_.evader_stay, posterior_, predicted_);
}

void EvaderMap::update(std::span<const Cell> pursuers, std::span<const std::uint8_t> detected,
                       std::span<const std::uint8_t> cleared) {
  const int n = config_.grid;
  const std::size_t cells = posterior_.size();
  require(detected.size() >= pursuers.size() * cells, "evader map: too few readings");
  const double q = config_.p_miss, p = config_.p_false;
  std::copy(predicted_.begin(), predicted_.end(), posterior_.begin());
  const int r = config_.view;
  for (std::size_t k = 0; k < pursuers.size(); ++k) {
    const Cell at = pursuers[k];
    const std::uint8_t* z = detected.data() + k * cells;
    const int x0 = std::max(1, at.x - r), x1 = std::min(n, at.x + r);
    const int y0 = std::max(1, at.y - r), y1 = std::min(n, at.y + r);
    // With p = 0 a detection can only come from the evader's own cell.
    int hits = 0;
    Cell hit{};
    if (p == 0.0)
      for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x)
          if (z[index_of(n, {x, y})]) {
            ++hits;
            hit = {x, y};
          }
    require(hits <= 1, "evader map: two detections by one pursuer with --p-false 0");
    if (hits == 1) {
      const double keep = posterior_[index_of(n, hit)] * (1.0 - q);
      std::fill(posterior_.begin(), posterior_.end(), 0.0);
      posterior_[index_of(n, hit)] = keep;
      continue;
    }
    const double seen = p > 0.0 ? (1.0 - q) / p : 0.0, unseen = q / (1.0 - p);
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const std::size_t i = index_of(n, {x, y});
        posterior_[i] *= z[i] ? seen : unseen;
      }
  }
  // The game goes on, so no pursuer has the evader in its capture region.
  if (!cleared.empty()) {
    require(cleared.size() == cells, "evader map: the cleared cells do not match the grid");
    for (std::size_t i = 0; i < cells; ++i)
      if (cleared[i]) posterior_[i] = 0.0;
  }
  for (const Cell at : cleared.empty() ? pursuers : std::span<const Cell>()) {
    const int c = static_cast<int>(std::ceil(config_.capture / config_.cell)) + 1;
    for (int y = std::max(1, at.y - c); y <= std::min(n, at.y + c); ++y)
      for (int x = std::max(1, at.x - c); x <= std::min(n, at.x + c); ++x)
        if (in_capture(config_, at, {x, y})) posterior_[index_of(n, {x, y})] = 0.0;
  }
  double sum = 0.0;
  for (double v : posterior_) sum += v;
  require(sum > 0.0 && std::isfinite(sum), "evader map: the readings are impossible");
  const double inv = 1.0 / sum;
  for (double& v : posterior_) v *= inv;
  predict(n, config_.evader_stay, posterior_, predicted_);
}

// ---------------------------------------------------------------------------------------------
// Features

namespace {

// Scratch shared by the feature computations of one thread: marks of the cells already seen
// along a frontier path, bins of f3. Grows once, then reused.
struct Scratch {
  std::vector<std::uint32_t> mark;
  std::uint32_t epoch = 0;
  std::vector<double> mass;
  std::vector<int> count;
  Forecast own;  // used when the view carries no forecast
};
thread_local Scratch scratch;

std::uint32_t next_epoch(std::size_t cells) {
  if (scratch.mark.size() < cells) scratch.mark.assign(cells, 0);
  if (++scratch.epoch == 0) {
    std::fill(scratch.mark.begin(), scratch.mark.end(), 0);
    scratch.epoch = 1;
  }
  return scratch.epoch;
}

int view_half_width(const PlannerView& v) {
  return static_cast<int>(std::floor(std::min(v.visibility_radius, 1e6)));
}

double weight(const PlannerView& v, const FeatureSettings& s, std::size_t i) {
  return s.weighted && !v.reward_weights.empty() ? v.reward_weights[i] : 1.0;
}

// Mass of the not-yet-marked cells of the visibility region at c; marks them if `take`.
// `from`, if given, is a cell whose whole square region is already marked: its cells are skipped
// without a look (a one-step move uncovers a strip of at most 4r + 1 cells).
double fresh_mass(const PlannerView& v, const FeatureSettings& s, std::span<const double> map,
                  Cell c, std::uint32_t epoch, bool take, const Cell* from = nullptr) {
  double sum = 0.0;
  if (v.visibility_shape == VisibilityShape::kSquare) {
    const int r = view_half_width(v);
    const int x0 = std::max(1, c.x - r), x1 = std::min(v.width, c.x + r);
    const int y0 = std::max(1, c.y - r), y1 = std::min(v.height, c.y + r);
    const double* m = map.data();
    const double* w = s.weighted && !v.reward_weights.empty() ? v.reward_weights.data() : nullptr;
    std::uint32_t* mark = scratch.mark.data();
    // Cells [a, b] of row y, in order (the same order as a plain scan: the same sums).
    auto run = [&](int y, int a, int b) {
      const std::size_t row = static_cast<std::size_t>(y - 1) * static_cast<std::size_t>(v.width);
      for (int x = a; x <= b; ++x) {
        const std::size_t i = row + static_cast<std::size_t>(x - 1);
        if (mark[i] == epoch) continue;
        sum += w ? m[i] * w[i] : m[i];
        if (take) mark[i] = epoch;
      }
    };
    for (int y = y0; y <= y1; ++y) {
      if (from && std::abs(y - from->y) <= r) {
        // inside the marked square's rows: only the columns left and right of it
        run(y, x0, std::min(x1, from->x - r - 1));
        run(y, std::max(x0, from->x + r + 1), x1);
      } else {
        run(y, x0, x1);
      }
    }
    return sum;
  }
  const int r = static_cast<int>(std::ceil(std::min(v.visibility_radius, 1e6)));
  for (int y = std::max(1, c.y - r); y <= std::min(v.height, c.y + r); ++y)
    for (int x = std::max(1, c.x - r); x <= std::min(v.width, c.x + r); ++x) {
      if (!visible_from(v, c, {x, y})) continue;
      const std::size_t i = index_of(v, {x, y});
      if (scratch.mark[i] == epoch) continue;
      sum += map[i] * weight(v, s, i);
      if (take) scratch.mark[i] = epoch;
    }
  return sum;
}

// f2: newly seen mass along the frontier-greedy path, tau = 0..T, weighted gamma2^tau.
double frontier_value(const PlannerView& v, const FeatureSettings& s, Forecast& fc, Cell next) {
  const std::uint32_t epoch = next_epoch(v.belief.size());
  Cell at = next;
  double sum = 0.0, g = 1.0;
  Cell prev{};
  bool has_prev = false;
  for (int tau = 0;; ++tau) {
    sum += g * fresh_mass(v, s, fc.at(tau), at, epoch, true, has_prev ? &prev : nullptr);
    if (tau >= s.horizon) break;
    g *= s.gamma2;
    const std::span<const double> ahead = fc.at(tau + 1);
    // STAY uncovers nothing (mass exactly 0) and wins ties, so it is the starting best.
    Cell best = at;
    double best_mass = 0.0;
    for (int a = 1; a < kActionCount; ++a) {
      const Cell c = step(at, static_cast<Action>(a));
      if (!inside(v, c)) continue;
      const double m = fresh_mass(v, s, ahead, c, epoch, false, &at);
      if (m > best_mass) {
        best_mass = m;
        best = c;
      }
    }
    prev = at;
    has_prev = true;
    at = best;
  }
  return sum;
}

// f3 over R(from, a): the cells c != from with -45 < angle(c - from, heading) <= 45 degrees,
// measured clockwise on the map (so each diagonal or axis ray belongs to exactly two regions,
// its own heading's and the one 45 degrees counter-clockwise of it).
// Narrows [lo, hi] to the integers v with a v + b >= 0.
void clip(int a, int b, int& lo, int& hi) {
  if (a > 0) {
    const int m = -b;  // v >= ceil(m / a)
    lo = std::max(lo, m >= 0 ? (m + a - 1) / a : -((-m) / a));
  } else if (a < 0) {
    const int m = b, d = -a;  // v <= floor(m / d)
    hi = std::min(hi, m >= 0 ? m / d : -((-m + d - 1) / d));
  } else if (b < 0) {
    hi = lo - 1;
  }
}

double quadrant_value(const PlannerView& v, const FeatureSettings& s, Cell from, int a, Cell next) {
  const Cell h = offset(static_cast<Action>(a));
  const int hx = h.x, hy = h.y;
  const std::size_t bins = static_cast<std::size_t>(std::max(v.width, v.height)) + 2;
  if (scratch.mass.size() < bins) {
    scratch.mass.assign(bins, 0.0);
    scratch.count.assign(bins, 0);
  }
  std::fill_n(scratch.mass.begin(), bins, 0.0);
  std::fill_n(scratch.count.begin(), bins, 0);
  // Per row, the region is an interval of x: with v = c - from, dot = h.v > 0, cross + dot > 0
  // and dot - cross >= 0 are each linear in v.x (cross = hx vy - hy vx > 0 is clockwise of the
  // heading, y growing south).
  for (int y = 1; y <= v.height; ++y) {
    const int vy = y - from.y;
    int lo = 1 - from.x, hi = v.width - from.x;
    clip(hx, hy * vy - 1, lo, hi);
    clip(hx - hy, (hx + hy) * vy - 1, lo, hi);
    clip(hx + hy, (hy - hx) * vy, lo, hi);
    const std::size_t row = static_cast<std::size_t>(y - 1) * static_cast<std::size_t>(v.width);
    const int dy = std::abs(y - next.y);
    for (int vx = lo; vx <= hi; ++vx) {
      const int x = from.x + vx;
      const auto d = static_cast<std::size_t>(std::max(dy, std::abs(x - next.x)));
      const std::size_t i = row + static_cast<std::size_t>(x - 1);
      scratch.mass[d] += v.belief[i] * weight(v, s, i);
      ++scratch.count[d];
    }
  }
  double sum = 0.0, g = 1.0;
  for (std::size_t d = 0; d < bins; ++d, g *= s.gamma3)
    if (scratch.count[d] > 0) sum += g / scratch.count[d] * scratch.mass[d];
  return sum;
}

}  // namespace

std::array<Features, kActionCount> features(const PlannerView& v, const FeatureSettings& s) {
  validate(v);
  require(s.horizon >= 0 && s.horizon <= 1000, "features: T must be in 0..1000");
  require(s.gamma2 >= 0.0 && s.gamma2 <= 1.0 && s.gamma3 >= 0.0 && s.gamma3 <= 1.0,
          "features: gamma2 and gamma3 must be in [0, 1]");
  require(v.width == v.height || v.forecast == nullptr, "features: a forecast needs a square grid");
  Forecast* fc = v.forecast;
  if (fc == nullptr) {
    require(v.width == v.height, "features: the grid must be square");
    scratch.own.reset(v.width, v.evader_stay, v.belief);
    fc = &scratch.own;
  }
  std::array<Features, kActionCount> out{};
  const Cell me = v.pursuers[static_cast<std::size_t>(v.acting_pursuer)];
  for (int a = 0; a < kActionCount; ++a) {
    const Cell next = step(me, static_cast<Action>(a));
    if (!inside(v, next)) continue;
    Features& f = out[static_cast<std::size_t>(a)];
    f.offered = true;
    double spread = 0.0;
    for (std::size_t i = 0; i < v.pursuers.size(); ++i)
      if (static_cast<int>(i) != v.acting_pursuer) spread += chebyshev(next, v.pursuers[i]);
    f.f1 = std::log(std::max(spread + s.alpha1 + 1.0, std::numeric_limits<double>::min()));
    f.f2 = frontier_value(v, s, *fc, next);
    f.f3 = a == 0 ? 0.0 : quadrant_value(v, s, me, a, next);
  }
  return out;
}

double phi(const Features& f, const Theta& t) {
  const double v2 = t.gamma2 < 1.0 ? f.f2 / (1.0 - t.gamma2) : f.f2;
  const double v3 = t.gamma3 < 1.0 ? f.f3 / (1.0 - t.gamma3) : f.f3;
  return t.alpha2 * f.f1 + t.alpha3 * v2 + t.alpha4 * std::sqrt(v2) + t.alpha5 * v3 +
         t.alpha6 * std::sqrt(v3);
}

// ---------------------------------------------------------------------------------------------
// The game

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
