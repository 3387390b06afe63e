// moeps bench duals: every available dual-solver backend on the duals of realistic steps.
//
// Problems: (i) "known" steps from validation/ (MORE d = 5..50, contextual MORE at the three paper sizes,
// REPS K = 10, 100) with a small step size so that epsilon lands near 0.03 (a realistic trust region) and
// eta* known exactly; (ii) "sampled" steps, the realistic case: a ridge surrogate fitted to a noisy,
// non-quadratic reward (negative Rosenbrock for MORE, a reacher-like reward for contextual MORE) sampled
// around the old distribution, at epsilon 0.01 and 0.05. Each (problem, backend) is solved from a cold
// start (the problem's own InitialPoint) and from a warm start (1.3 x the exact solver's eta, as in a
// training run where consecutive steps are close). The exact solver is the reference for eta.
#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "moeps/bench/bench.h"
#include "moeps/bench/bench_util.h"
#include "moeps/models/categorical.h"
#include "moeps/models/gaussian.h"
#include "moeps/models/linear_gaussian.h"
#include "moeps/models/random.h"
#include "moeps/objectives/gaussian_dual.h"
#include "moeps/objectives/more_step.h"
#include "moeps/objectives/surrogate.h"
#include "moeps/objectives/surrogate_ridge.h"
#include "moeps/common/check.h"
#include "moeps/solvers/solver.h"
#include "moeps/validation/known_problems.h"

