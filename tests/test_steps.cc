// The information-theoretic steps (MoreStep, ContextualMoreStep, RepsStep, SampleReps) on problems with
// known answers (validation/known_problems.h), for every solver backend of this build.
#define BOOST_TEST_MODULE steps
#include <boost/test/data/monomorphic.hpp>
#include <boost/test/data/test_case.hpp>
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <iomanip>
#include <limits>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "moeps/models/categorical.h"
#include "moeps/models/gaussian.h"
#include "moeps/models/linear_gaussian.h"
#include "moeps/objectives/gaussian_dual.h"
#include "moeps/objectives/more_step.h"
#include "moeps/objectives/reps_step.h"
#include "moeps/objectives/step.h"
#include "moeps/objectives/surrogate.h"
#include "moeps/solvers/solver.h"
#include "moeps/validation/known_problems.h"
#include "test_util.h"

namespace tt = boost::test_tools;
namespace bdata = boost::unit_test::data;
namespace val = moeps::validation;
using moeps::Categorical;
using moeps::ContextualMoreStep;
using moeps::Gaussian;
using moeps::LinearGaussian;
using moeps::MoreStep;
using moeps::RepsStep;
using moeps::StepOptions;
using moeps_test::MessageHas;
using moeps_test::RelativeError;

namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

const std::vector<std::string> kBackends = moeps_test::BackendNames();

// Tolerances asked of the steps: multipliers to 1e-8 relative (1e-10 for the exact solver), distributions
// and the achieved KL to 1e-6 relative, backends among themselves to 1e-8.
// The issue asks every backend for 1e-8 relative. The exact solver is held to 1e-9: on the large-step,
// entropy-active sweeps (step size 1.5) the reduced curvature of the dual in omega is ~1e-3, which turns
// double-precision rounding of the constructed surrogate into errors of up to ~5e-10 in (eta, omega).
double MultiplierTolerance(const std::string& backend) { return backend == "exact" ? 1e-9 : 1e-8; }
constexpr double kDistributionTolerance = 1e-6;
constexpr double kKlTolerance = 1e-6;
constexpr double kAgreementTolerance = 1e-8;
// Central differences of the duals: a relative step of 1e-4 balances truncation (h^2) against the roundoff of
// values of size ~10 (1e-16 |g| / h); at CheckGradient's default 1e-6 the roundoff alone is ~1e-6 relative.
constexpr double kFdStep = 1e-4;

struct Spec {
  const char* name;
  double entropy_bonus;
  bool entropy_active;
};
const Spec kSpecs[] = {
    {"plain", 0.0, false},
    {"entropy bonus", 0.5, false},
    {"entropy bound active", 0.0, true},
    {"entropy bound active + bonus", 0.3, true},
};

val::KnownProblemSpec ToSpec(const Spec& s) {
  val::KnownProblemSpec k;
  k.entropy_bonus = s.entropy_bonus;
  k.entropy_active = s.entropy_active;
  return k;
}

StepOptions WithBackend(StepOptions o, const std::string& backend) {
  o.solver.backend = moeps::ParseSolverBackend(backend);
  return o;
}

// Turns the entropy bound on with H_min one nat below the answer's entropy: omega* = 0, same answer.
StepOptions WithInactiveEntropyBound(StepOptions o, double entropy_old, double entropy_new) {
  o.entropy_bound.enabled = true;
  o.entropy_bound.gamma = 0.99;
  o.entropy_bound.h0 = (entropy_new - 1.0 - 0.99 * entropy_old) / (1 - 0.99);
  return o;
}

void CheckMultipliers(const moeps::StepSummary& s, double eta, double omega, const std::string& backend) {
  BOOST_TEST(RelativeError(s.eta, eta) <= MultiplierTolerance(backend),
             std::setprecision(17) << "eta " << s.eta << " vs known " << eta << ": relative error "
                                   << RelativeError(s.eta, eta));
  if (omega == 0.0) {
    BOOST_CHECK_SMALL(s.omega, 1e-10);
  } else {
    BOOST_TEST(RelativeError(s.omega, omega) <= MultiplierTolerance(backend),
               std::setprecision(17) << "omega " << s.omega << " vs known " << omega << ": relative error "
                                     << RelativeError(s.omega, omega));
  }
}

void CheckGaussian(const Gaussian& got, const Gaussian& want, double tol) {
  BOOST_TEST(RelativeError(got.mean(), want.mean()) <= tol);
  BOOST_TEST(RelativeError(got.covariance(), want.covariance()) <= tol);
}

void CheckLinearGaussian(const LinearGaussian& got, const LinearGaussian& want, double tol) {
  BOOST_TEST(RelativeError(got.gain(), want.gain()) <= tol);
  BOOST_TEST(RelativeError(got.offset(), want.offset()) <= tol);
  BOOST_TEST(RelativeError(got.covariance(), want.covariance()) <= tol);
}

void CheckMoreResult(const val::KnownMoreProblem& p, const moeps::StepResult<Gaussian>& r, const StepOptions& o,
                     const std::string& backend, double omega_expected) {
  BOOST_TEST_REQUIRE(r.summary.accepted, r.summary.BriefReport() << "\n" << r.summary.solver.FullReport());
  CheckMultipliers(r.summary, p.eta, omega_expected, backend);
  CheckGaussian(r.distribution, p.expected, kDistributionTolerance);
  BOOST_TEST(RelativeError(r.summary.kl, o.epsilon) <= kKlTolerance);
  BOOST_TEST(RelativeError(r.distribution.KL(p.old), o.epsilon) <= kKlTolerance);
  BOOST_TEST(r.summary.epsilon == o.epsilon);
  BOOST_TEST(r.summary.entropy_before == p.old.Entropy(), tt::tolerance(1e-12));
  BOOST_TEST(r.summary.entropy_after == r.distribution.Entropy(), tt::tolerance(1e-9));
  BOOST_TEST(r.summary.solver.evaluations > 0);
  BOOST_TEST(r.summary.surrogate.fitter.empty());  // the caller supplied the surrogate
  BOOST_TEST(!r.summary.BriefReport().empty());
  if (o.entropy_bound.enabled) {
    BOOST_TEST(r.summary.entropy_min == moeps::EntropyMinimum(o.entropy_bound, p.old.Entropy()), tt::tolerance(1e-14));
    BOOST_TEST(r.summary.entropy_after >= r.summary.entropy_min - 1e-8);
  } else {
    BOOST_TEST(std::isinf(r.summary.entropy_min));
  }
}

void CheckContextualResult(const val::KnownContextualMoreProblem& p, const moeps::StepResult<LinearGaussian>& r,
                           const StepOptions& o, const std::string& backend, double omega_expected) {
  BOOST_TEST_REQUIRE(r.summary.accepted, r.summary.BriefReport() << "\n" << r.summary.solver.FullReport());
  CheckMultipliers(r.summary, p.eta, omega_expected, backend);
  CheckLinearGaussian(r.distribution, p.expected, kDistributionTolerance);
  BOOST_TEST(RelativeError(r.summary.kl, o.epsilon) <= kKlTolerance);
  BOOST_TEST(RelativeError(r.distribution.ExpectedKL(p.old, p.contexts), o.epsilon) <= kKlTolerance);
  BOOST_TEST(r.summary.entropy_after == r.distribution.Entropy(), tt::tolerance(1e-9));
}

