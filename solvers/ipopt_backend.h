// Ipopt backend for DualSolver (no Ipopt header here). A TNLP adapter with bound constraints only, a
// limited-memory quasi-Newton Hessian, and exceptions from Evaluate() caught in the callbacks, the solve
// stopped (intermediate_callback returns false) and the exception rethrown after Ipopt returns. Points
// outside the domain are reported to Ipopt as evaluation failures, which makes it shorten the step.
#pragma once

#include <memory>

#include "moeps/solvers/solver.h"

namespace moeps {

// Throws std::invalid_argument if this build has no Ipopt (MOEPS_WITH_IPOPT=OFF).
std::unique_ptr<DualSolver> MakeIpoptSolver();

}  // namespace moeps