namespace moeps::bench {
namespace {

using util::Median;
using Clock = std::chrono::steady_clock;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kKlTolerance = 1e-6;        // |KL - eps| / eps when the bound is active
constexpr double kKnownEtaTolerance = 1e-6;  // |eta_exact - eta*| / eta* on the known problems
constexpr double kTargetEpsilon = 0.03;      // where the known problems' epsilon is put

// One dual to solve, with what is needed to judge a solution.
struct Problem {
  std::string name;
  std::string kind;  // more | contextual_more | reps
  double epsilon = 0;
  double known_eta = kNaN;  // eta* for the known problems
  std::unique_ptr<DualProblem> dual;
  std::function<bool(double eta, double* kl)> kl;  // the achieved KL at eta (omega = 0)
};

Problem FromGaussianDual(std::string name, std::string kind, double eps, double known_eta, GaussianStepDual dual) {
  Problem p;
  p.name = std::move(name);
  p.kind = std::move(kind);
  p.epsilon = eps;
  p.known_eta = known_eta;
  auto owned = std::make_unique<GaussianStepDual>(std::move(dual));
  const GaussianStepDual* raw = owned.get();
  p.kl = [raw](double eta, double* kl) {
    double h;
    return raw->KlAndEntropy(eta, 0.0, kl, &h);
  };
  p.dual = std::move(owned);
  return p;
}

// Sets the known problem's step size so that its epsilon is close to kTargetEpsilon (KL ~ step_size^2; the
// seed fixes every random draw, so KL is a smooth function of the step size).
template <typename Make>
validation::KnownProblemSpec SpecForEpsilon(validation::KnownProblemSpec spec, Make make) {
  spec.step_size = 0.1;
  for (int it = 0; it < 6; ++it) {
    const double eps = make(spec);
    if (!(eps > 0) || !std::isfinite(eps)) break;
    if (std::abs(std::log(eps / kTargetEpsilon)) < 0.05) break;
    spec.step_size *= std::sqrt(kTargetEpsilon / eps);
  }
  return spec;
}

double Rosenbrock(const Eigen::VectorXd& x) {
  double f = 0;
  for (Eigen::Index i = 0; i + 1 < x.size(); ++i)
    f += 100.0 * std::pow(x(i + 1) - x(i) * x(i), 2) + std::pow(1.0 - x(i), 2);
  return f;
}

std::vector<Problem> MakeProblems() {
  std::vector<Problem> out;
  const std::uint64_t seed = 20240611;

  // --- MORE, known answers
  for (int d : {5, 15, 25, 50}) {
    auto make = [&](const validation::KnownProblemSpec& s) {
      return validation::MakeKnownMoreProblem(d, seed + d, s).options.epsilon;
    };
    const validation::KnownProblemSpec spec = SpecForEpsilon({}, make);
    const validation::KnownMoreProblem k = validation::MakeKnownMoreProblem(d, seed + d, spec);
    out.push_back(FromGaussianDual("more-known d=" + std::to_string(d), "more", k.options.epsilon, k.eta,
                                   MakeMoreDual(k.old, k.surrogate, k.options)));
  }
  // --- MORE, sampled: ridge surrogate of a noisy negative Rosenbrock around a Gaussian
  for (int d : {5, 15, 25, 50}) {
    Rng rng(seed + 100 + d);
    const Eigen::VectorXd mean = 0.5 * rng.StandardNormal(d, 1);
    const Gaussian old(mean, validation::RandomSpd(d, 0.01, 0.05, rng));
    const int n = RecommendedSampleCount(d);
    const Eigen::MatrixXd x = old.Sample(n, rng);
    Eigen::VectorXd y(n);
    for (int i = 0; i < n; ++i) y(i) = -Rosenbrock(x.row(i).transpose()) + 0.5 * rng.Normal();
    const QuadraticFit fit = FitGaussianSurrogate(QuadraticRidge(), old, x, y);
    for (double eps : {0.01, 0.05}) {
      StepOptions o;
      o.epsilon = eps;
      out.push_back(FromGaussianDual("more-sampled d=" + std::to_string(d) + " eps=" + util::Format("%g", eps), "more",
                                     eps, kNaN, MakeMoreDual(old, fit.model, o)));
    }
  }
  // --- contextual MORE at the paper sizes (planar reacher, beer pong, table tennis), tau_H = alpha
  struct Size {
    const char* task;
    int d, m, n;
    double alpha;
  };
  const Size sizes[] = {
      {"reacher", 10, 2, 136, 1e-4}, {"beerpong", 15, 2, 256, 1e-3}, {"tabletennis", 22, 4, 567, 1e-5}};
  for (const Size& s : sizes) {
    validation::KnownProblemSpec base;
    base.entropy_bonus = s.alpha;
    auto make = [&](const validation::KnownProblemSpec& sp) {
      return validation::MakeKnownContextualMoreProblem(s.d, s.m, s.n, seed + s.d, sp).options.epsilon;
    };
    const validation::KnownProblemSpec spec = SpecForEpsilon(base, make);
    const validation::KnownContextualMoreProblem k =
        validation::MakeKnownContextualMoreProblem(s.d, s.m, s.n, seed + s.d, spec);
    out.push_back(FromGaussianDual(std::string("cmore-known ") + s.task, "contextual_more", k.options.epsilon, k.eta,
                                   MakeContextualMoreDual(k.old, k.surrogate, k.contexts, k.options)));
  }
  for (const Size& s : sizes) {
    Rng rng(seed + 200 + s.d);
    const LinearGaussian old(0.1 * rng.StandardNormal(s.d, s.m), 0.2 * rng.StandardNormal(s.d, 1),
                             validation::RandomSpd(s.d, 0.02, 0.1, rng));
    const Eigen::MatrixXd c = util::ReacherContexts(s.n, s.m, rng);
    const Eigen::MatrixXd theta = old.Sample(c, rng);
    Eigen::VectorXd y(s.n);
    for (int i = 0; i < s.n; ++i)
      y(i) = util::ReacherLikeReward(c.row(i).transpose(), theta.row(i).transpose()) + 0.1 * rng.Normal();
    const ContextualQuadraticFit fit = FitContextualSurrogate(QuadraticRidge(), old, c, theta, y);
    for (double eps : {0.01, 0.05}) {
      StepOptions o;
      o.epsilon = eps;
      o.entropy_bonus = s.alpha;
      out.push_back(FromGaussianDual(std::string("cmore-sampled ") + s.task + " eps=" + util::Format("%g", eps),
                                     "contextual_more", eps, kNaN, MakeContextualMoreDual(old, fit.model, c, o)));
    }
  }
  // --- REPS on a categorical, known answers
  for (int k : {10, 100}) {
    auto make = [&](const validation::KnownProblemSpec& sp) {
      return validation::MakeKnownRepsProblem(k, seed + k, sp).options.epsilon;
    };
    const validation::KnownProblemSpec spec = SpecForEpsilon({}, make);
    const validation::KnownRepsProblem r = validation::MakeKnownRepsProblem(k, seed + k, spec);
    Problem p;
    p.name = "reps-known K=" + std::to_string(k);
    p.kind = "reps";
    p.epsilon = r.options.epsilon;
    p.known_eta = r.eta;
    auto dual = std::make_unique<CategoricalStepDual>(r.old.log_probabilities(), r.rewards, r.options.epsilon,
                                                      r.options.entropy_bonus, false, 0.0);
    const CategoricalStepDual* raw = dual.get();
    const Categorical old = r.old;
    p.kl = [raw, old](double eta, double* kl) {
      Eigen::VectorXd lq;
      if (!raw->NewLogProbabilities(eta, 0.0, &lq) || lq.hasNaN()) return false;
      *kl = Categorical::FromLogits(lq).KL(old);
      return std::isfinite(*kl);
    };
    p.dual = std::move(dual);
    out.push_back(std::move(p));
  }
  return out;
}

struct Record {
  std::string problem, kind, backend, start, termination;
  double epsilon = 0;
  int evaluations = 0, iterations = 0, polish_evaluations = 0;
  double seconds = 0;       // median over repeats
  double start_eta = kNaN;  // where the solve started (cold: the problem's InitialPoint)
  double eta = kNaN, kl_error = kNaN, eta_rel_diff = kNaN, eta_known_rel_diff = kNaN;
  bool converged = false;  // usable (converged or accepted) and, with the bound active, |KL - eps| / eps small
};

Record Solve(const Problem& p, SolverBackend backend, const std::vector<double>& start, const char* start_name,
             int repeats) {
  SolverOptions options;
  options.backend = backend;
  const std::unique_ptr<DualSolver> solver = MakeSolver(backend);
  std::vector<double> times;
  SolverSummary summary;
  std::vector<double> x;
  for (int r = -1; r < repeats; ++r) {  // r = -1: warm-up, not timed
    x = start;
    const auto t0 = Clock::now();
    summary = solver->Solve(*p.dual, options, &x);
    const auto t1 = Clock::now();
    if (r >= 0) times.push_back(std::chrono::duration<double>(t1 - t0).count());
  }
  Record rec;
  rec.problem = p.name;
  rec.kind = p.kind;
  rec.backend = ToString(backend);
  rec.start = start_name;
  rec.epsilon = p.epsilon;
  rec.termination = ToString(summary.termination);
  // The cost of a solve: the backend's evaluations plus those of the solver layer's Newton polishing.
  rec.evaluations = summary.evaluations + summary.polish_evaluations;
  rec.polish_evaluations = summary.polish_evaluations;
  rec.iterations = summary.iterations;
  rec.seconds = Median(times);
  if (start.empty()) {
    std::vector<double> x0(p.dual->NumVariables());
    p.dual->InitialPoint(x0.data());
    rec.start_eta = x0[0];
  } else {
    rec.start_eta = start[0];
  }
  bool ok = summary.IsUsable() && !x.empty();
  if (!x.empty()) {
    rec.eta = x[0];
    double kl = kNaN;
    if (p.kl(x[0], &kl)) {
      rec.kl_error = std::abs(kl - p.epsilon) / p.epsilon;
    } else {
      ok = false;
    }
    const bool active = x[0] > 1e-12;
    if (active && !(rec.kl_error < kKlTolerance)) ok = false;
    if (std::isfinite(p.known_eta)) rec.eta_known_rel_diff = std::abs(x[0] - p.known_eta) / p.known_eta;
  }
  rec.converged = ok;
  return rec;
}

Json ToJson(const std::vector<Record>& recs) {
  Json out = Json::array();
  for (const Record& r : recs) {
    Json j;
    j["problem"] = r.problem;
    j["kind"] = r.kind;
    j["epsilon"] = r.epsilon;
    j["backend"] = r.backend;
    j["start"] = r.start;
    j["evaluations"] = r.evaluations;
    j["polish_evaluations"] = r.polish_evaluations;
    j["iterations"] = r.iterations;
    j["seconds"] = r.seconds;
    j["kl_error"] = r.kl_error;
    j["eta"] = r.eta;
    j["start_eta"] = r.start_eta;
    j["eta_rel_diff"] = r.eta_rel_diff;
    j["eta_known_rel_diff"] = r.eta_known_rel_diff;
    j["converged"] = r.converged;
    j["termination"] = r.termination;
    out.push_back(std::move(j));
  }
  return out;
}

std::string Sci(double v) { return std::isfinite(v) ? util::Format("%.1e", v) : std::string("-"); }

}  // namespace

int RunDuals(const std::vector<std::string>& args) {
  const util::BenchArgs a = util::ParseBenchArgs(args, "duals", 21);
  const std::vector<SolverBackend> backends = AvailableBackends();
  MOEPS_CHECK(!backends.empty() && backends.front() == SolverBackend::kExactNewton,
              "AvailableBackends() lists the exact solver first");
  const std::vector<Problem> problems = MakeProblems();

  std::printf(
      "bench duals: %zu problems x %zu backends, median of %d solves (cold = problem's InitialPoint, "
      "warm = 1.3 x exact eta)\n",
      problems.size(), backends.size(), a.repeats);
  std::printf("%-34s %-6s %-6s %6s %6s %10s %10s %9s %9s %9s %s\n", "problem", "eps", "backend", "ev.c", "ev.w",
              "t.cold[us]", "t.warm[us]", "|dKL|/e", "eta_rel", "eta*_rel", "converged");

  std::vector<Record> records;
  std::vector<std::string> failures;
  int exact_failures = 0;
  double exact_evals_cold = 0, exact_evals_warm = 0;
  for (const Problem& p : problems) {
    double exact_eta = kNaN;
    for (SolverBackend b : backends) {
      Record cold = Solve(p, b, {}, "cold", a.repeats);
      if (b == SolverBackend::kExactNewton) exact_eta = cold.eta;
      // Warm start at 1.3 x the exact eta (a nearby previous step); omega is not a variable here.
      const double w = std::isfinite(exact_eta) && exact_eta > 0 ? 1.3 * exact_eta : 1.0;
      Record warm = Solve(p, b, {w}, "warm", a.repeats);
      for (Record* r : {&cold, &warm}) {
        r->eta_rel_diff = std::isfinite(exact_eta) ? std::abs(r->eta - exact_eta) / exact_eta : kNaN;
        if (b == SolverBackend::kExactNewton && std::isfinite(p.known_eta) &&
            !(r->eta_known_rel_diff < kKnownEtaTolerance))
          r->converged = false;
        if (!r->converged) {
          failures.push_back(p.name + " / " + r->backend + " / " + r->start + ": " + r->termination +
                             ", |KL-eps|/eps = " + Sci(r->kl_error) + ", eta* rel = " + Sci(r->eta_known_rel_diff));
          if (b == SolverBackend::kExactNewton) ++exact_failures;
        }
      }
      if (b == SolverBackend::kExactNewton) {
        exact_evals_cold += cold.evaluations;
        exact_evals_warm += warm.evaluations;
      }
      std::string conv;
      for (const Record* r : {&cold, &warm}) {
        if (!conv.empty()) conv += " ";
        conv += r->start + ":";
        conv += !r->converged ? "NO(" + r->termination + ")" : r->termination == "CONVERGED" ? "yes" : "yes*";
      }
      std::printf("%-34s %-6.4f %-6s %6d %6d %10.1f %10.1f %9s %9s %9s %s\n", p.name.c_str(), p.epsilon,
                  cold.backend.c_str(), cold.evaluations, warm.evaluations, cold.seconds * 1e6, warm.seconds * 1e6,
                  Sci(std::max(cold.kl_error, warm.kl_error)).c_str(),
                  Sci(std::max(cold.eta_rel_diff, warm.eta_rel_diff)).c_str(),
                  Sci(std::max(cold.eta_known_rel_diff, warm.eta_known_rel_diff)).c_str(), conv.c_str());
      records.push_back(cold);
      records.push_back(warm);
    }
  }

  std::printf(
      "(ev.c/ev.w: dual evaluations from the cold/warm start, the backend's plus any Newton polishing; t: median\n"
      " solve time; |dKL|/e, eta_rel (vs exact), eta*_rel (vs the known answer): worst of cold and warm;\n"
      " yes* = the backend stopped early and was accepted with the gradient within the acceptable tolerance)\n");
  // Per-backend averages over all problems.
  std::printf("\naverages over %zu problems (evaluations per solve; median solve times averaged)\n", problems.size());
  std::printf("%-8s %10s %10s %12s %12s %8s\n", "backend", "evals.cold", "evals.warm", "t.cold[us]", "t.warm[us]",
              "failed");
  for (SolverBackend b : backends) {
    double ec = 0, ew = 0, tc = 0, tw = 0;
    int nc = 0, nw = 0, failed = 0;
    for (const Record& r : records) {
      if (r.backend != ToString(b)) continue;
      if (!r.converged) ++failed;
      if (r.start == "cold") {
        ec += r.evaluations;
        tc += r.seconds;
        ++nc;
      } else {
        ew += r.evaluations;
        tw += r.seconds;
        ++nw;
      }
    }
    std::printf("%-8s %10.1f %10.1f %12.1f %12.1f %8d\n", ToString(b).c_str(), ec / std::max(nc, 1),
                ew / std::max(nw, 1), 1e6 * tc / std::max(nc, 1), 1e6 * tw / std::max(nw, 1), failed);
  }
  const double n = static_cast<double>(problems.size());
  std::printf(
      "\nexact solver: %.1f evaluations per solve from a cold start, %.1f from a warm start "
      "(target <= 15; the Python reference averages ~220 with NLopt L-BFGS, cold): %s\n",
      exact_evals_cold / n, exact_evals_warm / n,
      exact_evals_cold / n <= 15 && exact_evals_warm / n <= 15 ? "met" : "MISSED");
  if (!failures.empty()) {
    std::printf("\n%zu solves did not pass (converged, |KL-eps|/eps < %g, exact eta within %g of eta*):\n",
                failures.size(), kKlTolerance, kKnownEtaTolerance);
    for (const std::string& f : failures) std::printf("  %s\n", f.c_str());
  }
  if (!a.json.empty()) {
    WriteJsonAtomically(a.json, ToJson(records));
    std::printf("wrote %s (%zu records)\n", a.json.c_str(), records.size());
  }
  if (exact_failures > 0) {
    std::printf("FAILED: %d exact-solver solves did not pass\n", exact_failures);
    return 1;
  }
  std::printf("PASSED: every exact-solver solve converged with KL = eps to %g\n", kKlTolerance);
  return 0;
}

}  // namespace moeps::bench