void CheckRepsResult(const val::KnownRepsProblem& p, const moeps::StepResult<Categorical>& r, const StepOptions& o,
                     const std::string& backend, double omega_expected) {
  BOOST_TEST_REQUIRE(r.summary.accepted, r.summary.BriefReport() << "\n" << r.summary.solver.FullReport());
  CheckMultipliers(r.summary, p.eta, omega_expected, backend);
  BOOST_TEST(RelativeError(r.distribution.probabilities(), p.expected.probabilities()) <= kDistributionTolerance);
  BOOST_TEST(RelativeError(r.summary.kl, o.epsilon) <= kKlTolerance);
  BOOST_TEST(RelativeError(r.distribution.KL(p.old), o.epsilon) <= kKlTolerance);
  BOOST_TEST(r.distribution.probabilities().sum() == 1.0, tt::tolerance(1e-12));
  BOOST_TEST(r.summary.entropy_after == r.distribution.Entropy(), tt::tolerance(1e-12));
}

// E_q[r] + tau H(q) for a Gaussian q and a quadratic r: the primal objective at the answer.
double PrimalMore(const Gaussian& q, const moeps::QuadraticModel& r, double tau) {
  const Eigen::MatrixXd mean_row = q.mean().transpose();
  return r.Evaluate(mean_row)(0) - 0.5 * (r.A * q.covariance()).trace() + tau * q.Entropy();
}

double PrimalContextual(const LinearGaussian& q, const moeps::ContextualQuadraticModel& r,
                        const Eigen::MatrixXd& contexts, double tau) {
  return r.Evaluate(contexts, q.Mean(contexts)).mean() - 0.5 * (r.A * q.covariance()).trace() + tau * q.Entropy();
}

}  // namespace

// ------------------------------------------------------------------------------------------- MoreStep

BOOST_AUTO_TEST_SUITE(more_step)

BOOST_DATA_TEST_CASE(known_problems, bdata::make(kBackends), backend) {
  std::uint64_t seed = 100;
  for (const int d : {3, 10, 25}) {
    for (const Spec& spec : kSpecs) {
      BOOST_TEST_CONTEXT(backend << ", d = " << d << ", " << spec.name << ", seed " << seed) {
        const val::KnownMoreProblem p = val::MakeKnownMoreProblem(d, seed++, ToSpec(spec));
        BOOST_TEST_REQUIRE(p.eta > 0);
        const StepOptions o = WithBackend(p.options, backend);
        const auto r = MoreStep(o).Update(p.old, p.surrogate);
        CheckMoreResult(p, r, o, backend, p.omega);
      }
    }
  }
}

// The same checks over many seeds and over small and large steps (step_size sets how far the answer is from
// the old distribution: 0.05 gives a large eta, 1.5 a small one and an A far from concave).
BOOST_DATA_TEST_CASE(known_problems_many_seeds_and_step_sizes, bdata::make(kBackends), backend) {
  std::uint64_t seed = 5000;
  for (const double step : {0.05, 1.5}) {
    for (const int d : {3, 10, 25}) {
      for (int rep = 0; rep < 6; ++rep) {
        const Spec& spec = kSpecs[rep % 4];
        BOOST_TEST_CONTEXT(backend << ", d = " << d << ", " << spec.name << ", step " << step << ", seed " << seed) {
          val::KnownProblemSpec k = ToSpec(spec);
          k.step_size = step;
          const val::KnownMoreProblem p = val::MakeKnownMoreProblem(d, seed++, k);
          const StepOptions o = WithBackend(p.options, backend);
          CheckMoreResult(p, MoreStep(o).Update(p.old, p.surrogate), o, backend, p.omega);
        }
      }
    }
  }
}

BOOST_DATA_TEST_CASE(entropy_bound_enabled_but_inactive, bdata::make(kBackends), backend) {
  std::uint64_t seed = 300;
  for (const int d : {3, 10, 25}) {
    for (const double bonus : {0.0, 0.5}) {
      BOOST_TEST_CONTEXT(backend << ", d = " << d << ", bonus " << bonus) {
        val::KnownProblemSpec spec;
        spec.entropy_bonus = bonus;
        const val::KnownMoreProblem p = val::MakeKnownMoreProblem(d, seed++, spec);
        const StepOptions o =
            WithBackend(WithInactiveEntropyBound(p.options, p.old.Entropy(), p.expected.Entropy()), backend);
        const auto r = MoreStep(o).Update(p.old, p.surrogate);
        CheckMoreResult(p, r, o, backend, 0.0);
      }
    }
  }
}

BOOST_DATA_TEST_CASE(warm_start_gives_the_same_answer, bdata::make(kBackends), backend) {
  const val::KnownMoreProblem p = val::MakeKnownMoreProblem(10, 7, ToSpec(kSpecs[3]));
  const StepOptions o = WithBackend(p.options, backend);
  for (const double f : {1.0, 0.3, 4.0}) {
    BOOST_TEST_CONTEXT(backend << ", warm start at " << f << " x the answer") {
      const moeps::Multipliers warm{f * p.eta, f * p.omega};
      const auto r = MoreStep(o).Update(p.old, p.surrogate, &warm);
      CheckMoreResult(p, r, o, backend, p.omega);
    }
  }
}

BOOST_AUTO_TEST_CASE(backends_agree) {
  std::uint64_t seed = 500;
  for (const int d : {3, 10, 25}) {
    for (const Spec& spec : kSpecs) {
      const val::KnownMoreProblem p = val::MakeKnownMoreProblem(d, seed++, ToSpec(spec));
      const auto ref = MoreStep(WithBackend(p.options, "exact")).Update(p.old, p.surrogate);
      BOOST_TEST_REQUIRE(ref.summary.accepted);
      for (const auto& b : kBackends) {
        BOOST_TEST_CONTEXT("d = " << d << ", " << spec.name << ", " << b << " vs exact") {
          const auto r = MoreStep(WithBackend(p.options, b)).Update(p.old, p.surrogate);
          BOOST_TEST_REQUIRE(r.summary.accepted);
          BOOST_TEST(RelativeError(r.summary.eta, ref.summary.eta) <= kAgreementTolerance);
          if (spec.entropy_active) BOOST_TEST(RelativeError(r.summary.omega, ref.summary.omega) <= kAgreementTolerance);
          CheckGaussian(r.distribution, ref.distribution, kAgreementTolerance);
        }
      }
    }
  }
}

BOOST_DATA_TEST_CASE(sample_based_update_reproduces_the_closed_form, bdata::make(kBackends), backend) {
  std::uint64_t seed = 700;
  for (const int d : {3, 10, 25}) {
    for (const Spec& spec : {kSpecs[0], kSpecs[3]}) {
      BOOST_TEST_CONTEXT(backend << ", d = " << d << ", " << spec.name) {
        const val::KnownMoreProblem p = val::MakeKnownMoreProblem(d, seed, ToSpec(spec));
        const int n = moeps::RecommendedSampleCount(d);
        const val::QuadraticSamples s = val::SampleQuadratic(p.old, p.surrogate, n, seed + 1);
        ++seed;
        BOOST_TEST_REQUIRE(s.theta.rows() == n);
        const StepOptions o = WithBackend(p.options, backend);
        const auto r = MoreStep(o).Update(p.old, s.theta, s.rewards);
        BOOST_TEST_REQUIRE(r.summary.accepted, r.summary.BriefReport());
        BOOST_TEST(r.summary.surrogate.fitter == "ridge");
        BOOST_TEST(r.summary.surrogate.num_samples == n);
        BOOST_TEST(r.summary.surrogate.r_squared == 1.0, tt::tolerance(1e-9));
        BOOST_TEST(RelativeError(r.summary.eta, p.eta) <= 1e-6, "eta " << r.summary.eta << " vs " << p.eta);
        if (spec.entropy_active)
          BOOST_TEST(RelativeError(r.summary.omega, p.omega) <= 1e-6, "omega " << r.summary.omega << " vs " << p.omega);
        CheckGaussian(r.distribution, p.expected, 1e-6);
        BOOST_TEST(RelativeError(r.distribution.KL(p.old), o.epsilon) <= kKlTolerance);
      }
    }
  }
}

