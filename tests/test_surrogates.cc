// Quadratic surrogate fitting: QuadraticRidge (closed form) and, when built, CeresQuadratic; the whitening
// wrappers FitGaussianSurrogate / FitContextualSurrogate; the feature layout.
#define BOOST_TEST_MODULE surrogates
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Eigenvalues>

#include "moeps/models/gaussian.h"
#include "moeps/models/linear_gaussian.h"
#include "moeps/models/random.h"
#include "moeps/objectives/more_step.h"
#include "moeps/objectives/surrogate.h"
#include "moeps/objectives/surrogate_ceres.h"
#include "moeps/objectives/surrogate_ridge.h"
#include "moeps/validation/known_problems.h"
#include "moeps_config/config.h"
#include "test_util.h"

namespace tt = boost::test_tools;
namespace val = moeps::validation;
using moeps::ContextualQuadraticModel;
using moeps::Gaussian;
using moeps::LinearGaussian;
using moeps::QuadraticFit;
using moeps::QuadraticModel;
using moeps::QuadraticRidge;
using moeps::Rng;
using moeps_test::MessageHas;
using moeps_test::RelativeError;

namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kRecovery = 1e-6;  // relative error asked of an exact recovery

Eigen::MatrixXd Symmetric(int d, Rng& rng) {
  const Eigen::MatrixXd m = rng.StandardNormal(d, d);
  return 0.5 * (m + m.transpose());
}

// A random quadratic; `concave` makes A positive definite (eigenvalues in [0.5, 2]).
QuadraticModel RandomQuadratic(int d, Rng& rng, bool concave) {
  QuadraticModel q;
  q.A = concave ? val::RandomSpd(d, 0.5, 2.0, rng) : Symmetric(d, rng);
  q.a = rng.StandardNormal(d, 1);
  q.a0 = 1.3;
  return q;
}

void CheckModel(const QuadraticModel& got, const QuadraticModel& want, double tol) {
  BOOST_TEST(RelativeError(got.A, want.A) <= tol);
  BOOST_TEST(RelativeError(got.a, want.a) <= tol);
  BOOST_TEST(RelativeError(got.a0, want.a0) <= tol, "a0 " << got.a0 << " vs " << want.a0);
}

double MinEigenvalue(const Eigen::MatrixXd& a) {
  return Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(a, Eigen::EigenvaluesOnly).eigenvalues().minCoeff();
}

Gaussian SomeGaussian(int d, Rng& rng) {
  return Gaussian(2.0 * rng.StandardNormal(d, 1), val::RandomSpd(d, 0.2, 3.0, rng));
}

// Weighted R^2 of `model` on (z, y, w), computed here.
double RSquared(const QuadraticModel& model, const Eigen::MatrixXd& z, const Eigen::VectorXd& y,
                const Eigen::VectorXd& w) {
  const double ybar = y.dot(w) / w.sum();
  const Eigen::VectorXd r = model.Evaluate(z) - y;
  return 1.0 - r.cwiseAbs2().dot(w) / (y.array() - ybar).square().matrix().dot(w);
}

}  // namespace

// ------------------------------------------------------------------------------------- features, models

BOOST_AUTO_TEST_SUITE(layout)

BOOST_AUTO_TEST_CASE(feature_counts) {
  BOOST_TEST(moeps::QuadraticFeatureCount(1) == 3);
  BOOST_TEST(moeps::QuadraticFeatureCount(5) == 21);
  BOOST_TEST(moeps::QuadraticFeatureCount(12) == 91);
  BOOST_TEST(moeps::RecommendedSampleCount(5) == 31);
  BOOST_TEST(moeps::RecommendedSampleCount(12) == 136);  // the planar reacher's buffer (d = 10, m = 2)
  BOOST_TEST(moeps::RecommendedSampleCount(26) == 567);  // table tennis (d = 22, m = 4)
}

BOOST_AUTO_TEST_CASE(features_and_coefficients) {
  Eigen::MatrixXd z(2, 2);
  z << 2.0, 3.0,  //
      -1.0, 0.5;
  Eigen::MatrixXd f;
  moeps::QuadraticFeatures(z, &f);
  BOOST_TEST_REQUIRE(f.rows() == 5);
  BOOST_TEST_REQUIRE(f.cols() == 2);
  const double expected0[] = {4.0, 6.0, 9.0, 2.0, 3.0};
  const double expected1[] = {1.0, -0.5, 0.25, -1.0, 0.5};
  for (int i = 0; i < 5; ++i) {
    BOOST_TEST(f(i, 0) == expected0[i]);
    BOOST_TEST(f(i, 1) == expected1[i]);
  }
  Eigen::VectorXd beta(5);
  beta << 0.5, -0.7, 1.5, 2.0, -3.0;  // z1^2, z1 z2, z2^2, z1, z2
  const QuadraticModel m = moeps::ModelFromCoefficients(2, beta, 0.25);
  BOOST_TEST(m.A(0, 0) == -1.0);
  BOOST_TEST(m.A(0, 1) == 0.7);
  BOOST_TEST(m.A(1, 0) == 0.7);
  BOOST_TEST(m.A(1, 1) == -3.0);
  BOOST_TEST(m.a(0) == 2.0);
  BOOST_TEST(m.a(1) == -3.0);
  BOOST_TEST(m.a0 == 0.25);
  // The model evaluates to the same number as the features times the coefficients.
  const Eigen::VectorXd v = m.Evaluate(z);
  for (int s = 0; s < 2; ++s) BOOST_TEST(v(s) == f.col(s).dot(beta) + 0.25, tt::tolerance(1e-14));
}

