// The solver layer: one suite, written once, run against every backend this build has
// (BOOST_DATA_TEST_CASE over moeps::AvailableBackends()), plus options validation and gradient checking.
#define BOOST_TEST_MODULE solvers
#include <boost/test/data/monomorphic.hpp>
#include <boost/test/data/test_case.hpp>
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "moeps/solvers/dual_problem.h"
#include "moeps/solvers/nlopt_backend.h"
#include "moeps/solvers/solver.h"
#include "moeps_config/config.h"
#include "test_util.h"

namespace tt = boost::test_tools;
namespace bdata = boost::unit_test::data;
using moeps::DualProblem;
using moeps::SolverBackend;
using moeps::SolverOptions;
using moeps::SolverSummary;
using moeps::Termination;
using moeps_test::MessageHas;
using moeps_test::RelativeError;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

SolverOptions OptionsFor(const std::string& backend) {
  SolverOptions o;
  o.backend = moeps::ParseSolverBackend(backend);
  return o;
}

// f(eta) = eps eta + 1/eta on eta > 0: the shape of a KL dual (df/deta = eps - m, m = 1/eta^2 decreasing).
// eta* = 1/sqrt(eps), f* = 2 sqrt(eps). `hints` switches the optional structure hints on (second derivative,
// divergence bound, gradient scale eps), so the exact solver is tested on both of its paths.
class OneDimDual : public DualProblem {
 public:
  OneDimDual(double eps, bool hints, double start = 1.0) : eps_(eps), hints_(hints), start_(start) {}
  int NumVariables() const override { return 1; }
  bool Evaluate(const double* x, double* value, double* gradient) const override {
    ++calls;
    const double eta = x[0];
    if (!(eta > 0)) return false;
    *value = eps_ * eta + 1.0 / eta;
    if (gradient) gradient[0] = eps_ - 1.0 / (eta * eta);
    return true;
  }
  void InitialPoint(double* x) const override { x[0] = start_; }
  bool SecondDerivative(const double* x, int i, double* d2) const override {
    if (!hints_ || !(x[0] > 0)) return false;
    *d2 = 2.0 / (x[0] * x[0] * x[0]);
    return true;
  }
  double GradientScale(int i) const override { return hints_ ? eps_ : 1.0; }
  bool DivergenceBound(int i, double* bound) const override {
    if (!hints_) return false;
    *bound = eps_;
    return true;
  }
  std::string VariableName(int i) const override { return "eta"; }
  double optimum() const { return 1.0 / std::sqrt(eps_); }
  double optimal_value() const { return 2.0 * std::sqrt(eps_); }

  mutable int calls = 0;

 private:
  double eps_;
  bool hints_;
  double start_;
};

// f(x, y) = eps x + (1 + y)^2 / x + 1/2 y^2 - b y on x > 0, y in [0, upper]: jointly convex (quadratic over
// linear plus a quadratic), coupled like a dual in (eta, omega). min_x f = 2 sqrt(eps) (1 + y) + 1/2 y^2 - b y,
// so y* = clamp(b - 2 sqrt(eps), 0, upper) and x* = (1 + y*) / sqrt(eps).
class TwoDimDual : public DualProblem {
 public:
  TwoDimDual(double eps, double b, double upper) : eps_(eps), b_(b), upper_(upper) {}
  int NumVariables() const override { return 2; }
  bool Evaluate(const double* x, double* value, double* gradient) const override {
    ++calls;
    const double e = x[0], w = x[1];
    if (!(e > 0) || !(w >= 0)) return false;
    const double q = (1 + w) * (1 + w);
    *value = eps_ * e + q / e + 0.5 * w * w - b_ * w;
    if (gradient) {
      gradient[0] = eps_ - q / (e * e);
      gradient[1] = 2 * (1 + w) / e + w - b_;
    }
    return true;
  }
  void Bounds(double* lower, double* upper) const override {
    lower[0] = 0;
    upper[0] = kInf;
    lower[1] = 0;
    upper[1] = upper_;
  }
  bool SecondDerivative(const double* x, int i, double* d2) const override {
    if (i != 0 || !(x[0] > 0) || !(x[1] >= 0)) return false;
    *d2 = 2 * (1 + x[1]) * (1 + x[1]) / (x[0] * x[0] * x[0]);
    return true;
  }
  double GradientScale(int i) const override { return i == 0 ? eps_ : 1.0; }
  bool DivergenceBound(int i, double* bound) const override {
    if (i != 0) return false;
    *bound = eps_;
    return true;
  }
  double omega() const { return std::min(std::max(b_ - 2 * std::sqrt(eps_), 0.0), upper_); }
  double eta() const { return (1 + omega()) / std::sqrt(eps_); }
  double value() const {
    const double w = omega();
    return 2 * std::sqrt(eps_) * (1 + w) + 0.5 * w * w - b_ * w;
  }