BOOST_AUTO_TEST_CASE(dual_value_equals_primal_and_gradients_check) {
  std::uint64_t seed = 900;
  for (const int d : {3, 10, 25}) {
    for (const Spec& spec : kSpecs) {
      BOOST_TEST_CONTEXT("d = " << d << ", " << spec.name) {
        const val::KnownMoreProblem p = val::MakeKnownMoreProblem(d, seed++, ToSpec(spec));
        const moeps::GaussianStepDual dual = moeps::MakeMoreDual(p.old, p.surrogate, p.options);
        BOOST_TEST(dual.NumVariables() == (spec.entropy_active ? 2 : 1));
        double g = 0;
        BOOST_TEST_REQUIRE(dual.DualValue(p.eta, p.omega, &g));
        BOOST_TEST(g == PrimalMore(p.expected, p.surrogate, spec.entropy_bonus), tt::tolerance(1e-9));
        // The closed-form distribution and KL/entropy at the known multipliers.
        LinearGaussian q;
        BOOST_TEST_REQUIRE(dual.NewDistribution(p.eta, p.omega, &q));
        BOOST_TEST(RelativeError(q.offset(), p.expected.mean()) <= 1e-9);
        BOOST_TEST(RelativeError(q.covariance(), p.expected.covariance()) <= 1e-9);
        double kl = 0, h = 0;
        BOOST_TEST_REQUIRE(dual.KlAndEntropy(p.eta, p.omega, &kl, &h));
        BOOST_TEST(kl == p.options.epsilon, tt::tolerance(1e-9));
        BOOST_TEST(h == p.expected.Entropy(), tt::tolerance(1e-9));
        // The gradient at the answer vanishes; elsewhere it matches finite differences.
        std::vector<double> x = {p.eta};
        if (spec.entropy_active) x.push_back(p.omega);
        std::vector<double> grad(x.size());
        double v = 0;
        BOOST_TEST_REQUIRE(dual.Evaluate(x.data(), &v, grad.data()));
        BOOST_CHECK_SMALL(grad[0] / p.options.epsilon, 1e-8);
        if (spec.entropy_active) BOOST_CHECK_SMALL(grad[1], 1e-8);
        for (const double f : {0.5, 2.0}) {
          std::vector<double> y = x;
          y[0] *= f;
          if (spec.entropy_active) y[1] = 0.5 * p.omega + 0.1;
          const moeps::GradientCheckResult c = moeps::CheckGradient(dual, y, kFdStep);
          BOOST_TEST_REQUIRE(c.evaluated);
          BOOST_TEST(c.max_relative_error <= 1e-6);
          double gy = 0;
          BOOST_TEST(dual.DualValue(y[0], spec.entropy_active ? y[1] : 0.0, &gy));
          BOOST_TEST(gy > g);  // the known point is the minimum
        }
        // The second derivative the exact solver uses, against a difference of gradients.
        double d2 = 0;
        BOOST_TEST_REQUIRE(dual.SecondDerivative(x.data(), 0, &d2));
        const double h_step = 1e-5 * p.eta;
        std::vector<double> xp = x, xm = x, gp(x.size()), gm(x.size());
        xp[0] += h_step;
        xm[0] -= h_step;
        BOOST_TEST_REQUIRE(dual.Evaluate(xp.data(), &v, gp.data()));
        BOOST_TEST_REQUIRE(dual.Evaluate(xm.data(), &v, gm.data()));
        BOOST_TEST(d2 == (gp[0] - gm[0]) / (2 * h_step), tt::tolerance(1e-5));
        // Outside the domain (eta <= 0 without a bonus) Evaluate says so rather than returning NaN.
        if (spec.entropy_bonus == 0 && !spec.entropy_active) {
          const double zero = 0.0;
          BOOST_TEST(!dual.Evaluate(&zero, &v, nullptr));
        }
      }
    }
  }
}

BOOST_AUTO_TEST_SUITE_END()

// --------------------------------------------------------------------------------- ContextualMoreStep

BOOST_AUTO_TEST_SUITE(contextual_more_step)

struct ContextualSize {
  int d, m, n;
};
const ContextualSize kContextualSizes[] = {{10, 2, 136}, {22, 4, 567}};

BOOST_DATA_TEST_CASE(known_problems, bdata::make(kBackends), backend) {
  std::uint64_t seed = 1100;
  for (const ContextualSize& z : kContextualSizes) {
    for (const Spec& spec : kSpecs) {
      BOOST_TEST_CONTEXT(backend << ", d = " << z.d << ", m = " << z.m << ", N = " << z.n << ", " << spec.name) {
        const auto p = val::MakeKnownContextualMoreProblem(z.d, z.m, z.n, seed++, ToSpec(spec));
        BOOST_TEST_REQUIRE(p.contexts.rows() == z.n);
        BOOST_TEST_REQUIRE(p.contexts.cols() == z.m);
        const StepOptions o = WithBackend(p.options, backend);
        const auto r = ContextualMoreStep(o).Update(p.old, p.surrogate, p.contexts);
        CheckContextualResult(p, r, o, backend, p.omega);
      }
    }
  }
}

BOOST_DATA_TEST_CASE(known_problems_many_seeds_and_step_sizes, bdata::make(kBackends), backend) {
  std::uint64_t seed = 6000;
  for (const double step : {0.05, 1.5}) {
    for (const ContextualSize& z : kContextualSizes) {
      for (int rep = 0; rep < 4; ++rep) {
        const Spec& spec = kSpecs[rep];
        BOOST_TEST_CONTEXT(backend << ", d = " << z.d << ", " << spec.name << ", step " << step << ", seed " << seed) {
          val::KnownProblemSpec k = ToSpec(spec);
          k.step_size = step;
          const auto p = val::MakeKnownContextualMoreProblem(z.d, z.m, z.n, seed++, k);
          const StepOptions o = WithBackend(p.options, backend);
          CheckContextualResult(p, ContextualMoreStep(o).Update(p.old, p.surrogate, p.contexts), o, backend, p.omega);
        }
      }
    }
  }
}

BOOST_DATA_TEST_CASE(entropy_bound_enabled_but_inactive, bdata::make(kBackends), backend) {
  std::uint64_t seed = 1300;
  for (const ContextualSize& z : kContextualSizes) {
    BOOST_TEST_CONTEXT(backend << ", d = " << z.d) {
      val::KnownProblemSpec spec;
      spec.entropy_bonus = 0.2;
      const auto p = val::MakeKnownContextualMoreProblem(z.d, z.m, z.n, seed++, spec);
      const StepOptions o =
          WithBackend(WithInactiveEntropyBound(p.options, p.old.Entropy(), p.expected.Entropy()), backend);
      const auto r = ContextualMoreStep(o).Update(p.old, p.surrogate, p.contexts);
      CheckContextualResult(p, r, o, backend, 0.0);
    }
  }
}

