#include "nmpc/closed_loop.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace fms::nmpc {

namespace {

constexpr double kAltitude = 10.0;
constexpr double kPi = std::numbers::pi;

// Phase of a reference that starts at rest and approaches the rate `rate` with time constant
// tau: theta(t) = rate (t - tau (1 - exp(-t / tau))).
double eased_phase(double t, double rate, double tau) {
  return rate * (t - tau * (1.0 - std::exp(-t / tau)));
}

model::State hover_at(const model::Params& p, double x, double y, double psi) {
  model::State s = model::trim_hover(p, psi).x;
  s[model::kX] = x;
  s[model::kY] = y;
  s[model::kZ] = -kAltitude;
  return s;
}

}  // namespace

Maneuver hover_in_gusts(const model::Params& p, double duration_s, double gust_stddev_mps) {
  Maneuver m;
  m.name = "hover_gusts";
  m.duration_s = duration_s;
  m.reference = [](double) { return ReferencePoint{0.0, 0.0, -kAltitude, 0.0}; };
  m.start = hover_at(p, 0.0, 0.0, 0.0);
  m.wind.gust_stddev_mps = gust_stddev_mps;
  m.wind.gust_time_constant_s = 1.0;
  return m;
}

Maneuver hover_step(const model::Params& p, double duration_s, double step_m) {
  Maneuver m;
  m.name = "step_10m";
  m.duration_s = duration_s;
  m.reference = [step_m](double t) {
    return ReferencePoint{t >= 0.0 ? step_m : 0.0, 0.0, -kAltitude, 0.0};
  };
  m.start = hover_at(p, 0.0, 0.0, 0.0);
  return m;
}

Maneuver circle(const model::Params& p, double duration_s, double radius_m, double speed_mps) {
  Maneuver m;
  m.name = "circle";
  m.duration_s = duration_s;
  const double rate = speed_mps / radius_m;
  m.reference = [radius_m, rate](double t) {
    const double th = eased_phase(t, rate, 1.0);
    // Nose along the track: heading = phase + 90 deg for a counter-clockwise circle in x-y.
    return ReferencePoint{radius_m * std::cos(th), radius_m * std::sin(th), -kAltitude,
                          model::wrap_angle(th + kPi / 2)};
  };
  m.start = hover_at(p, radius_m, 0.0, kPi / 2);
  return m;
}

Maneuver figure_eight(const model::Params& p, double duration_s, double size_m, double speed_mps) {
  Maneuver m;
  m.name = "figure_eight";
  m.duration_s = duration_s;
  // x = a sin(th), y = (a/2) sin(2 th): the peak speed a * rate * sqrt(2) sits at the crossing.
  const double rate = speed_mps / (size_m * std::sqrt(2.0));
  m.reference = [size_m, rate](double t) {
    const double th = eased_phase(t, rate, 1.0);
    return ReferencePoint{size_m * std::sin(th), 0.5 * size_m * std::sin(2.0 * th), -kAltitude,
                          0.0};
  };
  m.start = hover_at(p, 0.0, 0.0, 0.0);
  return m;
}

void reference_window(const Maneuver& m, double t_s, double step_s, int horizon,
                      std::vector<ReferencePoint>* out) {
  out->resize(static_cast<std::size_t>(horizon) + 1);
  for (int k = 0; k <= horizon; ++k) (*out)[k] = m.reference(t_s + k * step_s);
}

LoopResult run_closed_loop(Tracker& tracker, const Maneuver& m, const sim::WorldConfig& world,
                           sim::TelemetryWriter* telemetry) {
  sim::WorldConfig wc = world;
  wc.wind = m.wind;
  sim::World w(wc);
  const model::Params& p = wc.params;
  w.add_vehicle(m.start, model::trim_hover(p, m.start[model::kPsi]).u);
  tracker.reset(m.start);

  LoopResult r;
  r.name = m.name;
  const double dt = tracker.step_s();
  const int ticks = static_cast<int>(std::lround(m.duration_s / dt));
  std::vector<ReferencePoint> ref;
  double sum2 = 0.0;
  for (int i = 0; i < ticks; ++i) {
    const double t = w.time_s();
    reference_window(m, t, dt, tracker.horizon(), &ref);
    const TrackerOutput out = tracker.step(w.observed_state(0), ref, {});
    const bool valid = model::all_finite(out.input) &&
                       (out.input.array() >= p.input_min.array()).all() &&
                       (out.input.array() <= p.input_max.array()).all();
    r.inputs_valid = r.inputs_valid && valid;
    w.set_input(0, out.input);

    const Eigen::Vector3d err =
        model::position_ned(w.true_state(0)) - Eigen::Vector3d(ref[0].x, ref[0].y, ref[0].z);
    const double e = model::all_finite(w.true_state(0)) ? err.norm() : 1e9;
    sum2 += e * e;
    r.max_err_m = std::max(r.max_err_m, e);
    r.final_err_m = e;
    r.solve_ms.push_back(out.stats.solve_ms);
    r.cpu_ms.push_back(out.stats.cpu_ms);
    r.iterations.push_back(out.stats.iterations);
    r.deadline_misses += out.stats.deadline_missed;
    r.fallbacks += out.stats.status == SolveStatus::kFallback;
    r.hover_fallbacks += out.stats.status == SolveStatus::kHoverFallback;
    if (telemetry) {
      sim::TelemetryRecord rec;
      rec.t_s = t;
      rec.x = w.true_state(0);
      rec.u = out.input;
      rec.reference << ref[0].x, ref[0].y, ref[0].z, ref[0].psi;
      rec.solve_ms = out.stats.solve_ms;
      rec.iterations = out.stats.iterations;
      rec.status = to_string(out.stats.status);
      telemetry->write(rec);
    }
    w.step(dt);
  }
  r.ticks = ticks;
  r.rms_m = ticks > 0 ? std::sqrt(sum2 / ticks) : 0.0;
  return r;
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  // Nearest-rank percentile: the smallest value with at least q of the samples at or below it.
  const double rank = std::ceil(q * static_cast<double>(v.size()));
  const std::size_t i =
      static_cast<std::size_t>(std::clamp(rank, 1.0, static_cast<double>(v.size()))) - 1;
  return v[i];
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace fms::nmpc
