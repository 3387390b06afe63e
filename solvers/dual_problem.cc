#include "moeps/solvers/dual_problem.h"

#include <algorithm>
#include <cmath>

#include "moeps/common/check.h"

namespace moeps {

void DualProblem::Bounds(double* lower, double* upper) const {
  for (int i = 0; i < NumVariables(); ++i) {
    lower[i] = 0.0;
    upper[i] = std::numeric_limits<double>::infinity();
  }
}

void DualProblem::InitialPoint(double* x) const {
  for (int i = 0; i < NumVariables(); ++i) x[i] = 1.0;
}

GradientCheckResult CheckGradient(const DualProblem& problem, const std::vector<double>& x, double relative_step,
                                  double floor) {
  const int n = problem.NumVariables();
  MOEPS_REQUIRE(static_cast<int>(x.size()) == n, "x.size()", x.size(), "must equal NumVariables()");
  MOEPS_REQUIRE(relative_step > 0 && std::isfinite(relative_step), "relative_step", relative_step,
                "must be positive and finite");
  GradientCheckResult r;
  r.analytic.assign(n, 0.0);
  r.finite_difference.assign(n, 0.0);
  double value = 0;
  if (!problem.Evaluate(x.data(), &value, r.analytic.data())) return r;
  std::vector<double> p = x;
  for (int i = 0; i < n; ++i) {
    const double h = relative_step * std::max(std::abs(x[i]), 1e-3);
    double fp = 0, fm = 0;
    p[i] = x[i] + h;
    const bool okp = problem.Evaluate(p.data(), &fp, nullptr);
    p[i] = x[i] - h;
    const bool okm = problem.Evaluate(p.data(), &fm, nullptr);
    p[i] = x[i];
    if (!okp || !okm) return r;
    r.finite_difference[i] = (fp - fm) / (2 * h);
    const double scale = std::max({std::abs(r.analytic[i]), std::abs(r.finite_difference[i]), floor});
    r.max_relative_error = std::max(r.max_relative_error, std::abs(r.analytic[i] - r.finite_difference[i]) / scale);
  }
  r.evaluated = true;
  return r;
}

}  // namespace moeps
