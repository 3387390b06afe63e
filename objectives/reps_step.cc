#include "moeps/objectives/reps_step.h"

#include <chrono>
#include <cmath>

#include "moeps/models/linalg.h"
#include "moeps/objectives/gaussian_dual.h"
#include "moeps/objectives/more_step.h"
#include "moeps/common/check.h"
#include "moeps/common/numbers.h"

namespace moeps {

namespace {

using Clock = std::chrono::steady_clock;
double Seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

std::vector<double> WarmPoint(const Multipliers* warm, bool with_omega) {
  std::vector<double> x;
  if (warm && warm->eta > 0 && std::isfinite(warm->eta)) {
    x.push_back(warm->eta);
    if (with_omega) x.push_back(std::isfinite(warm->omega) ? std::max(0.0, warm->omega) : 0.0);
  }
  return x;
}

// Solves a categorical dual and returns the new log-probabilities in *log_q (unchanged on rejection).
void SolveCategorical(const Eigen::VectorXd& log_q_old, const Eigen::Ref<const Eigen::VectorXd>& rewards,
                      const StepOptions& o, double entropy_before, const Multipliers* warm, Eigen::VectorXd* log_q,
                      StepSummary* s) {
  s->accepted = false;
  s->epsilon = o.epsilon;
  s->entropy_before = entropy_before;
  s->entropy_after = entropy_before;
  s->entropy_min = EntropyMinimum(o.entropy_bound, entropy_before);
  const auto t0 = Clock::now();
  const CategoricalStepDual dual(log_q_old, rewards, o.epsilon, o.entropy_bonus, o.entropy_bound.enabled,
                                 s->entropy_min);
  std::vector<double> x = WarmPoint(warm, o.entropy_bound.enabled);
  s->solver = SolveDual(dual, o.solver, &x);
  const auto t1 = Clock::now();
  s->seconds_dual = Seconds(t0, t1);
  *log_q = log_q_old;
  if (!s->solver.IsUsable()) {
    s->message = "dual solve failed: " + s->solver.message;
    return;
  }
  s->eta = x[0];
  s->omega = o.entropy_bound.enabled ? x[1] : 0.0;
  Eigen::VectorXd lq;
  if (!dual.NewLogProbabilities(s->eta, s->omega, &lq) || lq.hasNaN()) {
    s->message = "the updated probabilities are not finite";
    return;
  }
  const Categorical fresh = Categorical::FromLogits(lq);
  const Categorical previous = Categorical::FromLogits(log_q_old);
  s->kl = fresh.KL(previous);
  s->entropy_after = fresh.Entropy();
  if (s->kl > o.epsilon * (1.0 + o.kl_slack)) {
    s->message = "diverging step: KL " + FormatDouble(s->kl) + " > epsilon " + FormatDouble(o.epsilon);
    s->entropy_after = entropy_before;
    return;
  }
  s->accepted = true;
  *log_q = fresh.log_probabilities();
  s->seconds_update = Seconds(t1, Clock::now());
}

void RequireValid(const StepOptions& o) {
  std::string why;
  if (!o.IsValid(&why)) throw std::invalid_argument(why);
}

}  // namespace

RepsStep::RepsStep(StepOptions options) : options_(std::move(options)) { RequireValid(options_); }

StepResult<Categorical> RepsStep::Update(const Categorical& old, const Eigen::Ref<const Eigen::VectorXd>& rewards,
                                         const Multipliers* warm) const {
  StepResult<Categorical> r;
  Eigen::VectorXd lq;
  SolveCategorical(old.log_probabilities(), rewards, options_, old.Entropy(), warm, &lq, &r.summary);
  r.distribution = r.summary.accepted ? Categorical::FromLogits(lq) : old;
  return r;
}

SampleReps::SampleReps(StepOptions options) : options_(std::move(options)) {
  RequireValid(options_);
  MOEPS_REQUIRE(options_.entropy_bonus == 0, "step.entropy_bonus", options_.entropy_bonus,
                "must be 0 for the classic sample-based REPS");
  MOEPS_REQUIRE(!options_.entropy_bound.enabled, "step.entropy_bound.enabled", "true",
                "is not part of the classic sample-based REPS");
}

SampleRepsWeights SampleReps::Weights(const Eigen::Ref<const Eigen::VectorXd>& rewards, const Multipliers* warm) const {
  MOEPS_REQUIRE(rewards.size() >= 2, "rewards.size()", rewards.size(), "needs at least 2 samples");
  RequireFinite("rewards", rewards);
  const Eigen::Index n = rewards.size();
  const Eigen::VectorXd uniform = Eigen::VectorXd::Constant(n, -std::log(static_cast<double>(n)));
  SampleRepsWeights out;
  Eigen::VectorXd lq;
  SolveCategorical(uniform, rewards, options_, std::log(static_cast<double>(n)), warm, &lq, &out.summary);
  out.weights = lq.array().exp();
  out.weights /= out.weights.sum();
  return out;
}

StepResult<Gaussian> SampleReps::Update(const Gaussian& old, const Eigen::Ref<const Eigen::MatrixXd>& samples,
                                        const Eigen::Ref<const Eigen::VectorXd>& rewards,
                                        const Multipliers* warm) const {
  RequireRows("samples", samples, rewards.size(), old.dim());
  SampleRepsWeights w = Weights(rewards, warm);
  StepResult<Gaussian> r{old, w.summary};
  if (!w.summary.accepted) return r;
  r.distribution = WeightedMaximumLikelihood(samples, w.weights);
  r.summary.entropy_before = old.Entropy();
  r.summary.entropy_after = r.distribution.Entropy();
  return r;
}

StepResult<LinearGaussian> SampleReps::Update(const LinearGaussian& old,
                                              const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                                              const Eigen::Ref<const Eigen::MatrixXd>& theta,
                                              const Eigen::Ref<const Eigen::VectorXd>& rewards,
                                              const Multipliers* warm) const {
  RequireRows("contexts", contexts, rewards.size(), old.context_dim());
  RequireRows("theta", theta, rewards.size(), old.dim());
  SampleRepsWeights w = Weights(rewards, warm);
  StepResult<LinearGaussian> r{old, w.summary};
  if (!w.summary.accepted) return r;
  r.distribution = WeightedMaximumLikelihood(contexts, theta, w.weights);
  r.summary.entropy_before = old.Entropy();
  r.summary.entropy_after = r.distribution.Entropy();
  return r;
}

Gaussian WeightedMaximumLikelihood(const Eigen::Ref<const Eigen::MatrixXd>& x,
                                   const Eigen::Ref<const Eigen::VectorXd>& w, double floor) {
  MOEPS_REQUIRE(w.size() == x.rows(), "weights.size()", w.size(), "must equal the number of samples");
  RequireFinite("samples", x);
  RequireFinite("weights", w);
  MOEPS_REQUIRE((w.array() >= 0).all() && w.sum() > 0, "weights", "negative or zero sum",
                "must be >= 0 with a positive sum");
  const Eigen::VectorXd wn = w / w.sum();
  const Eigen::VectorXd mean = x.transpose() * wn;
  const Eigen::MatrixXd c = x.rowwise() - mean.transpose();
  Eigen::MatrixXd cov = c.transpose() * wn.asDiagonal() * c;
  cov.diagonal().array() += floor;
  return Gaussian(mean, 0.5 * (cov + cov.transpose()));
}

LinearGaussian WeightedMaximumLikelihood(const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                                         const Eigen::Ref<const Eigen::MatrixXd>& theta,
                                         const Eigen::Ref<const Eigen::VectorXd>& w, double ridge, double floor) {
  const Eigen::Index n = contexts.rows(), m = contexts.cols();
  RequireRows("theta", theta, n, -1);
  MOEPS_REQUIRE(w.size() == n, "weights.size()", w.size(), "must equal the number of samples");
  RequireFinite("contexts", contexts);
  RequireFinite("theta", theta);
  RequireFinite("weights", w);
  MOEPS_REQUIRE((w.array() >= 0).all() && w.sum() > 0, "weights", "negative or zero sum",
                "must be >= 0 with a positive sum");
  const Eigen::VectorXd wn = w / w.sum();
  Eigen::MatrixXd X(n, m + 1);
  X.leftCols(m) = contexts;
  X.col(m).setOnes();
  Eigen::MatrixXd normal = X.transpose() * wn.asDiagonal() * X;
  normal.diagonal().head(m).array() += ridge;
  const Eigen::MatrixXd beta = normal.ldlt().solve(X.transpose() * wn.asDiagonal() * theta);  // (m+1) x d
  const Eigen::MatrixXd resid = theta - X * beta;
  Eigen::MatrixXd cov = resid.transpose() * wn.asDiagonal() * resid;
  cov.diagonal().array() += floor;
  return LinearGaussian(beta.topRows(m).transpose(), beta.row(m).transpose(), 0.5 * (cov + cov.transpose()));
}

}  // namespace moeps