  mutable int calls = 0;

 private:
  double eps_, b_, upper_;
};

// eps eta + 1/(eta - 1): the domain ends at eta = 1, inside the box [0, inf). eta* = 1 + 1/sqrt(eps).
class ShiftedDomainDual : public DualProblem {
 public:
  explicit ShiftedDomainDual(double eps) : eps_(eps) {}
  int NumVariables() const override { return 1; }
  bool Evaluate(const double* x, double* value, double* gradient) const override {
    const double y = x[0] - 1.0;
    if (!(y > 0)) return false;
    *value = eps_ * x[0] + 1.0 / y;
    if (gradient) gradient[0] = eps_ - 1.0 / (y * y);
    return true;
  }
  void InitialPoint(double* x) const override { x[0] = 1.5; }
  double GradientScale(int i) const override { return eps_; }
  double optimum() const { return 1.0 + 1.0 / std::sqrt(eps_); }

 private:
  double eps_;
};

// Throws std::runtime_error on its `throw_on`-th call of Evaluate; counts the calls made after that.
class ThrowingDual : public OneDimDual {
 public:
  ThrowingDual(double eps, int throw_on) : OneDimDual(eps, true, 0.05), throw_on_(throw_on) {}
  bool Evaluate(const double* x, double* value, double* gradient) const override {
    ++n_;
    if (n_ == throw_on_) throw std::runtime_error("dual evaluation failed on call " + std::to_string(n_));
    if (n_ > throw_on_) ++after_throw;
    return OneDimDual::Evaluate(x, value, gradient);
  }
  mutable int after_throw = 0;

 private:
  int throw_on_;
  mutable int n_ = 0;
};

// Throws on the first call (a two-variable problem).
class ThrowOnFirstCall : public TwoDimDual {
 public:
  ThrowOnFirstCall() : TwoDimDual(0.01, 0.7, 2.0) {}
  bool Evaluate(const double* x, double* v, double* g) const override {
    if (++n == 1) throw std::runtime_error("first call");
    return TwoDimDual::Evaluate(x, v, g);
  }
  mutable int n = 0;
};

// The 1-D dual with a gradient that is 1% wrong: CheckGradient must see it.
class WrongGradientDual : public OneDimDual {
 public:
  WrongGradientDual() : OneDimDual(0.01, true) {}
  bool Evaluate(const double* x, double* value, double* gradient) const override {
    const bool ok = OneDimDual::Evaluate(x, value, gradient);
    if (ok && gradient) gradient[0] *= 1.01;
    return ok;
  }
};

void CheckSummaryFilled(const SolverSummary& s, const std::string& backend, int n) {
  BOOST_TEST(s.IsUsable());
  BOOST_TEST(moeps::ToString(s.backend) == backend);
  BOOST_TEST(s.evaluations > 0);
  BOOST_TEST(s.iterations >= 0);
  BOOST_TEST(s.wall_seconds >= 0.0);
  BOOST_TEST(!s.backend_status_name.empty());
  BOOST_TEST(!s.message.empty());
  BOOST_TEST(static_cast<int>(s.x.size()) == n);
  BOOST_TEST(static_cast<int>(s.gradient.size()) == n);
  BOOST_TEST(std::isfinite(s.value));
  BOOST_TEST(s.scaled_projected_gradient >= 0.0);
  const std::string brief = s.BriefReport(), full = s.FullReport();
  BOOST_TEST(!brief.empty());
  BOOST_TEST(!full.empty());
  BOOST_TEST(brief.find(backend) != std::string::npos);
  BOOST_TEST(full.find(s.backend_status_name) != std::string::npos);
}

const std::vector<std::string> kBackends = moeps_test::BackendNames();

}  // namespace

// ------------------------------------------------------------------------------------ backends, names

BOOST_AUTO_TEST_SUITE(backends)

