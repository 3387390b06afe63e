// LaDiPS, reconstructed: one step (ladips_step.h).
#include "moeps/objectives/ladips_step.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "moeps/common/check.h"
#include "moeps/common/numbers.h"
#include "moeps/common/thread_pool.h"
#include "moeps/models/linalg.h"
#include "moeps/objectives/more_step.h"
#include "moeps/objectives/surrogate_ridge.h"

namespace moeps {

namespace {

constexpr double kEtaMin = 1e-12;
constexpr double kOmegaMax = 1e12;

}  // namespace

bool LadipsOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!(epsilon > 0) || !std::isfinite(epsilon))
    return fail(FieldMessage("ladips.epsilon", epsilon, "must be positive and finite"));
  if (!(epsilon_gating > 0) || !std::isfinite(epsilon_gating))
    return fail(FieldMessage("ladips.epsilon_gating", epsilon_gating, "must be positive and finite"));
  if (!std::isfinite(gating_entropy_min))
    return fail(FieldMessage("ladips.gating_entropy_min", gating_entropy_min, "must be finite"));
  if (!(min_effective_samples >= 0) || !std::isfinite(min_effective_samples))
    return fail(FieldMessage("ladips.min_effective_samples", min_effective_samples, "must be >= 0 and finite"));
  if (!(weight_trim >= 0 && weight_trim < 1))
    return fail(FieldMessage("ladips.weight_trim", weight_trim, "must be in [0, 1)"));
  if (!(kl_context_fraction >= 0 && kl_context_fraction <= 1))
    return fail(FieldMessage("ladips.kl_context_fraction", kl_context_fraction, "must be in [0, 1]"));
  if (!(kl_slack >= 0) || !std::isfinite(kl_slack))
    return fail(FieldMessage("ladips.kl_slack", kl_slack, "must be >= 0 and finite"));
  if (!(entropy_slack >= 0) || !std::isfinite(entropy_slack))
    return fail(FieldMessage("ladips.entropy_slack", entropy_slack, "must be >= 0 and finite"));
  if (!(ridge >= 0) || !std::isfinite(ridge)) return fail(FieldMessage("ladips.ridge", ridge, "must be >= 0"));
  if (!(gating_covariance_cap >= 1) || !std::isfinite(gating_covariance_cap))
    return fail(FieldMessage("ladips.gating_covariance_cap", gating_covariance_cap, "must be >= 1 and finite"));
  if (!(gating_error_max > 0) || !std::isfinite(gating_error_max))
    return fail(FieldMessage("ladips.gating_error_max", gating_error_max, "must be positive and finite"));
  std::string s;
  if (!solver.IsValid(&s)) return fail("ladips." + s);
  return true;
}

// ------------------------------------------------------------------------------------------------ the gating dual
LadipsGatingDual::LadipsGatingDual(const Eigen::Ref<const Eigen::MatrixXd>& log_gating,
                                   const Eigen::Ref<const Eigen::MatrixXd>& values, double epsilon_gating, double alpha)
    : l_(log_gating), v_(values), epsilon_(epsilon_gating), alpha_(alpha) {
  MOEPS_REQUIRE(l_.rows() >= 1 && l_.cols() >= 1, "log_gating",
                std::to_string(l_.rows()) + " x " + std::to_string(l_.cols()),
                "needs at least one context and one option");
  RequireRows("values", v_, l_.rows(), l_.cols());
  RequireFinite("values", v_);
  MOEPS_REQUIRE(!l_.array().isNaN().any() && (l_.array() < std::numeric_limits<double>::infinity()).all(), "log_gating",
                "NaN or +inf", "must be log-probabilities");
  MOEPS_REQUIRE(epsilon_ > 0 && std::isfinite(epsilon_), "epsilon_gating", epsilon_, "must be positive and finite");
  MOEPS_REQUIRE(std::isfinite(alpha_), "alpha", alpha_, "must be finite");
  // A -inf log-probability would make eta l - inf; any value this low contributes nothing either way.
  l_ = l_.array().max(-1e300).matrix();
  const double mean = v_.mean();
  const double sd = std::sqrt((v_.array() - mean).square().mean());
  eta0_ = sd > 0 ? sd : 1.0;
}