BOOST_AUTO_TEST_CASE(model_evaluation_by_hand) {
  QuadraticModel q;
  q.A.resize(2, 2);
  q.A << 2.0, 0.5, 0.5, 1.0;
  q.a.resize(2);
  q.a << 1.0, -1.0;
  q.a0 = 3.0;
  Eigen::MatrixXd x(1, 2);
  x << 1.0, 2.0;
  // -1/2 (2 + 2 * 0.5 * 2 + 4) + (1 - 2) + 3 = -4 - 1 + 3
  BOOST_TEST(q.Evaluate(x)(0) == -2.0, tt::tolerance(1e-15));

  ContextualQuadraticModel c;
  c.A = q.A;
  c.B.resize(2, 1);
  c.B << 1.0, 2.0;
  c.a = q.a;
  c.F = Eigen::MatrixXd::Constant(1, 1, 4.0);
  c.f = Eigen::VectorXd::Constant(1, 0.5);
  c.f0 = 3.0;
  Eigen::MatrixXd ctx(1, 1);
  ctx << 2.0;
  // -4 + theta^T (B c + a) = (1, 2) . (3, 3) = 9; -1/2 * 4 * 4 + 0.5 * 2 + 3 = -4
  BOOST_TEST(c.Evaluate(ctx, x)(0) == -4.0 + 9.0 - 4.0, tt::tolerance(1e-15));
  BOOST_CHECK_EXCEPTION(c.Evaluate(Eigen::MatrixXd::Zero(2, 1), x), std::invalid_argument, (MessageHas{"theta size"}));
}

BOOST_AUTO_TEST_SUITE_END()

// ---------------------------------------------------------------------------------------- ridge fitter

BOOST_AUTO_TEST_SUITE(ridge)

BOOST_AUTO_TEST_CASE(recovers_a_quadratic_in_whitened_coordinates) {
  Rng rng(1);
  for (const int d : {5, 12}) {
    for (const bool concave : {true, false}) {
      BOOST_TEST_CONTEXT("D = " << d << (concave ? ", concave" : ", indefinite")) {
        const QuadraticModel truth = RandomQuadratic(d, rng, concave);
        const int n = moeps::RecommendedSampleCount(d);
        const Eigen::MatrixXd z = rng.StandardNormal(n, d);
        const Eigen::VectorXd y = truth.Evaluate(z);
        const QuadraticFit fit = QuadraticRidge().Fit(z, y, Eigen::VectorXd());
        CheckModel(fit.model, truth, kRecovery);
        BOOST_TEST(fit.diagnostics.fitter == "ridge");
        BOOST_TEST(fit.diagnostics.num_samples == n);
        BOOST_TEST(fit.diagnostics.num_features == moeps::QuadraticFeatureCount(d));
        BOOST_TEST(fit.diagnostics.r_squared == 1.0, tt::tolerance(1e-9));
        const double ybar = y.mean();
        BOOST_TEST(fit.diagnostics.target_std == std::sqrt((y.array() - ybar).square().mean()), tt::tolerance(1e-12));
        BOOST_TEST(fit.diagnostics.solver_iterations == 0);
      }
    }
  }
}

BOOST_AUTO_TEST_CASE(the_minimum_sample_count_is_enough) {
  Rng rng(2);
  const int d = 5;
  const QuadraticModel truth = RandomQuadratic(d, rng, false);
  const int n = moeps::QuadraticFeatureCount(d);
  const Eigen::MatrixXd z = rng.StandardNormal(n, d);
  const QuadraticFit fit = QuadraticRidge().Fit(z, truth.Evaluate(z), Eigen::VectorXd());
  CheckModel(fit.model, truth, kRecovery);
}