BOOST_AUTO_TEST_CASE(available_backends_match_the_build) {
  const auto b = moeps::AvailableBackends();
  BOOST_TEST_REQUIRE(!b.empty());
  BOOST_TEST((b.front() == SolverBackend::kExactNewton));
  BOOST_TEST(moeps::IsBackendAvailable(SolverBackend::kExactNewton));
  BOOST_TEST(moeps::IsBackendAvailable(SolverBackend::kNlopt) == (MOEPS_HAVE_NLOPT != 0));
  BOOST_TEST(moeps::IsBackendAvailable(SolverBackend::kIpopt) == (MOEPS_HAVE_IPOPT != 0));
  BOOST_TEST(b.size() == 1u + (MOEPS_HAVE_NLOPT != 0) + (MOEPS_HAVE_IPOPT != 0));
  BOOST_TEST_MESSAGE("backends in this build: " << kBackends.size());
}

BOOST_AUTO_TEST_CASE(names_round_trip) {
  for (SolverBackend b : {SolverBackend::kExactNewton, SolverBackend::kNlopt, SolverBackend::kIpopt})
    BOOST_TEST((moeps::ParseSolverBackend(moeps::ToString(b)) == b));
  BOOST_TEST(moeps::ToString(SolverBackend::kExactNewton) == "exact");
  BOOST_TEST(moeps::ToString(SolverBackend::kNlopt) == "nlopt");
  BOOST_TEST(moeps::ToString(SolverBackend::kIpopt) == "ipopt");
  BOOST_CHECK_EXCEPTION(moeps::ParseSolverBackend("lbfgs"), std::invalid_argument,
                        (MessageHas{"solver.backend", "'lbfgs'"}));
  BOOST_TEST(moeps::ToString(Termination::kConverged) == "CONVERGED");
  BOOST_TEST(moeps::ToString(Termination::kMaxEvaluations) == "MAX_EVALUATIONS");
}

BOOST_AUTO_TEST_CASE(unavailable_backends_say_so) {
  for (SolverBackend b : {SolverBackend::kNlopt, SolverBackend::kIpopt}) {
    if (moeps::IsBackendAvailable(b)) continue;
    BOOST_CHECK_EXCEPTION(moeps::MakeSolver(b), std::invalid_argument,
                          (MessageHas{"solver.backend", "this build of moeps has no"}));
    SolverOptions o;  // the backend's absence is the error, not its (default) settings
    o.backend = b;
    std::string why;
    BOOST_TEST(o.IsValid(&why), why);
  }
  BOOST_TEST(moeps::IsNloptAlgorithmName("LD_LBFGS") == (MOEPS_HAVE_NLOPT != 0));
  BOOST_TEST(!moeps::IsNloptAlgorithmName("LN_COBYLA"));  // derivative-free: not accepted
  BOOST_TEST(!moeps::IsNloptAlgorithmName("LD_NOT_AN_ALGORITHM"));
}

BOOST_AUTO_TEST_SUITE_END()

// ------------------------------------------------------------------------------------------ options

BOOST_AUTO_TEST_SUITE(options)

BOOST_AUTO_TEST_CASE(defaults_are_valid) {
  std::string why = "untouched";
  BOOST_TEST(SolverOptions().IsValid(&why));
  BOOST_TEST(SolverOptions().IsValid(nullptr));
  for (const auto& b : kBackends) BOOST_TEST(OptionsFor(b).IsValid(&why));
}

