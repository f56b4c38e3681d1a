// The exact Bayes filter of the evader map and the evader model's prediction. Hot paths
// (predict, update) reuse their buffers: nothing is allocated per step once the first has run.
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "peg/filter.h"
#include "peg/require.h"

namespace fms::peg {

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

void EvaderMap::assume_predicted(std::span<const double> predicted) {
  require(predicted.size() == predicted_.size(), "evader map: the map does not match the grid");
  std::copy(predicted.begin(), predicted.end(), predicted_.begin());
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

std::vector<double> region_prior(std::span<const double> belief, std::span<const int> owner,
                                 std::span<const double> p) {
  require(owner.size() == belief.size(), "region prior: the owners do not match the map");
  const int n = static_cast<int>(p.size());
  for (const int o : owner) require(o < n, "region prior: an owner names no region");
  const std::size_t cells = belief.size();
  double total = 0.0;
  for (double b : belief) {
    require(std::isfinite(b) && b >= 0.0, "region prior: the map must be finite and >= 0");
    total += b;
  }
  // Jeffrey's rule: region s gets probability p_s, the unclaimed rest gets 1 - sum p; inside
  // each part the current belief keeps its shape (uniform where it holds no mass).
  const int rest = n;
  std::vector<double> mass(static_cast<std::size_t>(n) + 1, 0.0), target(mass.size(), 0.0);
  std::vector<std::size_t> count(mass.size(), 0);
  double claimed = 0.0;
  for (int s = 0; s < n; ++s) {
    target[static_cast<std::size_t>(s)] = p[static_cast<std::size_t>(s)];
    claimed += p[static_cast<std::size_t>(s)];
  }
  require(!(claimed > 1.0 + 1e-9), "the probabilities sum to " + std::to_string(claimed) + " > 1");
  target[static_cast<std::size_t>(rest)] = std::max(0.0, 1.0 - claimed);
  for (std::size_t i = 0; i < cells; ++i) {
    const auto part = static_cast<std::size_t>(owner[i] < 0 ? rest : owner[i]);
    mass[part] += total > 0.0 ? belief[i] / total : 0.0;
    ++count[part];
  }
  for (int s = 0; s <= n; ++s) {
    const auto k = static_cast<std::size_t>(s);
    if (count[k] == 0 && target[k] > 1e-12)
      throw std::invalid_argument(
          s == rest ? "the entries cover the whole grid but their probabilities sum to " +
                          std::to_string(claimed) + ", not 1"
                    : "entry " + std::to_string(s + 1) + " lies outside the grid");
  }
  std::vector<double> out(cells, 0.0);
  double sum = 0.0;
  for (std::size_t i = 0; i < cells; ++i) {
    const auto part = static_cast<std::size_t>(owner[i] < 0 ? rest : owner[i]);
    const double b = total > 0.0 ? belief[i] / total : 0.0;
    out[i] = mass[part] > 0.0 ? target[part] * b / mass[part]
                              : target[part] / static_cast<double>(count[part]);
    sum += out[i];
  }
  for (double& v : out) v /= sum;
  return out;
}

}  // namespace fms::peg