BOOST_AUTO_TEST_CASE(backends_agree) {
  std::uint64_t seed = 1500;
  for (const ContextualSize& z : kContextualSizes) {
    for (const Spec& spec : kSpecs) {
      const auto p = val::MakeKnownContextualMoreProblem(z.d, z.m, z.n, seed++, ToSpec(spec));
      const auto ref = ContextualMoreStep(WithBackend(p.options, "exact")).Update(p.old, p.surrogate, p.contexts);
      BOOST_TEST_REQUIRE(ref.summary.accepted);
      for (const auto& b : kBackends) {
        BOOST_TEST_CONTEXT("d = " << z.d << ", " << spec.name << ", " << b << " vs exact") {
          const auto r = ContextualMoreStep(WithBackend(p.options, b)).Update(p.old, p.surrogate, p.contexts);
          BOOST_TEST_REQUIRE(r.summary.accepted);
          BOOST_TEST(RelativeError(r.summary.eta, ref.summary.eta) <= kAgreementTolerance);
          if (spec.entropy_active) BOOST_TEST(RelativeError(r.summary.omega, ref.summary.omega) <= kAgreementTolerance);
          CheckLinearGaussian(r.distribution, ref.distribution, kAgreementTolerance);
        }
      }
    }
  }
}

BOOST_DATA_TEST_CASE(sample_based_update_reproduces_the_closed_form, bdata::make(kBackends), backend) {
  std::uint64_t seed = 1700;
  for (const ContextualSize& z : kContextualSizes) {
    for (const Spec& spec : {kSpecs[0], kSpecs[3]}) {
      BOOST_TEST_CONTEXT(backend << ", d = " << z.d << ", m = " << z.m << ", " << spec.name) {
        BOOST_TEST_REQUIRE(z.n == moeps::RecommendedSampleCount(z.d + z.m));
        const auto p = val::MakeKnownContextualMoreProblem(z.d, z.m, z.n, seed, ToSpec(spec));
        const val::QuadraticSamples s = val::SampleContextualQuadratic(p.old, p.surrogate, p.contexts, seed + 1);
        ++seed;
        const StepOptions o = WithBackend(p.options, backend);
        const auto r = ContextualMoreStep(o).Update(p.old, s.contexts, s.theta, s.rewards);
        BOOST_TEST_REQUIRE(r.summary.accepted, r.summary.BriefReport());
        BOOST_TEST(r.summary.surrogate.r_squared == 1.0, tt::tolerance(1e-9));
        BOOST_TEST(RelativeError(r.summary.eta, p.eta) <= 1e-6, "eta " << r.summary.eta << " vs " << p.eta);
        if (spec.entropy_active)
          BOOST_TEST(RelativeError(r.summary.omega, p.omega) <= 1e-6, "omega " << r.summary.omega << " vs " << p.omega);
        CheckLinearGaussian(r.distribution, p.expected, 1e-6);
        BOOST_TEST(RelativeError(r.distribution.ExpectedKL(p.old, p.contexts), o.epsilon) <= kKlTolerance);
      }
    }
  }
}

BOOST_AUTO_TEST_CASE(dual_value_equals_primal_and_gradients_check) {
  std::uint64_t seed = 1900;
  for (const ContextualSize& z : kContextualSizes) {
    for (const Spec& spec : kSpecs) {
      BOOST_TEST_CONTEXT("d = " << z.d << ", " << spec.name) {
        const auto p = val::MakeKnownContextualMoreProblem(z.d, z.m, z.n, seed++, ToSpec(spec));
        const auto dual = moeps::MakeContextualMoreDual(p.old, p.surrogate, p.contexts, p.options);
        double g = 0;
        BOOST_TEST_REQUIRE(dual.DualValue(p.eta, p.omega, &g));
        BOOST_TEST(g == PrimalContextual(p.expected, p.surrogate, p.contexts, spec.entropy_bonus), tt::tolerance(1e-9));
        std::vector<double> y = {0.7 * p.eta};
        if (spec.entropy_active) y.push_back(1.3 * p.omega);
        const moeps::GradientCheckResult c = moeps::CheckGradient(dual, y, kFdStep);
        BOOST_TEST_REQUIRE(c.evaluated);
        BOOST_TEST(c.max_relative_error <= 1e-6);
      }
    }
  }
}

BOOST_AUTO_TEST_SUITE_END()

// --------------------------------------------------------------------------------------------- RepsStep

BOOST_AUTO_TEST_SUITE(reps_step)

BOOST_DATA_TEST_CASE(known_problems, bdata::make(kBackends), backend) {
  std::uint64_t seed = 2100;
  for (const int k : {10, 100}) {
    for (const Spec& spec : kSpecs) {
      BOOST_TEST_CONTEXT(backend << ", K = " << k << ", " << spec.name) {
        const val::KnownRepsProblem p = val::MakeKnownRepsProblem(k, seed++, ToSpec(spec));
        const StepOptions o = WithBackend(p.options, backend);
        const auto r = RepsStep(o).Update(p.old, p.rewards);
        CheckRepsResult(p, r, o, backend, p.omega);
      }
    }
  }
}

BOOST_DATA_TEST_CASE(known_problems_many_seeds_and_step_sizes, bdata::make(kBackends), backend) {
  // With the entropy bound active and epsilon ~ 1e-3 Ipopt's limited-memory line search stalls at the
  // roundoff of the dual's value before it reaches the gradient tolerance (seed 7014); the adapter detects the
  // stall and Solve()'s Newton polish finishes. This sweep once ended in Restoration_Failed for Ipopt.
  std::uint64_t seed = 7000;
  for (const double step : {0.05, 1.5}) {
    for (const int k : {10, 100}) {
      for (int rep = 0; rep < 8; ++rep) {
        const Spec& spec = kSpecs[rep % 4];
        BOOST_TEST_CONTEXT(backend << ", K = " << k << ", " << spec.name << ", step " << step << ", seed " << seed) {
          val::KnownProblemSpec ks = ToSpec(spec);
          ks.step_size = step;
          const val::KnownRepsProblem p = val::MakeKnownRepsProblem(k, seed++, ks);
          const StepOptions o = WithBackend(p.options, backend);
          CheckRepsResult(p, RepsStep(o).Update(p.old, p.rewards), o, backend, p.omega);
        }
      }
    }
  }
}

BOOST_DATA_TEST_CASE(entropy_bound_enabled_but_inactive, bdata::make(kBackends), backend) {
  std::uint64_t seed = 2300;
  for (const int k : {10, 100}) {
    BOOST_TEST_CONTEXT(backend << ", K = " << k) {
      const val::KnownRepsProblem p = val::MakeKnownRepsProblem(k, seed++, {});
      const StepOptions o =
          WithBackend(WithInactiveEntropyBound(p.options, p.old.Entropy(), p.expected.Entropy()), backend);
      const auto r = RepsStep(o).Update(p.old, p.rewards);
      CheckRepsResult(p, r, o, backend, 0.0);
    }
  }
}

BOOST_AUTO_TEST_CASE(backends_agree) {
  std::uint64_t seed = 2500;
  for (const int k : {10, 100}) {
    for (const Spec& spec : kSpecs) {
      const val::KnownRepsProblem p = val::MakeKnownRepsProblem(k, seed++, ToSpec(spec));
      const auto ref = RepsStep(WithBackend(p.options, "exact")).Update(p.old, p.rewards);
      BOOST_TEST_REQUIRE(ref.summary.accepted);
      for (const auto& b : kBackends) {
        BOOST_TEST_CONTEXT("K = " << k << ", " << spec.name << ", " << b << " vs exact") {
          const auto r = RepsStep(WithBackend(p.options, b)).Update(p.old, p.rewards);
          BOOST_TEST_REQUIRE(r.summary.accepted);
          BOOST_TEST(RelativeError(r.summary.eta, ref.summary.eta) <= kAgreementTolerance);
          if (spec.entropy_active) BOOST_TEST(RelativeError(r.summary.omega, ref.summary.omega) <= kAgreementTolerance);
          BOOST_TEST(RelativeError(r.distribution.probabilities(), ref.distribution.probabilities()) <=
                     kAgreementTolerance);
        }
      }
    }
  }
}

