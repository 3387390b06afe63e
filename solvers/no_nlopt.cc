// Stub used when moeps is built with MOEPS_WITH_NLOPT=OFF.
#include "moeps/common/check.h"
#include "moeps/solvers/nlopt_backend.h"

namespace moeps {

std::unique_ptr<DualSolver> MakeNloptSolver() {
  ThrowInvalid("solver.backend", "nlopt", "this build of moeps has no NLopt (configure with MOEPS_WITH_NLOPT=ON)");
}

bool IsNloptAlgorithmName(const std::string& name) { return false; }

}  // namespace moeps
