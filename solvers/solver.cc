#include "moeps/solvers/solver.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "moeps/common/check.h"
#include "moeps/common/numbers.h"
#include "moeps/solvers/exact_newton.h"
#include "moeps/solvers/ipopt_backend.h"
#include "moeps/solvers/nlopt_backend.h"
#include "moeps/solvers/projected_gradient.h"
#include "moeps_config/config.h"

namespace moeps {

std::string ToString(SolverBackend backend) {
  switch (backend) {
    case SolverBackend::kExactNewton: return "exact";
    case SolverBackend::kNlopt: return "nlopt";
    case SolverBackend::kIpopt: return "ipopt";
  }
  return "unknown";
}

SolverBackend ParseSolverBackend(const std::string& name, const std::string& field) {
  if (name == "exact") return SolverBackend::kExactNewton;
  if (name == "nlopt") return SolverBackend::kNlopt;
  if (name == "ipopt") return SolverBackend::kIpopt;
  ThrowInvalid(field, "'" + name + "'", "must be one of exact, nlopt, ipopt");
}

bool IsBackendAvailable(SolverBackend backend) {
  switch (backend) {
    case SolverBackend::kExactNewton: return true;
    case SolverBackend::kNlopt: return MOEPS_HAVE_NLOPT != 0;
    case SolverBackend::kIpopt: return MOEPS_HAVE_IPOPT != 0;
  }
  return false;
}

std::vector<SolverBackend> AvailableBackends() {
  std::vector<SolverBackend> out;
  for (SolverBackend b : {SolverBackend::kExactNewton, SolverBackend::kNlopt, SolverBackend::kIpopt})
    if (IsBackendAvailable(b)) out.push_back(b);
  return out;
}

std::string ToString(Termination t) {
  switch (t) {
    case Termination::kConverged: return "CONVERGED";
    case Termination::kAcceptedRoundoff: return "ACCEPTED_ROUNDOFF";
    case Termination::kMaxIterations: return "MAX_ITERATIONS";
    case Termination::kMaxEvaluations: return "MAX_EVALUATIONS";
    case Termination::kMaxTime: return "MAX_TIME";
    case Termination::kFailure: return "FAILURE";
  }
  return "UNKNOWN";
}

bool SolverOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!(gradient_tolerance > 0) || !std::isfinite(gradient_tolerance))
    return fail(FieldMessage("solver.gradient_tolerance", gradient_tolerance, "must be positive and finite"));
  if (!(acceptable_gradient_tolerance >= gradient_tolerance) || !std::isfinite(acceptable_gradient_tolerance))
    return fail(FieldMessage("solver.acceptable_gradient_tolerance", acceptable_gradient_tolerance,
                             "must be finite and >= solver.gradient_tolerance"));
  if (!(x_tolerance > 0) || !(x_tolerance < 1))
    return fail(FieldMessage("solver.x_tolerance", x_tolerance, "must be in (0, 1)"));
  if (max_iterations < 1) return fail(FieldMessage("solver.max_iterations", max_iterations, "must be >= 1"));
  if (max_evaluations < 1) return fail(FieldMessage("solver.max_evaluations", max_evaluations, "must be >= 1"));
  if (!(max_seconds >= 0) || !std::isfinite(max_seconds))
    return fail(FieldMessage("solver.max_seconds", max_seconds, "must be >= 0 (0 = no limit) and finite"));
  if (polish_iterations < 0 || polish_iterations > 100)
    return fail(FieldMessage("solver.polish_iterations", polish_iterations, "must be in [0, 100]"));
  if (lbfgs_memory < 1 || lbfgs_memory > 1000)
    return fail(FieldMessage("solver.lbfgs_memory", lbfgs_memory, "must be in [1, 1000]"));
  if (backend == SolverBackend::kNlopt && IsBackendAvailable(backend) && !IsNloptAlgorithmName(nlopt_algorithm))
    return fail(FieldMessage("solver.nlopt_algorithm", "'" + nlopt_algorithm + "'",
                             "is not an NLopt gradient-based algorithm this build knows (e.g. LD_LBFGS, LD_MMA, "
                             "LD_SLSQP, LD_TNEWTON, LD_VAR2)"));
  for (const auto& kv : backend_options) {
    const bool ipopt_key = kv.first.rfind("ipopt.", 0) == 0 && kv.first.size() > 6;
    if (!ipopt_key)
      return fail(FieldMessage("solver.backend_options key", "'" + kv.first + "'",
                               "unknown backend option (allowed: ipopt.<option>)"));
    if (backend != SolverBackend::kIpopt)
      return fail(FieldMessage("solver.backend_options key", "'" + kv.first + "'",
                               "is an Ipopt option but solver.backend = " + ToString(backend)));
  }
  return true;
}