BOOST_DATA_TEST_CASE(impossible_outcomes_stay_impossible, bdata::make(kBackends), backend) {
  Eigen::VectorXd logits(4), rewards(4);
  logits << 0.0, 0.5, -kInf, 1.0;
  rewards << 1.0, 0.0, 100.0, -1.0;
  const Categorical old = Categorical::FromLogits(logits);
  StepOptions o;
  o.epsilon = 0.05;
  o.solver.backend = moeps::ParseSolverBackend(backend);
  const auto r = RepsStep(o).Update(old, rewards);
  BOOST_TEST_REQUIRE(r.summary.accepted, r.summary.BriefReport());
  const Eigen::VectorXd q = r.distribution.probabilities();
  BOOST_TEST(q(2) == 0.0);
  BOOST_TEST(RelativeError(r.distribution.KL(old), 0.05) <= kKlTolerance);
  // q_new ~ q_old exp(r / eta) on the support (no entropy terms: T = eta).
  const Eigen::VectorXd lq = r.distribution.log_probabilities();
  const double eta = r.summary.eta;
  for (int i : {1, 3})
    BOOST_TEST(lq(i) - lq(0) == logits(i) - logits(0) + (rewards(i) - rewards(0)) / eta, tt::tolerance(1e-9));
}

BOOST_AUTO_TEST_CASE(dual_value_equals_primal) {
  std::uint64_t seed = 2700;
  for (const int k : {10, 100}) {
    for (const Spec& spec : kSpecs) {
      BOOST_TEST_CONTEXT("K = " << k << ", " << spec.name) {
        const val::KnownRepsProblem p = val::MakeKnownRepsProblem(k, seed++, ToSpec(spec));
        const double hmin = moeps::EntropyMinimum(p.options.entropy_bound, p.old.Entropy());
        const moeps::CategoricalStepDual dual(p.old.log_probabilities(), p.rewards, p.options.epsilon,
                                              spec.entropy_bonus, spec.entropy_active, hmin);
        const double x[2] = {p.eta, p.omega};
        double v = 0;
        double grad[2] = {0, 0};
        BOOST_TEST_REQUIRE(dual.Evaluate(x, &v, grad));
        const Eigen::VectorXd q = p.expected.probabilities();
        const double primal = q.dot(p.rewards) + spec.entropy_bonus * p.expected.Entropy();
        BOOST_TEST(v + dual.ValueOffset() == primal, tt::tolerance(1e-9));
        BOOST_CHECK_SMALL(grad[0] / p.options.epsilon, 1e-8);
        if (spec.entropy_active) BOOST_CHECK_SMALL(grad[1], 1e-8);
        std::vector<double> y = {1.7 * p.eta};
        if (spec.entropy_active) y.push_back(0.6 * p.omega);
        const moeps::GradientCheckResult c = moeps::CheckGradient(dual, y, kFdStep);
        BOOST_TEST_REQUIRE(c.evaluated);
        BOOST_TEST(c.max_relative_error <= 1e-6);
      }
    }
  }
}

BOOST_AUTO_TEST_SUITE_END()

// ---------------------------------------------------------------------------------- failing solves

BOOST_AUTO_TEST_SUITE(failing_solve_keeps_the_old_distribution)

BOOST_DATA_TEST_CASE(more, bdata::make(kBackends), backend) {
  for (const Spec& spec : {kSpecs[0], kSpecs[3]}) {
    BOOST_TEST_CONTEXT(backend << ", " << spec.name) {
      const val::KnownMoreProblem p = val::MakeKnownMoreProblem(10, 31, ToSpec(spec));
      StepOptions o = WithBackend(p.options, backend);
      o.solver.max_evaluations = 1;
      o.solver.polish_iterations = 0;  // no Newton polish after the backend: the solve must fail
      moeps::StepResult<Gaussian> r;
      BOOST_CHECK_NO_THROW(r = MoreStep(o).Update(p.old, p.surrogate));
      BOOST_TEST(!r.summary.accepted);
      BOOST_TEST(!r.summary.message.empty());
      BOOST_TEST(!r.summary.solver.IsUsable());
      BOOST_TEST(r.distribution.mean().allFinite());
      BOOST_TEST(r.distribution.covariance().allFinite());
      BOOST_TEST(RelativeError(r.distribution.mean(), p.old.mean()) == 0.0);
      BOOST_TEST(RelativeError(r.distribution.covariance(), p.old.covariance()) == 0.0);
      BOOST_TEST(std::isfinite(r.summary.eta));
      BOOST_TEST(std::isfinite(r.summary.kl));
      BOOST_TEST(r.summary.entropy_after == r.summary.entropy_before);
      BOOST_TEST(r.summary.BriefReport().find("REJECTED") != std::string::npos);
    }
  }
}

BOOST_DATA_TEST_CASE(contextual_more, bdata::make(kBackends), backend) {
  const auto p = val::MakeKnownContextualMoreProblem(10, 2, 136, 32, {});
  StepOptions o = WithBackend(p.options, backend);
  o.solver.max_evaluations = 1;
  o.solver.polish_iterations = 0;  // no Newton polish after the backend: the solve must fail
  moeps::StepResult<LinearGaussian> r;
  BOOST_CHECK_NO_THROW(r = ContextualMoreStep(o).Update(p.old, p.surrogate, p.contexts));
  BOOST_TEST(!r.summary.accepted);
  BOOST_TEST(!r.summary.message.empty());
  BOOST_TEST(RelativeError(r.distribution.gain(), p.old.gain()) == 0.0);
  BOOST_TEST(RelativeError(r.distribution.offset(), p.old.offset()) == 0.0);
  BOOST_TEST(RelativeError(r.distribution.covariance(), p.old.covariance()) == 0.0);
  BOOST_TEST(std::isfinite(r.summary.kl));
}

BOOST_DATA_TEST_CASE(reps, bdata::make(kBackends), backend) {
  const val::KnownRepsProblem p = val::MakeKnownRepsProblem(10, 33, {});
  StepOptions o = WithBackend(p.options, backend);
  o.solver.max_evaluations = 1;
  o.solver.polish_iterations = 0;  // no Newton polish after the backend: the solve must fail
  moeps::StepResult<Categorical> r;
  BOOST_CHECK_NO_THROW(r = RepsStep(o).Update(p.old, p.rewards));
  BOOST_TEST(!r.summary.accepted);
  BOOST_TEST(!r.summary.message.empty());
  BOOST_TEST(RelativeError(r.distribution.probabilities(), p.old.probabilities()) == 0.0);
  BOOST_TEST(!r.distribution.log_probabilities().hasNaN());
}

