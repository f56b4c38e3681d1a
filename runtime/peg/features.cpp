// The features f1 f2 f3 of eq. 6 and phi. The hot path reuses its buffers: nothing is
// allocated per call once the first has run.
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "peg/features.h"
#include "peg/filter.h"
#include "peg/require.h"

namespace fms::peg {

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
// its own heading's and the one 45 degrees counter-clockwise of it, and the regions of N, E,
// S, W, like those of NE, SE, SW, NW, share out the grid).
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
  // Bin d - near, near the distance from `next` to the grid (0 unless ctx.heading_mass is asked
  // about a cell off the grid): every cell of the grid is within max(width, height) - 1 of it.
  const int near = std::max(std::max({0, 1 - next.x, next.x - v.width}),
                            std::max({0, 1 - next.y, next.y - v.height}));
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
      const auto d = static_cast<std::size_t>(std::max(dy, std::abs(x - next.x)) - near);
      const std::size_t i = row + static_cast<std::size_t>(x - 1);
      scratch.mass[d] += v.belief[i] * weight(v, s, i);
      ++scratch.count[d];
    }
  }
  double sum = 0.0, g = near > 0 ? std::pow(s.gamma3, near) : 1.0;
  for (std::size_t d = 0; d < bins; ++d, g *= s.gamma3)
    if (scratch.count[d] > 0) sum += g / scratch.count[d] * scratch.mass[d];
  return sum;
}

}  // namespace

double heading_mass(const PlannerView& v, Cell from, Action a, double gamma) {
  require(gamma >= 0.0 && gamma <= 1.0, "heading_mass: gamma must be in [0, 1]");
  validate(v);
  if (a == Action::kStay) return 0.0;
  FeatureSettings s;
  s.gamma3 = gamma;
  return quadrant_value(v, s, from, static_cast<int>(a), move_clamped(v, from, a));
}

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

}  // namespace fms::peg
