// Ipopt backend: a TNLP with n bounded variables and no constraints around a DualProblem.
//
// Quiet by construction: the application is created without its console journal, so nothing reaches
// stdout whatever print_level says; Ipopt's error-level messages go to a string journal instead and end up
// in exception texts and the summary message. (A log can still be had with ipopt.output_file.)
#include "IpSolveStatistics.hpp"
#include "IpTNLP.hpp"

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <climits>
#include <cmath>
#include <cstdlib>
#include <exception>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "moeps/common/check.h"
#include "moeps/solvers/ipopt_backend.h"
#include "moeps/solvers/ipopt_util.h"
#include "moeps/solvers/projected_gradient.h"

namespace moeps {
namespace {

using internal::IpoptStatusName;
using internal::ScaledProjectedGradient;
using Ipopt::Index;
using Ipopt::Number;

// Ipopt treats |bound| >= 1e19 as no bound (its nlp_lower_bound_inf / nlp_upper_bound_inf defaults, which
// are also set explicitly below so that a user option cannot silently turn +inf into a finite bound).
constexpr double kIpoptInfinity = 1e19;
// Iterations without a new lowest dual value after which a solve counts as stalled (see intermediate_callback).
constexpr int kStallIterations = 10;
// Above this barrier parameter the barrier, not f, decides the steps: the stall rule then waits longer.
constexpr double kStallMu = 1e-9;
constexpr int kStallIterationsLargeMu = 50;

// The TNLP. Evaluate() computes value and gradient together, so the point is cached: eval_f and
// eval_grad_f at the same x cost one evaluation. Nothing thrown by the problem crosses Ipopt: it is stored,
// every later callback fails and intermediate_callback stops the solve.
class DualTnlp final : public Ipopt::TNLP {
 public:
  // exact_hessian: the problem's Hessian() is handed to Ipopt (eval_h); otherwise Ipopt's limited-memory
  // approximation is used.
  DualTnlp(const DualProblem& problem, const SolverOptions& options, const std::vector<double>& start,
           const std::vector<double>& lower, const std::vector<double>& upper, bool exact_hessian)
      : problem_(problem),
        options_(options),
        n_(problem.NumVariables()),
        exact_hessian_(exact_hessian),
        start_(start),
        lower_(lower),
        upper_(upper),
        cache_gradient_(n_, 0.0),
        t0_(std::chrono::steady_clock::now()) {}

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag, IndexStyleEnum& index_style) override {
    n = n_;
    m = 0;
    nnz_jac_g = 0;
    nnz_h_lag = exact_hessian_ ? n_ * (n_ + 1) / 2 : 0;  // the lower triangle, dense; 0: limited memory
    index_style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Index n, Number* x_l, Number* x_u, Index m, Number* g_l, Number* g_u) override {
    for (Index i = 0; i < n; ++i) {
      x_l[i] = std::isinf(lower_[i]) ? -kIpoptInfinity : lower_[i];
      x_u[i] = std::isinf(upper_[i]) ? kIpoptInfinity : upper_[i];
    }
    return true;
  }

  bool get_starting_point(Index n, bool init_x, Number* x, bool init_z, Number* z_L, Number* z_U, Index m,
                          bool init_lambda, Number* lambda) override {
    if (init_z || init_lambda) return false;  // no warm-start multipliers
    if (init_x) std::copy(start_.begin(), start_.end(), x);
    return true;
  }

  bool eval_f(Index n, const Number* x, bool new_x, Number& obj_value) override {
    if (!EvaluateAt(x)) return false;
    obj_value = cache_value_;
    return true;
  }

  bool eval_grad_f(Index n, const Number* x, bool new_x, Number* grad_f) override {
    if (!EvaluateAt(x)) return false;
    std::copy(cache_gradient_.begin(), cache_gradient_.end(), grad_f);
    return true;
  }

  bool eval_g(Index n, const Number* x, bool new_x, Index m, Number* g) override { return true; }