// With the default Newton polish a one-evaluation budget may or may not be rescued; either way the step
// returns the old distribution or the right one, never anything in between and never NaN.
BOOST_DATA_TEST_CASE(tiny_budget_with_polish, bdata::make(kBackends), backend) {
  const val::KnownMoreProblem p = val::MakeKnownMoreProblem(10, 34, ToSpec(kSpecs[3]));
  StepOptions o = WithBackend(p.options, backend);
  o.solver.max_evaluations = 1;
  const auto r = MoreStep(o).Update(p.old, p.surrogate);
  BOOST_TEST_MESSAGE(backend << ": " << r.summary.BriefReport());
  if (r.summary.accepted) {
    CheckGaussian(r.distribution, p.expected, kDistributionTolerance);
  } else {
    BOOST_TEST(!r.summary.message.empty());
    BOOST_TEST(RelativeError(r.distribution.mean(), p.old.mean()) == 0.0);
    BOOST_TEST(RelativeError(r.distribution.covariance(), p.old.covariance()) == 0.0);
  }
}

BOOST_AUTO_TEST_SUITE_END()

// ------------------------------------------------------------------------------------------ bad input

BOOST_AUTO_TEST_SUITE(bad_input)

BOOST_AUTO_TEST_CASE(step_options_fields) {
  BOOST_TEST(StepOptions().IsValid(nullptr));
  struct Case {
    const char* name;
    void (*mutate)(StepOptions*);
    std::vector<std::string> expect;
  };
  const std::vector<Case> cases = {
      {"epsilon 0", [](StepOptions* o) { o->epsilon = 0; }, {"step.epsilon = 0"}},
      {"epsilon < 0", [](StepOptions* o) { o->epsilon = -0.5; }, {"step.epsilon = -0.5"}},
      {"epsilon nan", [](StepOptions* o) { o->epsilon = kNan; }, {"step.epsilon = nan"}},
      {"epsilon inf", [](StepOptions* o) { o->epsilon = kInf; }, {"step.epsilon = inf"}},
      {"entropy bonus < 0", [](StepOptions* o) { o->entropy_bonus = -1; }, {"step.entropy_bonus = -1"}},
      {"gamma > 1",
       [](StepOptions* o) {
         o->entropy_bound.enabled = true;
         o->entropy_bound.gamma = 1.5;
       },
       {"step.entropy_bound.gamma = 1.5"}},
      {"h0 nan",
       [](StepOptions* o) {
         o->entropy_bound.enabled = true;
         o->entropy_bound.h0 = kNan;
       },
       {"step.entropy_bound.h0 = nan"}},
      {"kl_slack < 0", [](StepOptions* o) { o->kl_slack = -0.1; }, {"step.kl_slack = -0.1"}},
      {"solver max_iterations 0", [](StepOptions* o) { o->solver.max_iterations = 0; }, {"solver.max_iterations = 0"}},
      {"solver unknown key", [](StepOptions* o) { o->solver.backend_options["foo"] = "1"; }, {"'foo'"}},
  };
  for (const Case& c : cases) {
    BOOST_TEST_CONTEXT(c.name) {
      StepOptions o;
      c.mutate(&o);
      std::string why;
      BOOST_TEST(!o.IsValid(&why));
      for (const auto& part : c.expect) BOOST_TEST(why.find(part) != std::string::npos, why);
      // Every step refuses them at construction, with the same message.
      const auto names = [&](const std::invalid_argument& e) { return std::string(e.what()) == why; };
      BOOST_CHECK_EXCEPTION(MoreStep{o}, std::invalid_argument, names);
      BOOST_CHECK_EXCEPTION(ContextualMoreStep{o}, std::invalid_argument, names);
      BOOST_CHECK_EXCEPTION(RepsStep{o}, std::invalid_argument, names);
      BOOST_CHECK_EXCEPTION(moeps::SampleReps{o}, std::invalid_argument, names);
    }
  }
  // The gamma and h0 rules apply only with the bound on.
  StepOptions off;
  off.entropy_bound.gamma = 7;
  BOOST_TEST(off.IsValid(nullptr));
}

BOOST_AUTO_TEST_CASE(more_sample_update) {
  const val::KnownMoreProblem p = val::MakeKnownMoreProblem(4, 41, {});
  const int n = moeps::RecommendedSampleCount(4);
  const val::QuadraticSamples s = val::SampleQuadratic(p.old, p.surrogate, n, 42);
  const MoreStep step(p.options);
  BOOST_CHECK_EXCEPTION(step.Update(p.old, s.theta, s.rewards.head(n - 1)), std::invalid_argument,
                        (MessageHas{"rewards.size() = " + std::to_string(n - 1), std::to_string(n)}));
  BOOST_CHECK_EXCEPTION(step.Update(p.old, s.theta.leftCols(3), s.rewards), std::invalid_argument,
                        (MessageHas{"samples size", "x3"}));
  Eigen::MatrixXd bad = s.theta;
  bad(2, 1) = kNan;
  BOOST_CHECK_EXCEPTION(step.Update(p.old, bad, s.rewards), std::invalid_argument, (MessageHas{"samples(2, 1) = nan"}));
  bad = s.theta;
  bad(0, 3) = -kInf;
  BOOST_CHECK_EXCEPTION(step.Update(p.old, bad, s.rewards), std::invalid_argument,
                        (MessageHas{"samples(0, 3) = -inf"}));
  Eigen::VectorXd r = s.rewards;
  r(5) = kInf;
  BOOST_CHECK_EXCEPTION(step.Update(p.old, s.theta, r), std::invalid_argument, (MessageHas{"rewards(5, 0) = inf"}));
  r(5) = kNan;
  BOOST_CHECK_EXCEPTION(step.Update(p.old, s.theta, r), std::invalid_argument, (MessageHas{"rewards(5, 0) = nan"}));
  Eigen::VectorXd w = Eigen::VectorXd::Ones(n);
  BOOST_CHECK_EXCEPTION(step.Update(p.old, s.theta, s.rewards, w.head(3)), std::invalid_argument,
                        (MessageHas{"weights.size() = 3"}));
  w(4) = -1;
  BOOST_CHECK_EXCEPTION(step.Update(p.old, s.theta, s.rewards, w), std::invalid_argument,
                        (MessageHas{"weights(4) = -1"}));
  // Too few samples for a quadratic in 4 dimensions (15 features).
  BOOST_CHECK_EXCEPTION(step.Update(p.old, s.theta.topRows(10), s.rewards.head(10)), std::invalid_argument,
                        (MessageHas{"number of samples", "10", "15"}));
  // A surrogate of the wrong dimension.
  moeps::QuadraticModel small;
  small.A = Eigen::MatrixXd::Identity(2, 2);
  small.a = Eigen::VectorXd::Zero(2);
  BOOST_CHECK_EXCEPTION(step.Update(p.old, small), std::invalid_argument, (MessageHas{"surrogate.dim() = 2", "4"}));
  moeps::QuadraticModel nan_model = p.surrogate;
  nan_model.a(1) = kNan;
  BOOST_CHECK_EXCEPTION(step.Update(p.old, nan_model), std::invalid_argument, (MessageHas{"surrogate.a(1, 0) = nan"}));
}

