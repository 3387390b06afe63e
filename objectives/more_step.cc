#include "moeps/objectives/more_step.h"

#include <chrono>
#include <cmath>
#include <limits>

#include "moeps/objectives/surrogate_ridge.h"
#include "moeps/common/check.h"
#include "moeps/common/numbers.h"

namespace moeps {

namespace {

using Clock = std::chrono::steady_clock;
double Seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

void RequireValid(const StepOptions& o) {
  std::string why;
  if (!o.IsValid(&why)) throw std::invalid_argument(why);
}

std::shared_ptr<const QuadraticFitter> OrRidge(std::shared_ptr<const QuadraticFitter> f) {
  return f ? f : std::make_shared<QuadraticRidge>();
}

LinearGaussian AsLinear(const Gaussian& g) {
  return LinearGaussian::FromCholesky(Eigen::MatrixXd(g.dim(), 0), g.mean(), g.cholesky());
}

ContextualQuadraticModel AsContextual(const QuadraticModel& q) {
  ContextualQuadraticModel c;
  c.A = q.A;
  c.B = Eigen::MatrixXd(q.dim(), 0);
  c.a = q.a;
  c.F = Eigen::MatrixXd(0, 0);
  c.f = Eigen::VectorXd(0);
  c.f0 = q.a0;
  return c;
}

Gaussian AsGaussian(const LinearGaussian& lg) { return Gaussian::FromCholesky(lg.offset(), lg.cholesky()); }

// The step shared by MORE and contextual MORE: solve the dual, build the closed-form update, check it.
StepResult<LinearGaussian> GaussianStep(const LinearGaussian& old, const ContextualQuadraticModel& surrogate,
                                        const Eigen::Ref<const Eigen::MatrixXd>& contexts, const StepOptions& o,
                                        const Multipliers* warm, StepSummary summary) {
  StepResult<LinearGaussian> result;
  result.distribution = old;
  summary.accepted = false;
  summary.epsilon = o.epsilon;
  summary.entropy_before = old.Entropy();
  summary.entropy_after = summary.entropy_before;
  summary.entropy_min = EntropyMinimum(o.entropy_bound, summary.entropy_before);
  const auto t0 = Clock::now();
  const GaussianStepDual dual(old, surrogate, contexts, o.epsilon, o.entropy_bonus, o.entropy_bound.enabled,
                              summary.entropy_min);
  std::vector<double> x;
  if (warm && warm->eta > 0 && std::isfinite(warm->eta)) {
    x.push_back(warm->eta);
    if (o.entropy_bound.enabled) x.push_back(std::isfinite(warm->omega) ? std::max(0.0, warm->omega) : 0.0);
  }
  summary.solver = SolveDual(dual, o.solver, &x);
  const auto t1 = Clock::now();
  summary.seconds_dual = Seconds(t0, t1);
  auto finish = [&](const std::string& why) {
    summary.message = why;
    summary.seconds_update = Seconds(t1, Clock::now());
    result.summary = summary;
    return result;
  };
  if (!summary.solver.IsUsable()) return finish("dual solve failed: " + summary.solver.message);
  summary.eta = x[0];
  summary.omega = o.entropy_bound.enabled ? x[1] : 0.0;
  LinearGaussian updated;
  if (!dual.NewDistribution(summary.eta, summary.omega, &updated))
    return finish("the updated covariance is not positive definite at the dual's solution");
  double kl = 0, h = 0;
  if (!dual.KlAndEntropy(summary.eta, summary.omega, &kl, &h)) return finish("KL of the update is not finite");
  summary.kl = kl;
  summary.entropy_after = h;
  if (kl > o.epsilon * (1.0 + o.kl_slack)) {
    summary.entropy_after = summary.entropy_before;
    return finish("diverging step: KL " + FormatDouble(kl) + " > epsilon " + FormatDouble(o.epsilon));
  }
  if (o.entropy_bound.enabled && h < summary.entropy_min - 1e-6 * std::max(1.0, std::abs(summary.entropy_min))) {
    summary.entropy_after = summary.entropy_before;
    return finish("entropy " + FormatDouble(h) + " below its bound " + FormatDouble(summary.entropy_min));
  }
  summary.accepted = true;
  result.distribution = std::move(updated);
  return finish("");
}

}  // namespace

double EntropyMinimum(const EntropyBoundOptions& bound, double entropy_old) {
  if (!bound.enabled) return -std::numeric_limits<double>::infinity();
  return bound.gamma * (entropy_old - bound.h0) + bound.h0;
}

GaussianStepDual MakeMoreDual(const Gaussian& old, const QuadraticModel& surrogate, const StepOptions& o) {
  RequireValid(o);
  return GaussianStepDual(AsLinear(old), AsContextual(surrogate), Eigen::MatrixXd(1, 0), o.epsilon, o.entropy_bonus,
                          o.entropy_bound.enabled, EntropyMinimum(o.entropy_bound, old.Entropy()));
}

GaussianStepDual MakeContextualMoreDual(const LinearGaussian& old, const ContextualQuadraticModel& surrogate,
                                        const Eigen::Ref<const Eigen::MatrixXd>& contexts, const StepOptions& o) {
  RequireValid(o);
  return GaussianStepDual(old, surrogate, contexts, o.epsilon, o.entropy_bonus, o.entropy_bound.enabled,
                          EntropyMinimum(o.entropy_bound, old.Entropy()));
}

// ------------------------------------------------------------------------------------------------ MoreStep

MoreStep::MoreStep(StepOptions options, std::shared_ptr<const QuadraticFitter> fitter)
    : options_(std::move(options)), fitter_(OrRidge(std::move(fitter))) {
  RequireValid(options_);
}

StepResult<Gaussian> MoreStep::Update(const Gaussian& old, const QuadraticModel& surrogate,
                                      const Multipliers* warm) const {
  MOEPS_REQUIRE(surrogate.dim() == old.dim(), "surrogate.dim()", surrogate.dim(),
                "must equal the distribution's dimension (" + std::to_string(old.dim()) + ")");
  StepResult<LinearGaussian> r =
      GaussianStep(AsLinear(old), AsContextual(surrogate), Eigen::MatrixXd(1, 0), options_, warm, StepSummary{});
  return {r.summary.accepted ? AsGaussian(r.distribution) : old, r.summary};
}

StepResult<Gaussian> MoreStep::Update(const Gaussian& old, const Eigen::Ref<const Eigen::MatrixXd>& samples,
                                      const Eigen::Ref<const Eigen::VectorXd>& rewards,
                                      const Eigen::Ref<const Eigen::VectorXd>& weights, const Multipliers* warm) const {
  const auto t0 = Clock::now();
  const QuadraticFit fit = FitGaussianSurrogate(*fitter_, old, samples, rewards, weights);
  StepSummary base;
  base.surrogate = fit.diagnostics;
  base.seconds_fit = Seconds(t0, Clock::now());
  StepResult<LinearGaussian> r =
      GaussianStep(AsLinear(old), AsContextual(fit.model), Eigen::MatrixXd(1, 0), options_, warm, base);
  return {r.summary.accepted ? AsGaussian(r.distribution) : old, r.summary};
}

// -------------------------------------------------------------------------------------- ContextualMoreStep

ContextualMoreStep::ContextualMoreStep(StepOptions options, std::shared_ptr<const QuadraticFitter> fitter)
    : options_(std::move(options)), fitter_(OrRidge(std::move(fitter))) {
  RequireValid(options_);
}

StepResult<LinearGaussian> ContextualMoreStep::Update(const LinearGaussian& old,
                                                      const ContextualQuadraticModel& surrogate,
                                                      const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                                                      const Multipliers* warm) const {
  return GaussianStep(old, surrogate, contexts, options_, warm, StepSummary{});
}

StepResult<LinearGaussian> ContextualMoreStep::Update(const LinearGaussian& old,
                                                      const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                                                      const Eigen::Ref<const Eigen::MatrixXd>& theta,
                                                      const Eigen::Ref<const Eigen::VectorXd>& rewards,
                                                      const Eigen::Ref<const Eigen::VectorXd>& weights,
                                                      const Multipliers* warm) const {
  const auto t0 = Clock::now();
  const ContextualQuadraticFit fit = FitContextualSurrogate(*fitter_, old, contexts, theta, rewards, weights);
  StepSummary base;
  base.surrogate = fit.diagnostics;
  base.seconds_fit = Seconds(t0, Clock::now());
  return GaussianStep(old, fit.model, contexts, options_, warm, base);
}

}  // namespace moeps