BOOST_AUTO_TEST_CASE(each_invalid_field_is_named) {
  struct Case {
    std::string name;
    void (*mutate)(SolverOptions*);
    std::vector<std::string> expect;
  };
  const std::vector<Case> cases = {
      {"gradient_tolerance 0",
       [](SolverOptions* o) { o->gradient_tolerance = 0; },
       {"solver.gradient_tolerance", "= 0"}},
      {"gradient_tolerance < 0",
       [](SolverOptions* o) { o->gradient_tolerance = -1e-8; },
       {"solver.gradient_tolerance", "-1e-08"}},
      {"gradient_tolerance nan",
       [](SolverOptions* o) { o->gradient_tolerance = std::numeric_limits<double>::quiet_NaN(); },
       {"solver.gradient_tolerance", "nan"}},
      {"acceptable < gradient",
       [](SolverOptions* o) {
         o->gradient_tolerance = 1e-6;
         o->acceptable_gradient_tolerance = 1e-8;
       },
       {"solver.acceptable_gradient_tolerance", "1e-08"}},
      {"x_tolerance 0", [](SolverOptions* o) { o->x_tolerance = 0; }, {"solver.x_tolerance", "= 0"}},
      {"x_tolerance 1", [](SolverOptions* o) { o->x_tolerance = 1; }, {"solver.x_tolerance", "= 1"}},
      {"max_iterations 0", [](SolverOptions* o) { o->max_iterations = 0; }, {"solver.max_iterations", "= 0"}},
      {"max_evaluations -3", [](SolverOptions* o) { o->max_evaluations = -3; }, {"solver.max_evaluations", "-3"}},
      {"max_seconds < 0", [](SolverOptions* o) { o->max_seconds = -1; }, {"solver.max_seconds", "-1"}},
      {"max_seconds inf", [](SolverOptions* o) { o->max_seconds = kInf; }, {"solver.max_seconds", "inf"}},
      {"lbfgs_memory 0", [](SolverOptions* o) { o->lbfgs_memory = 0; }, {"solver.lbfgs_memory", "= 0"}},
      {"unknown backend option",
       [](SolverOptions* o) { o->backend_options["foo"] = "1"; },
       {"solver.backend_options", "'foo'", "unknown"}},
      {"bare ipopt. prefix",
       [](SolverOptions* o) {
         o->backend = SolverBackend::kIpopt;
         o->backend_options["ipopt."] = "1";
       },
       {"solver.backend_options", "'ipopt.'"}},
      {"ipopt key with the exact backend",
       [](SolverOptions* o) { o->backend_options["ipopt.tol"] = "1e-9"; },
       {"solver.backend_options", "'ipopt.tol'", "exact"}},
  };
  for (const Case& c : cases) {
    BOOST_TEST_CONTEXT("case " << c.name) {
      SolverOptions o;
      c.mutate(&o);
      std::string why;
      BOOST_TEST(!o.IsValid(&why));
      BOOST_TEST(!o.IsValid(nullptr));
      for (const auto& part : c.expect) BOOST_TEST(why.find(part) != std::string::npos, why << " names " << part);
    }
  }
}

BOOST_AUTO_TEST_CASE(nlopt_specific_fields) {
  SolverOptions o;
  o.backend = SolverBackend::kNlopt;
  o.backend_options["ipopt.tol"] = "1e-9";
  std::string why;
  BOOST_TEST(!o.IsValid(&why));
  BOOST_TEST(why.find("'ipopt.tol'") != std::string::npos, why);
  BOOST_TEST(why.find("nlopt") != std::string::npos, why);

  SolverOptions a;
  a.backend = SolverBackend::kNlopt;
  a.nlopt_algorithm = "LD_NOT_AN_ALGORITHM";
  if (IsBackendAvailable(SolverBackend::kNlopt)) {
    BOOST_TEST(!a.IsValid(&why));
    BOOST_TEST(why.find("solver.nlopt_algorithm") != std::string::npos, why);
    BOOST_TEST(why.find("'LD_NOT_AN_ALGORITHM'") != std::string::npos, why);
    a.nlopt_algorithm = "LN_COBYLA";
    BOOST_TEST(!a.IsValid(&why));
    BOOST_TEST(why.find("'LN_COBYLA'") != std::string::npos, why);
  } else {
    // Without NLopt the name cannot be checked (NLopt's table is not there); solving says "no NLopt" instead.
    BOOST_TEST(a.IsValid(&why), why);
  }
  // The algorithm name only matters for the nlopt backend.
  a.backend = SolverBackend::kExactNewton;
  BOOST_TEST(a.IsValid(&why));
#if MOEPS_HAVE_NLOPT
  for (const char* name : {"LD_LBFGS", "LD_MMA", "LD_SLSQP", "LD_TNEWTON"}) {
    SolverOptions b;
    b.backend = SolverBackend::kNlopt;
    b.nlopt_algorithm = name;
    BOOST_TEST(b.IsValid(&why), name << ": " << why);
  }
#endif
}

BOOST_AUTO_TEST_CASE(ipopt_keys_are_valid_for_ipopt) {
  SolverOptions o;
  o.backend = SolverBackend::kIpopt;
  o.backend_options["ipopt.max_iter"] = "100";
  o.backend_options["ipopt.mu_strategy"] = "monotone";
  std::string why;
  BOOST_TEST(o.IsValid(&why), why);
}

