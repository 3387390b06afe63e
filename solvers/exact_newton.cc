#include "moeps/solvers/exact_newton.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "moeps/common/check.h"
#include "moeps/common/numbers.h"
#include "moeps/solvers/projected_gradient.h"

namespace moeps {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kLog10 = 2.302585092994046;
constexpr double kMaxLogStep = 23.0;  // at most a factor ~1e10 per step

struct Budget {
  int max_evaluations;
  int max_iterations;
  double max_seconds;
  std::chrono::steady_clock::time_point start = std::chrono::steady_clock::now();
  int evaluations = 0;
  int iterations = 0;
  Termination stop = Termination::kConverged;  // set when a budget runs out

  bool Exhausted() {
    if (evaluations >= max_evaluations) stop = Termination::kMaxEvaluations;
    else if (iterations >= max_iterations) stop = Termination::kMaxIterations;
    else if (max_seconds > 0 &&
             std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() > max_seconds)
      stop = Termination::kMaxTime;
    else return false;
    return true;
  }
};

struct Point {
  bool ok = false;
  double value = 0;
  std::vector<double> gradient;
};

Point EvaluateAt(const DualProblem& p, const std::vector<double>& x, Budget* budget) {
  Point pt;
  pt.gradient.assign(x.size(), 0.0);
  ++budget->evaluations;
  pt.ok = p.Evaluate(x.data(), &pt.value, pt.gradient.data());
  return pt;
}

// Minimises over x[i] with the other coordinates fixed. Returns the last in-domain point's gradient in *g
// (empty if none) and whether |df/dx_i| reached `tol` or the minimiser sits at a bound.
bool SolveOneDimension(const DualProblem& p, int i, double lower, double upper, double tol, double x_tol,
                       std::vector<double>* x, std::vector<double>* g, Budget* budget, std::string* note) {
  double bound = 0.0;
  const bool log_divergence = p.DivergenceBound(i, &bound) && bound > 0 && std::isfinite(bound);
  const bool finite_lower = std::isfinite(lower);
  // Coordinates: y = x - lower > 0 and s = log y when the lower bound is finite; otherwise x itself.
  auto to_x = [&](double s) { return finite_lower ? lower + std::exp(s) : s; };
  double xi = (*x)[i];
  if (finite_lower && !(xi > lower)) xi = lower + std::max(1.0, std::abs(lower));
  if (xi > upper) xi = upper;
  double s = finite_lower ? std::log(xi - lower) : xi;
  double s_lo = -kInf, s_hi = kInf;  // df/dx_i < 0 (or outside the domain) at s_lo, > 0 at s_hi
  bool tried_lower = false;
  double s_prev = kInf, g_prev = 0.0;
  // The last two steps taken (in s). A secant step inside a bracket that is not below half the step before
  // the last is replaced by the bracket's midpoint (Brent's safeguard): through a point where df/dx_i is
  // steep and one where it is nearly flat, secants crawl (1e-9 per step, seen where a KL fell by 1e4 within
  // a factor of 5 in x_i).
  double step_1 = kInf, step_2 = kInf;
  g->clear();

  while (!budget->Exhausted()) {
    ++budget->iterations;
    (*x)[i] = std::min(to_x(s), upper);
    const Point pt = EvaluateAt(p, *x, budget);
    double step;
    if (!pt.ok) {
      // Duals are +inf below their domain (eta too small for eta*Lambda + A > 0): the minimiser is above.
      s_lo = std::max(s_lo, s);
      step = std::isfinite(s_hi) ? 0.5 * (s_hi - s) : (finite_lower ? kLog10 : std::max(1.0, std::abs(s)));
      s += step;
      continue;
    }
    *g = pt.gradient;
    const double gi = pt.gradient[i];
    if (std::abs(gi) <= tol) return true;
    if ((*x)[i] >= upper && gi < 0) {
      *note = "x[" + std::to_string(i) + "] at its upper bound";
      return true;
    }
    if (gi < 0) s_lo = s;
    else s_hi = s;

    // df/dx_i > 0 with nothing known below: the minimiser may be the lower bound itself (constraint inactive).
    if (gi > 0 && !std::isfinite(s_lo) && finite_lower && !tried_lower) {
      tried_lower = true;
      const double keep = (*x)[i];
      (*x)[i] = lower;
      const Point at_lower = EvaluateAt(p, *x, budget);
      if (at_lower.ok && at_lower.gradient[i] >= -tol) {
        *g = at_lower.gradient;
        *note = "x[" + std::to_string(i) + "] at its lower bound";
        return true;
      }
      (*x)[i] = keep;
    }

    const double y = finite_lower ? (*x)[i] - lower : 1.0;  // dx/ds
    double d2 = 0.0;
    const bool have_d2 = p.SecondDerivative(x->data(), i, &d2) && d2 > 0;
    step = std::numeric_limits<double>::quiet_NaN();
    if (have_d2) {
      const double m = bound - gi;  // the divergence, e.g. KL
      if (log_divergence && m > 0) {
        // Newton on psi(s) = log m - log bound, dpsi/ds = -(dx/ds) d2 / m.
        step = (std::log(m) - std::log(bound)) * m / (y * d2);
      } else {
        step = -gi / (y * d2);
      }
    } else if (std::isfinite(s_prev) && gi != g_prev) {
      step = -gi * (s - s_prev) / (gi - g_prev);  // secant
      if (std::isfinite(s_lo) && std::isfinite(s_hi) && !(std::abs(step) < 0.5 * std::abs(step_2)))
        step = 0.5 * (s_lo + s_hi) - s;
    }
    s_prev = s;
    g_prev = gi;
    if (!std::isfinite(step)) step = gi < 0 ? kLog10 : -kLog10;
    step = std::clamp(step, -kMaxLogStep, kMaxLogStep);
    double s_new = s + step;
    if (!(s_new > s_lo && s_new < s_hi)) {
      if (std::isfinite(s_lo) && std::isfinite(s_hi)) s_new = 0.5 * (s_lo + s_hi);
      else if (std::isfinite(s_lo)) s_new = s_lo + std::max(kLog10, std::abs(step));
      else s_new = s_hi - std::max(kLog10, std::abs(step));
    }
    if (std::isfinite(s_lo) && std::isfinite(s_hi) && (s_hi - s_lo) < x_tol) {
      *note = "bracket on x[" + std::to_string(i) + "] narrower than x_tolerance";
      return false;
    }
    step_2 = step_1;
    step_1 = s_new - s;
    s = s_new;
  }
  return false;
}

// More than two variables (HiREPS's (eta, xi, vartheta)): projected Newton with the problem's exact Hessian.
// Variables at a bound whose gradient pushes them against it are held; the Newton step of the others (a
// Cholesky solve, with a Levenberg shift if the free block is not positive definite) is projected on the box
// and backtracked until the Armijo condition on f holds (halving; a point outside the domain also halves).
// Converged when the scaled projected gradient is within the tolerance (the test Solve() classifies by).
bool SolveProjectedNewton(const DualProblem& p, const SolverOptions& o, const std::vector<double>& lower,
                          const std::vector<double>& upper, std::vector<double>* x, Budget* budget, std::string* note) {
  const int n = p.NumVariables();
  Point cur = EvaluateAt(p, *x, budget);
  if (!cur.ok) {
    *note = "the start point is outside the domain";
    return false;
  }
  std::vector<double> h(static_cast<std::size_t>(n) * n);
  // Newton converges quadratically until round-off in the gradient stops it: three steps in a row that lower f
  // by no more than its round-off end the run there (Solve() then accepts the point if its gradient is within
  // the acceptable tolerance).
  int stalled = 0;
  while (!budget->Exhausted()) {
    const double spg = internal::ScaledProjectedGradient(p, *x, cur.gradient, lower, upper);
    if (spg <= o.gradient_tolerance) return true;
    if (stalled >= 3) {
      *note = "stalled at round-off, scaled projected gradient " + FormatDouble(spg);
      return false;
    }
    ++budget->iterations;
    if (!p.Hessian(x->data(), h.data())) {
      *note = "the problem gives no Hessian at the current point";
      return false;
    }
    std::vector<int> free;
    for (int i = 0; i < n; ++i)
      if (!((*x)[i] <= lower[i] && cur.gradient[i] > 0) && !((*x)[i] >= upper[i] && cur.gradient[i] < 0))
        free.push_back(i);
    const Eigen::Index nf = static_cast<Eigen::Index>(free.size());
    Eigen::MatrixXd hf(nf, nf);
    Eigen::VectorXd gf(nf);
    double max_diag = 0;
    for (Eigen::Index a = 0; a < nf; ++a) {
      gf(a) = cur.gradient[static_cast<std::size_t>(free[a])];
      for (Eigen::Index b = 0; b < nf; ++b) hf(a, b) = h[static_cast<std::size_t>(free[a]) * n + free[b]];
      max_diag = std::max(max_diag, std::abs(hf(a, a)));
    }
    Eigen::VectorXd d;
    for (double shift = 0; shift <= 1e6 * std::max(max_diag, 1.0);
         shift = shift == 0 ? 1e-12 * std::max(max_diag, 1e-300) : shift * 100) {
      Eigen::MatrixXd shifted = hf;
      shifted.diagonal().array() += shift;
      const Eigen::LLT<Eigen::MatrixXd> llt(shifted);
      if (llt.info() != Eigen::Success) continue;
      d = llt.solve(-gf);
      if (d.allFinite() && d.dot(gf) < 0) break;
      d.resize(0);
    }
    if (d.size() != nf || nf == 0) {
      *note = "no descent direction from the Hessian";
      return false;
    }
    // A variable with a positive lower bound (a multiplier whose domain ends at 0, like eta) may cover at most
    // nine tenths of its distance to that bound in one step: a Newton step in eta overshoots towards 0, where
    // the dual is steep.
    double alpha_max = 1.0;
    for (Eigen::Index a = 0; a < nf; ++a) {
      const int i = free[static_cast<std::size_t>(a)];
      if (lower[i] > 0 && d(a) < 0) alpha_max = std::min(alpha_max, 0.9 * ((*x)[i] - lower[i]) / -d(a));
    }
    bool moved = false;
    for (double alpha = alpha_max; alpha > 1e-20 * alpha_max && !budget->Exhausted(); alpha *= 0.5) {
      std::vector<double> trial = *x;
      double decrease = 0;
      for (Eigen::Index a = 0; a < nf; ++a) {
        const int i = free[static_cast<std::size_t>(a)];
        trial[i] = std::clamp((*x)[i] + alpha * d(a), lower[i], upper[i]);
        decrease += cur.gradient[i] * (trial[i] - (*x)[i]);
      }
      const Point next = EvaluateAt(p, trial, budget);
      if (!next.ok) continue;
      if (next.value <= cur.value + 1e-4 * decrease || next.value < cur.value) {
        // (the second test accepts progress below the Armijo margin once the value's round-off dominates)
        const double round_off = 1e-14 * std::max(1.0, std::abs(cur.value));
        stalled = cur.value - next.value <= round_off ? stalled + 1 : 0;
        *x = trial;
        cur = next;
        moved = true;
        break;
      }
    }
    if (!moved) {
      *note = "the line search found no lower value";
      return internal::ScaledProjectedGradient(p, *x, cur.gradient, lower, upper) <= o.gradient_tolerance;
    }
  }
  return false;
}

class ExactNewtonSolver final : public DualSolver {
 public:
  SolverBackend backend() const override { return SolverBackend::kExactNewton; }