BOOST_AUTO_TEST_CASE(contextual_updates) {
  const auto p = val::MakeKnownContextualMoreProblem(3, 2, 40, 43, {});
  const val::QuadraticSamples s = val::SampleContextualQuadratic(p.old, p.surrogate, p.contexts, 44);
  const ContextualMoreStep step(p.options);
  // theta rows vs contexts rows
  BOOST_CHECK_EXCEPTION(step.Update(p.old, s.contexts, s.theta.topRows(39), s.rewards), std::invalid_argument,
                        (MessageHas{"theta size", "39x3", "40x3"}));
  BOOST_CHECK_EXCEPTION(step.Update(p.old, s.contexts, s.theta, s.rewards.head(30)), std::invalid_argument,
                        (MessageHas{"rewards.size() = 30"}));
  BOOST_CHECK_EXCEPTION(step.Update(p.old, s.contexts.leftCols(1), s.theta, s.rewards), std::invalid_argument,
                        (MessageHas{"contexts size", "40x1"}));
  Eigen::MatrixXd c = s.contexts;
  c(7, 1) = kNan;
  BOOST_CHECK_EXCEPTION(step.Update(p.old, c, s.theta, s.rewards), std::invalid_argument,
                        (MessageHas{"contexts(7, 1) = nan"}));
  BOOST_CHECK_EXCEPTION(step.Update(p.old, p.surrogate, c), std::invalid_argument,
                        (MessageHas{"contexts(7, 1) = nan"}));
  Eigen::MatrixXd th = s.theta;
  th(3, 2) = kInf;
  BOOST_CHECK_EXCEPTION(step.Update(p.old, s.contexts, th, s.rewards), std::invalid_argument,
                        (MessageHas{"theta(3, 2) = inf"}));
  Eigen::VectorXd r = s.rewards;
  r(0) = kNan;
  BOOST_CHECK_EXCEPTION(step.Update(p.old, s.contexts, s.theta, r), std::invalid_argument,
                        (MessageHas{"rewards(0, 0) = nan"}));
  // The surrogate path: contexts of the wrong width, an empty batch, a surrogate of the wrong shape.
  BOOST_CHECK_EXCEPTION(step.Update(p.old, p.surrogate, Eigen::MatrixXd::Zero(5, 3)), std::invalid_argument,
                        (MessageHas{"contexts size", "5x3"}));
  BOOST_CHECK_EXCEPTION(step.Update(p.old, p.surrogate, Eigen::MatrixXd(0, 2)), std::invalid_argument,
                        (MessageHas{"contexts.rows() = 0"}));
  moeps::ContextualQuadraticModel bad = p.surrogate;
  bad.B = Eigen::MatrixXd::Zero(3, 3);
  BOOST_CHECK_EXCEPTION(step.Update(p.old, bad, p.contexts), std::invalid_argument,
                        (MessageHas{"surrogate.B size", "3x3", "3x2"}));
}

BOOST_AUTO_TEST_CASE(reps_updates) {
  const val::KnownRepsProblem p = val::MakeKnownRepsProblem(5, 45, {});
  const RepsStep step(p.options);
  BOOST_CHECK_EXCEPTION(step.Update(p.old, p.rewards.head(3)), std::invalid_argument,
                        (MessageHas{"rewards.size() = 3", "5"}));
  Eigen::VectorXd r = p.rewards;
  r(1) = kNan;
  BOOST_CHECK_EXCEPTION(step.Update(p.old, r), std::invalid_argument, (MessageHas{"rewards(1, 0) = nan"}));
  r(1) = -kInf;
  BOOST_CHECK_EXCEPTION(step.Update(p.old, r), std::invalid_argument, (MessageHas{"rewards(1, 0) = -inf"}));

  StepOptions bonus;
  bonus.entropy_bonus = 0.1;
  BOOST_CHECK_EXCEPTION(moeps::SampleReps{bonus}, std::invalid_argument, (MessageHas{"step.entropy_bonus = 0.1"}));
  StepOptions bound;
  bound.entropy_bound.enabled = true;
  BOOST_CHECK_EXCEPTION(moeps::SampleReps{bound}, std::invalid_argument, (MessageHas{"step.entropy_bound.enabled"}));
  const moeps::SampleReps reps(StepOptions{});
  BOOST_CHECK_EXCEPTION(reps.Weights(Eigen::VectorXd::Ones(1)), std::invalid_argument,
                        (MessageHas{"rewards.size() = 1"}));
  Eigen::VectorXd rr = Eigen::VectorXd::LinSpaced(6, 0, 1);
  rr(4) = kNan;
  BOOST_CHECK_EXCEPTION(reps.Weights(rr), std::invalid_argument, (MessageHas{"rewards(4, 0) = nan"}));
  const Gaussian g(Eigen::VectorXd::Zero(2), Eigen::MatrixXd::Identity(2, 2));
  BOOST_CHECK_EXCEPTION(reps.Update(g, Eigen::MatrixXd::Zero(5, 2), Eigen::VectorXd::Zero(6)), std::invalid_argument,
                        (MessageHas{"samples size", "5x2"}));
}

BOOST_AUTO_TEST_CASE(weighted_maximum_likelihood_input) {
  const Eigen::MatrixXd x = Eigen::MatrixXd::Random(6, 2);
  BOOST_CHECK_EXCEPTION(moeps::WeightedMaximumLikelihood(x, Eigen::VectorXd::Ones(5)), std::invalid_argument,
                        (MessageHas{"weights.size() = 5"}));
  BOOST_CHECK_EXCEPTION(moeps::WeightedMaximumLikelihood(x, Eigen::VectorXd::Zero(6)), std::invalid_argument,
                        (MessageHas{"weights"}));
  Eigen::VectorXd w = Eigen::VectorXd::Ones(6);
  w(2) = -0.5;
  BOOST_CHECK_EXCEPTION(moeps::WeightedMaximumLikelihood(x, w), std::invalid_argument, (MessageHas{"weights"}));
  Eigen::MatrixXd xn = x;
  xn(1, 0) = kNan;
  BOOST_CHECK_EXCEPTION(moeps::WeightedMaximumLikelihood(xn, Eigen::VectorXd::Ones(6)), std::invalid_argument,
                        (MessageHas{"samples(1, 0) = nan"}));
}

BOOST_AUTO_TEST_SUITE_END()

// ----------------------------------------------------------------------- SampleReps and weighted ML

BOOST_AUTO_TEST_SUITE(sample_reps)

BOOST_DATA_TEST_CASE(weights_meet_the_kl_bound, bdata::make(kBackends), backend) {
  moeps::Rng rng(51);
  const Gaussian old(Eigen::VectorXd::Zero(2), Eigen::MatrixXd::Identity(2, 2));
  const int n = 200;
  const Eigen::MatrixXd x = old.Sample(n, rng);
  Eigen::VectorXd target(2);
  target << 1.0, -0.5;
  const Eigen::VectorXd rewards = -(x.rowwise() - target.transpose()).rowwise().squaredNorm();
  for (const double eps : {0.05, 0.5}) {
    BOOST_TEST_CONTEXT(backend << ", epsilon " << eps) {
      StepOptions o;
      o.epsilon = eps;
      o.solver.backend = moeps::ParseSolverBackend(backend);
      const moeps::SampleReps reps(o);
      const moeps::SampleRepsWeights w = reps.Weights(rewards);
      BOOST_TEST_REQUIRE(w.summary.accepted, w.summary.BriefReport());
      BOOST_TEST_REQUIRE(w.weights.size() == n);
      BOOST_TEST((w.weights.array() >= 0).all());
      BOOST_TEST(w.weights.sum() == 1.0, tt::tolerance(1e-12));
      const double kl = (w.weights.array() * (w.weights.array() * n).log()).sum();  // KL(w || uniform)
      BOOST_TEST(RelativeError(kl, eps) <= kKlTolerance, "KL " << kl);
      BOOST_TEST(RelativeError(w.summary.kl, eps) <= kKlTolerance);
      // w_i ~ exp(R_i / eta).
      const double eta = w.summary.eta;
      BOOST_TEST_REQUIRE(eta > 0);
      for (int i = 1; i < n; i += 37)
        BOOST_TEST(std::log(w.weights(i) / w.weights(0)) == (rewards(i) - rewards(0)) / eta, tt::tolerance(1e-9));
      // The update is the weighted ML fit with those weights, and moves the mean towards the target.
      const auto r = reps.Update(old, x, rewards);
      BOOST_TEST_REQUIRE(r.summary.accepted);
      const Gaussian ml = moeps::WeightedMaximumLikelihood(x, w.weights);
      BOOST_TEST(RelativeError(r.distribution.mean(), ml.mean()) <= 1e-9);
      BOOST_TEST(RelativeError(r.distribution.covariance(), ml.covariance()) <= 1e-9);
      const double mean_reward_old = rewards.mean();
      const double mean_reward_new = w.weights.dot(rewards);
      BOOST_TEST(mean_reward_new > mean_reward_old);
    }
  }
}