BOOST_AUTO_TEST_CASE(recovers_a_quadratic_in_original_coordinates) {
  Rng rng(3);
  for (const int d : {5, 12}) {
    for (const bool concave : {true, false}) {
      BOOST_TEST_CONTEXT("D = " << d << (concave ? ", concave" : ", indefinite")) {
        const Gaussian old = SomeGaussian(d, rng);
        const QuadraticModel truth = RandomQuadratic(d, rng, concave);
        const Eigen::MatrixXd x = old.Sample(moeps::RecommendedSampleCount(d), rng);
        const QuadraticFit fit = moeps::FitGaussianSurrogate(QuadraticRidge(), old, x, truth.Evaluate(x));
        CheckModel(fit.model, truth, kRecovery);
        BOOST_TEST(fit.diagnostics.concave == concave);
        BOOST_TEST(fit.diagnostics.r_squared == 1.0, tt::tolerance(1e-9));
      }
    }
  }
}

BOOST_AUTO_TEST_CASE(recovers_a_contextual_quadratic) {
  Rng rng(4);
  struct Size {
    int d, m;
  };
  for (const Size s : {Size{4, 2}, Size{10, 2}, Size{6, 4}}) {
    BOOST_TEST_CONTEXT("d = " << s.d << ", m = " << s.m) {
      const LinearGaussian old(0.5 * rng.StandardNormal(s.d, s.m), rng.StandardNormal(s.d, 1),
                               val::RandomSpd(s.d, 0.3, 2.0, rng));
      ContextualQuadraticModel truth;
      truth.A = val::RandomSpd(s.d, 0.5, 2.0, rng);
      truth.B = rng.StandardNormal(s.d, s.m);
      truth.a = rng.StandardNormal(s.d, 1);
      truth.F = Symmetric(s.m, rng);
      truth.f = rng.StandardNormal(s.m, 1);
      truth.f0 = -0.8;
      const int n = moeps::RecommendedSampleCount(s.d + s.m);
      const Eigen::MatrixXd c = (1.5 * rng.StandardNormal(n, s.m)).array() + 2.0;
      const Eigen::MatrixXd theta = old.Sample(c, rng);
      const auto fit = moeps::FitContextualSurrogate(QuadraticRidge(), old, c, theta, truth.Evaluate(c, theta));
      BOOST_TEST(RelativeError(fit.model.A, truth.A) <= kRecovery);
      BOOST_TEST(RelativeError(fit.model.B, truth.B) <= kRecovery);
      BOOST_TEST(RelativeError(fit.model.a, truth.a) <= kRecovery);
      BOOST_TEST(RelativeError(fit.model.F, truth.F) <= kRecovery);
      BOOST_TEST(RelativeError(fit.model.f, truth.f) <= kRecovery);
      BOOST_TEST(RelativeError(fit.model.f0, truth.f0) <= kRecovery, "f0 " << fit.model.f0);
      BOOST_TEST(fit.diagnostics.concave);
      BOOST_TEST(fit.diagnostics.num_samples == n);
      BOOST_TEST(fit.diagnostics.num_features == moeps::QuadraticFeatureCount(s.d + s.m));
      BOOST_TEST(fit.diagnostics.r_squared == 1.0, tt::tolerance(1e-9));
    }
  }
}

BOOST_AUTO_TEST_CASE(zero_weight_outliers_change_nothing) {
  Rng rng(5);
  const int d = 5, n = moeps::RecommendedSampleCount(d), outliers = 10;
  const QuadraticModel truth = RandomQuadratic(d, rng, true);
  Eigen::MatrixXd z = rng.StandardNormal(n + outliers, d);
  Eigen::VectorXd y = truth.Evaluate(z);
  y.tail(outliers).setConstant(-30.0);
  Eigen::VectorXd w = Eigen::VectorXd::Ones(n + outliers);
  w.tail(outliers).setZero();
  const QuadraticFit weighted = QuadraticRidge().Fit(z, y, w);
  CheckModel(weighted.model, truth, kRecovery);
  BOOST_TEST(weighted.diagnostics.r_squared == 1.0, tt::tolerance(1e-9));
  // The same outliers with weight one do move the fit (the weights are what made the difference).
  const QuadraticFit unweighted = QuadraticRidge().Fit(z, y, Eigen::VectorXd());
  BOOST_TEST(RelativeError(unweighted.model.A, truth.A) > 0.05);
  BOOST_TEST(unweighted.diagnostics.r_squared < 0.99);
  // Positive non-uniform weights on exact data still recover it exactly.
  Eigen::VectorXd pw(n);
  for (int i = 0; i < n; ++i) pw(i) = 0.1 + 3.0 * rng.Uniform();
  CheckModel(QuadraticRidge().Fit(z.topRows(n), y.head(n), pw).model, truth, kRecovery);
}