  // obj_factor x the problem's Hessian, lower triangle row by row (no constraints: lambda is empty).
  bool eval_h(Index n, const Number* x, bool new_x, Number obj_factor, Index m, const Number* lambda, bool new_lambda,
              Index nele_hess, Index* iRow, Index* jCol, Number* values) override {
    if (!exact_hessian_ || error_) return false;
    if (values == nullptr) {
      Index k = 0;
      for (Index i = 0; i < n_; ++i)
        for (Index j = 0; j <= i; ++j, ++k) {
          iRow[k] = i;
          jCol[k] = j;
        }
      return true;
    }
    hessian_.resize(static_cast<std::size_t>(n_) * n_);
    bool ok = false;
    try {
      ok = problem_.Hessian(x, hessian_.data());
    } catch (...) {
      error_ = std::current_exception();
      return false;
    }
    if (!ok) return false;
    Index k = 0;
    for (Index i = 0; i < n_; ++i)
      for (Index j = 0; j <= i; ++j, ++k) {
        values[k] = obj_factor * hessian_[static_cast<std::size_t>(i) * n_ + j];
        if (!std::isfinite(values[k])) return false;
      }
    return true;
  }

  bool eval_jac_g(Index n, const Number* x, bool new_x, Index m, Index nele_jac, Index* iRow, Index* jCol,
                  Number* values) override {
    return true;
  }

  bool intermediate_callback(Ipopt::AlgorithmMode mode, Index iter, Number obj_value, Number inf_pr, Number inf_du,
                             Number mu, Number d_norm, Number regularization_size, Number alpha_du, Number alpha_pr,
                             Index ls_trials, const Ipopt::IpoptData* ip_data,
                             Ipopt::IpoptCalculatedQuantities* ip_cq) override {
    iterations_ = std::max(iterations_, static_cast<int>(iter));
    if (options_.max_seconds > 0 &&
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count() > options_.max_seconds)
      time_exceeded_ = true;
    // Stall: every accepted step of Ipopt's filter line search (no constraints here) lowers the barrier
    // objective f - mu sum log(bound distances), which is f itself once mu is small; so, with mu <= kStallMu,
    // kStallIterations iterations without a new lowest f mean its line search works at the roundoff of
    // the value. That happens when the gradient tolerance asked of it is below what a value-based line search
    // can resolve (e.g. |dg/deta| <= 1e-10 epsilon with epsilon ~ 1e-3): it then burns its whole evaluation
    // budget in line searches of ~30 trials each. Stop and hand the best point to Solve()'s Newton polish,
    // which works on the gradient and finishes the job. While mu is large the barrier moves the iterates and f
    // may rise for many iterations (LaDiPS's gating dual: f rose for 10 iterations from a start far inside the
    // box, and a rule counting them stopped a solve that converges in 43): then kStallIterationsLargeMu.
    if (mode == Ipopt::RegularMode) {
      if (best_value_ < stall_reference_) {
        stall_reference_ = best_value_;
        stall_count_ = 0;
      } else if (++stall_count_ >= (mu <= kStallMu ? kStallIterations : kStallIterationsLargeMu)) {
        stalled_ = true;
      }
    }
    return !(error_ || budget_exhausted_ || time_exceeded_ || stalled_);
  }

  void finalize_solution(Ipopt::SolverReturn status, Index n, const Number* x, const Number* z_L, const Number* z_U,
                         Index m, const Number* g, const Number* lambda, Number obj_value,
                         const Ipopt::IpoptData* ip_data, Ipopt::IpoptCalculatedQuantities* ip_cq) override {
    if (x == nullptr) return;
    for (Index i = 0; i < n; ++i)
      if (!std::isfinite(x[i])) return;
    // Ipopt stays inside the (possibly relaxed) box; clip onto the original one.
    solution_.resize(n_);
    for (Index i = 0; i < n; ++i) solution_[i] = std::min(std::max(x[i], lower_[i]), upper_[i]);
  }

  // Value and gradient at x, from the cache if x is the last point; false if outside the domain, after a
  // stored exception, or with the evaluation budget spent (unless ignore_budget: the final look at a point).
  bool EvaluateAt(const Number* x, bool ignore_budget = false) {
    if (have_cache_ && std::equal(x, x + n_, cache_x_.begin())) return cache_ok_;
    if (error_) return false;
    if (!ignore_budget && evaluations_ >= options_.max_evaluations) {
      budget_exhausted_ = true;
      return false;
    }
    cache_x_.assign(x, x + n_);
    have_cache_ = true;
    cache_ok_ = false;
    ++evaluations_;
    try {
      cache_ok_ = problem_.Evaluate(x, &cache_value_, cache_gradient_.data());
    } catch (...) {
      error_ = std::current_exception();
      return false;
    }
    cache_ok_ = cache_ok_ && std::isfinite(cache_value_);
    for (int i = 0; cache_ok_ && i < n_; ++i) cache_ok_ = std::isfinite(cache_gradient_[i]);
    if (cache_ok_ && cache_value_ < best_value_) {
      best_value_ = cache_value_;
      best_x_ = cache_x_;
      best_gradient_ = cache_gradient_;
    }
    return cache_ok_;
  }

