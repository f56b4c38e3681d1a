// The tracker benchmark's manoeuvres (reference trajectories flown from hover) and a closed-loop
// run of one on the vehicle host, with its tracking statistics. Used by `fms bench nmpc` and by
// the tracker's tests.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "host/host.h"
#include "sim/sim.h"
#include "tracker/tracker.h"

namespace fms::host {

using tracker::ReferencePoint;

struct Maneuver {
  std::string name;
  double duration_s = 10.0;
  std::function<ReferencePoint(double t_s)> reference;
  model::State start = model::State::Zero();
  sim::WindConfig wind;
};

// Manoeuvres of the benchmark (altitude 10 m, i.e. z = -10). Moving references start at rest
// and ease into their speed (phase rate reaches 63 % of nominal after ease_s), so that every
// manoeuvre starts from hover trim and the tracking error includes the whole transient.
Maneuver hover_in_gusts(const model::Params& p, double duration_s, double gust_stddev_mps);
// Hover in a steady wind blowing towards north at steady_mps, with gusts: the offset-free tracker's
// manoeuvre (issue 15: 10 m/s and 2 m/s).
Maneuver hover_in_wind(const model::Params& p, double duration_s, double steady_mps,
                       double gust_stddev_mps);
Maneuver hover_step(const model::Params& p, double duration_s, double step_m);
Maneuver circle(const model::Params& p, double duration_s, double radius_m, double speed_mps);
Maneuver figure_eight(const model::Params& p, double duration_s, double size_m, double speed_mps);

struct LoopResult {
  std::string name;
  int ticks = 0;
  double rms_m = 0.0;  // RMS over ticks of |p_true - p_ref|
  double max_err_m = 0.0;
  std::vector<double> solve_ms;
  std::vector<double> cpu_ms;
  std::vector<int> iterations;
  int deadline_misses = 0;
  int fallbacks = 0;         // kFallback
  int hover_fallbacks = 0;   // kHoverFallback
  bool inputs_valid = true;  // every input finite and inside the limits
  double final_err_m = 0.0;
  // Over the second half of the run: |mean(p_true - p_ref)| horizontally (the offset a steady
  // disturbance leaves; gusts average out) and the mean |heading error|.
  double steady_err_m = 0.0;
  double steady_heading_err_deg = 0.0;
};

// Flies one manoeuvre on a vehicle host (one vehicle tracking the manoeuvre's reference with the
// tracker `make_tracker` makes, the simulator at world.dt_s, the manoeuvre's wind) for
// round(duration / step) ticks. `observers` (telemetry, say) are attached to the host.
LoopResult fly_maneuver(const TrackerFactory& make_tracker, const Maneuver& m,
                        const sim::WorldConfig& world, std::vector<Observer*> observers = {});

// The reference over the tracker's horizon starting at t.
void reference_window(const Maneuver& m, double t_s, double step_s, int horizon,
                      std::vector<ReferencePoint>* out);

double median(std::vector<double> v);
double percentile(std::vector<double> v, double q);

}  // namespace fms::host
