#include "host/maneuvers.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace fms::host {

namespace {

constexpr double kAltitude = 10.0;
constexpr double kPi = std::numbers::pi;

// Phase of a reference that starts at rest and approaches the rate `rate` with time constant
// tau: theta(t) = rate (t - tau (1 - exp(-t / tau))).
double eased_phase(double t, double rate, double tau) {
  return rate * (t - tau * (1.0 - std::exp(-t / tau)));
}

model::State hover_at(const model::Params& p, double x, double y, double psi) {
  model::State s = model::trim_hover(p, psi)->x;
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

Maneuver hover_in_wind(const model::Params& p, double duration_s, double steady_mps,
                       double gust_stddev_mps) {
  Maneuver m;
  m.name = "hover_wind";
  m.duration_s = duration_s;
  m.reference = [](double) { return ReferencePoint{0.0, 0.0, -kAltitude, 0.0}; };
  m.start = hover_at(p, 0.0, 0.0, 0.0);
  m.wind.steady_ned = {steady_mps, 0.0, 0.0};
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

namespace {

// Collects the manoeuvre's statistics from the host's ticks.
class LoopStats : public Observer {
 public:
  LoopStats(LoopResult* r, const model::Params& p) : r_(r), p_(p) {}
  void on_tick(const TickSample& s) override {
    const model::Input& u = *s.input;
    const bool valid = model::all_finite(u) && (u.array() >= p_.input_min.array()).all() &&
                       (u.array() <= p_.input_max.array()).all();
    r_->inputs_valid = r_->inputs_valid && valid;
    const Eigen::Vector3d err = model::position_ned(*s.truth) -
                                Eigen::Vector3d(s.reference->x, s.reference->y, s.reference->z);
    const double e = model::all_finite(*s.truth) ? err.norm() : 1e9;
    sum2_ += e * e;
    r_->max_err_m = std::max(r_->max_err_m, e);
    r_->final_err_m = e;
    const tracker::TrackerStats& st = s.output->stats;
    r_->solve_ms.push_back(st.solve_ms);
    r_->cpu_ms.push_back(st.cpu_ms);
    r_->iterations.push_back(st.iterations);
    r_->deadline_misses += st.deadline_missed;
    r_->fallbacks += st.status == tracker::SolveStatus::kFallback;
    r_->hover_fallbacks += st.status == tracker::SolveStatus::kHoverFallback;
    if (r_->ticks >= settle_from_ && model::all_finite(*s.truth)) {
      steady_sum_ += err.head<2>();
      heading_sum_ += std::fabs(model::wrap_angle((*s.truth)[model::kPsi] - s.reference->psi));
      ++steady_n_;
    }
    ++r_->ticks;
  }
  double sum2() const { return sum2_; }
  void settle_from(int tick) { settle_from_ = tick; }
  void finish() const {
    if (steady_n_ == 0) return;
    r_->steady_err_m = (steady_sum_ / steady_n_).norm();
    r_->steady_heading_err_deg = heading_sum_ / steady_n_ * 180.0 / kPi;
  }

 private:
  LoopResult* r_;
  const model::Params& p_;
  double sum2_ = 0.0;
  int settle_from_ = 0;
  Eigen::Vector2d steady_sum_ = Eigen::Vector2d::Zero();
  double heading_sum_ = 0.0;
  int steady_n_ = 0;
};

}  // namespace

LoopResult fly_maneuver(const TrackerFactory& make_tracker, const Maneuver& m,
                        const sim::WorldConfig& world, std::vector<Observer*> observers) {
  HostConfig hc;
  hc.world = world;
  hc.world.wind = m.wind;
  hc.make_tracker = make_tracker;
  VehicleHost host(hc);
  VehicleSpec spec;
  spec.name = m.name;
  spec.reference = m.reference;
  spec.initial = m.start;
  host.add_vehicle(std::move(spec)).value();  // one vehicle, its start given: it cannot fail

  LoopResult r;
  r.name = m.name;
  LoopStats stats(&r, hc.world.params);
  for (Observer* o : observers) host.add_observer(o);
  host.add_observer(&stats);
  // The first tick makes the tracker, whose step fixes the tick count.
  host.step();
  const int ticks = static_cast<int>(std::lround(m.duration_s / host.step_s()));
  stats.settle_from(ticks / 2);
  for (int i = 1; i < ticks; ++i) host.step();
  r.rms_m = r.ticks > 0 ? std::sqrt(stats.sum2() / r.ticks) : 0.0;
  stats.finish();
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

}  // namespace fms::host
