// RunCoreChecks (checks.h): the core's numerical checks of docs/formulas.md Sec. 7 (items 4-6) on the known-answer
// problems of known_problems.h. Each named check is the worst case over a few problems (sizes, seeds, tau_H > 0,
// an active entropy bound); its detail lists the cases.
#include "moeps/validation/checks.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <Eigen/QR>

#include "moeps/models/linalg.h"
#include "moeps/models/mixture.h"
#include "moeps/models/random.h"
#include "moeps/objectives/gaussian_dual.h"
#include "moeps/objectives/hireps_step.h"
#include "moeps/objectives/ladips_step.h"
#include "moeps/objectives/kl_projection.h"
#include "moeps/objectives/more_step.h"
#include "moeps/objectives/reps_step.h"
#include "moeps/objectives/surrogate.h"
#include "moeps/objectives/surrogate_ceres.h"
#include "moeps/objectives/surrogate_ridge.h"
#include "moeps/solvers/dual_problem.h"
#include "moeps/solvers/solver.h"
#include "moeps/validation/known_problems.h"
#include "moeps/validation/primal.h"
#include "moeps_config/config.h"

namespace moeps::validation {
namespace {

using Clock = std::chrono::steady_clock;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kFdRelativeStep = 1e-4;

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

// max |x - y| / max |y| (norm-wise relative difference: entries near zero do not blow it up); 0 for empty.
double RelDiff(const Eigen::MatrixXd& x, const Eigen::MatrixXd& y) {
  if (x.rows() != y.rows() || x.cols() != y.cols()) return kInf;
  if (y.size() == 0) return 0.0;
  const double scale = std::max(y.cwiseAbs().maxCoeff(), 1e-300);
  const double d = (x - y).cwiseAbs().maxCoeff() / scale;
  return std::isnan(d) ? kInf : d;
}

double RelDiff(double x, double y) {
  const double d = std::abs(x - y) / std::max({std::abs(x), std::abs(y), 1e-300});
  return std::isnan(d) ? kInf : d;
}

// Accumulates one named check: the worst value over its cases and a short note per case.
class Check {
 public:
  Check(std::string name, double tolerance) : name_(std::move(name)), tolerance_(tolerance) {}
  void Add(const std::string& label, double value, const std::string& note = "") {
    if (std::isnan(value)) value = kInf;
    worst_ = std::max(worst_, value);
    ++cases_;
    if (!detail_.empty()) detail_ += "; ";
    detail_ += label + " " + Num(value) + (note.empty() ? "" : " (" + note + ")");
  }
  void Note(const std::string& s) { notes_ += (notes_.empty() ? "" : "; ") + s; }
  CheckResult Result() const {
    CheckResult r;
    r.name = name_;
    r.tolerance = tolerance_;
    r.value = cases_ > 0 ? worst_ : kInf;
    r.passed = cases_ > 0 && r.value <= tolerance_;
    r.detail = cases_ > 0 ? detail_ : "no case was evaluated";
    if (!notes_.empty()) r.detail += " | " + notes_;
    return r;
  }

