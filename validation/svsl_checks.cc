// RunSvslChecks (svsl_checks.h): docs/formulas.md Sec. 7 items 1-3 on a mixture and on a short training run.
//
// Notation per joint sample i = (o_i, c_i, theta_i) ~ pi(o) pi(c|o) pi(theta|c,o); r = pi(o|c,theta) (responsibility),
// g = pi(o|c) (gating), both rows over o. The derivations (docs/formulas.md Sec. 4):
//   log pi(theta|c) = log pi(theta|c,o) + log g_o - log r_o   and   log pi(c) = log pi(c|o) + log pi(o) - log g_o
// hold for EVERY o, so Eq. 3's integrand  R - alpha log pi(theta|c) - beta log pi(c)  equals
//   R + alpha log r_o + (beta - alpha) log g_o - alpha log pi(theta|c,o) - beta log pi(c|o) - beta log pi(o)
// for every o (the per-sample identity, checked at the sampled o_i).
// For Eq. 11 both J and L(pi; pi~) are estimated with o summed out (E f(o,c,theta) = E_{c,theta} sum_o r_o f and
// E f(o,c) = E_c sum_o g_o f — both unbiased), so that J_i - L_i is exactly the per-sample KL sum
//   alpha KL(r || r~) + (beta - alpha) KL(g || g~)
// up to roundoff; the library's own reward code (ContextRewards at the sampled o) is checked against the same
// KL terms in expectation.
#include "moeps/validation/svsl_checks.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "moeps/models/categorical.h"
#include "moeps/models/random.h"
#include "moeps/objectives/svsl/svsl.h"
#include "moeps/objectives/svsl/config.h"
#include "moeps/objectives/svsl/trainer.h"
#include "moeps/rollouts/planar_reacher.h"
#include "moeps/common/check.h"

namespace moeps::validation {
namespace {

using Clock = std::chrono::steady_clock;
constexpr double kInf = std::numeric_limits<double>::infinity();
// The tolerance of a check that only reports a value (always passed).
constexpr double kReportOnly = 1e300;

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

CheckResult Make(const std::string& name, double value, double tolerance, const std::string& detail) {
  CheckResult r;
  r.name = name;
  r.value = std::isnan(value) ? kInf : value;
  r.tolerance = tolerance;
  r.passed = r.value <= tolerance;
  r.detail = detail;
  return r;
}

// R(c, theta): the planar reacher's reward for (m, d) = (2, 10), else a fixed smooth quadratic.
class Reward {
 public:
  Reward(int m, int d) : reacher_(m == 2 && d == PlanarReacher::kLinks) {
    w_.resize(d, m);
    b_.resize(d);
    for (int i = 0; i < d; ++i) {
      b_(i) = 0.5 * std::cos(1.0 + i);
      for (int j = 0; j < m; ++j) w_(i, j) = 0.3 * std::sin(1.0 + i + 2.0 * j);
    }
  }
  bool is_reacher() const { return reacher_; }
  Eigen::VectorXd operator()(const Eigen::MatrixXd& c, const Eigen::MatrixXd& theta) const {
    if (reacher_) {
      TaskOutcome out;
      task_.Evaluate(c, theta, &out);
      return out.reward;
    }
    const Eigen::MatrixXd res = theta - c * w_.transpose() - Eigen::VectorXd::Ones(c.rows()) * b_.transpose();
    return -res.rowwise().squaredNorm();
  }
  std::string name() const { return reacher_ ? "planar-reacher reward" : "quadratic reward -|theta - W c - b|^2"; }

