// Stub of primal.h used when moeps is built with MOEPS_WITH_IPOPT=OFF: the primal solves need Ipopt.
#include "moeps/common/check.h"
#include "moeps/validation/primal.h"

namespace moeps::validation {

namespace {
[[noreturn]] void NoIpopt(const char* what) {
  ThrowInvalid("validation primal solve", what,
               "this build of moeps has no Ipopt (configure with MOEPS_WITH_IPOPT=ON to solve primals)");
}
}  // namespace

bool PrimalAvailable() { return false; }

MorePrimalResult SolveMorePrimal(const Gaussian&, const QuadraticModel&, const StepOptions&, const PrimalOptions&) {
  NoIpopt("SolveMorePrimal");
}

ContextualMorePrimalResult SolveContextualMorePrimal(const LinearGaussian&, const ContextualQuadraticModel&,
                                                     const Eigen::Ref<const Eigen::MatrixXd>&, const StepOptions&,
                                                     const PrimalOptions&) {
  NoIpopt("SolveContextualMorePrimal");
}

}  // namespace moeps::validation
