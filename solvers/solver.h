// Dual solvers: one Solve() in front of pluggable backends.
//
//   Backend            | what it is                                              | needs
//   kExactNewton       | safeguarded Newton/bisection on df/dx_0 = 0 (1-D); with | built in
//                      | a 2nd variable, an outer safeguarded secant on x_1 with  |
//                      | x_1 = lower bound tried first (active-set); with more   |
//                      | variables and an exact Hessian, projected Newton with   |
//                      | an Armijo backtracking line search                      |
//   kNlopt             | NLopt, LD_LBFGS by default, algorithm selectable        | MOEPS_WITH_NLOPT
//   kIpopt             | Ipopt interior point, limited-memory Hessian            | MOEPS_WITH_IPOPT
//
// Every backend reports through the same SolverSummary, and the final classification (converged /
// accepted-roundoff / failed) is made here from the projected gradient at the returned point, the same
// test for every backend, so "converged" means the same thing everywhere. Exceptions thrown by a problem's
// Evaluate() propagate out of Solve() unchanged, whatever the backend (C callbacks never unwind).
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "moeps/solvers/dual_problem.h"

namespace moeps {

enum class SolverBackend { kExactNewton, kNlopt, kIpopt };

std::string ToString(SolverBackend backend);
// Parses "exact", "nlopt", "ipopt"; throws std::invalid_argument "FIELD = 'NAME': must be one of ..." otherwise
// (field: the option or config key the name came from).
SolverBackend ParseSolverBackend(const std::string& name, const std::string& field = "solver.backend");
// True if this build has the backend.
bool IsBackendAvailable(SolverBackend backend);
// The backends this build has, exact first.
std::vector<SolverBackend> AvailableBackends();

struct SolverOptions {
  SolverBackend backend = SolverBackend::kExactNewton;

  // Converged when, for every variable not held at its lower bound by a positive gradient,
  // |df/dx_i| <= gradient_tolerance * problem.GradientScale(i).
  double gradient_tolerance = 1e-10;
  // A backend that stops early (NLopt's ROUNDOFF_LIMITED, an iteration limit) with a projected gradient
  // within acceptable_gradient_tolerance * scale is accepted and says so (Termination::kAcceptedRoundoff).
  double acceptable_gradient_tolerance = 1e-6;
  // Relative tolerance on x (NLopt xtol_rel; Newton bracket width).
  double x_tolerance = 1e-14;
  int max_iterations = 500;
  int max_evaluations = 10000;  // enforced by Solve() for every backend (polishing aside)
  double max_seconds = 0.0;     // 0 = no limit

  // Newton polishing: if the backend's point misses gradient_tolerance, up to this many Newton steps on the
  // gradient (using the problem's Hessian / SecondDerivative, when it has one) are taken from it, each kept
  // only if it lowers the projected gradient. Value-based line searches (NLopt's L-BFGS) cannot resolve the
  // multiplier beyond ~1e-8 relative in double precision; the gradient can. 0 = off. Reported in the summary.
  int polish_iterations = 5;

  // NLopt algorithm name without the "NLOPT_" prefix, e.g. "LD_LBFGS", "LD_MMA", "LD_SLSQP", "LD_TNEWTON".
  std::string nlopt_algorithm = "LD_LBFGS";
  // L-BFGS memory (NLopt vector storage; Ipopt limited_memory_max_history).
  int lbfgs_memory = 10;

  // Extra backend options, passed verbatim. Allowed keys:
  //   Ipopt: any Ipopt option, written "ipopt.<name>" (value parsed as int, double or string by the name's type).
  // Any other key is an error (IsValid fails), never ignored.
  std::map<std::string, std::string> backend_options;

  // True if every field is in range; otherwise false with the field, its value and the rule in *why.
  bool IsValid(std::string* why) const;
};

enum class Termination {
  kConverged,         // projected gradient within gradient_tolerance
  kAcceptedRoundoff,  // the backend stopped early but the gradient is within acceptable_gradient_tolerance
  kMaxIterations,     // budget exhausted, gradient not acceptable
  kMaxEvaluations,
  kMaxTime,
  kFailure,  // the backend failed, or its point is outside the domain / not stationary
};
std::string ToString(Termination t);

struct SolverSummary {
  SolverBackend backend = SolverBackend::kExactNewton;
  Termination termination = Termination::kFailure;
  std::string message;  // human readable, says why it stopped
  int iterations = 0;
  int evaluations = 0;         // calls of DualProblem::Evaluate by the backend (with or without gradient)
  int polish_steps = 0;        // Newton polishing steps kept (see SolverOptions::polish_iterations)
  int polish_evaluations = 0;  // evaluations spent polishing (not included in `evaluations`)
  double wall_seconds = 0.0;
  std::vector<double> x;                   // the solution (or the best point the backend returned)
  double value = 0.0;                      // f(x)
  std::vector<double> gradient;            // grad f(x)
  double scaled_projected_gradient = 0.0;  // max_i |projected g_i| / GradientScale(i)
  // The backend's own status code, verbatim (nlopt_result, Ipopt ApplicationReturnStatus / SolverReturn).
  int backend_status = 0;
  std::string backend_status_name;  // and its name

  // True if x can be used: converged or accepted.
  [[nodiscard]] bool IsUsable() const {
    return termination == Termination::kConverged || termination == Termination::kAcceptedRoundoff;
  }
  std::string BriefReport() const;
  std::string FullReport() const;
};

// Non-virtual interface: Solve() validates (options, sizes, bounds, start point, availability), times,
// counts evaluations and classifies the result; DoSolve() is the backend's minimisation only.
class DualSolver {
 public:
  virtual ~DualSolver() = default;
  virtual SolverBackend backend() const = 0;

  // Minimises `problem` over its box. *x is the start point if it has NumVariables() entries, otherwise
  // problem.InitialPoint() is used; on return *x is the solution (on failure: the best in-domain point seen,
  // which the caller should not use — check IsUsable()).
  // Throws std::invalid_argument for invalid options, a start point outside the bounds or an unavailable
  // backend; rethrows whatever problem.Evaluate() throws.
  SolverSummary Solve(const DualProblem& problem, const SolverOptions& options, std::vector<double>* x) const;

 protected:
  // Minimise; write the point into *x and the backend's status/iterations into *summary (termination may be
  // left for Solve() to classify, except kMaxTime/kMaxEvaluations which only the backend knows).
  virtual void DoSolve(const DualProblem& problem, const SolverOptions& options, std::vector<double>* x,
                       SolverSummary* summary) const = 0;
};

std::unique_ptr<DualSolver> MakeSolver(SolverBackend backend);

// Convenience: MakeSolver(options.backend)->Solve(problem, options, x).
SolverSummary SolveDual(const DualProblem& problem, const SolverOptions& options, std::vector<double>* x);

}  // namespace moeps