 private:
  bool reacher_;
  PlanarReacher task_;
  Eigen::MatrixXd w_;
  Eigen::VectorXd b_;
};

// A random lower-triangular factor with diagonal in [lo, hi] and small off-diagonal entries.
Eigen::MatrixXd RandomCholesky(int n, double lo, double hi, Rng& rng) {
  Eigen::MatrixXd l = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i < n; ++i) {
    l(i, i) = lo + (hi - lo) * rng.Uniform();
    for (int j = 0; j < i; ++j) l(i, j) = 0.3 * lo * rng.Normal();
  }
  return l;
}

// pi~: every number of `model` moved a little (shift_expert = 0: the experts are kept, only the context
// distributions and the prior move — which makes the gating KL dominate).
Mixture Perturbed(const Mixture& model, double shift_context, double shift_expert, std::uint64_t seed) {
  Rng rng(seed);
  Mixture out(model.context_dim(), model.parameter_dim());
  const int m = model.context_dim(), d = model.parameter_dim();
  for (int o = 0; o < model.size(); ++o) {
    const Gaussian& g = model.context(o);
    Eigen::VectorXd mu = g.mean() + shift_context * (g.cholesky() * rng.StandardNormal(m, 1));
    Eigen::MatrixXd lc = g.cholesky() * (1.0 + 0.2 * shift_context * (rng.Uniform() - 0.5));
    const LinearGaussian& e = model.expert(o);
    Eigen::VectorXd k = e.offset() + shift_expert * (e.cholesky() * rng.StandardNormal(d, 1));
    Eigen::MatrixXd gain = e.gain() + 0.1 * shift_expert * rng.StandardNormal(d, m);
    Eigen::MatrixXd le = e.cholesky() * (1.0 + 0.2 * shift_expert * (rng.Uniform() - 0.5));
    out.Add(LinearGaussian::FromCholesky(gain, k, le), Gaussian::FromCholesky(mu, lc));
  }
  Eigen::VectorXd logits = model.prior().log_probabilities();
  for (Eigen::Index o = 0; o < logits.size(); ++o)
    if (std::isfinite(logits(o))) logits(o) += 0.5 * shift_context * rng.Normal();
  out.SetPrior(Categorical::FromLogits(logits));
  return out;
}

// Standard error of the mean of v.
double StdErr(const Eigen::VectorXd& v) {
  const double n = static_cast<double>(v.size());
  if (n < 2) return kInf;
  const double mean = v.mean();
  return std::sqrt((v.array() - mean).square().sum() / (n - 1) / n);
}

// |x| / se in standard errors; 0 when both are 0 (e.g. a one-component model, where every term vanishes).
double InSe(double x, double se) {
  if (x == 0) return 0.0;
  return se > 0 ? std::abs(x) / se : kInf;
}

// sum_o exp(lp_o) * x_o with the convention 0 * anything = 0.
double Expect(const Eigen::Ref<const Eigen::RowVectorXd>& lp, const Eigen::Ref<const Eigen::RowVectorXd>& x) {
  double s = 0;
  for (Eigen::Index o = 0; o < lp.size(); ++o) {
    const double p = std::exp(lp(o));
    if (p > 0) s += p * x(o);
  }
  return s;
}

// Everything a check needs about one batch of joint samples under one mixture.
struct Batch {
  std::vector<int> comp;
  Eigen::MatrixXd c, theta;
  Eigen::VectorXd reward;
};

struct Logs {
  Eigen::MatrixXd resp, gating, expert, context;  // N x K
  Eigen::VectorXd density, marginal;              // log pi(theta|c), log pi(c)
  Eigen::VectorXd prior;                          // K
};

Logs ComputeLogs(const Mixture& mix, const Batch& b) {
  Logs l;
  l.resp = mix.LogResponsibilities(b.c, b.theta);
  l.gating = mix.LogGating(b.c);
  l.expert = mix.LogExpertDensities(b.c, b.theta);
  l.context = mix.LogContextDensities(b.c);
  l.density = mix.LogDensity(b.c, b.theta);
  l.marginal = mix.LogContextMarginal(b.c);
  l.prior = mix.prior().log_probabilities();
  return l;
}

// ---------------------------------------------------------------------------------------- Eq. 3 = Eq. 4

void Eq3Eq4(const Mixture& mix, const Batch& b, const Logs& l, double alpha, double beta,
            std::vector<CheckResult>* out) {
  const Eigen::Index n = b.c.rows();
  double worst_rel = 0, worst_abs = 0;
  Eigen::VectorXd eq3(n), first(n), rest(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const int o = b.comp[i];
    eq3(i) = b.reward(i) - alpha * l.density(i) - beta * l.marginal(i);
    first(i) = b.reward(i) + alpha * l.resp(i, o) + (beta - alpha) * l.gating(i, o);
    rest(i) = -alpha * l.expert(i, o) - beta * l.context(i, o) - beta * l.prior(o);
    const double eq4 = first(i) + rest(i);
    const double scale = std::abs(b.reward(i)) +
                         alpha * (std::abs(l.density(i)) + std::abs(l.resp(i, o)) + std::abs(l.expert(i, o))) +
                         beta * (std::abs(l.marginal(i)) + std::abs(l.context(i, o)) + std::abs(l.prior(o))) +
                         std::abs(beta - alpha) * std::abs(l.gating(i, o));
    const double d = std::abs(eq3(i) - eq4);
    worst_abs = std::max(worst_abs, std::isnan(d) ? kInf : d);
    worst_rel = std::max(worst_rel, std::isnan(d) ? kInf : d / std::max(1.0, scale));
  }
  out->push_back(Make("svsl.eq3_eq4.per_sample", worst_rel, 1e-10,
                      "max |Eq3_i - Eq4_i| / max(1, sum of |terms|) over n = " + std::to_string(n) +
                          " joint samples; max abs diff " + Num(worst_abs) + "; alpha " + Num(alpha) + ", beta " +
                          Num(beta)));

  // Eq. 4's second line in closed form.
  const Eigen::VectorXd p = mix.prior().probabilities();
  double analytic = beta * mix.prior().Entropy();
  for (int o = 0; o < mix.size(); ++o)
    analytic += p(o) * (alpha * mix.expert(o).Entropy() + beta * mix.context(o).Entropy());
  const double j3 = eq3.mean();
  const double j4 = first.mean() + analytic;
  // Shared samples: J3_hat - J4_hat = mean(rest) - analytic exactly, so its standard error is rest's.
  const double se = StdErr(rest);
  const double z = InSe(j3 - j4, se);
  out->push_back(Make("svsl.eq3_eq4.expectation", z, 3.0,
                      "|J_Eq3 - J_Eq4(analytic entropies)| in paired MC standard errors; n = " + std::to_string(n) +
                          ", J_Eq3 = " + Num(j3) + " (se " + Num(StdErr(eq3)) + "), J_Eq4 = " + Num(j4) + ", diff " +
                          Num(j3 - j4) + ", paired se " + Num(se)));
}

// ------------------------------------------------------------------------------------------- Eq. 11

struct GapEstimates {
  Eigen::VectorXd gap;  // J_i - L_i (o summed out)
  Eigen::VectorXd kl;   // alpha KL(r||r~) + (beta-alpha) KL(g||g~) per sample (Categorical::KL)
  Eigen::VectorXd kl_resp, kl_gating;
  Eigen::VectorXd library_gap;  // from ContextRewards at the sampled o
  double worst_identity = 0;    // max |gap_i - kl_i| / max(1, |J_i|, |L_i|)
  double j = 0, l = 0;          // the means of J_i, L_i
};

GapEstimates Gap(const Mixture& mix, const Mixture& aux, const Batch& b, const Logs& lg, double alpha, double beta) {
  const Eigen::Index n = b.c.rows();
  const int k = mix.size();
  const Eigen::MatrixXd resp_aux = aux.LogResponsibilities(b.c, b.theta);
  const Eigen::MatrixXd gating_aux = aux.LogGating(b.c);
  GapEstimates g;
  g.gap.resize(n);
  g.kl.resize(n);
  g.kl_resp.resize(n);
  g.kl_gating.resize(n);
  Eigen::VectorXd js(n), ls(n);
  Eigen::RowVectorXd ctx_prior(k);
  for (Eigen::Index i = 0; i < n; ++i) {
    // Shared terms E_i = -alpha sum_o r_o log pi(theta|c,o) - beta sum_o g_o [log pi(c|o) + log pi(o)].
    ctx_prior = lg.context.row(i) + lg.prior.transpose();
    const double shared =
        -alpha * Expect(lg.resp.row(i), lg.expert.row(i)) - beta * Expect(lg.gating.row(i), ctx_prior);
    js(i) = b.reward(i) + alpha * Expect(lg.resp.row(i), lg.resp.row(i)) +
            (beta - alpha) * Expect(lg.gating.row(i), lg.gating.row(i)) + shared;
    ls(i) = b.reward(i) + alpha * Expect(lg.resp.row(i), resp_aux.row(i)) +
            (beta - alpha) * Expect(lg.gating.row(i), gating_aux.row(i)) + shared;
    g.gap(i) = js(i) - ls(i);
    g.kl_resp(i) =
        Categorical::FromLogits(lg.resp.row(i).transpose()).KL(Categorical::FromLogits(resp_aux.row(i).transpose()));
    g.kl_gating(i) = Categorical::FromLogits(lg.gating.row(i).transpose())
                         .KL(Categorical::FromLogits(gating_aux.row(i).transpose()));
    g.kl(i) = alpha * g.kl_resp(i) + (beta - alpha) * g.kl_gating(i);
    const double d = std::abs(g.gap(i) - g.kl(i)) / std::max({1.0, std::abs(js(i)), std::abs(ls(i))});
    g.worst_identity = std::max(g.worst_identity, std::isnan(d) ? kInf : d);
  }
  g.j = js.mean();
  g.l = ls.mean();
  // The library's Eq. 6 reward with pi and with pi~ as auxiliaries, at each sample's own component; its
  // expert-entropy term (which uses the auxiliary's experts) is taken out, so the difference is
  // alpha log(r/r~) + (beta-alpha) log(g/g~) at the sampled o.
  const SvslCoefficients coef{alpha, beta, true};
  g.library_gap.resize(n);
  for (int o = 0; o < k; ++o) {
    std::vector<Eigen::Index> rows;
    for (Eigen::Index i = 0; i < n; ++i)
      if (b.comp[i] == o) rows.push_back(i);
    if (rows.empty()) continue;
    const Eigen::Index no = static_cast<Eigen::Index>(rows.size());
    Eigen::MatrixXd c(no, b.c.cols()), th(no, b.theta.cols());
    Eigen::VectorXd r(no);
    for (Eigen::Index j = 0; j < no; ++j) {
      c.row(j) = b.c.row(rows[j]);
      th.row(j) = b.theta.row(rows[j]);
      r(j) = b.reward(rows[j]);
    }
    const Eigen::VectorXd with_pi = ContextRewards(mix, o, c, th, r, coef).array() - alpha * mix.expert(o).Entropy();
    const Eigen::VectorXd with_aux = ContextRewards(aux, o, c, th, r, coef).array() - alpha * aux.expert(o).Entropy();
    for (Eigen::Index j = 0; j < no; ++j) g.library_gap(rows[j]) = with_pi(j) - with_aux(j);
  }
  return g;
}

void Eq11(const Mixture& mix, const Batch& b, const Logs& lg, double alpha, double beta, std::uint64_t seed,
          std::vector<CheckResult>* out) {
  const Eigen::Index n = b.c.rows();
  const std::string coeffs = "alpha " + Num(alpha) + ", beta " + Num(beta) + ", n = " + std::to_string(n);
  {
    const Mixture aux = Perturbed(mix, 0.5, 0.5, seed ^ 0xa11ceULL);
    const GapEstimates g = Gap(mix, aux, b, lg, alpha, beta);
    const double mean_gap = g.gap.mean(), mean_kl = g.kl.mean();
    const double mean_rel = std::abs(mean_gap - mean_kl) / std::max({1.0, std::abs(g.j), std::abs(g.l)});
    out->push_back(
        Make("svsl.eq11.identity", std::max(g.worst_identity, mean_rel), 1e-10,
             "J - L = alpha E KL(resp) + (beta-alpha) E KL(gating), pi~ perturbed; max per-sample rel. diff " +
                 Num(g.worst_identity) + ", of the means " + Num(mean_rel) + "; J = " + Num(g.j) + ", L = " + Num(g.l) +
                 ", J - L = " + Num(mean_gap) + " = " + Num(alpha) + " x " + Num(g.kl_resp.mean()) + " + " +
                 Num(beta - alpha) + " x " + Num(g.kl_gating.mean()) + "; " + coeffs));
    const Eigen::VectorXd diff = g.library_gap - g.kl;
    const double se = StdErr(diff);
    const double z = InSe(diff.mean(), se);
    out->push_back(Make("svsl.eq11.library_rewards", z, 3.0,
                        "gap from ContextRewards(pi) - ContextRewards(pi~) at the sampled o vs the KL terms, in "
                        "paired MC standard errors: mean " +
                            Num(g.library_gap.mean()) + " vs " + Num(mean_kl) + " (se " + Num(se) + "); " + coeffs));
    const double min_gap = g.kl.minCoeff();
    out->push_back(
        Make("svsl.eq11.gap_nonnegative", std::max(0.0, -min_gap), 1e-12,
             "beta >= alpha: min per-sample gap " + Num(min_gap) + ", mean gap " + Num(mean_kl) + "; " + coeffs));
  }
  {
    // beta < alpha: only the context distributions move, so the gating KL dominates.
    const double a2 = 1.0, b2 = 0.2;
    const Mixture aux = Perturbed(mix, 0.7, 0.0, seed ^ 0xbe7aULL);
    const GapEstimates g = Gap(mix, aux, b, lg, a2, b2);
    const double gap = g.kl.mean();
    CheckResult r = Make("svsl.eq11.beta_below_alpha", gap, kReportOnly,
                         std::string(gap < 0 ? "bound can fail when beta < alpha: gap = "
                                             : "bound can fail when beta < alpha (not on these samples): gap = ") +
                             Num(gap) + " = " + Num(a2) + " x " + Num(g.kl_resp.mean()) + " + " + Num(b2 - a2) + " x " +
                             Num(g.kl_gating.mean()) + "; alpha " + Num(a2) + ", beta " + Num(b2) +
                             ", pi~ moves only pi(c|o), pi(o); a report, not a requirement");
    r.passed = true;
    out->push_back(r);
  }
  {
    const Mixture aux = Mixture::Parse(mix.Serialize(), "copy");
    const GapEstimates g = Gap(mix, aux, b, lg, alpha, beta);
    const double worst =
        std::max({g.gap.cwiseAbs().maxCoeff(), g.kl.cwiseAbs().maxCoeff(), g.library_gap.cwiseAbs().maxCoeff()});
    out->push_back(Make("svsl.eq11.tight", worst, 1e-12,
                        std::string("pi~ = pi (Serialize/Parse copy, ") + (aux == mix ? "==" : "NOT ==") +
                            "): max |J_i - L_i|, |KL_i| and |library gap_i|; " + coeffs));
  }
}

// ------------------------------------------------------------------------------------ monotone improvement

void Monotone(std::uint64_t seed, std::vector<CheckResult>* out) {
  const PlanarReacher task;
  SvslConfig cfg = SvslConfig::Preset("planar-reacher");
  cfg.components = 1;
  cfg.iterations_per_component = 60;
  cfg.prior_iterations = 0;
  SvslRunSettings run;
  run.seed = seed;
  const double alpha = cfg.alpha, beta = cfg.beta;
  SampleEvaluator eval = [&task](const Eigen::MatrixXd& c, const Eigen::MatrixXd& th, SampleEvaluation* ev) {
    TaskOutcome o;
    task.Evaluate(c, th, &o);
    ev->reward = o.reward;
    ev->success = task.Success(o);
  };
  SvslTrainer trainer(cfg, task.context_lower(), task.context_upper(), task.parameter_dim(), eval, run);
  const int n = 20000, every = 5;
  // Eq. 3 per sample with common random numbers: the same seed for every estimate.
  auto estimate = [&](Eigen::VectorXd* per_sample) {
    Rng rng(seed ^ 0xc0ffeeULL);
    Batch b;
    trainer.model().SampleJoint(n, rng, &b.comp, &b.c, &b.theta);
    TaskOutcome o;
    task.Evaluate(b.c, b.theta, &o);
    *per_sample =
        o.reward - alpha * trainer.model().LogDensity(b.c, b.theta) - beta * trainer.model().LogContextMarginal(b.c);
  };
  Eigen::VectorXd prev, cur;
  std::vector<double> js, zs;
  double worst = -kInf, worst_drop = 0, worst_unpaired = -kInf;
  double prev_se = 0;
  long worst_at = 0;
  int estimates = 0;
  while (!trainer.done()) {
    trainer.Step();
    const long it = trainer.iteration();
    if (it != 1 && it % every != 0 && !trainer.done()) continue;
    estimate(&cur);
    ++estimates;
    js.push_back(cur.mean());
    if (prev.size()) {
      const Eigen::VectorXd d = prev - cur;  // > 0: a decrease
      const double se = StdErr(d);
      const double z = d.mean() / std::max(se, 1e-300);
      zs.push_back(z);
      worst_unpaired = std::max(worst_unpaired, d.mean() / std::hypot(prev_se, StdErr(cur)));
      if (z > worst) {
        worst = z;
        worst_at = it;
        worst_drop = d.mean();
      }
    }
    prev = cur;
    prev_se = StdErr(cur);
  }
  if (zs.empty()) worst = kInf;
  std::string traj;
  for (std::size_t i = 0; i < js.size(); ++i) traj += (i ? " " : "") + Num(js[i]);
  out->push_back(Make("svsl.monotone", worst, 3.0,
                      "SvslTrainer on the planar reacher, components 1, iterations 60 (alpha " + Num(alpha) +
                          ", beta " + Num(beta) + "); J (Eq. 3, n = " + std::to_string(n) +
                          " joint samples, common random numbers) after iteration 1 and every " +
                          std::to_string(every) + ": worst change " + Num(-worst_drop) + " = " + Num(-worst) +
                          " paired se (after iteration " + std::to_string(worst_at) + "), " + Num(-worst_unpaired) +
                          " unpaired se; J: " + traj));
}

}  // namespace

