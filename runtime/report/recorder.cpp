#include <algorithm>
#include <cmath>

#include "report/report.h"

#include "compiler/compiler.h"

namespace fms::report {

namespace {

// Log-spaced bins: bin b holds [kLow * kRatio^b, kLow * kRatio^(b+1)); bin 0 also holds
// everything below kLow.
constexpr double kLow = 1e-4;
constexpr double kRatio = 1.01;
constexpr std::size_t kBins = 2500;  // up to kLow * 1.01^2500, about 6.6e6

std::size_t bin_of(double v) {
  if (!(v > kLow)) return 0;
  const double b = std::floor(std::log(v / kLow) / std::log(kRatio));
  return std::min(kBins - 1, static_cast<std::size_t>(b));
}

double bin_value(std::size_t b) {
  return kLow * std::pow(kRatio, static_cast<double>(b) + 0.5);
}

}  // namespace

void Quantiles::add(double v) {
  if (!std::isfinite(v)) return;
  ++count_;
  max_ = std::max(max_, v);
  if (bins_.empty()) {
    exact_.push_back(v);
    if (exact_.size() > kExactSamples) fold();
    return;
  }
  ++bins_[bin_of(v)];
}

void Quantiles::fold() {
  bins_.assign(kBins, 0);
  for (double v : exact_) ++bins_[bin_of(v)];
  exact_.clear();
  exact_.shrink_to_fit();
}

double Quantiles::quantile(double q) const {
  if (count_ == 0) return 0;
  // Nearest rank: the smallest value with at least q of the samples at or below it.
  const auto rank = static_cast<std::size_t>(
      std::clamp(std::ceil(q * static_cast<double>(count_)), 1.0, static_cast<double>(count_)));
  if (bins_.empty()) {
    std::vector<double> v = exact_;
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(rank - 1), v.end());
    return v[rank - 1];
  }
  std::size_t seen = 0;
  for (std::size_t b = 0; b < bins_.size(); ++b) {
    seen += bins_[b];
    if (seen >= rank) return std::min(bin_value(b), max_);
  }
  return max_;
}

VehicleRecord& FlightRecorder::record(std::size_t vehicle) {
  if (vehicle >= vehicles_.size()) vehicles_.resize(vehicle + 1);
  return vehicles_[vehicle];
}

void FlightRecorder::clear(std::size_t vehicle) {
  if (vehicle >= vehicles_.size()) return;
  VehicleRecord fresh;
  fresh.name = vehicles_[vehicle].name;
  vehicles_[vehicle] = std::move(fresh);
}

void FlightRecorder::on_event(const host::VehicleHost& host, std::size_t vehicle,
                              const vm::Event& e) {
  record_event(vehicle, host.name(vehicle), e,
               e.kind == vm::EventKind::kFailsafe ? model::position_ned(host.true_state(vehicle))
                                                  : Eigen::Vector3d::Zero());
}

void FlightRecorder::record_event(std::size_t vehicle, const std::string& name, const vm::Event& e,
                                  const Eigen::Vector3d& at) {
  using vm::EventKind;
  VehicleRecord& v = record(vehicle);
  if (v.name.empty()) v.name = name;
  switch (e.kind) {
    case EventKind::kModeStarted:
      if (v.modes.size() == kMaxModes) {
        v.modes.pop_front();
        ++v.modes_dropped;
      }
      v.modes.push_back({e.line, e.command, e.source, e.t, -1, "running", 0, e.goal});
      break;
    case EventKind::kModeFinished:
    case EventKind::kModeFailed:
    case EventKind::kModeTimedOut:
    case EventKind::kModePreempted:
      if (!v.modes.empty()) {
        ModeRecord& m = v.modes.back();
        m.t_end = e.t;
        m.status = vm::to_string(e.kind);
        m.max_err_m = e.max_err_m;
      }
      break;
    case EventKind::kFailsafe:
      v.failsafe = e.message;
      v.failsafe_t_s = e.t;
      v.failsafe_at = at;
      v.failsafe_line = e.line;
      break;
    default:
      break;
  }
}

