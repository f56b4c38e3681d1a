// The derivative checks of the NLP handed to Ipopt: Ipopt's own derivative checker, and the
// Gauss-Newton Hessian against finite differences of the cost's gradient (nmpc.h).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <string>

#include <unistd.h>

#include "nmpc/nmpc.h"
#include "nmpc/tracker_impl.h"
#include "nmpc/tracking_nlp.h"

namespace fms::nmpc {

namespace {

// The perturbed cold start both checks run at, so that neither is made at a special point.
void check_point(TrackingNlp& nlp, const NmpcConfig& c, const State& x,
                 std::span<const ReferencePoint> reference,
                 std::span<const NeighbourPrediction> neighbours) {
  if (static_cast<int>(reference.size()) != c.horizon + 1)
    throw std::invalid_argument("nmpc: derivative checks need horizon + 1 reference points");
  cold_guess(nlp.layout(), x, nlp.trim_input(), c, nlp.wind(), &nlp.guess());
  for (std::size_t i = 0; i < nlp.guess().size(); ++i)
    nlp.guess()[i] += 0.01 * std::sin(1.7 * static_cast<double>(i));
  nlp.set_problem(x, reference, neighbours);
}

}  // namespace

double NmpcTracker::cost_hessian_error(const State& x, std::span<const ReferencePoint> reference,
                                       std::span<const NeighbourPrediction> neighbours) {
  Impl& m = *impl_;
  TrackingNlp& nlp = *m.nlp;
  check_point(nlp, m.cfg, x, reference, neighbours);
  Index n = 0, mc = 0, nnz_j = 0, nnz_h = 0;
  Ipopt::TNLP::IndexStyleEnum style;
  nlp.get_nlp_info(n, mc, nnz_j, nnz_h, style);
  std::vector<Index> rows(nnz_h), cols(nnz_h);
  std::vector<double> vals(nnz_h), lambda(mc, 0.0);
  const std::vector<double> w = nlp.guess();
  nlp.eval_h(n, w.data(), true, 1.0, mc, lambda.data(), true, nnz_h, rows.data(), cols.data(),
             nullptr);
  nlp.eval_h(n, w.data(), true, 1.0, mc, lambda.data(), true, nnz_h, nullptr, nullptr, vals.data());
  Eigen::MatrixXd h = Eigen::MatrixXd::Zero(n, n);
  for (Index e = 0; e < nnz_h; ++e) {
    h(rows[e], cols[e]) += vals[e];
    if (rows[e] != cols[e]) h(cols[e], rows[e]) += vals[e];
  }
  double worst = 0.0;
  std::vector<double> wp = w, wm = w, gp(n), gm(n);
  for (Index i = 0; i < n; ++i) {
    const double step = 1e-6;
    wp[i] = w[i] + step;
    wm[i] = w[i] - step;
    nlp.eval_grad_f(n, wp.data(), true, gp.data());
    nlp.eval_grad_f(n, wm.data(), true, gm.data());
    wp[i] = wm[i] = w[i];
    for (Index r = 0; r < n; ++r)
      worst = std::max(worst, std::fabs((gp[r] - gm[r]) / (2 * step) - h(r, i)));
  }
  m.have_plan = false;
  return worst;
}

int NmpcTracker::derivative_test(const State& x, std::span<const ReferencePoint> reference,
                                 std::span<const NeighbourPrediction> neighbours) {
  Impl& m = *impl_;
  TrackingNlp& nlp = *m.nlp;
  check_point(nlp, m.cfg, x, reference, neighbours);
  nlp.start_clock(1e9, false);
  const std::string path = "/tmp/fms_nmpc_derivative_test_" + std::to_string(::getpid()) + ".txt";
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  Ipopt::OptionsList& o = *app->Options();
  o.SetIntegerValue("print_level", 0);
  o.SetStringValue("sb", "yes");
  o.SetStringValue("output_file", path);
  o.SetIntegerValue("file_print_level", 5);
  const bool second = m.cfg.hessian == HessianMode::kExact;
  o.SetStringValue("derivative_test", second ? "second-order" : "first-order");
  o.SetNumericValue("derivative_test_tol", 1e-4);
  o.SetNumericValue("derivative_test_perturbation", 1e-7);
  o.SetIntegerValue("max_iter", 0);
  o.SetStringValue("hessian_approximation", second ? "exact" : "limited-memory");
  app->Initialize();
  app->OptimizeTNLP(m.nlp);
  app = nullptr;  // closes the output file
  std::ifstream in(path);
  std::string line;
  int errors = -1;
  while (std::getline(in, line)) {
    if (line.find("No errors detected by derivative checker") != std::string::npos) errors = 0;
    const std::size_t at = line.find("Derivative checker detected");
    int count = 0;
    if (at != std::string::npos &&
        std::sscanf(line.c_str() + at + sizeof("Derivative checker detected") - 1, "%d", &count) ==
            1)
      errors = count;
  }
  std::remove(path.c_str());
  m.have_plan = false;
  return errors;
}

}  // namespace fms::nmpc