BOOST_AUTO_TEST_CASE(contextual_update_is_weighted_regression) {
  moeps::Rng rng(52);
  const int n = 300;
  const LinearGaussian old(Eigen::MatrixXd::Zero(2, 1), Eigen::VectorXd::Zero(2), Eigen::MatrixXd::Identity(2, 2));
  const Eigen::MatrixXd c = rng.StandardNormal(n, 1);
  const Eigen::MatrixXd theta = old.Sample(c, rng);
  const Eigen::VectorXd rewards = -(theta.col(0) - c.col(0)).array().square().matrix() - theta.col(1).cwiseAbs2();
  const moeps::SampleReps reps(StepOptions{});
  const auto r = reps.Update(old, c, theta, rewards);
  BOOST_TEST_REQUIRE(r.summary.accepted);
  const moeps::SampleRepsWeights w = reps.Weights(rewards);
  const LinearGaussian ml = moeps::WeightedMaximumLikelihood(c, theta, w.weights);
  BOOST_TEST(RelativeError(r.distribution.gain(), ml.gain()) <= 1e-9);
  BOOST_TEST(RelativeError(r.distribution.offset(), ml.offset()) <= 1e-9);
  BOOST_TEST(r.distribution.gain()(0, 0) > 0.0);  // the reward wants theta_0 = c
}

BOOST_AUTO_TEST_CASE(weighted_ml_matches_hand_formulas) {
  moeps::Rng rng(53);
  const Eigen::MatrixXd x = rng.StandardNormal(50, 3);
  Eigen::VectorXd w(50);
  for (int i = 0; i < 50; ++i) w(i) = rng.Uniform();
  const Gaussian g = moeps::WeightedMaximumLikelihood(x, w, 0.0);
  const Eigen::VectorXd wn = w / w.sum();
  Eigen::VectorXd mean = Eigen::VectorXd::Zero(3);
  for (int i = 0; i < 50; ++i) mean += wn(i) * x.row(i).transpose();
  Eigen::MatrixXd cov = Eigen::MatrixXd::Zero(3, 3);
  for (int i = 0; i < 50; ++i) {
    const Eigen::VectorXd dlt = x.row(i).transpose() - mean;
    cov += wn(i) * dlt * dlt.transpose();
  }
  BOOST_TEST(RelativeError(g.mean(), mean) <= 1e-13);
  BOOST_TEST(RelativeError(g.covariance(), cov) <= 1e-13);
  // Scaling the weights changes nothing; the floor is added to the diagonal.
  const Gaussian g2 = moeps::WeightedMaximumLikelihood(x, 7.0 * w, 0.0);
  BOOST_TEST(RelativeError(g2.covariance(), cov) <= 1e-13);
  const Gaussian g3 = moeps::WeightedMaximumLikelihood(x, w, 0.25);
  BOOST_TEST(RelativeError(g3.covariance(), Eigen::MatrixXd(cov + 0.25 * Eigen::MatrixXd::Identity(3, 3))) <= 1e-13);
}

BOOST_AUTO_TEST_CASE(weighted_ml_recovers_a_known_gaussian) {
  Eigen::MatrixXd S(3, 3);
  S << 1.5, 0.4, -0.2,  //
      0.4, 0.8, 0.1,    //
      -0.2, 0.1, 0.6;
  Eigen::VectorXd mu(3);
  mu << 1.0, -2.0, 0.5;
  const Gaussian truth(mu, S);
  moeps::Rng rng(54);
  const int n = 100000;
  const Eigen::MatrixXd x = truth.Sample(n, rng);
  const Gaussian g = moeps::WeightedMaximumLikelihood(x, Eigen::VectorXd::Ones(n));
  for (int i = 0; i < 3; ++i) {
    BOOST_TEST(std::abs(g.mean()(i) - mu(i)) <= 5.0 * std::sqrt(S(i, i) / n));
    for (int j = 0; j < 3; ++j)
      BOOST_TEST(std::abs(g.covariance()(i, j) - S(i, j)) <=
                 5.0 * std::sqrt((S(i, i) * S(j, j) + S(i, j) * S(i, j)) / n) + 1e-10);
  }
}

BOOST_AUTO_TEST_CASE(contextual_weighted_ml_recovers_gain_and_offset) {
  moeps::Rng rng(55);
  Eigen::MatrixXd K(2, 3);
  K << 1.0, -0.5, 0.25,  //
      0.3, 0.0, -1.2;
  Eigen::VectorXd k(2);
  k << 0.7, -0.1;
  const int n = 40;
  const Eigen::MatrixXd c = rng.StandardNormal(n, 3);
  Eigen::VectorXd w(n);
  for (int i = 0; i < n; ++i) w(i) = 0.1 + rng.Uniform();
  // Noise-free: theta = K c + k exactly, so any positive weighting recovers K and k.
  const Eigen::MatrixXd theta = (c * K.transpose()).rowwise() + k.transpose();
  const LinearGaussian lg = moeps::WeightedMaximumLikelihood(c, theta, w, 0.0, 1e-10);
  BOOST_TEST(RelativeError(lg.gain(), K) <= 1e-9);
  BOOST_TEST(RelativeError(lg.offset(), k) <= 1e-9);
  BOOST_TEST(lg.covariance().maxCoeff() <= 1e-9);  // only the floor is left
  // With noise: the residual covariance is recovered statistically.
  const int big = 50000;
  const Eigen::MatrixXd cb = rng.StandardNormal(big, 3);
  const LinearGaussian truth(K, k, 0.5 * Eigen::MatrixXd::Identity(2, 2));
  const Eigen::MatrixXd tb = truth.Sample(cb, rng);
  const LinearGaussian fit = moeps::WeightedMaximumLikelihood(cb, tb, Eigen::VectorXd::Ones(big));
  BOOST_TEST(RelativeError(fit.gain(), K) <= 0.01);
  BOOST_TEST(std::abs(fit.covariance()(0, 0) - 0.5) <= 5.0 * std::sqrt(2 * 0.25 / big));
  BOOST_TEST(std::abs(fit.covariance()(0, 1)) <= 5.0 * std::sqrt(0.25 / big));
}

BOOST_AUTO_TEST_SUITE_END()

BOOST_AUTO_TEST_CASE(entropy_minimum_formula) {
  moeps::EntropyBoundOptions b;
  BOOST_TEST(std::isinf(moeps::EntropyMinimum(b, 3.0)));
  b.enabled = true;
  b.gamma = 0.99;
  b.h0 = -75;
  BOOST_TEST(moeps::EntropyMinimum(b, 3.0) == 0.99 * (3.0 + 75) - 75, tt::tolerance(1e-14));
}