std::string SolverSummary::BriefReport() const {
  std::ostringstream os;
  os.precision(6);
  os << ToString(backend) << ": " << ToString(termination) << ", " << iterations << " iterations, " << evaluations
     << " evaluations, |pg|/scale = " << scaled_projected_gradient << ", " << wall_seconds * 1e3 << " ms";
  return os.str();
}

std::string SolverSummary::FullReport() const {
  std::ostringstream os;
  os.precision(17);
  os << "Solver summary (moeps)\n"
     << "  backend              " << ToString(backend) << "\n"
     << "  termination          " << ToString(termination) << "\n"
     << "  message              " << message << "\n"
     << "  backend status       " << backend_status << " (" << backend_status_name << ")\n"
     << "  iterations           " << iterations << "\n"
     << "  evaluations          " << evaluations << "\n"
     << "  wall time [s]        " << wall_seconds << "\n"
     << "  value                " << value << "\n";
  for (size_t i = 0; i < x.size(); ++i)
    os << "  x[" << i << "] = " << x[i] << ", gradient = " << (i < gradient.size() ? gradient[i] : 0.0) << "\n";
  os << "  scaled proj. gradient " << scaled_projected_gradient << "\n";
  return os.str();
}

namespace {

using internal::ScaledProjectedGradient;

// Forwards to the user's problem, counts evaluations, turns non-finite results into "outside the domain"
// (so NaN never reaches a backend), and remembers the last evaluation for the final classification.
class CountingProblem final : public DualProblem {
 public:
  CountingProblem(const DualProblem& inner, int max_evaluations)
      : inner_(inner), n_(inner.NumVariables()), max_evaluations_(max_evaluations) {}
  int NumVariables() const override { return n_; }
  // The evaluation budget is enforced here, the same for every backend: past it the problem is not
  // called again and the point counts as outside the domain, which stops any backend.
  bool Evaluate(const double* x, double* value, double* gradient) const override {
    if (evaluations_ >= max_evaluations_) {
      budget_hit_ = true;
      return false;
    }
    ++evaluations_;
    std::vector<double> g(n_, 0.0);
    double v = 0.0;
    bool ok = inner_.Evaluate(x, &v, g.data());
    ok = ok && std::isfinite(v);
    for (int i = 0; ok && i < n_; ++i) ok = std::isfinite(g[i]);
    if (!ok) return false;
    *value = v;
    if (gradient) std::copy(g.begin(), g.end(), gradient);
    last_x_.assign(x, x + n_);
    last_value_ = v;
    last_gradient_ = g;
    return true;
  }
  void Bounds(double* l, double* u) const override { inner_.Bounds(l, u); }
  void InitialPoint(double* x) const override { inner_.InitialPoint(x); }
  bool SecondDerivative(const double* x, int i, double* d2) const override {
    return inner_.SecondDerivative(x, i, d2) && std::isfinite(*d2);
  }
  bool Hessian(const double* x, double* h) const override {
    if (!inner_.Hessian(x, h)) return false;
    for (int i = 0; i < n_ * n_; ++i)
      if (!std::isfinite(h[i])) return false;
    return true;
  }
  double GradientScale(int i) const override { return inner_.GradientScale(i); }
  bool DivergenceBound(int i, double* bound) const override { return inner_.DivergenceBound(i, bound); }
  std::string VariableName(int i) const override { return inner_.VariableName(i); }

  int evaluations() const { return evaluations_; }
  bool budget_hit() const { return budget_hit_; }
  // Newton polishing has its own small limit (polish_iterations) and is not the backend's budget.
  void LiftBudget() { max_evaluations_ = std::numeric_limits<int>::max(); }
  // Value and gradient at x: from the cache if x was the last point evaluated.
  bool Final(const std::vector<double>& x, double* value, std::vector<double>* gradient) const {
    if (x == last_x_) {
      *value = last_value_;
      *gradient = last_gradient_;
      return true;
    }
    gradient->assign(n_, 0.0);
    // The classification's own look is not the backend's work and is not limited by its budget.
    double v = 0.0;
    std::vector<double> g(n_, 0.0);
    bool ok = inner_.Evaluate(x.data(), &v, g.data()) && std::isfinite(v);
    for (int i = 0; ok && i < n_; ++i) ok = std::isfinite(g[i]);
    if (!ok) return false;
    *value = v;
    *gradient = g;
    last_x_ = x;
    last_value_ = v;
    last_gradient_ = g;
    return true;
  }

