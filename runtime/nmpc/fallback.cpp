// NmpcTracker::step's fallbacks, when a control step made no new plan (the solve failed, was
// stopped at its deadline, or the measured state was not finite): the previous plan flown on
// closed loop while it lasts, then the LQR about hover (nmpc.h, docs/nmpc.md).
#include <limits>
#include <span>
#include <vector>

#include "nmpc/lqr.h"
#include "nmpc/nmpc.h"
#include "nmpc/tracker_impl.h"
#include "nmpc/tracking_nlp.h"

namespace fms::nmpc {

void NmpcTracker::fall_back(const State& x, bool measured_ok,
                            std::span<const ReferencePoint> reference, TrackerOutput& out) {
  Impl& m = *impl_;
  const NmpcConfig& c = m.cfg;
  TrackingNlp& nlp = *m.nlp;
  const Layout& lay = nlp.layout();
  const int n = c.horizon;
  if (m.have_plan && m.plan_age + 1 < n) {
    // Fallback: the previous plan, one step on, flown closed loop: its input for this step
    // plus the LQR's feedback on the state it predicted for now (never open loop).
    const State x_plan = nlp.state(m.plan.data(), 1);
    const Input u_plan = nlp.input(m.plan.data(), 1);
    std::vector<double>& w = nlp.guess();
    shifted(lay, m.plan, 1, measured_ok ? x : x_plan, c, nlp.wind(), &w);
    m.plan = w;
    ++m.plan_age;
    out.stats.status = SolveStatus::kFallback;
    out.stats.cost = nlp.cost(m.plan.data(), nullptr);
    fill_output(nlp, c, m.plan, out);
    out.input =
        measured_ok ? m.lqr->feedback(x, x_plan, u_plan) : model::clamp_input(u_plan, c.params);
  } else {
    m.have_plan = false;
    out.stats.status = SolveStatus::kHoverFallback;
    // No plan: the LQR about hover holds the current reference point (never open loop),
    // about the hover trim in the estimated wind once the NLP has one (set_problem ran).
    const ReferencePoint& r0 = reference.front();
    if (measured_ok && !nlp.wind().isZero()) {
      State hover = nlp.trim_state();
      hover[model::kX] = r0.x;
      hover[model::kY] = r0.y;
      hover[model::kZ] = r0.z;
      hover[model::kPsi] = r0.psi;
      out.input = m.lqr->feedback(x, hover, nlp.trim_input());
    } else {
      out.input = measured_ok ? m.lqr->input(x, Eigen::Vector4d(r0.x, r0.y, r0.z, r0.psi))
                              : model::clamp_input(nlp.trim_input(), c.params);
    }
    for (auto& s : out.predicted) s = measured_ok ? x : nlp.trim_state();
    out.stats.cost = std::numeric_limits<double>::quiet_NaN();
  }
}

}  // namespace fms::nmpc