BOOST_AUTO_TEST_CASE(integer_weights_equal_repeated_samples) {
  Rng rng(6);
  const int d = 3, n = 40;
  const QuadraticModel truth = RandomQuadratic(d, rng, true);
  const Eigen::MatrixXd z = rng.StandardNormal(n, d);
  const Eigen::VectorXd y = truth.Evaluate(z) + 0.3 * rng.StandardNormal(n, 1);  // noisy: weights matter
  Eigen::VectorXd w(n);
  int total = 0;
  for (int i = 0; i < n; ++i) total += static_cast<int>(w(i) = 1 + static_cast<int>(rng.UniformInt(3)));
  Eigen::MatrixXd zr(total, d);
  Eigen::VectorXd yr(total);
  for (int i = 0, r = 0; i < n; ++i)
    for (int k = 0; k < static_cast<int>(w(i)); ++k, ++r) {
      zr.row(r) = z.row(i);
      yr(r) = y(i);
    }
  const QuadraticFit a = QuadraticRidge().Fit(z, y, w);
  const QuadraticFit b = QuadraticRidge().Fit(zr, yr, Eigen::VectorXd());
  CheckModel(a.model, b.model, 1e-8);
  BOOST_TEST(a.diagnostics.r_squared == b.diagnostics.r_squared, tt::tolerance(1e-8));
  // And the weighted fit differs from the unweighted one on noisy data.
  BOOST_TEST(RelativeError(QuadraticRidge().Fit(z, y, Eigen::VectorXd()).model.A, a.model.A) > 1e-4);
}

BOOST_AUTO_TEST_CASE(r_squared_with_and_without_noise) {
  Rng rng(7);
  const int d = 4, n = 200;
  const QuadraticModel truth = RandomQuadratic(d, rng, true);
  const Eigen::MatrixXd z = rng.StandardNormal(n, d);
  const Eigen::VectorXd clean = truth.Evaluate(z);
  BOOST_TEST(QuadraticRidge().Fit(z, clean, Eigen::VectorXd()).diagnostics.r_squared == 1.0, tt::tolerance(1e-10));
  const double sd = std::sqrt((clean.array() - clean.mean()).square().mean());
  const Eigen::VectorXd noisy = clean + 0.3 * sd * rng.StandardNormal(n, 1);
  Eigen::VectorXd w(n);
  for (int i = 0; i < n; ++i) w(i) = 0.5 + rng.Uniform();
  const QuadraticFit fit = QuadraticRidge().Fit(z, noisy, w);
  BOOST_TEST(fit.diagnostics.r_squared < 0.99);
  BOOST_TEST(fit.diagnostics.r_squared > 0.7);
  // The reported R^2 is the weighted R^2 of the returned model.
  BOOST_TEST(fit.diagnostics.r_squared == RSquared(fit.model, z, noisy, w), tt::tolerance(1e-9));
  const double ybar = noisy.dot(w) / w.sum();
  BOOST_TEST(fit.diagnostics.target_std == std::sqrt((noisy.array() - ybar).square().matrix().dot(w) / w.sum()),
             tt::tolerance(1e-12));
}

BOOST_AUTO_TEST_CASE(ridge_option_is_used) {
  Rng rng(8);
  const int d = 4, n = moeps::RecommendedSampleCount(d);
  const QuadraticModel truth = RandomQuadratic(d, rng, true);
  const Eigen::MatrixXd z = rng.StandardNormal(n, d);
  moeps::QuadraticRidgeOptions o;
  o.ridge = 100.0;
  const QuadraticFit shrunk = QuadraticRidge(o).Fit(z, truth.Evaluate(z), Eigen::VectorXd());
  BOOST_TEST(shrunk.model.A.norm() < 0.1 * truth.A.norm());
  BOOST_TEST(shrunk.diagnostics.r_squared < 0.5);
  // Constant targets: the constant model.
  const QuadraticFit flat = QuadraticRidge().Fit(z, Eigen::VectorXd::Constant(n, 5.0), Eigen::VectorXd());
  BOOST_CHECK_SMALL(flat.model.A.norm(), 1e-12);
  BOOST_CHECK_SMALL(flat.model.a.norm(), 1e-12);
  BOOST_TEST(flat.model.a0 == 5.0, tt::tolerance(1e-12));
}

