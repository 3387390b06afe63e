// The library's numerical checks (docs/formulas.md Sec. 7), run by `moeps validate` and by the tests.
// Each check returns its measured value, the tolerance it must stay within, and whether it passed.
#pragma once

#include <chrono>
#include <exception>
#include <string>
#include <vector>

namespace moeps::validation {

struct CheckResult {
  std::string name;
  double value = 0.0;      // the measured error (or the measured quantity, see name)
  double tolerance = 0.0;  // passed iff value <= tolerance
  bool passed = false;
  std::string detail;  // a human-readable note
};

// The core's checks: dual vs primal (MORE, contextual MORE; needs Ipopt — skipped with a note otherwise),
// backend agreement on (eta, omega), KL = epsilon at the optimum, analytic dual gradients vs finite
// differences, exact surrogate recovery (ridge and, if built, Ceres).
std::vector<CheckResult> RunCoreChecks();

// Runs one group of checks: an exception becomes a failed check named after the group (value inf, detail
// "threw: ..."), instead of ending the whole run; the group's wall time is appended to its last detail.
void AppendGroupTime(const std::string& group, double seconds, CheckResult* last);
CheckResult GroupFailure(const std::string& group, const std::string& what);
template <typename F>
void Guarded(const std::string& group, std::vector<CheckResult>* out, F&& f) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::size_t before = out->size();
  try {
    f();
    if (out->size() > before)
      AppendGroupTime(group, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(),
                      &out->back());
  } catch (const std::exception& e) {
    out->push_back(GroupFailure(group, e.what()));
  }
}

}  // namespace moeps::validation