BOOST_DATA_TEST_CASE(solve_rejects_invalid_options, bdata::make(kBackends), backend) {
  const OneDimDual p(0.01, true);
  SolverOptions o = OptionsFor(backend);
  o.max_iterations = 0;
  std::vector<double> x;
  BOOST_CHECK_EXCEPTION(moeps::SolveDual(p, o, &x), std::invalid_argument, (MessageHas{"solver.max_iterations", "0"}));
  o = OptionsFor(backend);
  o.backend_options["foo"] = "bar";
  BOOST_CHECK_EXCEPTION(moeps::SolveDual(p, o, &x), std::invalid_argument, (MessageHas{"'foo'"}));
  o = OptionsFor(backend);
  o.gradient_tolerance = -1;
  BOOST_CHECK_EXCEPTION(moeps::SolveDual(p, o, &x), std::invalid_argument,
                        (MessageHas{"solver.gradient_tolerance", "-1"}));
  BOOST_TEST(p.calls == 0);  // validation happens before any evaluation
}

BOOST_DATA_TEST_CASE(solve_rejects_start_outside_bounds, bdata::make(kBackends), backend) {
  const SolverOptions o = OptionsFor(backend);
  const OneDimDual p(0.01, true);
  std::vector<double> x = {-1.0};
  BOOST_CHECK_EXCEPTION(moeps::SolveDual(p, o, &x), std::invalid_argument,
                        (MessageHas{"start point x[0]", "-1", "bounds"}));
  x = {std::numeric_limits<double>::quiet_NaN()};
  BOOST_CHECK_EXCEPTION(moeps::SolveDual(p, o, &x), std::invalid_argument, (MessageHas{"start point x[0]"}));
  const TwoDimDual q(0.01, 0.7, 2.0);
  std::vector<double> y = {1.0, 3.0};  // omega above its upper bound 2
  BOOST_CHECK_EXCEPTION(moeps::SolveDual(q, o, &y), std::invalid_argument, (MessageHas{"start point x[1]", "3"}));
  BOOST_TEST(p.calls == 0);
  BOOST_TEST(q.calls == 0);
}

BOOST_DATA_TEST_CASE(solver_rejects_options_for_another_backend, bdata::make(kBackends), backend) {
  const auto solver = moeps::MakeSolver(moeps::ParseSolverBackend(backend));
  BOOST_TEST(moeps::ToString(solver->backend()) == backend);
  SolverOptions o;
  o.backend = solver->backend() == SolverBackend::kExactNewton ? moeps::AvailableBackends().back()
                                                               : SolverBackend::kExactNewton;
  if (o.backend == solver->backend()) return;  // only one backend in this build
  const OneDimDual p(0.01, true);
  std::vector<double> x;
  BOOST_CHECK_EXCEPTION(solver->Solve(p, o, &x), std::invalid_argument, (MessageHas{"solver.backend"}));
}

#if MOEPS_HAVE_IPOPT
BOOST_AUTO_TEST_CASE(ipopt_rejects_unknown_and_mistyped_options_at_solve) {
  const OneDimDual p(0.01, true);
  SolverOptions o;
  o.backend = SolverBackend::kIpopt;
  o.backend_options["ipopt.not_an_ipopt_option"] = "3";
  std::vector<double> x;
  BOOST_CHECK_EXCEPTION(moeps::SolveDual(p, o, &x), std::invalid_argument,
                        (MessageHas{"ipopt.not_an_ipopt_option", "'3'"}));
  o.backend_options.clear();
  o.backend_options["ipopt.max_iter"] = "many";
  BOOST_CHECK_EXCEPTION(moeps::SolveDual(p, o, &x), std::invalid_argument,
                        (MessageHas{"ipopt.max_iter", "'many'", "integer"}));
  o.backend_options.clear();
  o.backend_options["ipopt.max_iter"] = "300";  // a good one is applied and the solve works
  x.clear();
  const SolverSummary s = moeps::SolveDual(p, o, &x);
  BOOST_TEST(s.IsUsable(), s.FullReport());
  BOOST_TEST(x[0] == p.optimum(), tt::tolerance(1e-8));
}
#endif

BOOST_AUTO_TEST_SUITE_END()

// -------------------------------------------------------------------------- the suite run on every backend

BOOST_AUTO_TEST_SUITE(every_backend)

