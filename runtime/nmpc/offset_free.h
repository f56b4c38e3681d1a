// Offset-free tracking as a Tracker: the estimator between the measured state and the NMPC.
// Each step() corrects the estimate with the measurement (predicting with the input this
// tracker returned last, which the loop has applied since), hands the estimated wind to the
// NMPC's prediction and tracks from the estimated state. Any loop that holds a Tracker flies
// it unchanged; docs/nmpc.md ("Offset-free tracking") has the formulation.
#pragma once

#include <span>

#include "nmpc/estimator.h"
#include "nmpc/nmpc.h"

namespace fms::estimate {

class OffsetFreeTracker final : public nmpc::Tracker {
 public:
  OffsetFreeTracker(const nmpc::NmpcConfig& nmpc_config, const EstimatorConfig& estimator_config);

  double step_s() const override { return nmpc_.step_s(); }
  int horizon() const override { return nmpc_.horizon(); }
  void reset(const model::State& x) override;
  // On the ground the estimator is re-anchored at the measurement each step and its wind
  // estimate held: the ground's reaction would otherwise be read as wind.
  void set_on_ground(bool on_ground) override { on_ground_ = on_ground; }
  nmpc::TrackerOutput step(const model::State& measured,
                           std::span<const nmpc::ReferencePoint> reference,
                           std::span<const nmpc::NeighbourPrediction> neighbours) override;
  tracker::SeparationTerm separation() const override { return nmpc_.separation(); }

  const Estimator& estimator() const { return estimator_; }
  nmpc::NmpcTracker& nmpc() { return nmpc_; }

 private:
  nmpc::NmpcTracker nmpc_;
  Estimator estimator_;
  model::Input last_input_ = model::Input::Zero();
  bool started_ = false;
  bool on_ground_ = false;
};

}  // namespace fms::estimate
