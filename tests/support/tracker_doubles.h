// Tracker doubles for tests and benchmarks that fly the vehicle host without the optimiser.
// Header only; include as "support/tracker_doubles.h" (tests/ is on the include path of every
// test, and bench/ adds it).
#pragma once

#include <functional>
#include <span>
#include <utility>

#include "model/model.h"
#include "tracker/tracker.h"

namespace fms::test {

// Holds the hover trim (at the heading it was last reset to) whatever the reference, and
// plans the trim state over its horizon: the vehicle stays where it is, a flight is
// deterministic and costs nothing to compute. A hook may decorate each output (statistics,
// a plan that encodes the tick) and see what the host handed in.
class TrimTracker : public tracker::Tracker {
 public:
  // tick: the number of steps before this one (0, 1, ...).
  using Hook = std::function<void(tracker::TrackerOutput& out, int tick,
                                  std::span<const tracker::ReferencePoint> reference,
                                  std::span<const tracker::NeighbourPrediction> neighbours)>;

  explicit TrimTracker(int horizon, Hook hook = {}) : horizon_(horizon), hook_(std::move(hook)) {
    TrimTracker::reset(model::trim_hover({}, 0.0)->x);
  }
  double step_s() const override { return 0.05; }
  int horizon() const override { return horizon_; }
  void reset(const model::State& x) override {
    const model::Trim trim = model::trim_hover({}, x[model::kPsi]).value();
    base_.stats = {};
    base_.input = trim.u;
    base_.predicted.assign(static_cast<std::size_t>(horizon_) + 1, trim.x);
    base_.stats.status = tracker::SolveStatus::kSolved;
  }
  tracker::TrackerOutput step(const model::State& /*x*/,
                              std::span<const tracker::ReferencePoint> reference,
                              std::span<const tracker::NeighbourPrediction> neighbours) override {
    if (!hook_) return base_;
    tracker::TrackerOutput out = base_;
    hook_(out, ticks_++, reference, neighbours);
    return out;
  }

 private:
  int horizon_;
  Hook hook_;
  int ticks_ = 0;
  tracker::TrackerOutput base_;
};

}  // namespace fms::test