// SolveDual hands the problem's hints to the backend: with DivergenceBound the exact solver's Newton step runs
// on log KL - log epsilon, which is linear in log eta for KL = 1/eta^2, so from any start one step lands on
// eta* and the next evaluation confirms it (a start above eta* first tries the lower bound: three evaluations).
// Without the hint it takes more; the hint once did not reach the solver.
BOOST_AUTO_TEST_CASE(the_divergence_hint_reaches_the_exact_solver) {
  for (const double start : {0.05, 1.0, 300.0}) {
    BOOST_TEST_CONTEXT("start " << start) {
      const OneDimDual p(0.01, true, start);
      std::vector<double> x;
      const SolverSummary s = moeps::SolveDual(p, OptionsFor("exact"), &x);
      BOOST_TEST(s.IsUsable(), s.FullReport());
      BOOST_TEST(s.evaluations <= (start < p.optimum() ? 2 : 3), s.FullReport());
      BOOST_TEST(RelativeError(x[0], p.optimum()) <= 1e-13);
    }
  }
}

BOOST_DATA_TEST_CASE(one_dimensional_convex_dual, bdata::make(kBackends), backend) {
  for (const double eps : {0.01, 0.1, 1e-4}) {
    for (const bool hints : {true, false}) {
      BOOST_TEST_CONTEXT(backend << " eps=" << eps << " hints=" << hints) {
        const OneDimDual p(eps, hints);
        const SolverOptions o = OptionsFor(backend);
        std::vector<double> x;  // empty: the problem's InitialPoint
        const SolverSummary s = moeps::SolveDual(p, o, &x);
        BOOST_TEST_REQUIRE(x.size() == 1u);
        BOOST_TEST(s.IsUsable(), s.FullReport());
        // The exact solver has the second derivative (or secants) and must meet the strict test itself.
        if (backend == "exact") BOOST_TEST((s.termination == Termination::kConverged), s.FullReport());
        // What the termination type promises: |f'| <= tolerance * GradientScale ...
        const double scale = hints ? eps : 1.0;
        const double gtol =
            (s.termination == Termination::kConverged ? o.gradient_tolerance : o.acceptable_gradient_tolerance) * scale;
        BOOST_TEST(std::abs(eps - 1.0 / (x[0] * x[0])) <= gtol);
        // ... which bounds |eta - eta*| by about |f'| / f''(eta*) (factor 2 for the second-order term). With the
        // problem's own scale (hints) that is far below 1e-8 relative, and 1e-8 is what is asked for.
        const double eta = p.optimum();
        const double implied = 2.0 * gtol / (2.0 / (eta * eta * eta)) / eta;
        BOOST_TEST(RelativeError(x[0], eta) <= (hints ? 1e-8 : implied), "eta " << x[0] << " vs " << eta);
        BOOST_TEST(s.value == p.optimal_value(), tt::tolerance(1e-12));
        BOOST_TEST(s.x[0] == x[0]);
        // Summary.evaluations counts the backend's calls of Evaluate.
        BOOST_TEST(s.evaluations <= p.calls);
        BOOST_TEST(s.evaluations >= 1);
        CheckSummaryFilled(s, backend, 1);
      }
    }
  }
}

BOOST_DATA_TEST_CASE(warm_start_is_used, bdata::make(kBackends), backend) {
  const OneDimDual p(0.01, true);
  for (const double start : {1e-3, 0.5, 10.0, 1e4}) {
    BOOST_TEST_CONTEXT(backend << " start=" << start) {
      std::vector<double> x = {start};
      const SolverSummary s = moeps::SolveDual(p, OptionsFor(backend), &x);
      BOOST_TEST(s.IsUsable(), s.FullReport());
      BOOST_TEST(RelativeError(x[0], p.optimum()) <= 1e-8, "eta " << x[0]);
    }
  }
}

BOOST_DATA_TEST_CASE(two_dimensional_dual_interior_and_bounds, bdata::make(kBackends), backend) {
  struct Case {
    const char* where;
    double b;
  };
  // eps = 0.01: y* = b - 0.2 clamped to [0, 2].
  for (const Case c : {Case{"interior", 0.7}, Case{"lower bound", 0.1}, Case{"upper bound", 5.0}}) {
    BOOST_TEST_CONTEXT(backend << " omega at " << c.where) {
      const TwoDimDual p(0.01, c.b, 2.0);
      std::vector<double> x;
      const SolverSummary s = moeps::SolveDual(p, OptionsFor(backend), &x);
      BOOST_TEST_REQUIRE(x.size() == 2u);
      BOOST_TEST(s.IsUsable(), s.FullReport());
      BOOST_TEST(RelativeError(x[0], p.eta()) <= 1e-8, "eta " << x[0] << " vs " << p.eta());
      if (p.omega() == 0.0) {
        BOOST_CHECK_SMALL(x[1], 1e-10);
      } else {
        BOOST_TEST(RelativeError(x[1], p.omega()) <= 1e-8, "omega " << x[1] << " vs " << p.omega());
      }
      BOOST_TEST(x[1] >= 0.0);
      BOOST_TEST(x[1] <= 2.0);
      BOOST_TEST(s.value == p.value(), tt::tolerance(1e-10));
      CheckSummaryFilled(s, backend, 2);
    }
  }
}

