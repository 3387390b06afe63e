// The exact dual solver for duals with one multiplier (eta), optionally with a second one (omega) that is
// handled by an active set: omega = lower bound is tried first (the entropy bound inactive), and only if
// df/domega < 0 there is an outer safeguarded secant run on df/domega, each of its points an inner 1-D solve.
//
// The 1-D solve is a safeguarded Newton iteration on df/dx_0 = 0 in s = log(x_0 - lower): with the problem's
// DivergenceBound() hint it runs on log KL - log epsilon (nearly linear in s), else on df/dx_0 itself; a
// bracket [s_lo, s_hi] with df/dx_0 < 0 < df/dx_0 is kept, and any Newton step that leaves it, or lands
// outside the domain, is replaced by a bisection. Needs SecondDerivative(x, 0) for Newton steps (secant
// steps otherwise, each inside a bracket a bisection unless it is below half the step before the last).
#pragma once

#include <memory>

#include "moeps/solvers/solver.h"

namespace moeps {

std::unique_ptr<DualSolver> MakeExactNewtonSolver();

}  // namespace moeps