void FlightRecorder::on_tick(const host::TickSample& s) {
  VehicleRecord& v = record(s.vehicle);
  record_track(s.vehicle, s.t_s, model::position_ned(*s.truth),
               Eigen::Vector3d(s.reference->x, s.reference->y, s.reference->z),
               (*s.truth)[model::kPsi]);
  const tracker::TrackerStats& st = s.output->stats;
  v.solve_ms.add(st.solve_ms);
  v.fallbacks += st.status != tracker::SolveStatus::kSolved;
  v.deadline_misses += st.deadline_missed;
  // Reference vehicles have no sequencer and report no time for it.
  if (s.sequencer_us > 0) sequencer_us_.add(s.sequencer_us);
}

void FlightRecorder::record_track(std::size_t vehicle, double t, const Eigen::Vector3d& flown,
                                  const Eigen::Vector3d& reference, double psi) {
  VehicleRecord& v = record(vehicle);
  if (v.ticks++ % v.track_stride != 0) return;
  // Full: keep every other point and record half as often from now on.
  if (v.track.size() == kMaxTrack) {
    for (std::size_t k = 0; k < kMaxTrack / 2; ++k) v.track[k] = v.track[2 * k];
    v.track.resize(kMaxTrack / 2);
    v.track_stride *= 2;
  }
  v.track.push_back({t, flown, reference, psi});
}

void FlightRecorder::after_tick(const host::VehicleHost& host) {
  const std::size_t n = std::min(vehicles_.size(), host.vehicle_count());
  for (std::size_t i = 0; i < n; ++i) {
    if (vehicles_[i].name.empty()) vehicles_[i].name = host.name(i);
    for (std::size_t j = i + 1; j < n; ++j) {
      const double d =
          (model::position_ned(host.true_state(i)) - model::position_ned(host.true_state(j)))
              .norm();
      min_separation_m_ = std::min(min_separation_m_, d);
    }
  }
}

namespace {

// "line 7", "item 2" (an imported mission's line table holds its items), "fragment 1 at t=30 s,
// line 1" (another program than the vehicle's mission): compiler::line_label.
std::string label(const host::VehicleHost& host, std::size_t vehicle, const vm::Event& e) {
  return compiler::line_label(e.source, e.line, host.name(vehicle));
}

}  // namespace

void EventPrinter::on_event(const host::VehicleHost& host, std::size_t vehicle,
                            const vm::Event& e) {
  using vm::EventKind;
  if (vehicle >= mode_start_.size()) mode_start_.resize(vehicle + 1, 0.0);
  const std::string who = many_ ? "[" + std::to_string(vehicle) + "] " : "";
  switch (e.kind) {
    case EventKind::kModeStarted:
      mode_start_[vehicle] = e.t;
      if (modes_) {
        std::fprintf(out_, "%s%7.2f s  %-8s %-10s started\n", who.c_str(), e.t,
                     label(host, vehicle, e).c_str(), e.command.c_str());
      }
      break;
    case EventKind::kModeFinished:
    case EventKind::kModeFailed:
    case EventKind::kModeTimedOut:
    case EventKind::kModePreempted:
      if (modes_) {
        std::fprintf(out_, "%s%7.2f s  %-8s %-10s %-8s after %.2f s, max error %.2f m\n",
                     who.c_str(), e.t, label(host, vehicle, e).c_str(), e.command.c_str(),
                     vm::to_string(e.kind), e.t - mode_start_[vehicle], e.max_err_m);
      }
      break;
    case EventKind::kFailsafe:
      if (failsafes_) {
        std::fprintf(err_, "%s%s: %s: failsafe: %s\n", who.c_str(), host.name(vehicle).c_str(),
                     label(host, vehicle, e).c_str(), e.message.c_str());
      }
      break;
    case EventKind::kPaused:
    case EventKind::kResumed:
    case EventKind::kAborted:
    case EventKind::kCommandsQueued:
      if (modes_) {
        std::fprintf(out_, "%s%7.2f s  %s%s%s\n", who.c_str(), e.t, vm::to_string(e.kind),
                     e.message.empty() ? "" : " ", e.message.c_str());
      }
      break;
    case EventKind::kMissionComplete:
      break;
  }
}

}  // namespace fms::report
