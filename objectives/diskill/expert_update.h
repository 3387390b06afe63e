// One Di-SkilL expert update (docs/formulas.md Sec. 11): a policy-gradient step of pi(theta | c, o) through the
// KL trust-region projection (objectives/kl_projection.h), in the reference implementation's order.
//
// The batch holds the expert's n samples (c_i, theta_i), drawn from the network before the update (the "old"
// policy: means mu_old,i, Cholesky factor L_old, log densities log pi_old(theta_i | c_i)), and their advantages
// A_i (the caller forms them: task return plus alpha log pi~(o | c_i, theta_i) minus the critic's value).
// Advantages are standardised over the batch, (A - mean) / (std + 1e-8) with the n - 1 standard deviation.
// Then, for `epochs` full-batch Adam steps:
//   1. the network's (mu_i, Sigma = L L^T) is projected: mu~_i by the closed-form mean projection (bound eps_mu
//      on KL_mu with Sigma_old), Sigma~ by the covariance projection (bound eps_Sigma), once for the batch since
//      Sigma does not depend on c;
//   2. loss = - mean_i r_i A~_i - alpha H[N(., Sigma~)] + kappa mean_i 1/2 (mu_i - sg mu~_i)^T sg Sigma~^-1 (mu_i - sg mu~_i)
//      with r_i = exp(log N(theta_i | mu~_i, Sigma~) - log pi_old(theta_i | c_i)) (no ratio clipping) and sg =
//      stop-gradient: the last term (the trust-region loss, the mean part only) pulls the network towards its
//      own projection, because the next update's old policy is the network;
//   3. the gradient goes back through both projections (their backward passes), Sigma = L L^T and the
//      softplus parameterisation into the mean network's and the Cholesky parameters; one Adam step on each
//      (Adam is elementwise: two optimisers with the same options equal one over all parameters).
// After the epochs the projection of the final network is computed once more and its covariance written back
// into the Cholesky parameters (DeepExpert::SetCholesky); the mean network is kept as it is.
//
// Nothing non-finite reaches the expert: a step whose loss or gradient is not finite is not applied, the update
// stops there and says so (summary.rejected_step), leaving the parameters of the last good epoch.
#pragma once

#include <string>

#include <Eigen/Core>

#include "moeps/models/deep_mixture.h"
#include "moeps/models/mlp.h"
#include "moeps/objectives/kl_projection.h"

namespace moeps {

struct ExpertUpdateOptions {
  double epsilon_mean = 0.05;               // eps_mu
  double epsilon_cov = 0.005;               // eps_Sigma
  double entropy_coefficient = 1e-3;        // alpha (multiplies the entropy unscaled, as the reference does)
  double trust_region_coefficient = 100.0;  // kappa
  int epochs = 100;
  bool normalise_advantages = true;
  SolverOptions solver;  // the covariance projection's dual solver
  // True if valid; otherwise false with "field = value: rule" in *why.
  bool IsValid(std::string* why) const;
};

struct ExpertBatch {
  Eigen::MatrixXd contexts;         // n x m
  Eigen::MatrixXd theta;            // n x d
  Eigen::VectorXd advantages;       // n, raw (standardised inside if normalise_advantages)
  Eigen::VectorXd old_log_density;  // n, log pi_old(theta_i | c_i)
  Eigen::MatrixXd old_means;        // n x d, mu_old(c_i)
  Eigen::MatrixXd old_cholesky;     // d x d, L_old
};

// The old-policy fields of a batch from the expert as it is now (call before updating): old_means,
// old_cholesky and old_log_density of (contexts, theta).
void FillOldPolicy(DeepExpert* expert, ExpertBatch* batch);

struct ExpertUpdateSummary {
  int epochs = 0;              // epochs applied
  bool rejected_step = false;  // an epoch's loss or gradient was not finite: stopped before applying it
  std::string message;
  double loss_first = 0.0, loss_last = 0.0;          // the loss at the first and the last epoch applied
  double surrogate_last = 0.0;                       // - mean r A~ at the last epoch
  double entropy_before = 0.0, entropy_after = 0.0;  // H of the expert's covariance before / after write-back
  double mean_kl_max = 0.0;      // max_i KL_mu(mu_i || mu_old,i) of the final network (before projecting)
  double cov_kl = 0.0;           // KL_Sigma(Sigma || Sigma_old) of the final network (before projecting)
  double cov_kl_written = 0.0;   // KL_Sigma of the covariance written back (<= eps_Sigma)
  int mean_rows_projected = 0;   // rows of the final network's mean projection that were active
  KlProjectionStats projection;  // every projection of this update (epochs and the final one)
  double seconds = 0.0;
};

class ExpertUpdater {
 public:
  // Throws std::invalid_argument naming the field if the options are invalid.
  explicit ExpertUpdater(ExpertUpdateOptions options);
  const ExpertUpdateOptions& options() const { return options_; }

  // Updates `expert` in place; mean_adam and cholesky_adam are its optimisers (their sizes must equal the mean
  // network's and the Cholesky parameters'). The batch must be consistent with the expert's dimensions (n >= 2).
  ExpertUpdateSummary Update(DeepExpert* expert, Adam* mean_adam, Adam* cholesky_adam, const ExpertBatch& batch) const;

  // The loss of step 2 at the expert's current parameters for the (already standardised) advantages, and its
  // gradients with respect to the mean network's parameters and the Cholesky parameters (either may be null).
  // projection accumulates the projections' statistics. The trust-region term's targets (sg mu~, sg Sigma~) are
  // constants of the gradient, so a finite difference of this function differs from it by that term's
  // dependence on them; a non-finite loss gives NaN gradients. Exposed for the gradient checks.
  double Loss(DeepExpert* expert, const ExpertBatch& batch, const Eigen::VectorXd& advantages,
              Eigen::VectorXd* mean_gradient, Eigen::VectorXd* cholesky_gradient, KlProjection* projection,
              double* surrogate = nullptr) const;

  // (A - mean) / (std + 1e-8) with the n - 1 standard deviation.
  static Eigen::VectorXd Standardise(const Eigen::VectorXd& a);

 private:
  KlProjectionOptions ProjectionOptions() const;
  ExpertUpdateOptions options_;
};

}  // namespace moeps