void LadipsGatingDual::Bounds(double* lower, double* upper) const {
  lower[0] = kEtaMin;
  upper[0] = std::numeric_limits<double>::infinity();
  lower[1] = 0;
  upper[1] = kOmegaMax;
}

void LadipsGatingDual::InitialPoint(double* x) const {
  x[0] = eta0_;
  x[1] = 0;
}

double LadipsGatingDual::GradientScale(int i) const { return i == 0 ? epsilon_ : std::max(1.0, std::abs(alpha_)); }

bool LadipsGatingDual::DivergenceBound(int i, double* bound) const {
  if (i != 0) return false;
  *bound = epsilon_;
  return true;
}

LadipsGatingDual::Tilted& LadipsGatingDual::Scratch() {
  thread_local Tilted t;
  return t;
}

bool LadipsGatingDual::Tilt(const double* x, Tilted* t) const {
  const double eta = x[0], omega = x[1];
  if (!(eta > 0) || !(omega >= 0) || !std::isfinite(eta) || !std::isfinite(omega)) return false;
  t->s = eta + omega;
  t->u = (eta * l_ + v_) / t->s;
  // One exp per entry: p = exp(u - max) / sum, log p = u - (max + log sum).
  t->mx = t->u.rowwise().maxCoeff();
  t->p = (t->u.colwise() - t->mx).array().exp().matrix();
  t->sums = t->p.rowwise().sum();
  t->lse = t->mx + t->sums.array().log().matrix();
  if (!t->lse.allFinite()) return false;
  t->p = t->p.array().colwise() / t->sums.array();
  t->log_pi = t->u.colwise() - t->lse;
  return true;
}

bool LadipsGatingDual::LogGating(const double* x, Eigen::MatrixXd* log_pi) const {
  Tilted& t = Scratch();
  if (!Tilt(x, &t)) return false;
  *log_pi = t.log_pi;
  return true;
}

double LadipsGatingDual::MeanKl(const Eigen::Ref<const Eigen::MatrixXd>& log_pi) const {
  const Eigen::ArrayXXd p = log_pi.array().exp();
  // 0 log 0 = 0: an entry with p = 0 contributes nothing whatever its logs are.
  const Eigen::ArrayXXd terms = (p > 0).select(p * (log_pi.array() - l_.array()), 0.0);
  return terms.sum() / static_cast<double>(l_.rows());
}

double LadipsGatingDual::MeanEntropy(const Eigen::Ref<const Eigen::MatrixXd>& log_pi) {
  const Eigen::ArrayXXd p = log_pi.array().exp();
  const Eigen::ArrayXXd terms = (p > 0).select(p * log_pi.array(), 0.0);
  return -terms.sum() / static_cast<double>(log_pi.rows());
}

bool LadipsGatingDual::Evaluate(const double* x, double* value, double* gradient) const {
  Tilted& t = Scratch();
  if (!Tilt(x, &t)) return false;
  const double eta = x[0], omega = x[1];
  *value = eta * epsilon_ - omega * alpha_ + t.s * t.lse.mean();
  if (!std::isfinite(*value)) return false;
  if (gradient) {
    // KL and entropy from the same p (an entry with p = 0 contributes nothing: 0 log 0 = 0).
    const Eigen::ArrayXXd& p = t.p.array();
    const double n = static_cast<double>(l_.rows());
    gradient[0] = epsilon_ - (p > 0).select(p * (t.log_pi.array() - l_.array()), 0.0).sum() / n;
    gradient[1] = -(p > 0).select(p * t.log_pi.array(), 0.0).sum() / n - alpha_;
    if (!std::isfinite(gradient[0]) || !std::isfinite(gradient[1])) return false;
  }
  return true;
}

