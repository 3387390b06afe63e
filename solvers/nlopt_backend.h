// NLopt backend for DualSolver (no NLopt header here: the library is an implementation detail).
// Uses NLopt's C API so that exceptions from Evaluate() are caught at the callback, NLopt is force-stopped,
// and the exception is rethrown after nlopt_optimize returns. Points outside the domain are reported to
// NLopt as +HUGE_VAL, which its line searches treat as "step too long".
#pragma once

#include <memory>
#include <string>

#include "moeps/solvers/solver.h"

namespace moeps {

// Throws std::invalid_argument if this build has no NLopt (MOEPS_WITH_NLOPT=OFF).
std::unique_ptr<DualSolver> MakeNloptSolver();

// True if `name` (without "NLOPT_") is a gradient-based ("LD_") NLopt algorithm this build can run.
bool IsNloptAlgorithmName(const std::string& name);

}  // namespace moeps
