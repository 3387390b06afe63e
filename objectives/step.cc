#include "moeps/objectives/step.h"

#include <cmath>
#include <sstream>

#include "moeps/common/check.h"

namespace moeps {

bool StepOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!(epsilon > 0) || !std::isfinite(epsilon))
    return fail(FieldMessage("step.epsilon", epsilon, "must be positive and finite"));
  if (!(entropy_bonus >= 0) || !std::isfinite(entropy_bonus))
    return fail(FieldMessage("step.entropy_bonus", entropy_bonus, "must be >= 0 and finite"));
  if (entropy_bound.enabled) {
    if (!(entropy_bound.gamma >= 0 && entropy_bound.gamma <= 1))
      return fail(FieldMessage("step.entropy_bound.gamma", entropy_bound.gamma, "must be in [0, 1]"));
    if (!std::isfinite(entropy_bound.h0))
      return fail(FieldMessage("step.entropy_bound.h0", entropy_bound.h0, "must be finite"));
  }
  if (!(kl_slack >= 0) || !std::isfinite(kl_slack))
    return fail(FieldMessage("step.kl_slack", kl_slack, "must be >= 0 and finite"));
  return solver.IsValid(why);
}

std::string StepSummary::BriefReport() const {
  std::ostringstream os;
  os.precision(6);
  os << (accepted ? "accepted" : "REJECTED") << ": eta = " << eta << ", omega = " << omega << ", KL = " << kl << " / "
     << epsilon << ", H " << entropy_before << " -> " << entropy_after << ", " << solver.evaluations
     << " dual evaluations";
  if (!surrogate.fitter.empty()) os << ", " << surrogate.fitter << " R2 = " << surrogate.r_squared;
  if (!accepted) os << " (" << message << ")";
  return os.str();
}

}  // namespace moeps