 private:
  const DualProblem& inner_;
  const int n_;
  int max_evaluations_;
  mutable int evaluations_ = 0;
  mutable bool budget_hit_ = false;
  mutable std::vector<double> last_x_;
  mutable double last_value_ = 0.0;
  mutable std::vector<double> last_gradient_;
};

// The Newton step of the variables that are free (not held at a bound by their gradient) at x, into *step
// (zero for the held ones). One or two variables: from SecondDerivative / the 2 x 2 Hessian in closed form; more:
// a Cholesky solve on the free block of the full Hessian. False if there is no curvature or it is not positive.
bool NewtonStep(const CountingProblem& p, const std::vector<double>& lower, const std::vector<double>& upper,
                const std::vector<double>& x, const std::vector<double>& g, std::vector<double>* step) {
  const int n = p.NumVariables();
  std::vector<bool> free(n);
  for (int i = 0; i < n; ++i) free[i] = !(x[i] <= lower[i] && g[i] > 0) && !(x[i] >= upper[i] && g[i] < 0);
  step->assign(n, 0.0);
  if (n > 2) {
    std::vector<double> h(static_cast<std::size_t>(n) * n);
    if (!p.Hessian(x.data(), h.data())) return false;
    std::vector<int> idx;
    for (int i = 0; i < n; ++i)
      if (free[i]) idx.push_back(i);
    if (idx.empty()) return false;
    const Eigen::Index nf = static_cast<Eigen::Index>(idx.size());
    Eigen::MatrixXd hf(nf, nf);
    Eigen::VectorXd gf(nf);
    for (Eigen::Index a = 0; a < nf; ++a) {
      gf(a) = g[static_cast<std::size_t>(idx[a])];
      for (Eigen::Index b = 0; b < nf; ++b) hf(a, b) = h[static_cast<std::size_t>(idx[a]) * n + idx[b]];
    }
    const Eigen::LLT<Eigen::MatrixXd> llt(hf);
    if (llt.info() != Eigen::Success) return false;
    const Eigen::VectorXd d = llt.solve(-gf);
    if (!d.allFinite()) return false;
    for (Eigen::Index a = 0; a < nf; ++a) (*step)[static_cast<std::size_t>(idx[a])] = d(a);
    return true;
  }
  double h[4] = {0, 0, 0, 0};
  if (!p.Hessian(x.data(), h)) {
    if (n != 1 || !p.SecondDerivative(x.data(), 0, &h[0])) return false;
  }
  if (n == 1 || !free[1] || !free[0]) {
    const int i = free[0] ? 0 : 1;
    if (!free[i] || !(h[i * n + i] > 0)) return false;
    (*step)[i] = -g[i] / h[i * n + i];
  } else {
    const double det = h[0] * h[3] - h[1] * h[2];
    if (!(det > 0) || !(h[0] > 0)) return false;
    (*step)[0] = -(h[3] * g[0] - h[1] * g[1]) / det;
    (*step)[1] = -(h[0] * g[1] - h[2] * g[0]) / det;
  }
  return true;
}

// Newton steps on the gradient from the backend's point (see SolverOptions::polish_iterations). Variables
// held at a bound by their gradient stay there. Returns the number of steps kept.
int Polish(const CountingProblem& p, const SolverOptions& o, const std::vector<double>& lower,
           const std::vector<double>& upper, std::vector<double>* x, double* value, std::vector<double>* g) {
  const int n = p.NumVariables();
  int kept = 0;
  std::vector<double> step;
  for (int it = 0; it < o.polish_iterations; ++it) {
    const double spg = ScaledProjectedGradient(p, *x, *g, lower, upper);
    if (spg <= o.gradient_tolerance) break;
    if (!NewtonStep(p, lower, upper, *x, *g, &step)) break;
    std::vector<double> trial = *x;
    for (int i = 0; i < n; ++i) trial[i] = std::clamp(trial[i] + step[i], lower[i], upper[i]);
    double tv = 0.0;
    std::vector<double> tg(n, 0.0);
    if (!p.Evaluate(trial.data(), &tv, tg.data())) break;
    if (!(ScaledProjectedGradient(p, trial, tg, lower, upper) < spg)) break;
    *x = trial;
    *value = tv;
    *g = tg;
    ++kept;
  }
  return kept;
}

}  // namespace