Mixture RandomSvslTestMixture(std::uint64_t seed) {
  Rng rng(seed);
  const int k = 4, m = 2, d = 3;
  const PlanarReacher box;
  const Eigen::VectorXd& lo = box.context_lower();
  const Eigen::VectorXd& hi = box.context_upper();
  Mixture mix(m, d);
  for (int o = 0; o < k; ++o) {
    Eigen::VectorXd mu(m);
    for (int i = 0; i < m; ++i) mu(i) = lo(i) + (hi(i) - lo(i)) * (0.2 + 0.6 * rng.Uniform());
    const Eigen::MatrixXd lc = RandomCholesky(m, 0.3 + 0.3 * o, 0.6 + 0.5 * o, rng);
    // Experts about one to three standard deviations apart (both KL terms of Eq. 11 matter), varied covariances.
    Eigen::VectorXd off = 0.5 * rng.StandardNormal(d, 1);
    off(o % d) += 0.7 * (o + 1);
    const Eigen::MatrixXd gain = 0.1 * rng.StandardNormal(d, m);
    const Eigen::MatrixXd le = RandomCholesky(d, 0.2 + 0.15 * o, 0.5 + 0.3 * o, rng);
    mix.Add(LinearGaussian::FromCholesky(gain, off, le), Gaussian::FromCholesky(mu, lc));
  }
  Eigen::VectorXd p(k);
  p << 0.1, 0.2, 0.3, 0.4;
  mix.SetPrior(Categorical::FromProbabilities(p));
  return mix;
}

