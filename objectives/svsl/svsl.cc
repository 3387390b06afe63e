#include "moeps/objectives/svsl/svsl.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "moeps/models/linalg.h"
#include "moeps/common/check.h"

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
  return ComponentRewardsGivenDensities(aux, o, aux.LogExpertDensities(contexts, theta), contexts, task_rewards, k);
}

Eigen::VectorXd ContextRewards(const Mixture& aux, int o, const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                               const Eigen::Ref<const Eigen::MatrixXd>& theta,
                               const Eigen::Ref<const Eigen::VectorXd>& task_rewards, const SvslCoefficients& k) {
  RequireSamples(aux, o, contexts, theta, task_rewards);
  if (!k.use_responsibilities) return (task_rewards.array() + k.alpha * aux.expert(o).Entropy()).matrix();
  return ContextRewardsGivenDensities(aux, o, aux.LogExpertDensities(contexts, theta), contexts, task_rewards, k);
}

namespace {
void RequireDensities(const Mixture& aux, int o, const Eigen::Ref<const Eigen::MatrixXd>& e,
                      const Eigen::Ref<const Eigen::MatrixXd>& contexts, const Eigen::Ref<const Eigen::VectorXd>& r) {
  MOEPS_REQUIRE(o >= 0 && o < aux.size(), "component", o, "must be in [0, " + std::to_string(aux.size()) + ")");
  RequireRows("contexts", contexts, -1, aux.context_dim());
  RequireRows("log_expert_densities", e, contexts.rows(), aux.size());
  RequireRows("task_rewards", r, contexts.rows(), 1);
  RequireFinite("task_rewards", r);
}
}  // namespace

Eigen::VectorXd ComponentRewardsGivenDensities(const Mixture& aux, int o,
                                               const Eigen::Ref<const Eigen::MatrixXd>& log_expert_densities,
                                               const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                                               const Eigen::Ref<const Eigen::VectorXd>& task_rewards,
                                               const SvslCoefficients& k) {
  RequireDensities(aux, o, log_expert_densities, contexts, task_rewards);
  if (!k.use_responsibilities || k.alpha == 0.0) return task_rewards;
  // log pi~(o|c,theta) = log pi(theta|c,o) + log pi(o|c) - LSE_o'[...], as Mixture::LogResponsibilities.
  const Eigen::MatrixXd joint = log_expert_densities + aux.LogGating(contexts);
  const Eigen::VectorXd lse = LogSumExpRows(joint);
  return task_rewards + k.alpha * (joint.col(o) - lse);
}