  // Value and gradient at x for the final choice of the point: from the last or the best evaluation when x is
  // one of them (with the budget spent the problem refuses every further call, so a good point must not be
  // lost for want of one more evaluation), else a fresh evaluation.
  bool Lookup(const std::vector<double>& x, double* value, std::vector<double>* gradient) {
    if (have_cache_ && x == cache_x_) {
      if (!cache_ok_) return false;
      *value = cache_value_;
      *gradient = cache_gradient_;
      return true;
    }
    if (!best_x_.empty() && x == best_x_) {
      *value = best_value_;
      *gradient = best_gradient_;
      return true;
    }
    if (!EvaluateAt(x.data(), /*ignore_budget=*/true)) return false;
    *value = cache_value_;
    *gradient = cache_gradient_;
    return true;
  }

  double cached_value() const { return cache_value_; }
  const std::vector<double>& cached_gradient() const { return cache_gradient_; }

  const std::exception_ptr& error() const { return error_; }
  bool budget_exhausted() const { return budget_exhausted_; }
  bool time_exceeded() const { return time_exceeded_; }
  bool stalled() const { return stalled_; }
  int iterations() const { return iterations_; }
  const std::vector<double>& solution() const { return solution_; }
  const std::vector<double>& best_x() const { return best_x_; }
  double best_value() const { return best_value_; }

 private:
  const DualProblem& problem_;
  const SolverOptions& options_;
  const int n_;
  const bool exact_hessian_;
  std::vector<double> hessian_;
  const std::vector<double> start_, lower_, upper_;

  bool have_cache_ = false;
  bool cache_ok_ = false;
  std::vector<double> cache_x_;
  double cache_value_ = 0.0;
  std::vector<double> cache_gradient_;

  std::exception_ptr error_;
  bool budget_exhausted_ = false;
  bool time_exceeded_ = false;
  int evaluations_ = 0;
  int iterations_ = 0;
  std::vector<double> solution_;
  std::vector<double> best_x_, best_gradient_;
  double best_value_ = std::numeric_limits<double>::infinity();
  double stall_reference_ = std::numeric_limits<double>::infinity();
  int stall_count_ = 0;
  bool stalled_ = false;
  const std::chrono::steady_clock::time_point t0_;
};

bool ParseInt(const std::string& s, int* out) {
  if (s.empty()) return false;
  errno = 0;
  char* end = nullptr;
  const long v = std::strtol(s.c_str(), &end, 10);
  if (errno != 0 || *end != '\0' || v < INT_MIN || v > INT_MAX) return false;
  *out = static_cast<int>(v);
  return true;
}

bool ParseDouble(const std::string& s, double* out) {
  if (s.empty()) return false;
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (errno != 0 || *end != '\0') return false;
  *out = v;
  return true;
}

// Ipopt's recent error-level messages, for exception texts (the journal may hold a long option description).
std::string Recent(const std::ostringstream& log) {
  std::string s = log.str();
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  if (s.size() > 600) s = "..." + s.substr(s.size() - 600);
  return s;
}

// Applies one "ipopt.<name>" = value entry. The value is read by the type Ipopt registered for <name>
// (an integer, a number or a string); Ipopt's refusal (unknown name, wrong type, out of range) is an
// std::invalid_argument naming the key and the value.
void SetUserOption(Ipopt::IpoptApplication* app, const std::string& key, const std::string& value,
                   std::ostringstream* log) {
  const std::string name = key.substr(6);  // after "ipopt."
  const std::string field = "solver.backend_options[" + key + "]";
  const std::string shown = "'" + value + "'";
  Ipopt::SmartPtr<const Ipopt::RegisteredOption> reg = app->RegOptions()->GetOption(name);
  if (Ipopt::IsNull(reg)) ThrowInvalid(field, shown, "'" + name + "' is not an Ipopt " IPOPT_VERSION " option");
  log->str("");
  bool ok = false;
  int i = 0;
  double d = 0.0;
  switch (reg->Type()) {
    case Ipopt::OT_Integer:
      if (!ParseInt(value, &i)) ThrowInvalid(field, shown, "Ipopt option '" + name + "' takes an integer");
      ok = app->Options()->SetIntegerValue(name, i);
      break;
    case Ipopt::OT_Number:
      if (!ParseDouble(value, &d)) ThrowInvalid(field, shown, "Ipopt option '" + name + "' takes a number");
      ok = app->Options()->SetNumericValue(name, d);
      break;
    default: ok = app->Options()->SetStringValue(name, value); break;
  }
  if (!ok) ThrowInvalid(field, shown, "rejected by Ipopt: " + Recent(*log));
}

class IpoptSolver final : public DualSolver {
 public:
  SolverBackend backend() const override { return SolverBackend::kIpopt; }

