// What NmpcTracker keeps between steps, and the plan helpers its step, its fallbacks and its
// derivative checks share. Private to fms_nmpc.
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
  bool same_structure = false;  // Ipopt told to keep its structures between solves
  // The fallback that flies when there is no plan at all.
  std::unique_ptr<HoverLqr> lqr;
};

// Fills `w` with the trajectory that holds the trim input from x (cold start).
void cold_guess(const Layout& lay, const State& x, const Input& u, const NmpcConfig& c,
                const Eigen::Vector3d& wind, std::vector<double>* w);

// Shifts a plan by `by` steps (repeating its last input), re-anchors x_0 at the measured state
// and moves the heading by whole turns so that the plan starts next to the measured heading.
void shifted(const Layout& lay, const std::vector<double>& plan, int by, const State& x,
             const NmpcConfig& c, const Eigen::Vector3d& wind, std::vector<double>* w);

// The output of a plan: its predicted states, and its first input within the limits.
void fill_output(const TrackingNlp& nlp, const NmpcConfig& c, const std::vector<double>& w,
                 TrackerOutput& out);

}  // namespace fms::nmpc