 protected:
  void DoSolve(const DualProblem& p, const SolverOptions& o, std::vector<double>* x,
               SolverSummary* summary) const override {
    const int n = p.NumVariables();
    std::vector<double> lower(n), upper(n);
    p.Bounds(lower.data(), upper.data());
    Budget budget{o.max_evaluations, o.max_iterations, o.max_seconds};
    if (n > 2) {
      std::vector<double> probe(static_cast<std::size_t>(n) * n);
      if (!p.Hessian(x->data(), probe.data()))
        ThrowInvalid("problem.NumVariables()", n,
                     "the exact solver handles more than two variables only for a problem with an exact Hessian "
                     "(projected Newton); use nlopt or ipopt");
      std::string note;
      summary->backend_status_name = "exact-projected-newton";
      const bool ok = SolveProjectedNewton(p, o, lower, upper, x, &budget, &note);
      summary->iterations = budget.iterations;
      summary->backend_status = ok ? 0 : 1;
      summary->termination =
          ok ? Termination::kConverged : (budget.stop != Termination::kConverged ? budget.stop : Termination::kFailure);
      summary->message = std::string(ok ? "projected Newton converged" : "projected Newton stopped") +
                         (note.empty() ? "" : " (" + note + ")");
      return;
    }
    const double tol0 = o.gradient_tolerance * p.GradientScale(0);
    std::string note;
    std::vector<double> g;
    summary->backend_status_name = "exact-newton";

    auto finish = [&](bool ok, const std::string& how) {
      summary->iterations = budget.iterations;
      summary->backend_status = ok ? 0 : 1;
      summary->termination =
          ok ? Termination::kConverged : (budget.stop != Termination::kConverged ? budget.stop : Termination::kFailure);
      summary->message = how + (note.empty() ? "" : " (" + note + ")");
    };

    if (n == 1) {
      const bool ok = SolveOneDimension(p, 0, lower[0], upper[0], tol0, o.x_tolerance, x, &g, &budget, &note);
      finish(ok, ok ? "Newton converged" : "Newton stopped");
      return;
    }

    // Two variables: active set on x[1] (an entropy multiplier, usually zero).
    const double tol1 = o.gradient_tolerance * p.GradientScale(1);
    const double start1 = (*x)[1];
    (*x)[1] = lower[1];
    bool ok = SolveOneDimension(p, 0, lower[0], upper[0], tol0, o.x_tolerance, x, &g, &budget, &note);
    if (!ok || g.empty()) {
      finish(false, "inner Newton failed with x[1] at its lower bound");
      return;
    }
    if (g[1] >= -tol1 || !std::isfinite(lower[1])) {
      finish(true, "x[1] at its lower bound (inactive)");
      return;
    }
    // h(x1) = min_x0 f(x0, x1) is convex with h' = df/dx1 at the inner minimiser; root by Illinois in t = log(x1 - l1).
    double t_lo = -kInf, h_lo = g[1], t_hi = kInf, h_hi = 0.0;
    double t = std::log(start1 > lower[1] ? start1 - lower[1] : 1.0);
    int side = 0;
    int refined = 0;
    while (!budget.Exhausted()) {
      (*x)[1] = std::min(lower[1] + std::exp(t), upper[1]);
      note.clear();  // the message tells how the last inner solve ended, not an earlier one
      ok = SolveOneDimension(p, 0, lower[0], upper[0], tol0, o.x_tolerance, x, &g, &budget, &note);
      if (!ok || g.empty()) {
        finish(false, "inner Newton failed");
        return;
      }
      double hess[4];
      const bool have_hess = p.Hessian(x->data(), hess) && hess[0] > 0;
      const double h2 = have_hess ? hess[3] - hess[1] * hess[2] / hess[0] : 0.0;
      // h'(x1) at the inner minimiser. The inner solve stops with |df/dx0| up to tol0, which moves df/dx1 by
      // f_01 df/dx0 / f_00; with a Hessian that first-order error is taken out (x0 inside its box only), so
      // the outer root is not limited by the inner tolerance.
      const bool x0_inside = std::abs(g[0]) <= tol0 && (*x)[0] > lower[0];
      const double h = (have_hess && x0_inside) ? g[1] - hess[1] / hess[0] * g[0] : g[1];
      const double y1 = (*x)[1] - lower[1];
      if (std::abs(h) <= tol1 || ((*x)[1] >= upper[1] && h < 0)) {
        // A small gradient can still leave x1 off when the reduced curvature h'' is small: with a Hessian,
        // stop only once the Newton correction in log(x1) is also negligible (at most three more inner solves).
        const double correction = (have_hess && h2 > 0) ? std::abs(h / (y1 * h2)) : 0.0;
        if (correction <= 1e-13 || refined >= 3 || (*x)[1] >= upper[1]) {
          finish(true, "active set: both multipliers converged");
          return;
        }
        ++refined;
      }
      if (h < 0) {
        t_lo = t;
        h_lo = h;
        if (side == -1) h_hi *= 0.5;
        side = -1;
      } else {
        t_hi = t;
        h_hi = h;
        if (side == 1) h_lo *= 0.5;
        side = 1;
      }
      if (std::isfinite(t_lo) && std::isfinite(t_hi) && t_hi - t_lo < o.x_tolerance) {
        note = "bracket on x[1] narrower than x_tolerance";
        break;
      }
      // Newton on h'(x1) = 0 with h'' = f_11 - f_01^2 / f_00 (the inner minimiser moves with x1), in t.
      if (have_hess) {
        const double t_newton = t - h / (y1 * h2);
        if (h2 > 0 && std::isfinite(t_newton) && t_newton > t_lo && t_newton < t_hi &&
            std::abs(t_newton - t) < kMaxLogStep) {
          t = t_newton;
          continue;
        }
      }
      if (std::isfinite(t_lo) && std::isfinite(t_hi)) {
        t = t_lo - h_lo * (t_hi - t_lo) / (h_hi - h_lo);  // Illinois regula falsi
        if (!(t > t_lo && t < t_hi)) t = 0.5 * (t_lo + t_hi);
      } else if (std::isfinite(t_hi)) {
        t = t_hi - kLog10;  // h > 0 everywhere seen: go down towards the bound (h < 0 there)
      } else {
        t = t_lo + kLog10;
      }
    }
    finish(false, "outer secant on x[1] stopped");
  }
};

}  // namespace

std::unique_ptr<DualSolver> MakeExactNewtonSolver() { return std::make_unique<ExactNewtonSolver>(); }

}  // namespace moeps