 protected:
  void DoSolve(const DualProblem& problem, const SolverOptions& options, std::vector<double>* x,
               SolverSummary* summary) const override {
    const int n = problem.NumVariables();
    std::vector<double> lower(n), upper(n);
    problem.Bounds(lower.data(), upper.data());

    // Declared before the application, which keeps a pointer to it in its journal.
    std::ostringstream log;
    Ipopt::SmartPtr<Ipopt::IpoptApplication> app = internal::MakeQuietIpoptApplication(options.lbfgs_memory, &log);

    // Our settings first, so that ipopt.* entries override them. Solve() classifies by
    // |projected df/dx_i| <= gradient_tolerance * GradientScale(i); the absolute (unscaled) dual-infeasibility
    // and complementarity tolerances are set from that, and tol (on Ipopt's scaled error) below it.
    double min_scale = std::numeric_limits<double>::infinity();
    for (int i = 0; i < n; ++i) {
      const double s = problem.GradientScale(i);
      min_scale = std::min(min_scale, s > 0 && std::isfinite(s) ? s : 1.0);
    }
    const double gtol = options.gradient_tolerance * min_scale;
    const double atol = options.acceptable_gradient_tolerance * min_scale;
    Ipopt::OptionsList& o = *app->Options();
    bool ok = true;
    ok &= o.SetStringValue("mu_strategy", "adaptive");
    ok &= o.SetNumericValue("tol", 1e-2 * gtol);
    ok &= o.SetNumericValue("dual_inf_tol", 0.5 * gtol);
    ok &= o.SetNumericValue("compl_inf_tol", 1e-2 * gtol);
    ok &= o.SetNumericValue("acceptable_tol", 1e-2 * atol);
    ok &= o.SetNumericValue("acceptable_dual_inf_tol", 0.5 * atol);
    ok &= o.SetNumericValue("acceptable_compl_inf_tol", 1e-2 * atol);
    ok &= o.SetIntegerValue("max_iter", options.max_iterations);
    if (options.max_seconds > 0) ok &= o.SetNumericValue("max_cpu_time", options.max_seconds);
    ok &= o.SetNumericValue("nlp_lower_bound_inf", -kIpoptInfinity);
    ok &= o.SetNumericValue("nlp_upper_bound_inf", kIpoptInfinity);
    // A problem with an exact Hessian gets Newton steps (its Hessian is tried at the start point); an
    // ipopt.hessian_approximation of the user's still overrides this.
    std::vector<double> probe(static_cast<std::size_t>(n) * n);
    const bool exact_hessian = problem.Hessian(x->data(), probe.data());
    if (exact_hessian) ok &= o.SetStringValue("hessian_approximation", "exact");
    MOEPS_CHECK(ok, "Ipopt refused a built-in option: " + Recent(log));

    bool read_option_file = false;
    for (const auto& kv : options.backend_options) {
      SetUserOption(GetRawPtr(app), kv.first, kv.second, &log);
      if (kv.first == "ipopt.option_file_name") read_option_file = true;
    }

    // Initialize("") skips the options file; a stray ipopt.opt in the working directory must not change a
    // solve. Only an explicit ipopt.option_file_name reads one.
    log.str("");
    const Ipopt::ApplicationReturnStatus init = read_option_file ? app->Initialize() : app->Initialize("");
    if (init != Ipopt::Solve_Succeeded)
      ThrowInvalid("solver.backend_options", "(Ipopt options)",
                   "Ipopt failed to initialise (" + IpoptStatusName(init) + "): " + Recent(log));

    Ipopt::SmartPtr<DualTnlp> tnlp = new DualTnlp(problem, options, *x, lower, upper, exact_hessian);
    log.str("");
    const Ipopt::ApplicationReturnStatus status = app->OptimizeTNLP(GetRawPtr(tnlp));
    if (tnlp->error()) std::rethrow_exception(tnlp->error());
    if (status == Ipopt::Invalid_Option)
      ThrowInvalid("solver.backend_options", "(Ipopt options)", "rejected by Ipopt: " + Recent(log));

    summary->backend_status = static_cast<int>(status);
    summary->backend_status_name = IpoptStatusName(status);
    Ipopt::SmartPtr<Ipopt::SolveStatistics> stats = app->Statistics();
    summary->iterations = Ipopt::IsValid(stats) ? stats->IterationCount() : tnlp->iterations();

    const bool succeeded = status == Ipopt::Solve_Succeeded || status == Ipopt::Solved_To_Acceptable_Level;
    if (succeeded) summary->termination = Termination::kConverged;
    else if (tnlp->budget_exhausted()) summary->termination = Termination::kMaxEvaluations;
    else if (tnlp->time_exceeded() || status == Ipopt::Maximum_CpuTime_Exceeded)
      summary->termination = Termination::kMaxTime;
    else if (status == Ipopt::Maximum_Iterations_Exceeded) summary->termination = Termination::kMaxIterations;
    else summary->termination = Termination::kFailure;
    if (!succeeded) {
      std::string why = "Ipopt stopped with " + summary->backend_status_name;
      if (tnlp->budget_exhausted()) why += " (evaluation budget " + std::to_string(options.max_evaluations) + " spent)";
      if (tnlp->time_exceeded()) why += " (time limit exceeded)";
      if (tnlp->stalled())
        why += " (stalled: no decrease of the dual in " + std::to_string(kStallIterations) +
               " iterations, its line search at the roundoff of the value; the best point is polished by Newton)";
      if (tnlp->best_x().empty()) why += " (no point it tried was in the problem's domain)";
      const std::string detail = Recent(log);
      if (!detail.empty()) why += ": " + detail;
      summary->message = why;
    }

    // The point to return: Ipopt's if it is in the domain (and, after a failure, no worse than the best
    // point seen), else the best in-domain point, else the start point unchanged.
    std::vector<double> result, g;
    double result_value = 0.0;
    if (!tnlp->solution().empty() && tnlp->Lookup(tnlp->solution(), &result_value, &g)) {
      result = tnlp->solution();
      if (!succeeded && !tnlp->best_x().empty() && tnlp->best_value() < result_value) result.clear();
    }
    if (result.empty() && !tnlp->best_x().empty()) {
      result = tnlp->best_x();
      if (!tnlp->Lookup(result, &result_value, &g)) result.clear();
    }
    if (result.empty()) return;

    // An interior point method stops a little inside an active bound (x_i - l_i ~ mu / z_i), where the
    // gradient is not projected away. Put such variables on their bound if that is in the domain and
    // lowers the scaled projected gradient: the test Solve() applies next.
    const double spg = ScaledProjectedGradient(problem, result, g, lower, upper);
    if (spg > options.gradient_tolerance) {
      std::vector<double> snapped = result;
      bool moved = false;
      for (int i = 0; i < n; ++i) {
        const double near = 1e-6;
        if (g[i] > 0 && std::isfinite(lower[i]) && snapped[i] > lower[i] &&
            snapped[i] - lower[i] <= near * std::max(1.0, std::abs(lower[i]))) {
          snapped[i] = lower[i];
          moved = true;
        } else if (g[i] < 0 && std::isfinite(upper[i]) && snapped[i] < upper[i] &&
                   upper[i] - snapped[i] <= near * std::max(1.0, std::abs(upper[i]))) {
          snapped[i] = upper[i];
          moved = true;
        }
      }
      if (moved && tnlp->EvaluateAt(snapped.data(), /*ignore_budget=*/true) &&
          tnlp->cached_value() <= result_value + 1e-12 * std::max(1.0, std::abs(result_value)) &&
          ScaledProjectedGradient(problem, snapped, tnlp->cached_gradient(), lower, upper) < spg)
        result = snapped;
    }
    *x = result;
  }
};

}  // namespace

std::unique_ptr<DualSolver> MakeIpoptSolver() { return std::make_unique<IpoptSolver>(); }

}  // namespace moeps
