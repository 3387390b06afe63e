#include <nlopt.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <vector>

#include "moeps/common/check.h"
#include "moeps/solvers/nlopt_backend.h"
#include "moeps/solvers/projected_gradient.h"

namespace moeps {

bool IsNloptAlgorithmName(const std::string& name) {
  if (name.rfind("LD_", 0) != 0) return false;
  const int a = static_cast<int>(nlopt_algorithm_from_string(name.c_str()));
  return a >= 0;
}

namespace {

struct CallbackData {
  const DualProblem* problem = nullptr;
  double scale = 1.0;  // objective multiplier handed to NLopt
  nlopt_opt opt = nullptr;
  std::exception_ptr error;
  std::vector<double> best_x;
  double best_value = HUGE_VAL;
};

double Objective(unsigned n, const double* x, double* grad, void* data) {
  auto* d = static_cast<CallbackData*>(data);
  if (d->error) return HUGE_VAL;  // NLopt may still call after a forced stop: the problem is not touched again
  try {
    double value = 0.0;
    std::vector<double> g(n, 0.0);
    if (!d->problem->Evaluate(x, &value, g.data())) {
      if (grad)
        for (unsigned i = 0; i < n; ++i) grad[i] = 0.0;
      return HUGE_VAL;
    }
    if (grad)
      for (unsigned i = 0; i < n; ++i) grad[i] = d->scale * g[i];
    if (value < d->best_value) {
      d->best_value = value;
      d->best_x.assign(x, x + n);
    }
    return d->scale * value;
  } catch (...) {
    d->error = std::current_exception();
    nlopt_force_stop(d->opt);
    return HUGE_VAL;
  }
}

constexpr int kMaxRuns = 4;

// The scaled projected gradient at x (HUGE_VAL outside the domain), evaluated afresh.
double ScaledProjectedGradientAt(const DualProblem& p, const std::vector<double>& x, const std::vector<double>& lower,
                                 const std::vector<double>& upper) {
  double value = 0;
  std::vector<double> g(x.size(), 0.0);
  if (!p.Evaluate(x.data(), &value, g.data())) return HUGE_VAL;
  return internal::ScaledProjectedGradient(p, x, g, lower, upper);
}

class NloptSolver final : public DualSolver {
 public:
  SolverBackend backend() const override { return SolverBackend::kNlopt; }

 protected:
  void DoSolve(const DualProblem& problem, const SolverOptions& options, std::vector<double>* x,
               SolverSummary* summary) const override {
    const unsigned n = static_cast<unsigned>(problem.NumVariables());
    const nlopt_algorithm alg = nlopt_algorithm_from_string(options.nlopt_algorithm.c_str());
    nlopt_opt opt = nlopt_create(alg, n);
    MOEPS_CHECK(opt != nullptr, "nlopt_create failed");
    struct Guard {
      nlopt_opt o;
      ~Guard() { nlopt_destroy(o); }
    } guard{opt};

    std::vector<double> lower(n), upper(n);
    problem.Bounds(lower.data(), upper.data());
    CallbackData data;
    data.problem = &problem;
    data.opt = opt;
    // NLopt's L-BFGS (Luksan) stops when max |gradient| <= 1e-8, an absolute test. For a problem without
    // curvature information (a Hessian, or a second derivative in 1-D: what Solve() needs to polish the result with Newton steps), the objective is
    // scaled by 1e-8 / (gradient_tolerance * min scale) so that this test coincides with ours. Problems
    // with curvature are left unscaled: a large scale hurts L-BFGS's first steps from a poor start.
    double min_scale = HUGE_VAL;
    for (unsigned i = 0; i < n; ++i) min_scale = std::min(min_scale, problem.GradientScale(static_cast<int>(i)));
    std::vector<double> probe(static_cast<std::size_t>(n) * n);  // the Hessian is n x n (was 4 entries: n <= 2)
    const bool has_curvature =
        problem.Hessian(x->data(), probe.data()) || (n == 1 && problem.SecondDerivative(x->data(), 0, probe.data()));
    if (!has_curvature && options.nlopt_algorithm == "LD_LBFGS" && min_scale > 0 && std::isfinite(min_scale))
      data.scale = 1e-8 / (options.gradient_tolerance * min_scale);
    nlopt_set_lower_bounds(opt, lower.data());
    nlopt_set_upper_bounds(opt, upper.data());
    nlopt_set_min_objective(opt, &Objective, &data);
    nlopt_set_xtol_rel(opt, options.x_tolerance);
    nlopt_set_ftol_rel(opt, 1e-15);
    if (options.max_seconds > 0) nlopt_set_maxtime(opt, options.max_seconds);
    nlopt_set_vector_storage(opt, static_cast<unsigned>(options.lbfgs_memory));

    // NLopt's L-BFGS reports SUCCESS on its own internal gradient test, which is looser than ours; it is
    // restarted from its own point (fresh memory) while it makes progress and our test is not met.
    double last_best = HUGE_VAL;
    double minf = HUGE_VAL;
    nlopt_result r = NLOPT_FAILURE;
    int used = 0;
    for (int run = 0; run < kMaxRuns; ++run) {
      nlopt_set_maxeval(opt, options.max_evaluations - used);
      r = nlopt_optimize(opt, x->data(), &minf);
      if (data.error) std::rethrow_exception(data.error);
      used += nlopt_get_numevals(opt);
      if (r != NLOPT_SUCCESS || used + 2 >= options.max_evaluations) break;  // a restart needs room
      if (!data.best_x.empty()) *x = data.best_x;
      ++used;  // the check below evaluates once
      if (ScaledProjectedGradientAt(problem, *x, lower, upper) <= options.gradient_tolerance) break;
      if (run > 0 && !(data.best_value < last_best)) break;  // no progress from the last restart
      last_best = data.best_value;
    }

    summary->backend_status = static_cast<int>(r);
    summary->backend_status_name = std::string("NLOPT_") + nlopt_result_to_string(r);
    summary->iterations = used;  // NLopt counts evaluations, not iterations
    // NLopt may hand back its last trial point after a failure; the best in-domain point is what we keep.
    if (!data.best_x.empty() && (r < 0 || !std::isfinite(minf) || minf > data.best_value)) *x = data.best_x;
    if (r == NLOPT_MAXEVAL_REACHED) summary->termination = Termination::kMaxEvaluations;
    else if (r == NLOPT_MAXTIME_REACHED) summary->termination = Termination::kMaxTime;
    else if (r > 0) summary->termination = Termination::kConverged;
    else summary->termination = Termination::kFailure;
    if (r < 0) {
      const char* msg = nlopt_get_errmsg(opt);
      summary->message =
          std::string("NLopt stopped with ") + nlopt_result_to_string(r) + (msg ? std::string(": ") + msg : "");
    }
  }
};

}  // namespace

std::unique_ptr<DualSolver> MakeNloptSolver() { return std::make_unique<NloptSolver>(); }

}  // namespace moeps
