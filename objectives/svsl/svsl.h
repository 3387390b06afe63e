// The SVSL lower-bound objectives (paper Eqs. 5, 6, 7 and 14; docs/formulas.md) as augmented rewards for the
// three information-theoretic steps. The auxiliary distributions pi~ are the responsibilities and gating of a
// given mixture (the model before the step); "tightening the bound" is simply computing them from the
// updated model before the next step.
//
//   component step (Eq. 5):  r(c, theta) = R(c, theta) + alpha log pi~(o|c,theta)        tau_H = alpha
//   context step   (Eq. 6):  r(c)        = R(c, theta) + alpha log pi~(o|c,theta) + alpha H[pi(theta|c,o)]
//                                          + (beta - alpha) log pi~(o|c)                  tau_H = beta
//   prior step  (Eq. 7/14):  r_o = mean_{c in buffer o} [L_c(o,c) + (beta - alpha) log pi~(o|c) - V(c)]
//                                  + beta H[pi(c|o)]                                      tau_H = beta_w
// with V(c) a Nadaraya-Watson regression of the task reward over all samples, each sample j (drawn from
// component o_j) importance-weighted by pi(o_j|c_j) / pi_hat(o_j|c_j) (pi_hat: the gating frozen when the
// prior phase starts). Samples whose context lies outside the task's context region (PriorSamples::in_region)
// are left out of V's regression, and V at any context is regressed on the in-region samples nearest to it:
// a baseline regressed on them would subtract the task's out-of-range punishment from the only component
// that lives there, which then looks as good as any and can collect most of pi(o) (bench/RESULTS.md). Whether a
// sample is in the region is the task's statement (SampleEvaluation::in_region; the planar reacher's region is
// its box, the MuJoCo reacher's a disk or half-disk inside its bounding box).
// With use_responsibilities = false the log pi~ terms are dropped (the paper's ablation, Fig. 1d/f).
#pragma once

#include <vector>

#include <Eigen/Core>

#include "moeps/models/categorical.h"
#include "moeps/models/mixture.h"
#include "moeps/objectives/svsl/responsibility_cache.h"

namespace moeps {

struct SvslCoefficients {
  double alpha = 1e-4;  // entropy weight of pi(theta|c)
  double beta = 1.0;    // entropy weight of pi(c)
  bool use_responsibilities = true;
};

// Eq. 5 rewards for component o on samples (contexts N x m, theta N x d, task rewards N).
Eigen::VectorXd ComponentRewards(const Mixture& aux, int o, const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                                 const Eigen::Ref<const Eigen::MatrixXd>& theta,
                                 const Eigen::Ref<const Eigen::VectorXd>& task_rewards, const SvslCoefficients& k);

// Eq. 6 rewards for the context distribution of component o (one theta per context, drawn from component o).
Eigen::VectorXd ContextRewards(const Mixture& aux, int o, const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                               const Eigen::Ref<const Eigen::MatrixXd>& theta,
                               const Eigen::Ref<const Eigen::VectorXd>& task_rewards, const SvslCoefficients& k);

// The same two rewards from precomputed log expert densities log pi(theta_n|c_n,o') of the samples (N x K, as
// Mixture::LogExpertDensities returns them); lets a caller reuse columns of experts that did not change.
Eigen::VectorXd ComponentRewardsGivenDensities(const Mixture& aux, int o,
                                               const Eigen::Ref<const Eigen::MatrixXd>& log_expert_densities,
                                               const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                                               const Eigen::Ref<const Eigen::VectorXd>& task_rewards,
                                               const SvslCoefficients& k);
Eigen::VectorXd ContextRewardsGivenDensities(const Mixture& aux, int o,
                                             const Eigen::Ref<const Eigen::MatrixXd>& log_expert_densities,
                                             const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                                             const Eigen::Ref<const Eigen::VectorXd>& task_rewards,
                                             const SvslCoefficients& k);

// The samples of the prior phase: every sample j carries the component it was drawn from.
struct PriorSamples {
  std::vector<int> component;  // o_j
  Eigen::MatrixXd contexts;    // N x m
  Eigen::MatrixXd theta;       // N x d
  Eigen::VectorXd rewards;     // task rewards R_j
  // in_region[j]: c_j lies in the task's context region (empty = every sample does). Only these enter V(c).
  std::vector<bool> in_region;
};

// Eq. 14's value baseline and rewards. Construct once when the prior phase starts (freezes pi_hat = the
// mixture's gating with `frozen_prior` and precomputes the kernel matrix exp(-|c_i - c_j|^2 / bandwidth)),
// then call Rewards() with the current mixture before every prior step.
class PriorObjective {
 public:
  PriorObjective(const Mixture& model, const Categorical& frozen_prior, PriorSamples samples, double bandwidth,
                 SvslCoefficients coefficients);
  // The same with V(c) regressed on `value_samples` (M of them) instead of on `samples` themselves: r_o then
  // averages over many samples per component (N) at the cost of an N x M kernel instead of N x N.
  PriorObjective(const Mixture& model, const Categorical& frozen_prior, PriorSamples samples,
                 PriorSamples value_samples, double bandwidth, SvslCoefficients coefficients);
  // r_o for every component (K).
  Eigen::VectorXd Rewards(const Mixture& current) const;
  // V(c_j) for every sample, with the importance weights of `current` (exposed for tests).
  Eigen::VectorXd Values(const Mixture& current) const;
  // The importance weights pi(o_i|c_i) / pi_hat(o_i|c_i), aligned with the value samples (= the samples with
  // the first constructor).
  Eigen::VectorXd ImportanceWeights(const Mixture& current) const;
  const PriorSamples& samples() const { return samples_; }

 private:
  // True if `current` has the construction model's experts and context distributions (only pi(o) may differ),
  // so that the cached densities below apply.
  bool SameComponents(const Mixture& current) const;
  // x(j, o_j) + log p(o_j) - LSE_k [x(j, k) + log p(k)] for each sample j with its component o_j.
  static Eigen::VectorXd OwnLogNormalised(const ShiftedExpRows& x, const Categorical& p,
                                          const std::vector<int>& component);

  PriorSamples samples_, value_samples_;
  SvslCoefficients k_;
  Mixture model_;                   // the components at construction
  Eigen::VectorXd log_gating_hat_;  // log pi_hat(o_i|c_i) of the value samples
  Eigen::MatrixXd kernel_;          // N x M
  // Of the construction model, with their shifted exponentials: only pi(o) changes during the prior phase, so
  // each step's gating and responsibilities cost multiplies, not exps (responsibility_cache.h).
  ShiftedExpRows context_;        // x = log pi(c_j|o') of the samples (N x K)
  ShiftedExpRows joint_;          // x = log pi(theta_j|c_j,o') + log pi(c_j|o') (N x K)
  ShiftedExpRows value_context_;  // x = log pi(c_i|o') of the value samples (M x K)
};

// The value of the gating / responsibility column of each sample's own component: out(j) = m(j, o_j).
Eigen::VectorXd OwnColumn(const Eigen::Ref<const Eigen::MatrixXd>& m, const std::vector<int>& component);

}  // namespace moeps
