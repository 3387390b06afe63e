// The library's numerical checks (math.md Sec. 7), run by `moeps validate` and by the tests.
// Each check returns its measured value, the tolerance it must stay within, and whether it passed.
#pragma once

#include <string>
#include <vector>

namespace moeps::validation {

struct CheckResult {
  std::string name;
  double value = 0.0;      // the measured error (or the measured quantity, see name)
  double tolerance = 0.0;  // passed iff value <= tolerance
  bool passed = false;
  std::string detail;      // a human-readable note
};

// The core's checks: dual vs primal (MORE, contextual MORE; needs Ipopt — skipped with a note otherwise),
// backend agreement on (eta, omega), KL = epsilon at the optimum, analytic dual gradients vs finite
// differences, exact surrogate recovery (ridge and, if built, Ceres).
std::vector<CheckResult> RunCoreChecks();

}  // namespace moeps::validation