namespace {

// (1/(sM)) sum_i Cov_i(a, b) under p(.|c_i) for per-entry arrays a, b (masked where p = 0).
double MeanCovariance(const Eigen::ArrayXXd& p, const Eigen::ArrayXXd& a, const Eigen::ArrayXXd& b, double scale) {
  const Eigen::ArrayXd ma = (p * a).rowwise().sum(), mb = (p * b).rowwise().sum();
  return ((p * a * b).rowwise().sum() - ma * mb).sum() * scale;
}

}  // namespace

bool LadipsGatingDual::Hessian(const double* x, double* hessian) const {
  Tilted& t = Scratch();
  if (!Tilt(x, &t)) return false;
  // Per context the covariance under p of a = l - u and b = -u, summed over the contexts.
  const Eigen::ArrayXXd& p = t.p.array();
  t.a = (p > 0).select(l_.array() - t.u.array(), 0.0);
  t.b = (p > 0).select(-t.u.array(), 0.0);
  const double scale = 1.0 / (t.s * static_cast<double>(t.u.rows()));
  hessian[0] = MeanCovariance(p, t.a, t.a, scale);
  hessian[1] = hessian[2] = MeanCovariance(p, t.a, t.b, scale);
  hessian[3] = MeanCovariance(p, t.b, t.b, scale);
  return std::isfinite(hessian[0]) && std::isfinite(hessian[1]) && std::isfinite(hessian[3]);
}

bool LadipsGatingDual::SecondDerivative(const double* x, int i, double* d2) const {
  // One diagonal entry of the Hessian: one covariance, not three.
  Tilted& t = Scratch();
  if (i < 0 || i > 1 || !Tilt(x, &t)) return false;
  const Eigen::ArrayXXd& p = t.p.array();
  if (i == 0) t.a = (p > 0).select(l_.array() - t.u.array(), 0.0);
  else t.a = (p > 0).select(-t.u.array(), 0.0);
  *d2 = MeanCovariance(p, t.a, t.a, 1.0 / (t.s * static_cast<double>(t.u.rows())));
  return std::isfinite(*d2);
}

// ------------------------------------------------------------------------------------------------ option values
Eigen::VectorXd ContextQuadratic::Evaluate(const Eigen::Ref<const Eigen::MatrixXd>& contexts) const {
  const Eigen::MatrixXd cb = contexts * B;
  return (-0.5 * (cb.array() * contexts.array()).rowwise().sum()).matrix() + contexts * b +
         Eigen::VectorXd::Constant(contexts.rows(), b0);
}

ContextQuadratic ExpectedSurrogateValue(const ContextualQuadraticModel& r, const LinearGaussian& expert) {
  MOEPS_REQUIRE(r.dim() == expert.dim() && r.context_dim() == expert.context_dim(), "surrogate",
                std::to_string(r.dim()) + " x " + std::to_string(r.context_dim()),
                "must have the expert's dimensions " + std::to_string(expert.dim()) + " x " +
                    std::to_string(expert.context_dim()));
  const Eigen::MatrixXd& K = expert.gain();
  const Eigen::VectorXd& k = expert.offset();
  const Eigen::MatrixXd A = 0.5 * (r.A + r.A.transpose());
  ContextQuadratic v;
  const Eigen::MatrixXd kb = K.transpose() * r.B;
  v.B = K.transpose() * A * K - kb - kb.transpose() + r.F;
  v.B = 0.5 * (v.B + v.B.transpose());
  v.b = -K.transpose() * (A * k) + K.transpose() * r.a + r.B.transpose() * k + r.f;
  v.b0 = -0.5 * (A.cwiseProduct(expert.covariance())).sum() - 0.5 * k.dot(A * k) + k.dot(r.a) + r.f0;
  return v;
}