 private:
  std::string name_;
  double tolerance_;
  double worst_ = 0.0;
  int cases_ = 0;
  std::string detail_, notes_;
};

StepOptions WithBackend(StepOptions o, SolverBackend b) {
  o.solver.backend = b;
  return o;
}

struct MoreCase {
  std::string label;
  KnownMoreProblem p;
};
struct ContextualCase {
  std::string label;
  KnownContextualMoreProblem p;
};
struct RepsCase {
  std::string label;
  KnownRepsProblem p;
};

KnownProblemSpec Spec(double tau, bool entropy, double step = 0.3) {
  KnownProblemSpec s;
  s.entropy_bonus = tau;
  s.entropy_active = entropy;
  s.step_size = step;
  return s;
}

std::vector<MoreCase> MoreCases() {
  return {{"more(d=3)", MakeKnownMoreProblem(3, 11, Spec(0.0, false))},
          {"more(d=5,tau=0.5)", MakeKnownMoreProblem(5, 12, Spec(0.5, false))},
          {"more(d=4,H)", MakeKnownMoreProblem(4, 13, Spec(0.0, true))},
          {"more(d=6,tau=0.2,H)", MakeKnownMoreProblem(6, 14, Spec(0.2, true, 0.5))}};
}

std::vector<ContextualCase> ContextualCases() {
  return {{"cmore(d=10,m=2,N=136)", MakeKnownContextualMoreProblem(10, 2, 136, 21, Spec(0.0, false))},
          {"cmore(d=10,m=2,N=136,tau=0.3,H)", MakeKnownContextualMoreProblem(10, 2, 136, 22, Spec(0.3, true))},
          {"cmore(d=3,m=1,N=20,tau=0.1)", MakeKnownContextualMoreProblem(3, 1, 20, 23, Spec(0.1, false, 0.5))}};
}

std::vector<RepsCase> RepsCases() {
  return {{"reps(K=5)", MakeKnownRepsProblem(5, 31, Spec(0.0, false))},
          {"reps(K=8,tau=0.5)", MakeKnownRepsProblem(8, 32, Spec(0.5, false))},
          {"reps(K=6,H)", MakeKnownRepsProblem(6, 33, Spec(0.0, true))},
          {"reps(K=10,tau=1,H)", MakeKnownRepsProblem(10, 34, Spec(1.0, true, 0.5))}};
}

// ------------------------------------------------------------------------------------ dual vs primal

void DualVsPrimal(const std::vector<MoreCase>& more, const std::vector<ContextualCase>& cmore,
                  std::vector<CheckResult>* out) {
  {
    Check mean("more.dual_vs_primal.mean", 1e-6), cov("more.dual_vs_primal.covariance", 1e-6),
        value("more.dual_vs_primal.value", 1e-6);
    for (const MoreCase& c : more) {
      const StepOptions o = WithBackend(c.p.options, SolverBackend::kExactNewton);
      const StepResult<Gaussian> dual = MoreStep(o).Update(c.p.old, c.p.surrogate);
      const MorePrimalResult primal = SolveMorePrimal(c.p.old, c.p.surrogate, o);
      const std::string note =
          "Ipopt " + primal.status_name + ", " + std::to_string(primal.iterations) + " it, multipliers " +
          Num(primal.kl_multiplier) + "/" + Num(primal.entropy_multiplier) + " vs dual " + Num(dual.summary.eta) + "/" +
          Num(dual.summary.omega) + ", KL - eps " + Num(primal.kl - o.epsilon) +
          (o.entropy_bound.enabled ? ", H - H_min " + Num(primal.entropy - primal.entropy_min) : "");
      if (!dual.summary.accepted || !primal.succeeded) {
        const std::string why = !dual.summary.accepted ? "dual step rejected: " + dual.summary.message : note;
        mean.Add(c.label, kInf, why);
        cov.Add(c.label, kInf, why);
        value.Add(c.label, kInf, why);
        continue;
      }
      double dual_value = kInf;
      const GaussianStepDual g = MakeMoreDual(c.p.old, c.p.surrogate, o);
      if (!g.DualValue(dual.summary.eta, dual.summary.omega, &dual_value)) dual_value = kInf;
      mean.Add(c.label, RelDiff(dual.distribution.mean(), primal.distribution.mean()), note);
      cov.Add(c.label, RelDiff(dual.distribution.covariance(), primal.distribution.covariance()));
      value.Add(c.label, RelDiff(dual_value, primal.objective),
                "g = " + Num(dual_value) + ", primal " + Num(primal.objective));
    }
    mean.Note("relative: max|dual - primal| / max|primal|");
    out->push_back(mean.Result());
    out->push_back(cov.Result());
    out->push_back(value.Result());
  }
  {
    Check mean("cmore.dual_vs_primal.mean", 1e-6), cov("cmore.dual_vs_primal.covariance", 1e-6),
        value("cmore.dual_vs_primal.value", 1e-6);
    for (const ContextualCase& c : cmore) {
      const StepOptions o = WithBackend(c.p.options, SolverBackend::kExactNewton);
      const StepResult<LinearGaussian> dual = ContextualMoreStep(o).Update(c.p.old, c.p.surrogate, c.p.contexts);
      const ContextualMorePrimalResult primal = SolveContextualMorePrimal(c.p.old, c.p.surrogate, c.p.contexts, o);
      const std::string note =
          "Ipopt " + primal.status_name + ", " + std::to_string(primal.iterations) + " it, multipliers " +
          Num(primal.kl_multiplier) + "/" + Num(primal.entropy_multiplier) + " vs dual " + Num(dual.summary.eta) + "/" +
          Num(dual.summary.omega) + ", KL - eps " + Num(primal.kl - o.epsilon) +
          (o.entropy_bound.enabled ? ", H - H_min " + Num(primal.entropy - primal.entropy_min) : "");
      if (!dual.summary.accepted || !primal.succeeded) {
        const std::string why = !dual.summary.accepted ? "dual step rejected: " + dual.summary.message : note;
        mean.Add(c.label, kInf, why);
        cov.Add(c.label, kInf, why);
        value.Add(c.label, kInf, why);
        continue;
      }
      double dual_value = kInf;
      const GaussianStepDual g = MakeContextualMoreDual(c.p.old, c.p.surrogate, c.p.contexts, o);
      if (!g.DualValue(dual.summary.eta, dual.summary.omega, &dual_value)) dual_value = kInf;
      // The mean is K c + k: compare the conditional means over the batch, and (K, k) themselves.
      const double dm = std::max({RelDiff(dual.distribution.Mean(c.p.contexts), primal.distribution.Mean(c.p.contexts)),
                                  RelDiff(dual.distribution.gain(), primal.distribution.gain()),
                                  RelDiff(dual.distribution.offset(), primal.distribution.offset())});
      mean.Add(c.label, dm, note);
      cov.Add(c.label, RelDiff(dual.distribution.covariance(), primal.distribution.covariance()));
      value.Add(c.label, RelDiff(dual_value, primal.objective),
                "g = " + Num(dual_value) + ", primal " + Num(primal.objective));
    }
    mean.Note("mean: worst of the batch's conditional means K c + k, of K and of k");
    out->push_back(mean.Result());
    out->push_back(cov.Result());
    out->push_back(value.Result());
  }
}

// ------------------------------------------------------------------------- backends, KL = epsilon

void Backends(const std::vector<MoreCase>& more, const std::vector<ContextualCase>& cmore,
              const std::vector<RepsCase>& reps, std::vector<CheckResult>* out) {
  Check eta("backends.agree.eta", 1e-8), omega("backends.agree.omega", 1e-8), known("backends.agree.known_eta", 1e-10),
      kl("kl_equals_epsilon", 1e-6);
  const std::vector<SolverBackend> backends = AvailableBackends();

  // One family at a time: the exact step is the reference; every other backend is compared with it.
  auto compare = [&](const std::string& label, double known_eta, double known_omega, double epsilon,
                     const std::vector<StepSummary>& runs) {
    const StepSummary& ref = runs[0];
    if (!ref.accepted) {
      known.Add(label, kInf, "exact step rejected: " + ref.message);
      kl.Add(label, kInf, "exact step rejected");
    } else {
      known.Add(
          label, RelDiff(ref.eta, known_eta),
          "eta " + Num(ref.eta) + (known_omega > 0 ? ", omega rel. err. " + Num(RelDiff(ref.omega, known_omega)) : ""));
      kl.Add(label, std::abs(ref.kl - epsilon) / epsilon);
    }
    for (size_t b = 1; b < runs.size(); ++b) {
      const std::string l = label + "/" + ToString(backends[b]);
      const StepSummary& s = runs[b];
      if (!s.accepted || !ref.accepted) {
        eta.Add(l, kInf, s.accepted ? "exact step rejected" : "step rejected: " + s.message);
        if (known_omega > 0) omega.Add(l, kInf);
        continue;
      }
      eta.Add(l, RelDiff(s.eta, ref.eta));
      if (known_omega > 0) omega.Add(l, RelDiff(s.omega, ref.omega));
    }
  };

  for (const MoreCase& c : more) {
    std::vector<StepSummary> runs;
    for (SolverBackend b : backends)
      runs.push_back(MoreStep(WithBackend(c.p.options, b)).Update(c.p.old, c.p.surrogate).summary);
    compare(c.label, c.p.eta, c.p.omega, c.p.options.epsilon, runs);
  }
  for (const ContextualCase& c : cmore) {
    std::vector<StepSummary> runs;
    for (SolverBackend b : backends)
      runs.push_back(
          ContextualMoreStep(WithBackend(c.p.options, b)).Update(c.p.old, c.p.surrogate, c.p.contexts).summary);
    compare(c.label, c.p.eta, c.p.omega, c.p.options.epsilon, runs);
  }
  for (const RepsCase& c : reps) {
    std::vector<StepSummary> runs;
    for (SolverBackend b : backends)
      runs.push_back(RepsStep(WithBackend(c.p.options, b)).Update(c.p.old, c.p.rewards).summary);
    compare(c.label, c.p.eta, c.p.omega, c.p.options.epsilon, runs);
  }

  std::string names;
  for (SolverBackend b : backends) names += (names.empty() ? "" : ", ") + ToString(b);
  eta.Note("backends: " + names + " against exact");
  omega.Note("cases with an active entropy bound (omega* > 0)");
  // Without a second backend there is nothing to compare: the agreement checks are left out, not passed.
  if (backends.size() >= 2) {
    out->push_back(eta.Result());
    out->push_back(omega.Result());
  } else {
    known.Note("backends.agree.eta/.omega not run: only the exact backend is built");
  }
  out->push_back(known.Result());
  kl.Note("|KL - eps| / eps of the exact step");
  if (!PrimalAvailable()) kl.Note("dual-vs-primal checks not run: this build has no Ipopt");
  out->push_back(kl.Result());
}

// ------------------------------------------------------------------------------------- dual derivatives

// The points away from the optimum: (eta, omega) = (0.5 eta*, 0.5 omega* + 0.1) and (2 eta*, 2 omega* + 0.1).
std::vector<std::vector<double>> ProbePoints(int n, double eta, double omega) {
  std::vector<std::vector<double>> pts;
  for (double f : {0.5, 2.0}) {
    std::vector<double> x = {f * eta};
    if (n == 2) x.push_back(f * omega + 0.1);
    pts.push_back(x);
  }
  return pts;
}

void ProbeDual(const std::string& label, const DualProblem& dual, double eta, double omega, Check* gradient,
               Check* second) {
  for (const std::vector<double>& x : ProbePoints(dual.NumVariables(), eta, omega)) {
    const std::string l = label + "@" + Num(x[0]) + (x.size() > 1 ? "," + Num(x[1]) : "");
    // Relative step 1e-4, not CheckGradient's default 1e-6: the duals' values carry rounding of ~1e-14 from
    // terms like T * LSE, which at h = 1e-6 |x| (omega ~ 1) is ~1e-6 of the gradient by itself.
    const GradientCheckResult g = CheckGradient(dual, x, kFdRelativeStep);
    gradient->Add(l, g.evaluated ? g.max_relative_error : kInf, g.evaluated ? "" : "outside the domain");
    // d2g/deta2 against a central difference of the analytic dg/deta.
    double d2 = 0, vp = 0, vm = 0;
    const double h = 1e-4 * x[0];
    std::vector<double> p = x, m = x, gp(x.size()), gm(x.size());
    p[0] += h;
    m[0] -= h;
    if (!dual.SecondDerivative(x.data(), 0, &d2) || !dual.Evaluate(p.data(), &vp, gp.data()) ||
        !dual.Evaluate(m.data(), &vm, gm.data())) {
      second->Add(l, kInf, "not evaluated");
      continue;
    }
    second->Add(l, RelDiff(d2, (gp[0] - gm[0]) / (2 * h)));
  }
}

void DualDerivatives(const std::vector<MoreCase>& more, const std::vector<ContextualCase>& cmore,
                     const std::vector<RepsCase>& reps, std::vector<CheckResult>* out) {
  Check gradient("dual.gradient_fd", 1e-6), second("dual.second_derivative_fd", 1e-5);
  for (const MoreCase& c : more)
    ProbeDual(c.label, MakeMoreDual(c.p.old, c.p.surrogate, c.p.options), c.p.eta, c.p.omega, &gradient, &second);
  for (const ContextualCase& c : cmore)
    ProbeDual(c.label, MakeContextualMoreDual(c.p.old, c.p.surrogate, c.p.contexts, c.p.options), c.p.eta, c.p.omega,
              &gradient, &second);
  for (const RepsCase& c : reps) {
    const StepOptions& o = c.p.options;
    const CategoricalStepDual dual(c.p.old.log_probabilities(), c.p.rewards, o.epsilon, o.entropy_bonus,
                                   o.entropy_bound.enabled, EntropyMinimum(o.entropy_bound, c.p.old.Entropy()));
    ProbeDual(c.label, dual, c.p.eta, c.p.omega, &gradient, &second);
  }
  gradient.Note(
      "moeps::CheckGradient (central differences, relative step 1e-4) at (0.5 eta*, 0.5 omega* + 0.1) "
      "and (2 eta*, 2 omega* + 0.1)");
  second.Note("SecondDerivative(x, 0) vs the central difference of dg/deta with h = 1e-4 eta");
  out->push_back(gradient.Result());
  out->push_back(second.Result());
}

// ------------------------------------------------------------------------------------------- surrogates

double ModelError(const QuadraticModel& fit, const QuadraticModel& truth) {
  return std::max({RelDiff(fit.A, truth.A), RelDiff(fit.a, truth.a), RelDiff(fit.a0, truth.a0)});
}

double ModelError(const ContextualQuadraticModel& fit, const ContextualQuadraticModel& truth) {
  return std::max({RelDiff(fit.A, truth.A), RelDiff(fit.B, truth.B), RelDiff(fit.a, truth.a), RelDiff(fit.F, truth.F),
                   RelDiff(fit.f, truth.f), RelDiff(fit.f0, truth.f0)});
}

// The data sets: noise-free samples of known quadratics around the old distributions (reference sample counts).
struct SurrogateData {
  std::string label;
  bool contextual = false;
  Gaussian old;
  QuadraticModel truth;
  LinearGaussian old_c;
  ContextualQuadraticModel truth_c;
  QuadraticSamples samples;
};

std::vector<SurrogateData> SurrogateSets() {
  std::vector<SurrogateData> sets;
  for (int d : {4, 10}) {
    const KnownMoreProblem p = MakeKnownMoreProblem(d, 40 + d, Spec(0.0, false));
    SurrogateData s;
    s.label = "gauss(d=" + std::to_string(d) + ",N=" + std::to_string(RecommendedSampleCount(d)) + ")";
    s.old = p.old;
    s.truth = p.surrogate;
    s.samples = SampleQuadratic(p.old, p.surrogate, RecommendedSampleCount(d), 50 + d);
    sets.push_back(s);
  }
  const int dm[2][2] = {{3, 2}, {10, 2}};
  for (const auto& x : dm) {
    const int d = x[0], m = x[1];
    const int n = std::max(RecommendedSampleCount(d + m), d == 10 ? 136 : 0);
    const KnownContextualMoreProblem p = MakeKnownContextualMoreProblem(d, m, n, 60 + d, Spec(0.0, false));
    SurrogateData s;
    s.label = "contextual(d=" + std::to_string(d) + ",m=" + std::to_string(m) + ",N=" + std::to_string(n) + ")";
    s.contextual = true;
    s.old_c = p.old;
    s.truth_c = p.surrogate;
    s.samples = SampleContextualQuadratic(p.old, p.surrogate, p.contexts, 70 + d);
    sets.push_back(s);
  }
  return sets;
}

// Fits one data set (optionally with noisy targets and random weights) and returns the model's error against
// `reference` (the truth, or another fitter's model).
struct Fitted {
  QuadraticModel model;
  ContextualQuadraticModel model_c;
};

Fitted Fit(const QuadraticFitter& fitter, const SurrogateData& s, const Eigen::VectorXd& y, const Eigen::VectorXd& w) {
  Fitted f;
  if (s.contextual)
    f.model_c = FitContextualSurrogate(fitter, s.old_c, s.samples.contexts, s.samples.theta, y, w).model;
  else f.model = FitGaussianSurrogate(fitter, s.old, s.samples.theta, y, w).model;
  return f;
}

double Error(const SurrogateData& s, const Fitted& fit, const Fitted* reference) {
  if (s.contextual) return ModelError(fit.model_c, reference ? reference->model_c : s.truth_c);
  return ModelError(fit.model, reference ? reference->model : s.truth);
}

void Surrogates(std::vector<CheckResult>* out) {
  const std::vector<SurrogateData> sets = SurrogateSets();
  const QuadraticRidge ridge;
  Check ridge_check("surrogate.ridge.recovery", 1e-6);
  for (const SurrogateData& s : sets)
    ridge_check.Add(s.label, Error(s, Fit(ridge, s, s.samples.rewards, Eigen::VectorXd()), nullptr));
  ridge_check.Note("max over the blocks (A, a, a0; A, B, a, F, f, f0) of max|fit - truth| / max|truth|");
#if MOEPS_HAVE_CERES
  out->push_back(ridge_check.Result());
  const CeresQuadratic ceres;
  Check ceres_check("surrogate.ceres.recovery", 1e-6), agree("surrogate.ceres_vs_ridge", 1e-6);
  Rng rng(80);
  for (const SurrogateData& s : sets) {
    ceres_check.Add(s.label, Error(s, Fit(ceres, s, s.samples.rewards, Eigen::VectorXd()), nullptr));
    // The same weighted least-squares problem with noise: both fitters must find the same minimiser.
    const Eigen::Index n = s.samples.rewards.size();
    const double scale = std::sqrt((s.samples.rewards.array() - s.samples.rewards.mean()).square().mean());
    Eigen::VectorXd y = s.samples.rewards;
    Eigen::VectorXd w(n);
    for (Eigen::Index i = 0; i < n; ++i) {
      y(i) += 0.1 * scale * rng.Normal();
      w(i) = 0.2 + rng.Uniform();
    }
    const Fitted by_ridge = Fit(ridge, s, y, w);
    agree.Add(s.label, Error(s, Fit(ceres, s, y, w), &by_ridge));
  }
  agree.Note("targets with 10% noise and random weights; blocks relative to the ridge model");
  out->push_back(ceres_check.Result());
  out->push_back(agree.Result());
#else
  ridge_check.Note("Ceres checks not run: this build has no Ceres");
  out->push_back(ridge_check.Result());
#endif
}

// ------------------------------------------------------------------------------------ KL projection

// A symmetric positive definite matrix with eigenvalues log-uniform in [lo, hi] in a random basis.
Eigen::MatrixXd RandomSpd(int d, double lo, double hi, std::mt19937_64& g) {
  std::normal_distribution<double> n;
  Eigen::MatrixXd a(d, d);
  for (int j = 0; j < d; ++j)
    for (int i = 0; i < d; ++i) a(i, j) = n(g);
  const Eigen::MatrixXd q = Eigen::HouseholderQR<Eigen::MatrixXd>(a).householderQ();
  std::uniform_real_distribution<double> u(std::log(lo), std::log(hi));
  Eigen::VectorXd ev(d);
  for (int i = 0; i < d; ++i) ev(i) = std::exp(u(g));
  const Eigen::MatrixXd s = q * ev.asDiagonal() * q.transpose();
  return 0.5 * (s + s.transpose());
}

struct ProjectionCase {
  std::string label;
  Eigen::MatrixXd sigma, old;
  double epsilon;
  bool diagonal;
  bool primal;  // also solved by Ipopt (small and well-conditioned: the interior point needs both)
};

std::vector<ProjectionCase> ProjectionCases() {
  std::vector<ProjectionCase> out;
  std::mt19937_64 g(41);
  auto add = [&](const std::string& label, int d, double lo, double hi, double eps, bool diagonal) {
    ProjectionCase c{label,    RandomSpd(d, lo / 10, hi * 10, g),    RandomSpd(d, lo, hi, g), eps,
                     diagonal, !diagonal && d <= 10 && hi / lo < 1e3};
    if (diagonal) {
      c.sigma = Eigen::MatrixXd(c.sigma.diagonal().asDiagonal());
      c.old = Eigen::MatrixXd(c.old.diagonal().asDiagonal());
    }
    out.push_back(std::move(c));
  };
  add("full(d=3,eps=0.05)", 3, 0.3, 3.0, 0.05, false);
  add("full(d=10,eps=5e-4)", 10, 0.3, 3.0, 5e-4, false);
  add("full(d=30,eps=5e-4)", 30, 0.3, 3.0, 5e-4, false);
  add("full(d=8,cond=1e8,eps=1e-4)", 8, 1e-5, 1e3, 1e-4, false);
  add("diag(d=10,eps=1e-3)", 10, 0.3, 3.0, 1e-3, true);
  return out;
}

CovarianceProjection RunProjection(KlProjection* p, const ProjectionCase& c, const Eigen::MatrixXd& sigma) {
  return c.diagonal ? p->ProjectVariances(sigma.diagonal(), c.old.diagonal()) : p->ProjectCovariance(sigma, c.old);
}

KlProjection MakeProjection(double eps_cov, SolverBackend backend) {
  KlProjectionOptions o;
  o.epsilon_cov = eps_cov;
  o.epsilon_mean = 0.01;
  o.solver.backend = backend;
  return KlProjection(o);
}

void Projections(std::vector<CheckResult>* out) {
  Check at_bound("projection: |KL_Sigma(Sigma~ || Sigma_old) / eps - 1| when active", 1e-9);
  Check backends("projection: backends agree on eta (relative)", 1e-8);
  Check backward("projection: backward pass vs finite differences, eta re-solved (relative)", 1e-6);
  Check more("projection: equals the MORE step with A = Sigma^-1, tau_H = 1 (covariance, relative)", 1e-8);
  Check primal_cov("projection: dual vs Ipopt primal, covariance (relative)", 1e-6);
  Check primal_eta("projection: eta vs the Ipopt primal's KL multiplier (relative)", 1e-5);
  Check fallbacks("projection: fallbacks to the old covariance", 0.0);
  long fallback_count = 0;
  std::mt19937_64 g(42);
  for (const ProjectionCase& c : ProjectionCases()) {
    const int d = static_cast<int>(c.old.rows());
    KlProjection p = MakeProjection(c.epsilon, SolverBackend::kExactNewton);
    const CovarianceProjection r = RunProjection(&p, c, c.sigma);
    if (!r.active) ThrowInvalid("projection case " + c.label, "inactive", "the case must violate its bound");
    at_bound.Add(c.label, std::abs(KlCovariance(r.covariance, c.old) / c.epsilon - 1.0),
                 "eta " + Num(r.eta) + ", " + std::to_string(r.summary.evaluations) + " evaluations");
    for (SolverBackend b : AvailableBackends()) {
      if (b == SolverBackend::kExactNewton) continue;
      KlProjection q = MakeProjection(c.epsilon, b);
      const CovarianceProjection rb = RunProjection(&q, c, c.sigma);
      backends.Add(c.label + " " + ToString(b), rb.fallback ? kInf : RelDiff(rb.eta, r.eta),
                   std::to_string(rb.summary.evaluations) + " evaluations");
      fallback_count += q.stats().fallbacks;
    }
    // Central differences of <W, Sigma~(Sigma)> along symmetric directions (the diagonal ones for diag).
    std::normal_distribution<double> n;
    Eigen::MatrixXd w(d, d);
    for (int j = 0; j < d; ++j)
      for (int i = 0; i < d; ++i) w(i, j) = n(g);
    w = 0.5 * (w + w.transpose());
    const Eigen::MatrixXd grad = p.CovarianceBackward(r, w);
    double worst = 0.0;
    const double scale = std::max(grad.cwiseAbs().maxCoeff(), 1e-300);
    // Steps that keep Sigma +- h E positive definite; the ill-conditioned case has none that differences resolve.
    const double lambda_min = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(c.sigma).eigenvalues().minCoeff();
    const int probes = lambda_min > 1e-3 ? std::min(d, 6) : 0;
    for (int k = 0; k < probes; ++k) {
      const int i = k, j = c.diagonal ? k : (k + 1) % d;
      Eigen::MatrixXd e = Eigen::MatrixXd::Zero(d, d);
      e(i, j) = e(j, i) = 1.0;
      const double h = 1e-5 * std::sqrt(c.sigma(i, i) * c.sigma(j, j));
      const CovarianceProjection rp = RunProjection(&p, c, c.sigma + h * e);
      const CovarianceProjection rm = RunProjection(&p, c, c.sigma - h * e);
      const double fd =
          ((w.array() * rp.covariance.array()).sum() - (w.array() * rm.covariance.array()).sum()) / (2 * h);
      worst = std::max(worst, std::abs(fd - (grad.array() * e.array()).sum()) / scale);
    }
    if (probes > 0) backward.Add(c.label, worst, std::to_string(probes) + " directions");
    // The same problem as a MORE step: maximise E_q[-1/2 theta^T Sigma^-1 theta + theta^T Sigma^-1 mu_old] + H(q)
    // s.t. KL(q || q_old) <= eps; its mean stays at mu_old and its covariance is the projection.
    if (!c.diagonal) {
      const Eigen::VectorXd mu = Eigen::VectorXd::Zero(d);
      const Gaussian old = Gaussian::FromCholesky(mu, CholeskyOrThrow("old", c.old));
      QuadraticModel s;
      s.A = c.sigma.inverse();
      s.A = 0.5 * (s.A + s.A.transpose());
      s.a = Eigen::VectorXd::Zero(d);
      StepOptions so;
      so.epsilon = c.epsilon;
      so.entropy_bonus = 1.0;
      const auto step = MoreStep(so).Update(old, s);
      more.Add(c.label, step.summary.accepted ? RelDiff(step.distribution.covariance(), r.covariance) : kInf);
      if (PrimalAvailable() && c.primal) {
        PrimalOptions po;
        const MorePrimalResult pr = SolveMorePrimal(old, s, so, po);
        primal_cov.Add(c.label, pr.succeeded ? RelDiff(pr.distribution.covariance(), r.covariance) : kInf,
                       pr.status_name + ", " + std::to_string(pr.iterations) + " iterations");
        primal_eta.Add(c.label, pr.succeeded ? RelDiff(pr.kl_multiplier, r.eta) : kInf);
      }
    }
    fallback_count += p.stats().fallbacks;
  }
  fallbacks.Add("all solves above", static_cast<double>(fallback_count));
  out->push_back(at_bound.Result());
  if (AvailableBackends().size() >= 2) out->push_back(backends.Result());  // else nothing to agree with
  out->push_back(backward.Result());
  out->push_back(more.Result());
  if (PrimalAvailable()) {
    out->push_back(primal_cov.Result());
    out->push_back(primal_eta.Result());
  }
  out->push_back(fallbacks.Result());

  // Means: KL_mu = eps on the projected rows, and the backward pass against central differences.
  Check mean_bound("projection: |KL_mu(mu~ || mu_old) / eps_mu - 1| on projected rows", 1e-12);
  Check mean_backward("projection: mean backward vs finite differences (relative)", 1e-6);
  const int d = 6, rows = 20;
  const Eigen::MatrixXd l = CholeskyOrThrow("old", RandomSpd(d, 0.3, 3.0, g));
  Eigen::MatrixXd old_means(rows, d), means(rows, d), w(rows, d);
  std::normal_distribution<double> n;
  for (int j = 0; j < d; ++j)
    for (int i = 0; i < rows; ++i) {
      old_means(i, j) = n(g);
      means(i, j) = old_means(i, j) + 0.3 * n(g);
      w(i, j) = n(g);
    }
  KlProjection p = MakeProjection(1e-3, SolverBackend::kExactNewton);
  const MeanProjection mp = p.ProjectMeans(means, old_means, l);
  double worst = 0.0;
  for (int i = 0; i < rows; ++i) {
    if (!(mp.kl(i) > 0.01)) continue;
    const Eigen::VectorXd wv = l.triangularView<Eigen::Lower>().solve((mp.means.row(i) - old_means.row(i)).transpose());
    worst = std::max(worst, std::abs(0.5 * wv.squaredNorm() / 0.01 - 1.0));
  }
  mean_bound.Add("d=6, " + std::to_string(mp.active) + " of " + std::to_string(rows) + " rows", worst);
  const Eigen::MatrixXd gm = p.MeanBackward(mp, l, w);
  worst = 0.0;
  for (int i = 0; i < rows; i += 3)
    for (int j = 0; j < d; ++j) {
      const double h = 1e-6;
      Eigen::MatrixXd a = means, b = means;
      a(i, j) += h;
      b(i, j) -= h;
      const double fd = ((w.array() * p.ProjectMeans(a, old_means, l).means.array()).sum() -
                         (w.array() * p.ProjectMeans(b, old_means, l).means.array()).sum()) /
                        (2 * h);
      worst = std::max(worst, std::abs(fd - gm(i, j)) / std::max(1.0, gm.cwiseAbs().maxCoeff()));
    }
  mean_backward.Add("d=6", worst);
  out->push_back(mean_bound.Result());
  out->push_back(mean_backward.Result());
}

}  // namespace

void AppendGroupTime(const std::string& group, double seconds, CheckResult* last) {
  last->detail += " [group " + group + ": " + Num(seconds) + " s]";
}

CheckResult GroupFailure(const std::string& group, const std::string& what) {
  CheckResult r;
  r.name = group;
  r.value = kInf;
  r.passed = false;
  r.detail = "threw: " + what;
  return r;
}

namespace {

// The Hessian of a dual at x against central differences of its gradient (relative, with a floor of 1e-4),
// added to `check` under `label`: infinite if there is no Hessian or a probe leaves the domain.
void AddHessianCheck(const DualProblem& dual, const std::vector<double>& x, const std::string& label, Check* check) {
  const int n = dual.NumVariables();
  std::vector<double> h(static_cast<std::size_t>(n) * n);
  if (!dual.Hessian(x.data(), h.data())) {
    check->Add(label, kInf, "no Hessian");
    return;
  }
  double worst = 0;
  for (int j = 0; j < n; ++j) {
    const double step = kFdRelativeStep * std::max(std::abs(x[j]), 1e-1);
    std::vector<double> xp = x, xm = x, gp(n), gm(n);
    xp[j] += step;
    xm[j] -= step;
    double vp = 0, vm = 0;
    if (!dual.Evaluate(xp.data(), &vp, gp.data()) || !dual.Evaluate(xm.data(), &vm, gm.data())) {
      worst = kInf;
      break;
    }
    for (int i = 0; i < n; ++i) {
      const double fd = (gp[i] - gm[i]) / (2 * step), an = h[static_cast<std::size_t>(j) * n + i];
      worst = std::max(worst, std::abs(fd - an) / std::max({std::abs(fd), std::abs(an), 1e-4}));
    }
  }
  check->Add(label, worst);
}

}  // namespace

// HiREPS (objectives/hireps_step.h) on synthetic mixtures: the dual's gradient and Hessian against central
// differences, the three constraints at the solution, and the backends agreeing on the dual's minimum.
void Hireps(std::vector<CheckResult>* out) {
  Check gradient("hireps: dual gradient vs finite differences (relative)", 1e-6);
  Check hessian("hireps: dual Hessian vs finite differences of the gradient (relative)", 1e-5);
  Check kl("hireps: |KL / epsilon - 1| at the solution", 1e-6);
  Check entropy("hireps: responsibility entropy above its bound (relative)", 1e-8);
  Check features("hireps: feature match max |phi_hat - E_p phi|", 1e-7);
  Check backends("hireps: backends agree on the dual's minimum (relative)", 1e-9);
  std::mt19937_64 g(7);
  std::normal_distribution<double> nd;
  for (int k : {1, 3, 6}) {
    const std::string label = std::to_string(k) + " option" + (k > 1 ? "s" : "");
    Mixture mix(2, 3);
    for (int o = 0; o < k; ++o) {
      Eigen::VectorXd mu(2), off(3);
      Eigen::MatrixXd gain(3, 2);
      for (int i = 0; i < 2; ++i) mu(i) = 0.5 * nd(g);
      for (int i = 0; i < 3; ++i) off(i) = nd(g);
      for (int i = 0; i < 6; ++i) gain(i % 3, i / 3) = 0.3 * nd(g);
      mix.Add(LinearGaussian(gain, off, 0.5 * Eigen::MatrixXd::Identity(3, 3)),
              Gaussian(mu, 0.4 * Eigen::MatrixXd::Identity(2, 2)));
    }
    Rng rng(11 + static_cast<std::uint64_t>(k));
    std::vector<int> comps;
    Eigen::MatrixXd c, th;
    mix.SampleJoint(300, rng, &comps, &c, &th);
    Eigen::VectorXd r(300);
    for (int i = 0; i < 300; ++i) r(i) = -(th.row(i).head(2) - c.row(i)).squaredNorm() - 0.3 * th(i, 2) * th(i, 2);
    const Eigen::MatrixXd phi = SquaredExponentialFeatures(c, c.topRows(8), Eigen::VectorXd::Constant(2, 0.7));
    HirepsOptions o;
    o.epsilon = 0.4;
    o.kappa = 0.9;
    Mixture next;
    const HirepsStepSummary st = HirepsUpdate(mix, c, th, r, phi, o, nullptr, &next);
    if (!st.accepted) ThrowInvalid("hireps case " + label, st.message, "the step must succeed");
    kl.Add(label, std::abs(st.kl / o.epsilon - 1), std::to_string(st.solver.evaluations) + " evaluations");
    if (k > 1)
      entropy.Add(label, std::max(0.0, st.entropy_after / st.entropy_bound - 1),
                  "H " + Num(st.entropy_after) + ", bound " + Num(st.entropy_bound) + ", xi " + Num(st.xi));
    features.Add(label, st.feature_error);
    const HirepsDual dual(r, mix.LogResponsibilities(c, th), phi, phi.colwise().mean().transpose(), o.epsilon,
                          st.entropy_bound, o.xi_max);
    const int n = dual.NumVariables();
    // Two points off the solution (at it the gradient is ~0 and a relative error means nothing), xi off its
    // bound; relative step 1e-5 (the dual's values are O(1), so round-off stays ~1e-11 of the gradient).
    std::vector<double> p1 = st.x, p2 = st.x;
    p1[0] *= 1.5;
    p1[1] += 0.1;
    p2[0] *= 0.7;
    p2[1] += 0.3;
    for (int i = 2; i < n; ++i) p2[i] += 0.05;
    for (const std::vector<double>& x : {p1, p2}) {
      const GradientCheckResult gc = CheckGradient(dual, x, 1e-5);
      gradient.Add(label, gc.evaluated ? gc.max_relative_error : kInf);
      AddHessianCheck(dual, x, label, &hessian);
    }
    for (SolverBackend b : AvailableBackends()) {
      if (b == SolverBackend::kExactNewton) continue;  // the reference point st
      SolverOptions so = o.solver;
      so.backend = b;
      so.acceptable_gradient_tolerance = 1e-5;
      std::vector<double> x;
      const SolverSummary sb = SolveDual(dual, so, &x);
      double v0 = 0;
      dual.Evaluate(st.x.data(), &v0, nullptr);
      backends.Add(label + " " + ToString(b), sb.IsUsable() ? RelDiff(sb.value, v0) : kInf,
                   std::to_string(sb.evaluations) + " evaluations");
    }
  }
  backends.Note("Ipopt with the dual's exact Hessian, NLopt's L-BFGS");
  for (const Check* ch : {&gradient, &hessian, &kl, &entropy, &features}) out->push_back(ch->Result());
  if (AvailableBackends().size() > 1) out->push_back(backends.Result());
}

// LaDiPS as reconstructed (objectives/ladips_step.h) on synthetic mixtures: the gating dual's gradient and Hessian
// against central differences, the bounds at the solution (KL <= epsilon_gating, mean entropy >= alpha, the active
// one met), the closed-form Gaussian gating against the dual's tilted gating, and the backends agreeing.
void Ladips(std::vector<CheckResult>* out) {
  Check gradient("ladips: gating dual gradient vs finite differences (relative)", 1e-6);
  Check hessian("ladips: gating dual Hessian vs finite differences of the gradient (relative)", 1e-5);
  Check bounds("ladips: gating bounds violated at the solution (relative)", 1e-8);
  Check active("ladips: active gating bound met (|KL/epsilon - 1| or |H/alpha - 1|)", 1e-6);
  Check closed("ladips: closed-form Gaussian gating vs the dual's gating (max |log difference|)", 1e-9);
  Check backends("ladips: backends agree on the gating dual's minimum (relative)", 1e-9);
  std::mt19937_64 g(9);
  std::normal_distribution<double> nd;
  for (int k : {3, 6}) {
    Mixture mix(2, 3);
    for (int o = 0; o < k; ++o) {
      Eigen::VectorXd mu(2), off(3);
      Eigen::MatrixXd gain(3, 2);
      for (int i = 0; i < 2; ++i) mu(i) = 0.5 * nd(g);
      for (int i = 0; i < 3; ++i) off(i) = nd(g);
      for (int i = 0; i < 6; ++i) gain(i % 3, i / 3) = 0.3 * nd(g);
      mix.Add(LinearGaussian(gain, off, 0.5 * Eigen::MatrixXd::Identity(3, 3)),
              Gaussian(mu, 0.6 * Eigen::MatrixXd::Identity(2, 2)));
    }
    Rng rng(21 + static_cast<std::uint64_t>(k));
    const Eigen::MatrixXd c = rng.StandardNormal(600, 2);
    const Eigen::MatrixXd th = mix.Act(c, rng, false);
    const Eigen::VectorXd lq = mix.LogDensity(c, th);
    Eigen::VectorXd r(600);
    for (int i = 0; i < 600; ++i) r(i) = -(th.row(i).head(2) - c.row(i)).squaredNorm() - 0.3 * th(i, 2) * th(i, 2);
    const Eigen::MatrixXd gc = c.topRows(300);
    const Eigen::MatrixXd l = mix.LogGating(gc);
    const double h_old = LadipsGatingDual::MeanEntropy(l);
    for (const double alpha : {0.2, h_old - 0.02}) {
      const std::string label = std::to_string(k) + " options, alpha " + Num(alpha);
      LadipsOptions o;
      o.epsilon = 0.2;
      o.epsilon_gating = 0.1;
      o.gating_entropy_min = alpha;
      Mixture next;
      const LadipsStepSummary st = LadipsUpdate(mix, c, th, r, lq, gc, o, nullptr, &next);
      if (!st.accepted) ThrowInvalid("ladips case " + label, st.message, "the gating step must succeed");
      const Eigen::MatrixXd lp = next.LogGating(gc);
      // The bounds recomputed from the returned mixture's own gating.
      double kl = 0;
      for (Eigen::Index i = 0; i < lp.rows(); ++i)
        for (Eigen::Index j = 0; j < lp.cols(); ++j) kl += std::exp(lp(i, j)) * (lp(i, j) - l(i, j));
      kl /= static_cast<double>(lp.rows());
      const double h = LadipsGatingDual::MeanEntropy(lp);
      bounds.Add(label, std::max({0.0, kl / o.epsilon_gating - 1, (alpha - h) / std::max(1.0, std::abs(alpha))}),
                 "KL " + Num(kl) + ", H " + Num(h) + ", omega " + Num(st.omega));
      active.Add(label, st.omega > 0 ? std::abs(h / alpha - 1) : std::abs(kl / o.epsilon_gating - 1),
                 st.omega > 0 ? "entropy bound active" : "KL bound active");
      closed.Add(label, st.gating_error);
      // The step's dual, rebuilt from the returned gating: V = s log pi_new - eta l differs from the step's
      // values by a constant per context, which shifts the dual's value by a constant and leaves its minimiser.
      const Eigen::MatrixXd vals = (st.eta + st.omega) * lp - st.eta * l;
      const LadipsGatingDual dual(l, vals, o.epsilon_gating, alpha);
      std::vector<double> p1 = {st.eta * 1.5, st.omega + 0.1}, p2 = {st.eta * 0.7, st.omega + 0.3};
      for (const std::vector<double>& x : {p1, p2}) {
        const GradientCheckResult gch = CheckGradient(dual, x, 1e-5);
        gradient.Add(label, gch.evaluated ? gch.max_relative_error : kInf);
        AddHessianCheck(dual, x, label, &hessian);
      }
      std::vector<double> x0 = {st.eta, st.omega};
      double v0 = 0;
      dual.Evaluate(x0.data(), &v0, nullptr);
      for (SolverBackend b : AvailableBackends()) {
        if (b == SolverBackend::kExactNewton) continue;
        SolverOptions so = o.solver;
        so.backend = b;
        std::vector<double> x;
        const SolverSummary sb = SolveDual(dual, so, &x);
        backends.Add(label + " " + ToString(b), sb.IsUsable() ? RelDiff(sb.value, v0) : kInf,
                     std::to_string(sb.evaluations) + " evaluations");
      }
    }
  }
  for (const Check* ch : {&gradient, &hessian, &bounds, &active, &closed}) out->push_back(ch->Result());
  if (AvailableBackends().size() > 1) out->push_back(backends.Result());
}

std::vector<CheckResult> RunCoreChecks() {
  std::vector<CheckResult> out;
  const std::vector<MoreCase> more = MoreCases();
  const std::vector<ContextualCase> cmore = ContextualCases();
  const std::vector<RepsCase> reps = RepsCases();
  if (PrimalAvailable()) Guarded("dual_vs_primal", &out, [&] { DualVsPrimal(more, cmore, &out); });
  Guarded("backends", &out, [&] { Backends(more, cmore, reps, &out); });
  Guarded("dual.derivatives", &out, [&] { DualDerivatives(more, cmore, reps, &out); });
  Guarded("surrogate", &out, [&] { Surrogates(&out); });
  Guarded("projection", &out, [&] { Projections(&out); });
  Guarded("hireps", &out, [&] { Hireps(&out); });
  Guarded("ladips", &out, [&] { Ladips(&out); });
  return out;
}

}  // namespace moeps::validation
