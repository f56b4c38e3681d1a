// What NmpcTracker keeps between steps, and the initial guesses its step and its derivative
// checks share. Private to fms_nmpc.
#pragma once

#include <memory>
#include <vector>

#include "nmpc/lqr.h"
#include "nmpc/nmpc.h"
#include "nmpc/tracking_nlp.h"

namespace fms::nmpc {

struct NmpcTracker::Impl {
  NmpcConfig cfg;
  Ipopt::SmartPtr<TrackingNlp> nlp;
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app;
  // The last returned plan, as NLP variables, and how many steps ago it was made.
  std::vector<double> plan;
  bool have_plan = false;
  int plan_age = 0;
  int solves = 0;
  bool optimized_once = false;
  // The fallback that flies when there is no plan at all.
  std::unique_ptr<HoverLqr> lqr;
};

// Fills `w` with the trajectory that holds the trim input from x (cold start).
void cold_guess(const Layout& lay, const State& x, const Input& u, const NmpcConfig& c,
                const Eigen::Vector3d& wind, std::vector<double>* w);

}  // namespace fms::nmpc
