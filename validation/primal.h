// The primal of a (contextual) MORE step solved directly (docs/formulas.md Sec. 7, item 4), for checking the
// dual's closed form:
//
//   maximise  E_c E_{q(.|c)}[r(c, theta)] + tau_H H(q)
//   s.t.      E_c KL(q(.|c) || q_old(.|c)) <= epsilon,   and, if options.entropy_bound.enabled,  H(q) >= H_min,
//
// over the parameters of q = N(K c + k, L L^T) (plain MORE: K has no columns and the mean is k), with
// H_min = EntropyMinimum(options.entropy_bound, H(q_old)) and E_c the average over the context batch.
// Ipopt (interior point, limited-memory Hessian) works on (K, k, L) with the diagonal of L written as
// exp(l_i), so the covariance is positive definite everywhere; objective and constraints are closed form in the
// parameters (E[-1/2 x^T A x + a^T x] = -1/2 tr(A Sigma) - 1/2 mu^T A mu + a^T mu) with exact gradients. The
// solve starts from q_old. Nothing here uses the dual or the library's whitening: it is an independent answer.
//
// Needs Ipopt (validation/primal_ipopt.cc); without it (validation/no_ipopt.cc) the solvers throw
// std::invalid_argument and PrimalAvailable() is false.
#pragma once

#include <string>

#include <Eigen/Core>

#include "moeps/models/gaussian.h"
#include "moeps/models/linear_gaussian.h"
#include "moeps/objectives/step.h"
#include "moeps/objectives/surrogate.h"

namespace moeps::validation {

struct PrimalOptions {
  double tolerance = 1e-12;  // Ipopt tol (and, unscaled, dual_inf_tol / constr_viol_tol / compl_inf_tol)
  int max_iterations = 3000;
  int lbfgs_memory = 20;  // Ipopt limited_memory_max_history
};

// The primal optimum and how it was reached.
template <typename Distribution>
struct PrimalResult {
  Distribution distribution;        // the primal optimum q*
  double objective = 0.0;           // E[r] + tau_H H(q*) (reward units, constants of r included)
  double expected_reward = 0.0;     // E_c E_q*[r]
  double entropy = 0.0;             // H(q*)
  double kl = 0.0;                  // E_c KL(q*(.|c) || q_old(.|c)), the KL constraint's value (<= epsilon)
  double entropy_min = 0.0;         // H_min (-inf if the bound is off)
  double kl_multiplier = 0.0;       // Ipopt's multiplier of the KL constraint (the dual's eta)
  double entropy_multiplier = 0.0;  // and of the entropy constraint (omega; 0 if the bound is off)
  int status = 0;                   // Ipopt's ApplicationReturnStatus, verbatim
  std::string status_name;
  bool succeeded = false;  // Solve_Succeeded or Solved_To_Acceptable_Level
  int iterations = 0;
  double seconds = 0.0;
};

using MorePrimalResult = PrimalResult<Gaussian>;
using ContextualMorePrimalResult = PrimalResult<LinearGaussian>;

// True if this build can solve primals (it has Ipopt).
bool PrimalAvailable();

// Throws std::invalid_argument on size mismatch, invalid options, or if this build has no Ipopt.
MorePrimalResult SolveMorePrimal(const Gaussian& old, const QuadraticModel& surrogate, const StepOptions& options,
                                 const PrimalOptions& primal = {});
// contexts: N x m, the batch the expectations and the KL average run over.
ContextualMorePrimalResult SolveContextualMorePrimal(const LinearGaussian& old,
                                                     const ContextualQuadraticModel& surrogate,
                                                     const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                                                     const StepOptions& options, const PrimalOptions& primal = {});

}  // namespace moeps::validation
