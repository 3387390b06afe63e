// Internal to the solver layer (solver.cc and the backends), not part of the API: the convergence measure
// that Solve() classifies by and that the backends stop on, written once so that "converged" means the
// same thing everywhere.
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include "moeps/solvers/dual_problem.h"

namespace moeps::internal {

// Max over i of |projected g_i| / GradientScale(i): a gradient that pushes a variable against the bound it
// sits on is projected away; a scale that is not positive counts as 1.
inline double ScaledProjectedGradient(const DualProblem& problem, const std::vector<double>& x,
                                      const std::vector<double>& g, const std::vector<double>& lower,
                                      const std::vector<double>& upper) {
  double spg = 0.0;
  for (size_t i = 0; i < x.size(); ++i) {
    double gi = g[i];
    if (x[i] <= lower[i] && gi > 0) gi = 0;
    if (x[i] >= upper[i] && gi < 0) gi = 0;
    const double scale = problem.GradientScale(static_cast<int>(i));
    spg = std::max(spg, std::abs(gi) / (scale > 0 ? scale : 1.0));
  }
  return spg;
}

}  // namespace moeps::internal