Eigen::VectorXd ContextRewardsGivenDensities(const Mixture& aux, int o,
                                             const Eigen::Ref<const Eigen::MatrixXd>& log_expert_densities,
                                             const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                                             const Eigen::Ref<const Eigen::VectorXd>& task_rewards,
                                             const SvslCoefficients& k) {
  RequireDensities(aux, o, log_expert_densities, contexts, task_rewards);
  Eigen::VectorXd r = task_rewards.array() + k.alpha * aux.expert(o).Entropy();
  if (k.use_responsibilities) {
    const Eigen::MatrixXd gating = aux.LogGating(contexts);
    const Eigen::MatrixXd joint = log_expert_densities + gating;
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
    : PriorObjective(model, frozen_prior, samples, samples, bandwidth, coefficients) {}

PriorObjective::PriorObjective(const Mixture& model, const Categorical& frozen_prior, PriorSamples samples,
                               PriorSamples value_samples, double bandwidth, SvslCoefficients coefficients)
    : samples_(std::move(samples)), value_samples_(std::move(value_samples)), k_(coefficients), model_(model) {
  MOEPS_REQUIRE(bandwidth > 0 && std::isfinite(bandwidth), "value_bandwidth", bandwidth, "must be finite and > 0");
  for (const PriorSamples* ps : {&samples_, &value_samples_}) {
    const Eigen::Index n = ps->contexts.rows();
    MOEPS_REQUIRE(n >= 1, "prior_samples", n, "must be >= 1");
    RequireRows("prior_samples.contexts", ps->contexts, -1, model.context_dim());
    RequireRows("prior_samples.theta", ps->theta, n, model.parameter_dim());
    RequireRows("prior_samples.rewards", ps->rewards, n, 1);
    RequireFinite("prior_samples.rewards", ps->rewards);
  }
  auto refresh = [](ShiftedExpRows* e) {
    e->Refresh(std::vector<char>(e->x.rows(), 1), std::vector<char>(e->x.cols(), 1));
  };
  context_.x = model.LogContextDensities(samples_.contexts);
  joint_.x = model.LogExpertDensities(samples_.contexts, samples_.theta) + context_.x;
  value_context_.x = model.LogContextDensities(value_samples_.contexts);
  refresh(&context_);
  refresh(&joint_);
  refresh(&value_context_);
  // log pi_hat(o|c) with the frozen prior (the model's own prior may differ).
  MOEPS_REQUIRE(frozen_prior.size() == model.size(), "frozen_prior.size()", frozen_prior.size(),
                "must equal the number of components " + std::to_string(model.size()));
  for (const PriorSamples* ps : {&samples_, &value_samples_}) {
    MOEPS_REQUIRE(static_cast<Eigen::Index>(ps->component.size()) == ps->contexts.rows(),
                  "prior_samples.component.size()", ps->component.size(),
                  "must equal the number of samples " + std::to_string(ps->contexts.rows()));
    for (int o : ps->component)
      MOEPS_REQUIRE(o >= 0 && o < model.size(), "prior_samples.component", o,
                    "must be in [0, " + std::to_string(model.size()) + ")");
  }
  log_gating_hat_ = OwnLogNormalised(value_context_, frozen_prior, value_samples_.component);
  const Eigen::Index n = samples_.contexts.rows(), mv = value_samples_.contexts.rows();
  for (const PriorSamples* ps : {&samples_, &value_samples_})
    MOEPS_REQUIRE(ps->in_region.empty() || static_cast<Eigen::Index>(ps->in_region.size()) == ps->contexts.rows(),
                  "prior_samples.in_region.size()", ps->in_region.size(),
                  "must be 0 or the number of samples " + std::to_string(ps->contexts.rows()));
  // V is regressed on the in-region value samples (all of them if none is in the region). Each row of the
  // kernel is scaled by exp(+min_j d2_ij / bandwidth), which leaves the Nadaraya-Watson ratio unchanged and
  // keeps it defined for a context far from every value sample (an unscaled row would underflow to 0).
  std::vector<bool> use(mv, true);
  if (!value_samples_.in_region.empty() && std::find(value_samples_.in_region.begin(), value_samples_.in_region.end(),
                                                     true) != value_samples_.in_region.end())
    use = value_samples_.in_region;
  // kernel_ first holds the squared distances, then (in place) the scaled kernel.
  kernel_.resize(n, mv);
  for (Eigen::Index j = 0; j < mv; ++j)
    for (Eigen::Index i = 0; i < n; ++i)
      kernel_(i, j) = (samples_.contexts.row(i) - value_samples_.contexts.row(j)).squaredNorm();
  Eigen::VectorXd nearest = Eigen::VectorXd::Constant(n, std::numeric_limits<double>::infinity());
  for (Eigen::Index j = 0; j < mv; ++j)
    if (use[j]) nearest = nearest.cwiseMin(kernel_.col(j));
  for (Eigen::Index j = 0; j < mv; ++j)
    kernel_.col(j) =
        use[j] ? Eigen::VectorXd((-(kernel_.col(j) - nearest) / bandwidth).array().exp()) : Eigen::VectorXd::Zero(n);
}

bool PriorObjective::SameComponents(const Mixture& current) const {
  if (current.size() != model_.size() || current.context_dim() != model_.context_dim() ||
      current.parameter_dim() != model_.parameter_dim())
    return false;
  for (int o = 0; o < current.size(); ++o) {
    const LinearGaussian &a = current.expert(o), &b = model_.expert(o);
    const Gaussian &ca = current.context(o), &cb = model_.context(o);
    if (a.gain() != b.gain() || a.offset() != b.offset() || a.cholesky() != b.cholesky() || ca.mean() != cb.mean() ||
        ca.cholesky() != cb.cholesky())
      return false;
  }
  return true;
}

Eigen::VectorXd PriorObjective::OwnLogNormalised(const ShiftedExpRows& x, const Categorical& p,
                                                 const std::vector<int>& component) {
  const Eigen::VectorXd& lp = p.log_probabilities();
  const Eigen::VectorXd lse = x.LogSumExp(lp, p.probabilities());
  Eigen::VectorXd out(lse.size());
  for (Eigen::Index j = 0; j < out.size(); ++j) out(j) = x.x(j, component[j]) + lp(component[j]) - lse(j);
  return out;
}

Eigen::VectorXd PriorObjective::ImportanceWeights(const Mixture& current) const {
  const Eigen::VectorXd log_gating =
      SameComponents(current) ? OwnLogNormalised(value_context_, current.prior(), value_samples_.component)
                              : OwnColumn(current.LogGating(value_samples_.contexts), value_samples_.component);
  return (log_gating - log_gating_hat_).array().exp().matrix();
}

Eigen::VectorXd PriorObjective::Values(const Mixture& current) const {
  const Eigen::VectorXd w = ImportanceWeights(current);
  const Eigen::VectorXd wr = (w.array() * value_samples_.rewards.array()).matrix();
  // Numerator and denominator in one pass over the kernel, a column at a time (the column stays in cache for
  // the second product). A matrix product would first copy the N x M kernel into its packed layout, which at
  // the paper's sizes (2,940 x 540) costs more than the multiplies.
  Eigen::VectorXd num = Eigen::VectorXd::Zero(kernel_.rows()), den = Eigen::VectorXd::Zero(kernel_.rows());
  for (Eigen::Index i = 0; i < kernel_.cols(); ++i) {
    if (w(i) == 0.0) continue;  // an unused or zero-weight value sample adds exactly nothing
    num += kernel_.col(i) * wr(i);
    den += kernel_.col(i) * w(i);
  }
  Eigen::VectorXd v(num.size());
  for (Eigen::Index j = 0; j < v.size(); ++j) v(j) = den(j) > 0 ? num(j) / den(j) : samples_.rewards(j);
  return v;
}

Eigen::VectorXd PriorObjective::Rewards(const Mixture& current) const {
  const int k = current.size();
  const Eigen::VectorXd values = Values(current);
  Eigen::VectorXd per_sample = samples_.rewards - values;
  if (k_.use_responsibilities) {
    Eigen::VectorXd own_resp, own_gating;
    if (SameComponents(current)) {
      own_resp = OwnLogNormalised(joint_, current.prior(), samples_.component);
      own_gating = OwnLogNormalised(context_, current.prior(), samples_.component);
    } else {
      const Eigen::MatrixXd gating = current.LogGating(samples_.contexts);
      const Eigen::MatrixXd joint = current.LogExpertDensities(samples_.contexts, samples_.theta) + gating;
      own_resp = OwnColumn(joint, samples_.component) - LogSumExpRows(joint);
      own_gating = OwnColumn(gating, samples_.component);
    }
    per_sample += k_.alpha * own_resp + (k_.beta - k_.alpha) * own_gating;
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