BOOST_AUTO_TEST_CASE(bad_input_names_the_field) {
  Rng rng(9);
  const int d = 5;
  const int need = moeps::QuadraticFeatureCount(d);  // 21
  const Eigen::MatrixXd z = rng.StandardNormal(31, d);
  const Eigen::VectorXd y = rng.StandardNormal(31, 1);
  const QuadraticRidge ridge;
  BOOST_CHECK_EXCEPTION(ridge.Fit(z.topRows(need - 1), y.head(need - 1), Eigen::VectorXd()), std::invalid_argument,
                        (MessageHas{"number of samples with positive weight = 20", "at least 21"}));
  Eigen::VectorXd w = Eigen::VectorXd::Ones(31);
  w.head(11).setZero();  // 20 left with positive weight
  BOOST_CHECK_EXCEPTION(ridge.Fit(z, y, w), std::invalid_argument,
                        (MessageHas{"number of samples with positive weight = 20", "21"}));
  BOOST_CHECK_EXCEPTION(ridge.Fit(z, y.head(30), Eigen::VectorXd()), std::invalid_argument,
                        (MessageHas{"rewards.size() = 30", "31"}));
  BOOST_CHECK_EXCEPTION(ridge.Fit(z, y, Eigen::VectorXd::Ones(7)), std::invalid_argument,
                        (MessageHas{"weights.size() = 7"}));
  Eigen::VectorXd neg = Eigen::VectorXd::Ones(31);
  neg(3) = -1.0;
  BOOST_CHECK_EXCEPTION(ridge.Fit(z, y, neg), std::invalid_argument, (MessageHas{"weights(3) = -1"}));
  neg(3) = kInf;
  BOOST_CHECK_EXCEPTION(ridge.Fit(z, y, neg), std::invalid_argument, (MessageHas{"weights(3, 0) = inf"}));
  Eigen::MatrixXd zn = z;
  zn(2, 4) = kNan;
  BOOST_CHECK_EXCEPTION(ridge.Fit(zn, y, Eigen::VectorXd()), std::invalid_argument,
                        (MessageHas{"samples(2, 4) = nan"}));
  Eigen::VectorXd yn = y;
  yn(6) = -kInf;
  BOOST_CHECK_EXCEPTION(ridge.Fit(z, yn, Eigen::VectorXd()), std::invalid_argument,
                        (MessageHas{"rewards(6, 0) = -inf"}));
  BOOST_CHECK_EXCEPTION(ridge.Fit(Eigen::MatrixXd(31, 0), y, Eigen::VectorXd()), std::invalid_argument,
                        (MessageHas{"samples.cols() = 0"}));
  moeps::QuadraticRidgeOptions o;
  o.ridge = -1;
  BOOST_CHECK_EXCEPTION(QuadraticRidge{o}, std::invalid_argument, (MessageHas{"surrogate.ridge = -1"}));
  o.ridge = kNan;
  BOOST_CHECK_EXCEPTION(QuadraticRidge{o}, std::invalid_argument, (MessageHas{"surrogate.ridge = nan"}));
  // The whitening wrappers check their sizes too.
  const Gaussian old = SomeGaussian(d, rng);
  BOOST_CHECK_EXCEPTION(moeps::FitGaussianSurrogate(ridge, old, z.leftCols(4), y), std::invalid_argument,
                        (MessageHas{"samples size", "31x4"}));
  BOOST_CHECK_EXCEPTION(moeps::FitGaussianSurrogate(ridge, old, z.topRows(10), y.head(10)), std::invalid_argument,
                        (MessageHas{"number of samples with positive weight = 10"}));
  const LinearGaussian lg(Eigen::MatrixXd::Zero(3, 2), Eigen::VectorXd::Zero(3), Eigen::MatrixXd::Identity(3, 3));
  BOOST_CHECK_EXCEPTION(moeps::FitContextualSurrogate(ridge, lg, z.leftCols(2), z.leftCols(2), y),
                        std::invalid_argument, (MessageHas{"theta size"}));
  BOOST_CHECK_EXCEPTION(moeps::FitContextualSurrogate(ridge, lg, z.leftCols(2), z.leftCols(3), y.head(20)),
                        std::invalid_argument, (MessageHas{"rewards.size() = 20"}));
}

BOOST_AUTO_TEST_SUITE_END()

// ---------------------------------------------------------------------------------------- Ceres fitter

#if MOEPS_HAVE_CERES

BOOST_AUTO_TEST_SUITE(ceres)

using moeps::CeresQuadratic;
using moeps::CeresQuadraticOptions;
using Loss = CeresQuadraticOptions::Loss;
using LinearSolver = CeresQuadraticOptions::LinearSolver;

const LinearSolver kLinearSolvers[] = {LinearSolver::kDenseQr, LinearSolver::kDenseNormalCholesky,
                                       LinearSolver::kSparseNormalCholesky, LinearSolver::kCgnr};

