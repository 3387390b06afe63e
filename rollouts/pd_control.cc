#include "moeps/rollouts/pd_control.h"

#include <cmath>
#include <stdexcept>

#include "moeps/common/check.h"
#include "moeps/common/numbers.h"

namespace moeps {

bool PdOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& field, const std::string& value, const std::string& rule) {
    if (why) *why = FieldMessage(field, value, rule);
    return false;
  };
  const Eigen::Index n = kp.size();
  if (n < 1) return fail("kp.size()", std::to_string(n), "must be >= 1 (one gain per joint)");
  if (kd.size() != n)
    return fail("kd.size()", std::to_string(kd.size()), "must equal kp.size() = " + std::to_string(n));
  if (tau_lower.size() != n)
    return fail("tau_lower.size()", std::to_string(tau_lower.size()), "must equal kp.size() = " + std::to_string(n));
  if (tau_upper.size() != n)
    return fail("tau_upper.size()", std::to_string(tau_upper.size()), "must equal kp.size() = " + std::to_string(n));
  for (Eigen::Index j = 0; j < n; ++j) {
    const std::string i = "(" + std::to_string(j) + ")";
    if (!(std::isfinite(kp[j]) && kp[j] >= 0)) return fail("kp" + i, FormatDouble(kp[j]), "must be finite and >= 0");
    if (!(std::isfinite(kd[j]) && kd[j] >= 0)) return fail("kd" + i, FormatDouble(kd[j]), "must be finite and >= 0");
    if (std::isnan(tau_lower[j]) || std::isnan(tau_upper[j]) || !(tau_lower[j] <= tau_upper[j]))
      return fail("tau_lower" + i, FormatDouble(tau_lower[j]),
                  "must be <= tau_upper" + i + " = " + FormatDouble(tau_upper[j]) + " (no NaN)");
  }
  if (why) why->clear();
  return true;
}

PdController::PdController(PdOptions options) : options_(std::move(options)) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument("PdOptions: " + why);
}

void PdController::CheckSize(Eigen::Index size, const std::string& field) const {
  MOEPS_REQUIRE(size == num_joints(), field + ".size()", size,
                "must equal the controller's number of joints " + std::to_string(num_joints()));
}

}  // namespace moeps