BOOST_DATA_TEST_CASE(domain_smaller_than_the_box, bdata::make(kBackends), backend) {
  const ShiftedDomainDual p(0.01);
  std::vector<double> x;
  const SolverSummary s = moeps::SolveDual(p, OptionsFor(backend), &x);
  BOOST_TEST(s.IsUsable(), s.FullReport());
  BOOST_TEST(RelativeError(x[0], p.optimum()) <= 1e-8, "eta " << x[0] << " vs " << p.optimum());
  BOOST_TEST(std::isfinite(s.value));
}

BOOST_DATA_TEST_CASE(exception_in_evaluate_propagates, bdata::make(kBackends), backend) {
  // On the second call: with its hints (a KL falling as 1/eta^2) the exact solver needs only two.
  const ThrowingDual p(0.01, 2);
  std::vector<double> x;
  bool thrown = false;
  try {
    (void)moeps::SolveDual(p, OptionsFor(backend), &x);
  } catch (const std::runtime_error& e) {
    thrown = true;
    BOOST_TEST(std::string(e.what()) == "dual evaluation failed on call 2");
  }
  BOOST_TEST(thrown, backend << ": the exception did not come out of SolveDual");
  BOOST_TEST(p.after_throw <= 3, backend << " called Evaluate " << p.after_throw << " times after the throw");
  BOOST_TEST_MESSAGE(backend << ": " << p.after_throw << " evaluations after the throw");

  // Also when the throw comes in a two-variable solve, and on the very first call.
  const ThrowOnFirstCall first;
  std::vector<double> y;
  BOOST_CHECK_EXCEPTION(moeps::SolveDual(first, OptionsFor(backend), &y), std::runtime_error,
                        (MessageHas{"first call"}));
  BOOST_TEST(first.n <= 3);
}

BOOST_DATA_TEST_CASE(budget_exhaustion_is_reported_not_thrown, bdata::make(kBackends), backend) {
  const OneDimDual p(0.01, true, 1e-3);  // far from eta* = 10
  SolverOptions o = OptionsFor(backend);
  o.max_evaluations = 1;
  std::vector<double> x;
  SolverSummary s;
  BOOST_CHECK_NO_THROW(s = moeps::SolveDual(p, o, &x));
  BOOST_TEST(!s.IsUsable(), s.FullReport());
  BOOST_TEST(!s.message.empty());
  BOOST_TEST((s.termination != Termination::kConverged));
  BOOST_TEST(x.size() == 1u);
  BOOST_TEST(std::isfinite(x[0]));
  BOOST_TEST(s.evaluations <= 2);
  BOOST_TEST(!s.BriefReport().empty());
}

BOOST_DATA_TEST_CASE(evaluation_budget_is_honoured, bdata::make(kBackends), backend) {
  // summary.evaluations counts the backend's calls; it must not exceed max_evaluations.
  for (const int budget : {1, 2, 5, 12}) {
    BOOST_TEST_CONTEXT(backend << ", max_evaluations " << budget) {
      const OneDimDual p(0.01, true, 1e-3);
      SolverOptions o = OptionsFor(backend);
      o.max_evaluations = budget;
      std::vector<double> x;
      const SolverSummary s = moeps::SolveDual(p, o, &x);
      BOOST_TEST(s.evaluations <= budget, s.FullReport());
      for (const double b : {0.1, 0.7}) {  // omega* at its lower bound / inside
        const TwoDimDual q(0.01, b, 2.0);
        std::vector<double> y;
        const SolverSummary t = moeps::SolveDual(q, o, &y);
        BOOST_TEST(t.evaluations <= budget, "2-D, b = " << b << "\n" << t.FullReport());
      }
    }
  }
}