std::vector<CheckResult> RunSvslChecks(const Mixture* model, std::uint64_t seed) {
  std::vector<CheckResult> out;
  Mixture random;
  if (!model) random = RandomSvslTestMixture(seed);
  const Mixture& mix = model ? *model : random;
  Guarded("svsl.objective", &out, [&] {
    MOEPS_REQUIRE(mix.size() >= 1, "model.size()", mix.size(), "the model has no components");
    const double alpha = 0.3, beta = 1.0;
    const int n = 100000;
    Rng rng(seed ^ 0x5e5eULL);
    Batch b;
    mix.SampleJoint(n, rng, &b.comp, &b.c, &b.theta);
    const Reward reward(mix.context_dim(), mix.parameter_dim());
    b.reward = reward(b.c, b.theta);
    const Logs lg = ComputeLogs(mix, b);
    const std::size_t first = out.size();
    Eq3Eq4(mix, b, lg, alpha, beta, &out);
    Eq11(mix, b, lg, alpha, beta, seed, &out);
    const std::string what = std::string(model ? "given model" : "random model") + " (K " + std::to_string(mix.size()) +
                             ", m " + std::to_string(mix.context_dim()) + ", d " + std::to_string(mix.parameter_dim()) +
                             "), " + reward.name();
    for (std::size_t i = first; i < out.size(); ++i) out[i].detail += "; " + what;
  });
  Guarded("svsl.monotone", &out, [&] { Monotone(seed, &out); });
  return out;
}

}  // namespace moeps::validation
