// The tracking layer's interface: state + reference over the horizon -> input, predicted
// trajectory and solve statistics. The VM, the flight modes and the vehicle host see only this
// header, never Ipopt; the NMPC (runtime/nmpc) is one implementation, tests plug in others.
#pragma once

#include <span>
#include <vector>

#include <Eigen/Core>

#include "model/model.h"

namespace fms::tracker {

// Desired output y_d at one horizon step: NED metres, heading rad.
struct ReferencePoint {
  double x, y, z, psi;
};

// Another vehicle's predicted positions (NED), one per horizon step (k = 0..N).
struct NeighbourPrediction {
  std::vector<Eigen::Vector3d> positions;
};

enum class SolveStatus {
  kSolved,         // the optimiser's plan (converged, or its best iterate within the budget)
  kFallback,       // the solve failed or ran out of time: shifted previous plan used
  kHoverFallback,  // no plan at all: the LQR about hover holds the reference point
};

struct TrackerStats {
  double solve_ms = 0.0;  // wall time of step()
  int iterations = 0;     // optimiser iterations
  SolveStatus status = SolveStatus::kHoverFallback;
  bool deadline_missed = false;
  double cost = 0.0;       // J of the returned plan
  double cpu_ms = 0.0;     // CPU time of this thread in step(): insensitive to other load
  bool converged = false;  // Ipopt met its tolerance (false: stopped by the iteration budget)
};

struct TrackerOutput {
  model::Input input;                   // always finite and inside the input limits
  std::vector<model::State> predicted;  // x_0..x_N of the returned plan
  TrackerStats stats;
  // The disturbance the tracker estimated and flew against (wind, NED, m/s), if it estimates
  // one: the host's wind-limit failsafe watches it.
  bool disturbance_estimated = false;
  Eigen::Vector3d disturbance_ned = Eigen::Vector3d::Zero();
};

// How a tracker keeps its vehicle apart from the others' predictions (the NMPC's collision
// potential), in the terms the host's diagnostics use: a mode held off its goal by another
// vehicle within reach_m is said to be held by that vehicle's separation. All 0: no such term.
struct SeparationTerm {
  double keep_m = 0.0;   // the safety distance the term is tuned to keep
  double reach_m = 0.0;  // beyond this distance its push is negligible (under 1 % of its weight)
};

class Tracker {
 public:
  virtual ~Tracker() = default;
  virtual double step_s() const = 0;              // reference spacing (controller step), s
  virtual int horizon() const = 0;                // N; step() takes N+1 reference points
  virtual void reset(const model::State& x) = 0;  // forget warm starts
  // The host says, before each step, whether the vehicle stands on the ground: the ground's
  // reaction is then no disturbance to estimate (an estimator holds its estimate).
  virtual void set_on_ground(bool /*on_ground*/) {}
  virtual TrackerOutput step(const model::State& x, std::span<const ReferencePoint> reference,
                             std::span<const NeighbourPrediction> neighbours) = 0;
  // The tracker's separation term (default: none).
  virtual SeparationTerm separation() const { return {}; }
};

inline const char* to_string(SolveStatus s) {
  switch (s) {
    case SolveStatus::kSolved:
      return "solved";
    case SolveStatus::kFallback:
      return "fallback";
    case SolveStatus::kHoverFallback:
      return "hover_fallback";
  }
  return "?";
}

}  // namespace fms::tracker