BOOST_AUTO_TEST_CASE(options_and_names) {
  BOOST_TEST(CeresQuadraticOptions().IsValid(nullptr));
  for (Loss l : {Loss::kSquared, Loss::kHuber, Loss::kCauchy, Loss::kSoftLOne})
    BOOST_TEST((moeps::ParseCeresLoss(moeps::ToString(l)) == l));
  for (LinearSolver s : kLinearSolvers) BOOST_TEST((moeps::ParseCeresLinearSolver(moeps::ToString(s)) == s));
  BOOST_CHECK_EXCEPTION(moeps::ParseCeresLoss("tukey"), std::invalid_argument,
                        (MessageHas{"surrogate.ceres.loss", "tukey"}));
  BOOST_CHECK_EXCEPTION(moeps::ParseCeresLinearSolver("schur"), std::invalid_argument,
                        (MessageHas{"surrogate.ceres.linear_solver", "schur"}));
  struct Case {
    const char* name;
    void (*mutate)(CeresQuadraticOptions*);
    const char* expect;
  };
  const Case cases[] = {
      {"loss_scale 0", [](CeresQuadraticOptions* o) { o->loss_scale = 0; }, "surrogate.ceres.loss_scale = 0"},
      {"ridge < 0", [](CeresQuadraticOptions* o) { o->ridge = -1; }, "surrogate.ceres.ridge = -1"},
      {"max_iterations 0", [](CeresQuadraticOptions* o) { o->max_iterations = 0; },
       "surrogate.ceres.max_iterations = 0"},
      {"function_tolerance nan", [](CeresQuadraticOptions* o) { o->function_tolerance = kNan; },
       "surrogate.ceres.function_tolerance = nan"},
      {"num_threads 0", [](CeresQuadraticOptions* o) { o->num_threads = 0; }, "surrogate.ceres.num_threads = 0"},
  };
  for (const Case& c : cases) {
    BOOST_TEST_CONTEXT(c.name) {
      CeresQuadraticOptions o;
      c.mutate(&o);
      std::string why;
      BOOST_TEST(!o.IsValid(&why));
      BOOST_TEST(why.find(c.expect) != std::string::npos, why);
      BOOST_CHECK_EXCEPTION(CeresQuadratic{o}, std::invalid_argument, (MessageHas{c.expect}));
    }
  }
}

BOOST_AUTO_TEST_CASE(recovers_a_quadratic_with_every_linear_solver) {
  for (const LinearSolver s : kLinearSolvers) {
    Rng rng(11);
    for (const int d : {5, 12}) {
      BOOST_TEST_CONTEXT(moeps::ToString(s) << ", D = " << d) {
        const QuadraticModel truth = RandomQuadratic(d, rng, false);
        const int n = moeps::RecommendedSampleCount(d);
        const Eigen::MatrixXd z = rng.StandardNormal(n, d);
        CeresQuadraticOptions o;
        o.linear_solver = s;
        const QuadraticFit fit = CeresQuadratic(o).Fit(z, truth.Evaluate(z), Eigen::VectorXd());
        CheckModel(fit.model, truth, kRecovery);
        BOOST_TEST(fit.diagnostics.fitter == "ceres");
        BOOST_TEST(fit.diagnostics.num_features == moeps::QuadraticFeatureCount(d));
        BOOST_TEST(fit.diagnostics.r_squared == 1.0, tt::tolerance(1e-9));
        BOOST_TEST(!fit.diagnostics.message.empty());
        BOOST_TEST(fit.diagnostics.message.find("not converged") == std::string::npos, fit.diagnostics.message);
      }
    }
  }
}

BOOST_AUTO_TEST_CASE(agrees_with_ridge) {
  Rng rng(12);
  const int d = 6;
  const Gaussian old = SomeGaussian(d, rng);
  const QuadraticModel truth = RandomQuadratic(d, rng, false);
  const int n = moeps::RecommendedSampleCount(d);
  const Eigen::MatrixXd x = old.Sample(n, rng);
  const Eigen::VectorXd clean = truth.Evaluate(x);
  const CeresQuadratic ceres;
  // Clean data, original coordinates.
  const QuadraticFit c = moeps::FitGaussianSurrogate(ceres, old, x, clean);
  const QuadraticFit r = moeps::FitGaussianSurrogate(QuadraticRidge(), old, x, clean);
  CheckModel(c.model, r.model, 1e-6);
  CheckModel(c.model, truth, kRecovery);
  // Noisy, weighted data: the squared loss is the ridge's weighted least squares exactly.
  const double sd = std::sqrt((clean.array() - clean.mean()).square().mean());
  const Eigen::VectorXd noisy = clean + 0.2 * sd * rng.StandardNormal(n, 1);
  Eigen::VectorXd w(n);
  for (int i = 0; i < n; ++i) w(i) = 0.2 + rng.Uniform();
  const QuadraticFit cn = moeps::FitGaussianSurrogate(ceres, old, x, noisy, w);
  const QuadraticFit rn = moeps::FitGaussianSurrogate(QuadraticRidge(), old, x, noisy, w);
  CheckModel(cn.model, rn.model, 1e-6);
  BOOST_TEST(cn.diagnostics.r_squared == rn.diagnostics.r_squared, tt::tolerance(1e-6));
  BOOST_TEST(cn.diagnostics.r_squared < 0.999);
  // Contextual wrapper with Ceres.
  const LinearGaussian lg(0.5 * rng.StandardNormal(3, 2), rng.StandardNormal(3, 1), val::RandomSpd(3, 0.5, 1.5, rng));
  ContextualQuadraticModel ct;
  ct.A = val::RandomSpd(3, 0.5, 2.0, rng);
  ct.B = rng.StandardNormal(3, 2);
  ct.a = rng.StandardNormal(3, 1);
  ct.F = Eigen::MatrixXd::Identity(2, 2);
  ct.f = rng.StandardNormal(2, 1);
  ct.f0 = 0.4;
  const int nc = moeps::RecommendedSampleCount(5);
  const Eigen::MatrixXd cc = rng.StandardNormal(nc, 2);
  const Eigen::MatrixXd th = lg.Sample(cc, rng);
  const auto cf = moeps::FitContextualSurrogate(ceres, lg, cc, th, ct.Evaluate(cc, th));
  BOOST_TEST(RelativeError(cf.model.A, ct.A) <= kRecovery);
  BOOST_TEST(RelativeError(cf.model.B, ct.B) <= kRecovery);
  BOOST_TEST(RelativeError(cf.model.a, ct.a) <= kRecovery);
  BOOST_TEST(RelativeError(cf.model.F, ct.F) <= kRecovery);
  BOOST_TEST(RelativeError(cf.model.f, ct.f) <= kRecovery);
  BOOST_TEST(RelativeError(cf.model.f0, ct.f0) <= kRecovery);
}

