// DualProblem: what every dual solver in moeps minimises.
//
// The solver layer knows nothing about distributions. A DualProblem is a smooth convex function of a few
// multipliers (the KL multiplier eta, the entropy multiplier omega, ...) on a box, whose evaluation may fail
// when a point lies outside the function's domain (eta <= 0, a precision eta*Lambda + A that is not
// positive definite). Returning false there is the contract: the backends back off; nobody sees NaN.
#pragma once

#include <limits>
#include <string>
#include <vector>

namespace moeps {

class DualProblem {
 public:
  virtual ~DualProblem() = default;

  // Number of variables (1 or 2 for the moeps steps).
  virtual int NumVariables() const = 0;

  // Evaluates the function at x[0..n). gradient may be null. Returns false if x is outside the domain;
  // value and gradient are then unspecified and must not be used.
  virtual bool Evaluate(const double* x, double* value, double* gradient) const = 0;

  // Box bounds; the default is [0, +inf) for every variable (Lagrange multipliers of inequality constraints).
  virtual void Bounds(double* lower, double* upper) const;

  // A point to start from (warm start); the default is 1 for every variable.
  virtual void InitialPoint(double* x) const;

  // Optional exact second derivative d^2 f / d x_i^2 at x (the safeguarded Newton solver uses it, others
  // ignore it). Returns false if not provided or if x is outside the domain.
  virtual bool SecondDerivative(const double* x, int i, double* d2) const { return false; }

  // Optional exact Hessian (n x n, row-major) at x. The exact solver uses it for the outer Newton step on a
  // second multiplier. Returns false if not provided or if x is outside the domain.
  virtual bool Hessian(const double* x, double* hessian) const { return false; }

  // The natural size of |df/dx_i| at which x_i counts as converged when multiplied by the solver's
  // gradient_tolerance (for the KL multiplier: epsilon, since df/deta = epsilon - KL). Default 1.
  virtual double GradientScale(int i) const { return 1.0; }

  // Optional structure hint for the exact solver. If df/dx_i = bound - m(x) with m(x) > 0 decreasing in x_i
  // (a divergence bound: bound = epsilon, m = KL(q_x || q_old)), return true and the bound. Newton then works
  // on log m - log bound against log x_i, which is close to linear (KL ~ 1/eta^2 for large eta).
  virtual bool DivergenceBound(int i, double* bound) const { return false; }

  // Optional names of the variables, used in reports ("eta", "omega").
  virtual std::string VariableName(int i) const { return "x" + std::to_string(i); }
};

// Compares a problem's analytic gradient with central finite differences (Ceres' GradientChecker idea).
struct GradientCheckResult {
  bool evaluated = false;           // false if x or a probe point was outside the domain
  double max_relative_error = 0.0;  // max_i |g_i - fd_i| / max(|g_i|, |fd_i|, floor)
  std::vector<double> analytic;
  std::vector<double> finite_difference;
};

// Relative step h_i = relative_step * max(|x_i|, 1e-3). `floor` guards the relative error near zero gradients.
GradientCheckResult CheckGradient(const DualProblem& problem, const std::vector<double>& x, double relative_step = 1e-6,
                                  double floor = 1e-10);

}  // namespace moeps
