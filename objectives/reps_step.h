// REPS steps (Peters et al. 2010; docs/formulas.md Sec. 2c).
//
// RepsStep: the exact update of a categorical q against one reward per outcome,
//   q_new(o) ~ q_old(o)^{eta/T} exp(r_o / T), T = eta + omega + tau_H — SVSL's prior step (paper Eq. 7/14).
// SampleReps: the classic sample-based REPS that the baselines use: weights w_i ~ exp(R_i / eta) on samples
// from q_old with eta from the dual eta eps + eta log mean_i exp(R_i / eta) (the categorical dual with a
// uniform q_old over the samples), followed by a weighted maximum-likelihood refit.
#pragma once

#include "moeps/models/categorical.h"
#include "moeps/models/gaussian.h"
#include "moeps/models/linear_gaussian.h"
#include "moeps/objectives/step.h"

namespace moeps {

class RepsStep {
 public:
  explicit RepsStep(StepOptions options);
  const StepOptions& options() const { return options_; }
  // rewards: one per outcome (finite). Never throws for numerical reasons (see MoreStep).
  StepResult<Categorical> Update(const Categorical& old, const Eigen::Ref<const Eigen::VectorXd>& rewards,
                                 const Multipliers* warm_start = nullptr) const;

 private:
  StepOptions options_;
};

struct SampleRepsWeights {
  Eigen::VectorXd weights;  // normalised to sum 1; uniform if the step was rejected
  StepSummary summary;      // kl = KL(weights || uniform), the sample estimate of the step's KL
};

class SampleReps {
 public:
  // options.entropy_bonus and options.entropy_bound are not used by the classic REPS and must be off.
  explicit SampleReps(StepOptions options);
  const StepOptions& options() const { return options_; }
  SampleRepsWeights Weights(const Eigen::Ref<const Eigen::VectorXd>& rewards,
                            const Multipliers* warm_start = nullptr) const;
  // Weights, then the weighted ML refit. Rejected steps return the old distribution.
  StepResult<Gaussian> Update(const Gaussian& old, const Eigen::Ref<const Eigen::MatrixXd>& samples,
                              const Eigen::Ref<const Eigen::VectorXd>& rewards,
                              const Multipliers* warm_start = nullptr) const;
  StepResult<LinearGaussian> Update(const LinearGaussian& old, const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                                    const Eigen::Ref<const Eigen::MatrixXd>& theta,
                                    const Eigen::Ref<const Eigen::VectorXd>& rewards,
                                    const Multipliers* warm_start = nullptr) const;

 private:
  StepOptions options_;
};

// Weighted maximum likelihood (weights >= 0, positive sum). `covariance_floor` is added to the diagonal
// so a degenerate weighting still gives a positive definite covariance.
Gaussian WeightedMaximumLikelihood(const Eigen::Ref<const Eigen::MatrixXd>& samples,
                                   const Eigen::Ref<const Eigen::VectorXd>& weights, double covariance_floor = 1e-10);
// Weighted linear regression of theta on [c, 1] (ridge `ridge` on the gain) and the weighted residual covariance.
LinearGaussian WeightedMaximumLikelihood(const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                                         const Eigen::Ref<const Eigen::MatrixXd>& theta,
                                         const Eigen::Ref<const Eigen::VectorXd>& weights, double ridge = 1e-10,
                                         double covariance_floor = 1e-10);

}  // namespace moeps