BOOST_AUTO_TEST_CASE(zero_weight_outliers_change_nothing) {
  Rng rng(13);
  const int d = 5, n = moeps::RecommendedSampleCount(d), outliers = 10;
  const QuadraticModel truth = RandomQuadratic(d, rng, true);
  const Eigen::MatrixXd z = rng.StandardNormal(n + outliers, d);
  Eigen::VectorXd y = truth.Evaluate(z);
  y.tail(outliers).setConstant(-30.0);
  Eigen::VectorXd w = Eigen::VectorXd::Ones(n + outliers);
  w.tail(outliers).setZero();
  for (const Loss l : {Loss::kSquared, Loss::kHuber}) {
    BOOST_TEST_CONTEXT(moeps::ToString(l)) {
      CeresQuadraticOptions o;
      o.loss = l;
      CheckModel(CeresQuadratic(o).Fit(z, y, w).model, truth, kRecovery);
    }
  }
}

BOOST_AUTO_TEST_CASE(concave_option_gives_a_positive_definite_A) {
  Rng rng(14);
  const int d = 5, n = moeps::RecommendedSampleCount(d);
  CeresQuadraticOptions o;
  o.concave = true;
  const CeresQuadratic concave(o);
  // From a concave quadratic: the exact model, which is concave.
  const QuadraticModel truth = RandomQuadratic(d, rng, true);
  const Eigen::MatrixXd z = rng.StandardNormal(n, d);
  const QuadraticFit fit = concave.Fit(z, truth.Evaluate(z), Eigen::VectorXd());
  CheckModel(fit.model, truth, kRecovery);
  BOOST_TEST(fit.diagnostics.concave);
  BOOST_TEST(MinEigenvalue(fit.model.A) > 0.0);
  // From an indefinite quadratic: still positive definite (by construction), and worse than the free fit.
  QuadraticModel saddle = RandomQuadratic(d, rng, true);
  saddle.A(0, 0) = -3.0;
  BOOST_TEST_REQUIRE(MinEigenvalue(saddle.A) < 0.0);
  const Eigen::VectorXd ys = saddle.Evaluate(z);
  const QuadraticFit cs = concave.Fit(z, ys, Eigen::VectorXd());
  BOOST_TEST(cs.diagnostics.concave);
  BOOST_TEST(MinEigenvalue(cs.model.A) > 0.0, "min eigenvalue " << MinEigenvalue(cs.model.A));
  BOOST_TEST(cs.diagnostics.r_squared < 1.0 - 1e-6);
  BOOST_TEST(cs.diagnostics.r_squared == RSquared(cs.model, z, ys, Eigen::VectorXd::Ones(n)), tt::tolerance(1e-8));
  const QuadraticFit free_fit = CeresQuadratic().Fit(z, ys, Eigen::VectorXd());
  BOOST_TEST(!free_fit.diagnostics.concave);
  BOOST_TEST(free_fit.diagnostics.r_squared == 1.0, tt::tolerance(1e-9));
}

