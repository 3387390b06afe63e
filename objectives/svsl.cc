#include "moeps/objectives/svsl.h"

#include <cmath>

#include "moeps/models/linalg.h"
#include "moeps/solvers/check.h"

namespace moeps {

namespace {
void RequireSamples(const Mixture& aux, int o, const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                    const Eigen::Ref<const Eigen::MatrixXd>& theta, const Eigen::Ref<const Eigen::VectorXd>& r) {
  MOEPS_REQUIRE(o >= 0 && o < aux.size(), "component", o, "must be in [0, " + std::to_string(aux.size()) + ")");
  RequireRows("contexts", contexts, -1, aux.context_dim());
  RequireRows("theta", theta, contexts.rows(), aux.parameter_dim());
  RequireRows("task_rewards", r, contexts.rows(), 1);
  RequireFinite("task_rewards", r);
}
}  // namespace

Eigen::VectorXd ComponentRewards(const Mixture& aux, int o, const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                                 const Eigen::Ref<const Eigen::MatrixXd>& theta,
                                 const Eigen::Ref<const Eigen::VectorXd>& task_rewards, const SvslCoefficients& k) {
  RequireSamples(aux, o, contexts, theta, task_rewards);
  if (!k.use_responsibilities || k.alpha == 0.0) return task_rewards;
  return task_rewards + k.alpha * aux.LogResponsibilities(contexts, theta).col(o);
}

Eigen::VectorXd ContextRewards(const Mixture& aux, int o, const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                               const Eigen::Ref<const Eigen::MatrixXd>& theta,
                               const Eigen::Ref<const Eigen::VectorXd>& task_rewards, const SvslCoefficients& k) {
  RequireSamples(aux, o, contexts, theta, task_rewards);
  Eigen::VectorXd r = task_rewards.array() + k.alpha * aux.expert(o).Entropy();
  if (k.use_responsibilities) {
    const Eigen::MatrixXd gating = aux.LogGating(contexts);
    Eigen::MatrixXd joint = aux.LogExpertDensities(contexts, theta) + gating;
    const Eigen::VectorXd lse = LogSumExpRows(joint);
    r += k.alpha * (joint.col(o) - lse) + (k.beta - k.alpha) * gating.col(o);
  }
  return r;
}

Eigen::VectorXd OwnColumn(const Eigen::Ref<const Eigen::MatrixXd>& m, const std::vector<int>& component) {
  MOEPS_REQUIRE(static_cast<Eigen::Index>(component.size()) == m.rows(), "component.size()", component.size(),
                "must equal the number of samples " + std::to_string(m.rows()));
  Eigen::VectorXd out(m.rows());
  for (Eigen::Index j = 0; j < m.rows(); ++j) {
    const int o = component[j];
    MOEPS_REQUIRE(o >= 0 && o < m.cols(), "component[" + std::to_string(j) + "]", o,
                  "must be in [0, " + std::to_string(m.cols()) + ")");
    out(j) = m(j, o);
  }
  return out;
}

PriorObjective::PriorObjective(const Mixture& model, const Categorical& frozen_prior, PriorSamples samples,
                               double bandwidth, SvslCoefficients coefficients)
    : samples_(std::move(samples)), k_(coefficients) {
  MOEPS_REQUIRE(bandwidth > 0 && std::isfinite(bandwidth), "value_bandwidth", bandwidth, "must be finite and > 0");
  const Eigen::Index n = samples_.contexts.rows();
  MOEPS_REQUIRE(n >= 1, "prior_samples", n, "must be >= 1");
  RequireRows("prior_samples.contexts", samples_.contexts, -1, model.context_dim());
  RequireRows("prior_samples.theta", samples_.theta, n, model.parameter_dim());
  RequireRows("prior_samples.rewards", samples_.rewards, n, 1);
  RequireFinite("prior_samples.rewards", samples_.rewards);
  log_gating_hat_ = OwnColumn(model.LogGating(samples_.contexts, frozen_prior), samples_.component);
  kernel_.resize(n, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    kernel_(i, i) = 1.0;
    for (Eigen::Index j = 0; j < i; ++j) {
      const double d2 = (samples_.contexts.row(i) - samples_.contexts.row(j)).squaredNorm();
      kernel_(i, j) = kernel_(j, i) = std::exp(-d2 / bandwidth);
    }
  }
}

Eigen::VectorXd PriorObjective::ImportanceWeights(const Mixture& current) const {
  const Eigen::VectorXd log_gating = OwnColumn(current.LogGating(samples_.contexts), samples_.component);
  return (log_gating - log_gating_hat_).array().exp().matrix();
}

Eigen::VectorXd PriorObjective::Values(const Mixture& current) const {
  const Eigen::VectorXd w = ImportanceWeights(current);
  const Eigen::VectorXd num = kernel_ * (w.array() * samples_.rewards.array()).matrix();
  const Eigen::VectorXd den = kernel_ * w;
  Eigen::VectorXd v(num.size());
  for (Eigen::Index j = 0; j < v.size(); ++j) v(j) = den(j) > 0 ? num(j) / den(j) : samples_.rewards(j);
  return v;
}

Eigen::VectorXd PriorObjective::Rewards(const Mixture& current) const {
  const int k = current.size();
  const Eigen::VectorXd values = Values(current);
  Eigen::VectorXd per_sample = samples_.rewards - values;
  if (k_.use_responsibilities) {
    const Eigen::MatrixXd gating = current.LogGating(samples_.contexts);
    Eigen::MatrixXd joint = current.LogExpertDensities(samples_.contexts, samples_.theta) + gating;
    const Eigen::VectorXd lse = LogSumExpRows(joint);
    per_sample += k_.alpha * (OwnColumn(joint, samples_.component) - lse) +
                  (k_.beta - k_.alpha) * OwnColumn(gating, samples_.component);
  }
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(k);
  Eigen::VectorXd count = Eigen::VectorXd::Zero(k);
  for (Eigen::Index j = 0; j < per_sample.size(); ++j) {
    sum(samples_.component[j]) += per_sample(j);
    count(samples_.component[j]) += 1;
  }
  Eigen::VectorXd r(k);
  for (int o = 0; o < k; ++o) {
    MOEPS_REQUIRE(count(o) > 0, "prior_samples of component", o, "every component needs at least one sample");
    r(o) = sum(o) / count(o) + k_.alpha * current.expert(o).Entropy() + k_.beta * current.context(o).Entropy();
  }
  return r;
}

}  // namespace moeps
