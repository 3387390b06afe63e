// Stub used when moeps is built with MOEPS_WITH_IPOPT=OFF.
#include "moeps/common/check.h"
#include "moeps/solvers/ipopt_backend.h"

namespace moeps {

std::unique_ptr<DualSolver> MakeIpoptSolver() {
  ThrowInvalid("solver.backend", "ipopt", "this build of moeps has no Ipopt (configure with MOEPS_WITH_IPOPT=ON)");
}

}  // namespace moeps
