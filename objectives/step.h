// What every information-theoretic step shares (docs/formulas.md Sec. 2): maximise E_q[r] + tau_H H(q) subject to
// KL(q || q_old) <= epsilon and, optionally, H(q) >= H_min with H_min = gamma (H_old - h0) + h0.
// The options, the summary of one step, and the step's result.
#pragma once

#include <string>

#include "moeps/objectives/surrogate.h"
#include "moeps/solvers/solver.h"

namespace moeps {

struct EntropyBoundOptions {
  bool enabled = false;  // adds the multiplier omega to the dual
  double gamma = 0.99;   // H_min = gamma (H_old - h0) + h0   (reference values)
  double h0 = -75.0;
};

struct StepOptions {
  double epsilon = 0.01;       // KL bound
  double entropy_bonus = 0.0;  // tau_H (alpha for components, beta for contexts, beta_w for the prior)
  EntropyBoundOptions entropy_bound;
  SolverOptions solver;
  // A step whose achieved KL exceeds epsilon * (1 + kl_slack) is rejected as diverging.
  double kl_slack = 1e-3;

  // True if valid; otherwise false with "field = value: rule" in *why (fields are prefixed "step.").
  bool IsValid(std::string* why) const;
};

// The multipliers of a step's dual; pass one back as a warm start for the next step of the same distribution.
struct Multipliers {
  double eta = 0.0;
  double omega = 0.0;
};

struct StepSummary {
  bool accepted = false;  // false: the old distribution was kept (message says why)
  std::string message;
  double eta = 0.0;    // KL multiplier
  double omega = 0.0;  // entropy multiplier (0 when the bound is off or inactive)
  double kl = 0.0;     // achieved KL(q_new || q_old) (sample-averaged over contexts when contextual)
  double epsilon = 0.0;
  double entropy_before = 0.0;
  double entropy_after = 0.0;
  double entropy_min = 0.0;  // H_min (-inf if the bound is off)
  FitDiagnostics surrogate;  // empty fitter name if the caller supplied the surrogate
  SolverSummary solver;
  double seconds_fit = 0.0, seconds_dual = 0.0, seconds_update = 0.0;

  Multipliers multipliers() const { return {eta, omega}; }
  std::string BriefReport() const;
};

template <typename Distribution>
struct StepResult {
  Distribution distribution;  // the new distribution, or the old one if !summary.accepted
  StepSummary summary;
};

}  // namespace moeps