SolverSummary DualSolver::Solve(const DualProblem& problem, const SolverOptions& options,
                                std::vector<double>* x) const {
  MOEPS_REQUIRE(x != nullptr, "x", "null", "Solve() needs a vector for the solution");
  std::string why;
  if (!options.IsValid(&why)) throw std::invalid_argument(why);
  if (options.backend != backend())
    ThrowInvalid("solver.backend", ToString(options.backend),
                 "does not match this solver (" + ToString(backend()) + ")");
  if (!IsBackendAvailable(backend()))
    ThrowInvalid("solver.backend", ToString(backend()), "is not available in this build of moeps");
  const int n = problem.NumVariables();
  MOEPS_REQUIRE(n >= 1, "problem.NumVariables()", n, "must be >= 1");
  std::vector<double> lower(n), upper(n);
  problem.Bounds(lower.data(), upper.data());
  for (int i = 0; i < n; ++i) {
    if (!(lower[i] <= upper[i]) || std::isnan(lower[i]) || std::isnan(upper[i]))
      ThrowInvalid("problem bounds[" + std::to_string(i) + "]",
                   "[" + FormatDouble(lower[i]) + ", " + FormatDouble(upper[i]) + "]", "need lower <= upper");
  }
  if (static_cast<int>(x->size()) != n) {
    x->assign(n, 0.0);
    problem.InitialPoint(x->data());
  }
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite((*x)[i]) || (*x)[i] < lower[i] || (*x)[i] > upper[i])
      ThrowInvalid("start point x[" + std::to_string(i) + "]", (*x)[i], "must be finite and within the bounds");
  }

  CountingProblem counted(problem, options.max_evaluations);
  SolverSummary summary;
  summary.backend = backend();
  summary.termination = Termination::kFailure;
  const auto t0 = std::chrono::steady_clock::now();
  DoSolve(counted, options, x, &summary);
  summary.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  summary.evaluations = counted.evaluations();
  summary.x = *x;

  // One classification for every backend: the projected gradient at the returned point.
  double value = 0.0;
  std::vector<double> g;
  const bool in_domain = counted.Final(*x, &value, &g);
  if (in_domain && options.polish_iterations > 0) {
    const int before = counted.evaluations();
    counted.LiftBudget();
    summary.polish_steps = Polish(counted, options, lower, upper, x, &value, &g);
    summary.polish_evaluations = counted.evaluations() - before;
    summary.x = *x;
  }
  if (!in_domain) {
    summary.termination = Termination::kFailure;
    summary.message = "the returned point is outside the problem's domain; " + summary.message;
    summary.scaled_projected_gradient = std::numeric_limits<double>::infinity();
    return summary;
  }
  summary.value = value;
  summary.gradient = g;
  const double spg = ScaledProjectedGradient(problem, *x, g, lower, upper);
  summary.scaled_projected_gradient = spg;
  const Termination backend_said = summary.termination;
  std::ostringstream os;
  os.precision(3);
  if (spg <= options.gradient_tolerance) {
    summary.termination = Termination::kConverged;
    os << "converged: scaled projected gradient " << spg << " <= " << options.gradient_tolerance;
  } else if (spg <= options.acceptable_gradient_tolerance) {
    summary.termination = Termination::kAcceptedRoundoff;
    os << "accepted: the backend stopped (" << summary.backend_status_name << ") with scaled projected gradient " << spg
       << " <= acceptable " << options.acceptable_gradient_tolerance;
  } else {
    summary.termination = counted.budget_hit()                        ? Termination::kMaxEvaluations
                          : (backend_said == Termination::kConverged) ? Termination::kFailure
                                                                      : backend_said;
    os << "not converged: scaled projected gradient " << spg << " > acceptable "
       << options.acceptable_gradient_tolerance << " (backend: " << summary.backend_status_name << ")";
  }
  if (summary.polish_steps > 0) os << "; polished by " << summary.polish_steps << " Newton step(s)";
  if (!summary.message.empty()) os << "; " << summary.message;
  summary.message = os.str();
  return summary;
}

std::unique_ptr<DualSolver> MakeSolver(SolverBackend backend) {
  switch (backend) {
    case SolverBackend::kExactNewton: return MakeExactNewtonSolver();
    case SolverBackend::kNlopt: return MakeNloptSolver();
    case SolverBackend::kIpopt: return MakeIpoptSolver();
  }
  ThrowInvalid("solver.backend", static_cast<int>(backend), "unknown backend");
}

SolverSummary SolveDual(const DualProblem& problem, const SolverOptions& options, std::vector<double>* x) {
  return MakeSolver(options.backend)->Solve(problem, options, x);
}

}  // namespace moeps