BOOST_DATA_TEST_CASE(looser_tolerance_still_meets_its_own_test, bdata::make(kBackends), backend) {
  // gradient_tolerance is relative to GradientScale: |eps - 1/eta^2| <= tol * eps.
  const OneDimDual p(0.01, true);
  SolverOptions o = OptionsFor(backend);
  o.gradient_tolerance = 1e-4;
  o.acceptable_gradient_tolerance = 1e-3;
  std::vector<double> x;
  const SolverSummary s = moeps::SolveDual(p, o, &x);
  BOOST_TEST(s.IsUsable(), s.FullReport());
  const double g = 0.01 - 1.0 / (x[0] * x[0]);
  const double bound = (s.termination == Termination::kConverged ? 1e-4 : 1e-3) * 0.01;
  BOOST_TEST(std::abs(g) <= bound);
  BOOST_TEST(s.scaled_projected_gradient == std::abs(g) / 0.01, tt::tolerance(1e-6));
}

BOOST_DATA_TEST_CASE(backends_agree, bdata::make(kBackends), backend) {
  const TwoDimDual p(0.05, 1.3, 10.0);
  std::vector<double> reference, x;
  (void)moeps::SolveDual(p, OptionsFor("exact"), &reference);
  const SolverSummary s = moeps::SolveDual(p, OptionsFor(backend), &x);
  BOOST_TEST(s.IsUsable(), s.FullReport());
  BOOST_TEST(RelativeError(x[0], reference[0]) <= 1e-8);
  BOOST_TEST(RelativeError(x[1], reference[1]) <= 1e-8);
}

BOOST_AUTO_TEST_SUITE_END()

#if MOEPS_HAVE_NLOPT
BOOST_AUTO_TEST_CASE(nlopt_other_algorithms) {
  for (const char* alg : {"LD_MMA", "LD_SLSQP", "LD_TNEWTON"}) {
    BOOST_TEST_CONTEXT("nlopt " << alg) {
      const OneDimDual p(0.01, true);
      SolverOptions o = OptionsFor("nlopt");
      o.nlopt_algorithm = alg;
      std::vector<double> x;
      const SolverSummary s = moeps::SolveDual(p, o, &x);
      BOOST_TEST(s.IsUsable(), s.FullReport());
      BOOST_TEST(RelativeError(x[0], p.optimum()) <= 1e-6, "eta " << x[0]);
      BOOST_TEST(s.backend_status_name.rfind("NLOPT_", 0) == 0u);
    }
  }
}
#endif

// ---------------------------------------------------------------------------------------- CheckGradient

BOOST_AUTO_TEST_SUITE(gradient_check)

BOOST_AUTO_TEST_CASE(correct_gradients_pass) {
  const TwoDimDual p(0.01, 0.7, 2.0);
  for (const std::vector<double>& x : {std::vector<double>{3.0, 0.4}, {15.0, 0.9}, {100.0, 1.9}}) {
    const moeps::GradientCheckResult r = moeps::CheckGradient(p, x);
    BOOST_TEST_REQUIRE(r.evaluated);
    BOOST_TEST(r.max_relative_error <= 1e-6);
    BOOST_TEST(r.analytic.size() == 2u);
    BOOST_TEST(r.finite_difference.size() == 2u);
    BOOST_TEST(r.analytic[0] == 0.01 - (1 + x[1]) * (1 + x[1]) / (x[0] * x[0]), tt::tolerance(1e-12));
    BOOST_TEST(r.finite_difference[1] == r.analytic[1], tt::tolerance(1e-6));
  }
}

BOOST_AUTO_TEST_CASE(a_wrong_gradient_is_found) {
  const WrongGradientDual p;
  const moeps::GradientCheckResult r = moeps::CheckGradient(p, {3.0});
  BOOST_TEST_REQUIRE(r.evaluated);
  BOOST_TEST(r.max_relative_error == 0.01 / 1.01, tt::tolerance(1e-4));
}

BOOST_AUTO_TEST_CASE(outside_the_domain_and_bad_input) {
  const OneDimDual p(0.01, true);
  BOOST_TEST(!moeps::CheckGradient(p, {-1.0}).evaluated);
  BOOST_TEST(!moeps::CheckGradient(p, {1e-9}, 1.0).evaluated);  // the probe eta - h is outside
  BOOST_CHECK_EXCEPTION(moeps::CheckGradient(p, {1.0, 2.0}), std::invalid_argument, (MessageHas{"x.size()"}));
  BOOST_CHECK_EXCEPTION(moeps::CheckGradient(p, {1.0}, 0.0), std::invalid_argument, (MessageHas{"relative_step"}));
}

BOOST_AUTO_TEST_SUITE_END()