// ------------------------------------------------------------------------------------------------ the step
std::string LadipsStepSummary::BriefReport() const {
  std::ostringstream os;
  os.precision(6);
  os << "options: " << experts_updated << " updated, " << experts_kept << " kept (too few samples), "
     << experts_rejected << " rejected; mean ESS " << mean_effective_samples << ", mean KL " << mean_expert_kl
     << ", mean R2 " << mean_r_squared << "; gating " << (accepted ? "accepted" : "REJECTED") << ": eta = " << eta
     << ", omega = " << omega << ", KL = " << gating_kl << ", H " << gating_entropy_before << " -> "
     << gating_entropy_after << " (min " << gating_entropy_min << "), error " << gating_error << ", " << gating_capped
     << " capped, value spread " << value_spread << ", " << solver.evaluations << " dual evaluations";
  if (!accepted) os << ": " << message;
  for (const std::string& m : expert_messages) os << "; " << m;
  return os.str();
}

LadipsStepSummary LadipsUpdate(const Mixture& old, const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                               const Eigen::Ref<const Eigen::MatrixXd>& theta,
                               const Eigen::Ref<const Eigen::VectorXd>& rewards,
                               const Eigen::Ref<const Eigen::VectorXd>& log_behaviour,
                               const Eigen::Ref<const Eigen::MatrixXd>& gating_contexts, const LadipsOptions& options,
                               const std::vector<double>* warm_start, Mixture* out, ThreadPool* pool) {
  std::string why;
  if (!options.IsValid(&why)) throw std::invalid_argument(why);
  MOEPS_REQUIRE(old.size() >= 1, "mixture", "no option", "must have at least one option");
  const int K = old.size(), m = old.context_dim(), d = old.parameter_dim();
  const Eigen::Index n = contexts.rows();
  MOEPS_REQUIRE(contexts.cols() == m, "contexts.cols()", contexts.cols(),
                "must equal the mixture's context dimension " + std::to_string(m));
  RequireRows("theta", theta, n, d);
  MOEPS_REQUIRE(rewards.size() == n, "rewards.size()", rewards.size(), "must equal the number of samples");
  MOEPS_REQUIRE(log_behaviour.size() == n, "log_behaviour.size()", log_behaviour.size(),
                "must equal the number of samples");
  MOEPS_REQUIRE(gating_contexts.cols() == m && gating_contexts.rows() >= 1, "gating_contexts",
                std::to_string(gating_contexts.rows()) + " x " + std::to_string(gating_contexts.cols()),
                "needs at least one row of " + std::to_string(m) + " columns");
  RequireFinite("contexts", contexts);
  RequireFinite("theta", theta);
  RequireFinite("rewards", rewards);
  RequireFinite("log_behaviour", log_behaviour);
  RequireFinite("gating_contexts", gating_contexts);

  LadipsStepSummary s;
  s.options = K;
  s.gating_entropy_min = options.gating_entropy_min;
  s.warm.assign(static_cast<std::size_t>(2 * K + 2), 0.0);
  const bool warm_ok = warm_start && static_cast<int>(warm_start->size()) == 2 * K + 2;
  *out = old;

  // 1. The options. w_io ~ pi(o | c_i) pi(theta_i | c_i, o) / q_i, normalised per option.
  const Eigen::MatrixXd log_w =
      (old.LogGating(contexts) + old.LogExpertDensities(contexts, theta)).colwise() - log_behaviour;
  StepOptions step;
  step.epsilon = options.epsilon;
  step.solver = options.solver;
  step.kl_slack = options.kl_slack;
  QuadraticRidgeOptions ro;
  ro.ridge = options.ridge;
  const auto fitter = std::make_shared<QuadraticRidge>(ro);
  const ContextualMoreStep more(step, fitter);
  const int min_fit = QuadraticFeatureCount(m + d);
  const double r_floor = rewards.minCoeff();
  // Each option's step depends only on the old mixture and the samples, so the options run in parallel (on
  // `pool`, if given) into their own slots; the slots are then read in option order, so the step is the same
  // doubles whatever the thread count.
  struct OptionWork {
    enum Outcome { kKept, kUpdated, kRejected } outcome = kKept;
    double ess = 0, kl = 0, r2 = 0, eta = 0, omega = 0;
    std::string message;
    LinearGaussian expert;
    ContextQuadratic value;
  };
  std::vector<OptionWork> work(static_cast<std::size_t>(K));
  const auto update_option = [&](int o) {
    OptionWork& ow = work[static_cast<std::size_t>(o)];
    ContextQuadratic& v = ow.value;
    v.B = Eigen::MatrixXd::Zero(m, m);
    v.b = Eigen::VectorXd::Zero(m);
    const Eigen::VectorXd lw = log_w.col(o);
    const double mx = lw.maxCoeff();
    Eigen::VectorXd w = Eigen::VectorXd::Zero(n);
    if (std::isfinite(mx)) w = (lw.array() - mx).exp().matrix();
    const double sum = w.sum(), sq = w.squaredNorm();
    ow.ess = sq > 0 ? sum * sum / sq : 0.0;
    // Its value if it is not updated: the weighted mean reward (the batch's lowest if it has no weight at all).
    v.b0 = sum > 0 ? w.dot(rewards) / sum : r_floor;
    std::vector<Eigen::Index> fit_rows, kl_rows;
    for (Eigen::Index i = 0; i < n; ++i) {
      if (w(i) > options.weight_trim && w(i) > 0) fit_rows.push_back(i);
      if (w(i) >= options.kl_context_fraction) kl_rows.push_back(i);
    }
    if (ow.ess < options.min_effective_samples || static_cast<int>(fit_rows.size()) < min_fit || kl_rows.empty())
      return;  // kept
    const auto nf = static_cast<Eigen::Index>(fit_rows.size());
    Eigen::MatrixXd c(nf, m), th(nf, d);
    Eigen::VectorXd r(nf), wf(nf);
    for (Eigen::Index j = 0; j < nf; ++j) {
      const Eigen::Index i = fit_rows[static_cast<std::size_t>(j)];
      c.row(j) = contexts.row(i);
      th.row(j) = theta.row(i);
      r(j) = rewards(i);
      wf(j) = w(i);
    }
    Eigen::MatrixXd ckl(static_cast<Eigen::Index>(kl_rows.size()), m);
    for (std::size_t j = 0; j < kl_rows.size(); ++j) ckl.row(static_cast<Eigen::Index>(j)) = contexts.row(kl_rows[j]);
    Multipliers warm_o;
    const Multipliers* warm_p = nullptr;
    if (warm_ok && (*warm_start)[static_cast<std::size_t>(2 * o)] > 0) {
      warm_o.eta = (*warm_start)[static_cast<std::size_t>(2 * o)];
      warm_o.omega = (*warm_start)[static_cast<std::size_t>(2 * o + 1)];
      warm_p = &warm_o;
    }
    try {
      const ContextualQuadraticFit fit = FitContextualSurrogate(*fitter, old.expert(o), c, th, r, wf);
      const StepResult<LinearGaussian> res = more.Update(old.expert(o), fit.model, ckl, warm_p);
      if (!res.summary.accepted) {
        ow.outcome = OptionWork::kRejected;
        ow.message = "option " + std::to_string(o) + ": " + res.summary.message;
        return;
      }
      ow.outcome = OptionWork::kUpdated;
      ow.expert = res.distribution;
      v = ExpectedSurrogateValue(fit.model, res.distribution);
      ow.eta = res.summary.eta;
      ow.omega = res.summary.omega;
      ow.kl = res.summary.kl;
      ow.r2 = fit.diagnostics.r_squared;
    } catch (const std::invalid_argument& e) {
      ow.outcome = OptionWork::kRejected;
      ow.message = "option " + std::to_string(o) + ": " + e.what();
      return;
    }
    // Concave in c: the negated Hessian B of V made positive semi-definite.
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(v.B);
    v.B = es.eigenvectors() * es.eigenvalues().cwiseMax(0.0).asDiagonal() * es.eigenvectors().transpose();
    v.B = 0.5 * (v.B + v.B.transpose());
  };
  if (pool && pool->threads() > 1 && K > 1)
    pool->ParallelFor(K, [&](std::int64_t o, int) { update_option(static_cast<int>(o)); });
  else
    for (int o = 0; o < K; ++o) update_option(o);

  std::vector<ContextQuadratic> values(static_cast<std::size_t>(K));
  double ess_sum = 0, kl_sum = 0, r2_sum = 0;
  for (int o = 0; o < K; ++o) {
    OptionWork& ow = work[static_cast<std::size_t>(o)];
    ess_sum += ow.ess;
    values[static_cast<std::size_t>(o)] = std::move(ow.value);
    if (ow.outcome == OptionWork::kKept) {
      ++s.experts_kept;
    } else if (ow.outcome == OptionWork::kRejected) {
      ++s.experts_rejected;
      s.expert_messages.push_back(std::move(ow.message));
    } else {
      out->SetExpert(o, ow.expert);
      s.warm[static_cast<std::size_t>(2 * o)] = ow.eta;
      s.warm[static_cast<std::size_t>(2 * o + 1)] = ow.omega;
      ++s.experts_updated;
      kl_sum += ow.kl;
      r2_sum += ow.r2;
    }
  }
  s.mean_effective_samples = ess_sum / K;
  if (s.experts_updated > 0) {
    s.mean_expert_kl = kl_sum / s.experts_updated;
    s.mean_r_squared = r2_sum / s.experts_updated;
  }

  // 2. The gating.
  const Eigen::MatrixXd l = old.LogGating(gating_contexts);
  s.gating_entropy_before = s.gating_entropy_after = LadipsGatingDual::MeanEntropy(l);
  Eigen::MatrixXd vals(gating_contexts.rows(), K);
  for (int o = 0; o < K; ++o) vals.col(o) = values[static_cast<std::size_t>(o)].Evaluate(gating_contexts);
  if (vals.rows() > 0) {
    // Weighted by the old gating: an option the gating does not use at a context (whose value there is its
    // surrogate's far extrapolation) does not count.
    const Eigen::ArrayXXd pi = l.array().exp();
    const Eigen::ArrayXd mean_v = (pi * vals.array()).rowwise().sum();
    const Eigen::ArrayXd var = (pi * (vals.array().colwise() - mean_v).square()).rowwise().sum();
    s.value_spread = var.cwiseMax(0.0).sqrt().mean();
  }
  if (K == 1) {
    s.message = "one option: the gating is fixed";
    return s;
  }
  if (options.gating_entropy_min >= std::log(static_cast<double>(K))) {
    s.message = "the gating entropy bound " + FormatDouble(options.gating_entropy_min) +
                " cannot hold: it is at least log K = " + FormatDouble(std::log(static_cast<double>(K)));
    return s;
  }
  // The smallest gating precision: 1 / (cap x the contexts' spread)^2, the spread being the root mean per-axis
  // variance of the step's contexts (1 if they do not spread).
  double spread2 = 0;
  for (int a = 0; a < m; ++a) {
    const Eigen::VectorXd col = gating_contexts.col(a);
    spread2 += (col.array() - col.mean()).square().mean() / m;
  }
  if (!(spread2 > 0) || !std::isfinite(spread2)) spread2 = 1;
  const double min_precision = 1.0 / (options.gating_covariance_cap * options.gating_covariance_cap * spread2);
  // The options' old precisions and the smallest eigenvalue of eta P + B is needed per round.
  std::vector<Eigen::MatrixXd> precisions(static_cast<std::size_t>(K));
  Eigen::MatrixXd dist2(gating_contexts.rows(), K);  // |c_i - mu_o|^2
  for (int o = 0; o < K; ++o) {
    precisions[static_cast<std::size_t>(o)] = old.context(o).precision();
    dist2.col(o) = (gating_contexts.rowwise() - old.context(o).mean().transpose()).rowwise().squaredNorm();
  }
  // Up to four rounds: solve the dual; where an option's new precision (eta P + B + beta I) / s would fall below
  // min_precision, raise its locality penalty beta_o (the value V_o(c) - beta_o |c - mu_o|^2 / 2: no change at
  // the option's own mean, lower away from it) and solve again. Each round's dual is exact for its values, so
  // the bounds hold exactly whatever the penalties.
  Eigen::VectorXd beta = Eigen::VectorXd::Zero(K);
  std::vector<double> x(2);
  std::unique_ptr<LadipsGatingDual> dual;
  constexpr int kRounds = 4;
  for (int round = 0; round < kRounds; ++round) {
    const Eigen::MatrixXd penalised = vals - 0.5 * dist2 * beta.asDiagonal();
    dual = std::make_unique<LadipsGatingDual>(l, penalised, options.epsilon_gating, options.gating_entropy_min);
    if (round == 0) {
      dual->InitialPoint(x.data());
      if (warm_ok) {
        const double e = (*warm_start)[static_cast<std::size_t>(2 * K)];
        const double w = (*warm_start)[static_cast<std::size_t>(2 * K + 1)];
        if (std::isfinite(e) && e > 0 && std::isfinite(w) && w >= 0) {
          x[0] = std::max(e, kEtaMin);
          x[1] = std::min(w, kOmegaMax);
        }
      }
    }
    // A start inside the box (a previous round's or step's solution may sit at or just past a bound).
    x[0] = std::isfinite(x[0]) ? std::max(x[0], kEtaMin) : 1.0;
    x[1] = std::isfinite(x[1]) ? std::clamp(x[1], 0.0, kOmegaMax) : 0.0;
    s.solver = SolveDual(*dual, options.solver, &x);
    // The last round's solution is final: its penalties are the ones the closed form below uses.
    if (!s.solver.IsUsable() || round == kRounds - 1) break;
    const double sm = x[0] + x[1];
    bool raised = false;
    for (int o = 0; o < K; ++o) {
      const Eigen::MatrixXd q = x[0] * precisions[static_cast<std::size_t>(o)] + values[static_cast<std::size_t>(o)].B;
      const double lo =
          Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(0.5 * (q + q.transpose()), Eigen::EigenvaluesOnly)
              .eigenvalues()
              .minCoeff();
      if (lo + beta(o) < min_precision * sm * (1 - 1e-9)) {
        beta(o) = 1.1 * (min_precision * sm - lo);
        raised = true;
      }
    }
    if (!raised) break;
    s.gating_capped = static_cast<int>((beta.array() > 0).count());
  }
  s.eta = x[0];
  s.omega = x[1];
  if (!s.solver.IsUsable()) {
    s.message = "the gating's dual was not solved (" + s.solver.BriefReport() + "); the old gating is kept";
    return s;
  }
  const double eta = x[0], omega = x[1], sum_mult = eta + omega;
  Mixture next = *out;
  try {
    Eigen::VectorXd log_prior(K);
    for (int o = 0; o < K; ++o) {
      // In d = c - mu_o (no large constants such as mu^T P mu cancel): log pi_old(o) N(c | mu, Gamma) =
      // a - 1/2 d^T P d and V(c) = V(mu) + grad^T d - 1/2 d^T B d, so the tilted log-gating is
      // (eta a + V(mu)) / s + (grad / s)^T d - 1/2 d^T P' d with P' = (eta P + B) / s: a Gaussian with mean
      // mu + P'^-1 grad / s and weight log pi'(o) = (eta a + V(mu)) / s + 1/2 h^T P'^-1 h + 1/2 log det 2 pi Gamma'.
      const Gaussian& g = old.context(o);
      const ContextQuadratic& v = values[static_cast<std::size_t>(o)];
      const Eigen::VectorXd& mu = g.mean();
      const double a = old.prior().log_probabilities()(o) - 0.5 * (m * kLog2Pi + g.log_det_covariance());
      const double v_mu = v.b0 + v.b.dot(mu) - 0.5 * mu.dot(v.B * mu);
      const Eigen::VectorXd h = (v.b - v.B * mu) / sum_mult;
      Eigen::MatrixXd P2 = (eta * precisions[static_cast<std::size_t>(o)] + v.B) / sum_mult;
      P2.diagonal().array() += beta(o) / sum_mult;
      P2 = 0.5 * (P2 + P2.transpose());
      const Eigen::LLT<Eigen::MatrixXd> llt(P2);
      if (llt.info() != Eigen::Success) throw std::runtime_error("option " + std::to_string(o) + ": precision not PD");
      const Eigen::VectorXd shift = llt.solve(h);
      Eigen::MatrixXd cov2 = llt.solve(Eigen::MatrixXd::Identity(m, m));
      cov2 = 0.5 * (cov2 + cov2.transpose());
      const Eigen::LLT<Eigen::MatrixXd> cl(cov2);
      if (cl.info() != Eigen::Success || !shift.allFinite())
        throw std::runtime_error("option " + std::to_string(o) + ": covariance not PD");
      const Gaussian g2 = Gaussian::FromCholesky(mu + shift, cl.matrixL());
      log_prior(o) = (eta * a + v_mu) / sum_mult + 0.5 * h.dot(shift) + 0.5 * (m * kLog2Pi + g2.log_det_covariance());
      next.SetContext(o, g2);
    }
    if (!log_prior.allFinite()) throw std::runtime_error("the new prior is not finite");
    next.SetPrior(Categorical::FromLogits(log_prior));
  } catch (const std::exception& e) {
    s.message = std::string("the new gating is not a Gaussian gating (") + e.what() + "); the old gating is kept";
    return s;
  }
  Eigen::MatrixXd target;
  dual->LogGating(x.data(), &target);
  const Eigen::MatrixXd achieved = next.LogGating(gating_contexts);
  // Compare where either has mass (two log-probabilities below -700 are both 0 for every purpose).
  double err = 0;
  for (Eigen::Index i = 0; i < achieved.rows(); ++i)
    for (int o = 0; o < K; ++o)
      if (std::max(achieved(i, o), target(i, o)) > -700) err = std::max(err, std::abs(achieved(i, o) - target(i, o)));
  s.gating_error = err;
  s.gating_kl = dual->MeanKl(achieved);
  const double h_new = LadipsGatingDual::MeanEntropy(achieved);
  if (!(err <= options.gating_error_max)) {
    s.message = "the new gating's closed form differs from the dual's by " + FormatDouble(err) +
                " in log pi (more than gating_error_max " + FormatDouble(options.gating_error_max) +
                ", eta + omega = " + FormatDouble(sum_mult) + "); the old is kept";
    return s;
  }
  if (!(s.gating_kl <= options.epsilon_gating * (1 + options.kl_slack))) {
    s.message = "the new gating's KL " + FormatDouble(s.gating_kl) + " exceeds epsilon_gating; the old is kept";
    return s;
  }
  if (!(h_new >=
        options.gating_entropy_min - options.entropy_slack * std::max(1.0, std::abs(options.gating_entropy_min)))) {
    s.message = "the new gating's entropy " + FormatDouble(h_new) + " is below its bound; the old is kept";
    return s;
  }
  s.gating_entropy_after = h_new;
  s.warm[static_cast<std::size_t>(2 * K)] = eta;
  s.warm[static_cast<std::size_t>(2 * K + 1)] = omega;
  *out = std::move(next);
  s.accepted = true;
  return s;
}

}  // namespace moeps