BOOST_AUTO_TEST_CASE(huber_resists_punishment_outliers) {
  Rng rng(15);
  const int d = 4, n = 3 * moeps::RecommendedSampleCount(d);
  const QuadraticModel truth = RandomQuadratic(d, rng, true);
  const Eigen::MatrixXd z = rng.StandardNormal(n, d);
  Eigen::VectorXd y = truth.Evaluate(z);
  // 10% of the samples get the -30 punishment instead of their reward.
  for (int i = 0; i < n; i += 10) y(i) = -30.0;
  auto error = [&](const QuadraticFit& f) {
    return RelativeError(f.model.A, truth.A) + RelativeError(f.model.a, truth.a);
  };
  auto fit_with = [&](Loss loss, double scale) {
    CeresQuadraticOptions o;
    o.loss = loss;
    o.loss_scale = scale;
    return CeresQuadratic(o).Fit(z, y, Eigen::VectorXd());
  };
  const QuadraticFit sq = CeresQuadratic().Fit(z, y, Eigen::VectorXd());
  const double err_sq = error(sq);
  const double err_hb = error(fit_with(Loss::kHuber, 1.0));  // the default loss_scale
  const double err_hb_tight = error(fit_with(Loss::kHuber, 0.1));
  const double err_cauchy_tight = error(fit_with(Loss::kCauchy, 0.1));
  BOOST_TEST_MESSAGE("A/a relative error with 10% outliers at -30: squared "
                     << err_sq << ", huber(1) " << err_hb << ", huber(0.1) " << err_hb_tight << ", cauchy(0.1) "
                     << err_cauchy_tight);
  BOOST_TEST(err_sq > 0.1);  // the outliers do hurt the squared loss
  BOOST_TEST(err_hb < err_sq);
  // loss_scale is in units of the target std, which the outliers inflate: a tighter bend resists far better.
  BOOST_TEST(err_hb_tight < 0.25 * err_sq);
  BOOST_TEST(err_cauchy_tight < 0.05 * err_sq);
  // Ridge and Ceres' squared loss see the same outliers the same way.
  CheckModel(sq.model, QuadraticRidge().Fit(z, y, Eigen::VectorXd()).model, 1e-6);
}

BOOST_AUTO_TEST_CASE(as_the_fitter_of_a_more_step) {
  const val::KnownMoreProblem p = val::MakeKnownMoreProblem(3, 17, {});
  const int n = moeps::RecommendedSampleCount(3);
  const val::QuadraticSamples s = val::SampleQuadratic(p.old, p.surrogate, n, 18);
  const moeps::MoreStep step(p.options, std::make_shared<CeresQuadratic>());
  const auto r = step.Update(p.old, s.theta, s.rewards);
  BOOST_TEST_REQUIRE(r.summary.accepted, r.summary.BriefReport());
  BOOST_TEST(r.summary.surrogate.fitter == "ceres");
  BOOST_TEST(RelativeError(r.summary.eta, p.eta) <= 1e-6);
  BOOST_TEST(RelativeError(r.distribution.mean(), p.expected.mean()) <= 1e-6);
  BOOST_TEST(RelativeError(r.distribution.covariance(), p.expected.covariance()) <= 1e-6);
}

BOOST_AUTO_TEST_CASE(bad_input_names_the_field) {
  Rng rng(16);
  const Eigen::MatrixXd z = rng.StandardNormal(20, 5);
  const Eigen::VectorXd y = rng.StandardNormal(20, 1);
  BOOST_CHECK_EXCEPTION(CeresQuadratic().Fit(z, y, Eigen::VectorXd()), std::invalid_argument,
                        (MessageHas{"number of samples with positive weight = 20", "21"}));
}

BOOST_AUTO_TEST_SUITE_END()

#else

BOOST_AUTO_TEST_CASE(ceres_is_not_built) {
  BOOST_CHECK_EXCEPTION(moeps::CeresQuadratic(), std::invalid_argument, (MessageHas{"surrogate.fitter", "Ceres"}));
}

#endif

// AddGramLower must give exactly the naive loop's doubles (each entry summed over the samples in order), at
// the sizes the steps use, on top of a non-zero matrix, with a workspace grown by a larger call first, and its
// strict upper triangle untouched.
BOOST_AUTO_TEST_CASE(gram_lower_matches_naive_loop_bitwise) {
  moeps::Rng rng(5);
  moeps::GramWorkspace ws;
  const std::vector<std::pair<int, int>> sizes = {{567, 377}, {136, 90}, {256, 170}, {9, 5}, {1, 3}, {600, 1}, {7, 9}};
  for (const auto& [n, f] : sizes) {
    const Eigen::MatrixXd x = rng.StandardNormal(n, f);
    const Eigen::MatrixXd start = rng.StandardNormal(f, f);
    Eigen::MatrixXd expected = start;
    for (int j = 0; j < f; ++j)
      for (int i = j; i < f; ++i)
        for (int r = 0; r < n; ++r) expected(i, j) += x(r, i) * x(r, j);
    Eigen::MatrixXd got = start;
    moeps::AddGramLower(x, &got, &ws);
    BOOST_TEST_CONTEXT("N = " << n << ", F = " << f) { BOOST_TEST((expected.array() == got.array()).all()); }
  }
  Eigen::MatrixXd wrong(3, 4);
  BOOST_CHECK_THROW(moeps::AddGramLower(Eigen::MatrixXd::Ones(5, 3), &wrong, &ws), std::invalid_argument);
}
