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
#include <string>
#include <vector>

#include "moeps/objectives/gaussian_dual.h"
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

std::vector<CheckResult> RunCoreChecks() {
  std::vector<CheckResult> out;
  const std::vector<MoreCase> more = MoreCases();
  const std::vector<ContextualCase> cmore = ContextualCases();
  const std::vector<RepsCase> reps = RepsCases();
  if (PrimalAvailable()) Guarded("dual_vs_primal", &out, [&] { DualVsPrimal(more, cmore, &out); });
  Guarded("backends", &out, [&] { Backends(more, cmore, reps, &out); });
  Guarded("dual.derivatives", &out, [&] { DualDerivatives(more, cmore, reps, &out); });
  Guarded("surrogate", &out, [&] { Surrogates(&out); });
  return out;
}

}  // namespace moeps::validation
