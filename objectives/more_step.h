// MORE steps (Abdolmaleki et al. 2015; docs/formulas.md Sec. 2a/2b): one KL-bounded, entropy-regularised update of
// a Gaussian (MoreStep) or a linear-conditional Gaussian (ContextualMoreStep) against a quadratic surrogate
// of the reward, solved through the dual in gaussian_dual.h. SVSL uses ContextualMoreStep for pi(theta|c,o)
// (paper Eq. 5, tau_H = alpha) and MoreStep for pi(c|o) (Eq. 6, tau_H = beta).
//
// A step never throws for numerical reasons: if the dual solve fails, the new distribution is not
// positive definite, or the achieved KL exceeds epsilon (1 + kl_slack), the old distribution is returned
// with summary.accepted = false and the reason. It throws std::invalid_argument for bad input.
#pragma once

#include <memory>

#include "moeps/models/gaussian.h"
#include "moeps/models/linear_gaussian.h"
#include "moeps/objectives/gaussian_dual.h"
#include "moeps/objectives/step.h"
#include "moeps/objectives/surrogate.h"

namespace moeps {

class MoreStep {
 public:
  // fitter: the surrogate fitter for the sample-based Update (default QuadraticRidge).
  explicit MoreStep(StepOptions options, std::shared_ptr<const QuadraticFitter> fitter = nullptr);
  const StepOptions& options() const { return options_; }

  // One step against a given surrogate. warm_start: the previous step's multipliers (optional).
  StepResult<Gaussian> Update(const Gaussian& old, const QuadraticModel& surrogate,
                              const Multipliers* warm_start = nullptr) const;
  // Fit the surrogate to (samples, rewards[, weights]) whitened by `old`, then step.
  StepResult<Gaussian> Update(const Gaussian& old, const Eigen::Ref<const Eigen::MatrixXd>& samples,
                              const Eigen::Ref<const Eigen::VectorXd>& rewards,
                              const Eigen::Ref<const Eigen::VectorXd>& weights = Eigen::VectorXd(),
                              const Multipliers* warm_start = nullptr) const;

 private:
  StepOptions options_;
  std::shared_ptr<const QuadraticFitter> fitter_;
};

class ContextualMoreStep {
 public:
  explicit ContextualMoreStep(StepOptions options, std::shared_ptr<const QuadraticFitter> fitter = nullptr);
  const StepOptions& options() const { return options_; }

  // One step against a given surrogate; the KL bound holds on average over `contexts` (N x m).
  StepResult<LinearGaussian> Update(const LinearGaussian& old, const ContextualQuadraticModel& surrogate,
                                    const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                                    const Multipliers* warm_start = nullptr) const;
  // Fit the surrogate to (contexts, theta, rewards[, weights]), then step with the same contexts.
  StepResult<LinearGaussian> Update(const LinearGaussian& old, const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                                    const Eigen::Ref<const Eigen::MatrixXd>& theta,
                                    const Eigen::Ref<const Eigen::VectorXd>& rewards,
                                    const Eigen::Ref<const Eigen::VectorXd>& weights = Eigen::VectorXd(),
                                    const Multipliers* warm_start = nullptr) const;

 private:
  StepOptions options_;
  std::shared_ptr<const QuadraticFitter> fitter_;
};

// The dual that a step would solve (for validation, benchmarks and users who want to solve it themselves).
GaussianStepDual MakeMoreDual(const Gaussian& old, const QuadraticModel& surrogate, const StepOptions& options);
GaussianStepDual MakeContextualMoreDual(const LinearGaussian& old, const ContextualQuadraticModel& surrogate,
                                        const Eigen::Ref<const Eigen::MatrixXd>& contexts, const StepOptions& options);

// H_min = gamma (H_old - h0) + h0, or -inf when the bound is off.
double EntropyMinimum(const EntropyBoundOptions& bound, double entropy_old);

}  // namespace moeps
