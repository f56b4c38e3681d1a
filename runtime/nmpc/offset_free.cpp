#include "nmpc/offset_free.h"

#include <stdexcept>

namespace fms::estimate {

namespace {
EstimatorConfig matched(const nmpc::NmpcConfig& n, EstimatorConfig e) {
  // One model and one step for both: the estimator predicts over exactly one control step.
  e.step_s = n.step_s;
  e.params = n.params;
  return e;
}
}  // namespace

OffsetFreeTracker::OffsetFreeTracker(const nmpc::NmpcConfig& nmpc_config,
                                     const EstimatorConfig& estimator_config)
    : nmpc_(nmpc_config), estimator_(matched(nmpc_config, estimator_config)) {}

void OffsetFreeTracker::reset(const model::State& x) {
  nmpc_.reset(x);
  estimator_.reset(x);
  nmpc_.set_disturbance(Eigen::Vector3d::Zero());
  started_ = false;
}

nmpc::TrackerOutput OffsetFreeTracker::step(const model::State& measured,
                                            std::span<const nmpc::ReferencePoint> reference,
                                            std::span<const nmpc::NeighbourPrediction> neighbours) {
  if (!started_ || on_ground_) {
    // Start, or stand on the ground: the state is the measurement, the wind estimate is held.
    if (model::all_finite(measured)) estimator_.reset(measured, estimator_.wind_ned());
    started_ = true;
  } else {
    estimator_.update(last_input_, measured);
  }
  nmpc_.set_disturbance(estimator_.wind_ned());
  nmpc::TrackerOutput out = nmpc_.step(estimator_.state(), reference, neighbours);
  last_input_ = out.input;
  out.disturbance_estimated = true;
  out.disturbance_ned = estimator_.wind_ned();
  return out;
}

}  // namespace fms::estimate
