// Tests of the distributions (Gaussian, LinearGaussian, Categorical) and the random number generator.
#define BOOST_TEST_MODULE models
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

#include <Eigen/Dense>

#include "moeps/models/categorical.h"
#include "moeps/models/gaussian.h"
#include "moeps/models/linalg.h"
#include "moeps/models/linear_gaussian.h"
#include "moeps/models/random.h"
#include "test_util.h"

namespace tt = boost::test_tools;
using moeps::Categorical;
using moeps::Gaussian;
using moeps::LinearGaussian;
using moeps::Rng;
using moeps_test::MessageHas;
using moeps_test::RelativeError;

namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
const double kPi = std::acos(-1.0);

Eigen::MatrixXd Cov3() {
  Eigen::MatrixXd c(3, 3);
  c << 2.0, 0.3, -0.4,  //
      0.3, 1.0, 0.2,    //
      -0.4, 0.2, 0.7;
  return c;
}

Eigen::VectorXd Mean3() {
  Eigen::VectorXd m(3);
  m << 0.5, -1.2, 2.0;
  return m;
}

// log N(x | mu, S) from the textbook formula with a dense inverse and determinant.
double HandLogDensity(const Eigen::VectorXd& x, const Eigen::VectorXd& mu, const Eigen::MatrixXd& S) {
  const Eigen::VectorXd d = x - mu;
  const double k = static_cast<double>(x.size());
  return -0.5 * (k * std::log(2 * kPi) + std::log(S.determinant()) + d.dot(S.inverse() * d));
}

double HandKL(const Eigen::VectorXd& m1, const Eigen::MatrixXd& S1, const Eigen::VectorXd& m2,
              const Eigen::MatrixXd& S2) {
  const Eigen::MatrixXd S2i = S2.inverse();
  const Eigen::VectorXd dm = m2 - m1;
  return 0.5 * ((S2i * S1).trace() + dm.dot(S2i * dm) - static_cast<double>(m1.size()) +
                std::log(S2.determinant() / S1.determinant()));
}

}  // namespace

// ------------------------------------------------------------------------------------------------ Gaussian

BOOST_AUTO_TEST_SUITE(gaussian)

BOOST_AUTO_TEST_CASE(constructor_accessors_and_sizes) {
  const Gaussian g(Mean3(), Cov3());
  BOOST_TEST(g.dim() == 3);
  BOOST_TEST(RelativeError(g.mean(), Mean3()) == 0.0);
  BOOST_TEST(RelativeError(g.covariance(), Cov3()) <= 1e-14);
  // The factor is lower triangular and reproduces the covariance.
  const Eigen::MatrixXd& L = g.cholesky();
  BOOST_TEST(L(0, 1) == 0.0);
  BOOST_TEST(L(0, 2) == 0.0);
  BOOST_TEST(L(1, 2) == 0.0);
  BOOST_TEST(RelativeError(Eigen::MatrixXd(g.precision() * Cov3()), Eigen::MatrixXd::Identity(3, 3)) <= 1e-13);
  BOOST_TEST(g.log_det_covariance() == std::log(Cov3().determinant()), tt::tolerance(1e-12));

  Rng rng(1);
  const Eigen::MatrixXd s = g.Sample(7, rng);
  BOOST_TEST(s.rows() == 7);
  BOOST_TEST(s.cols() == 3);
  BOOST_TEST(g.Sample(0, rng).rows() == 0);
  BOOST_TEST(g.LogDensity(s).size() == 7);
}

BOOST_AUTO_TEST_CASE(rejects_bad_input_naming_the_field) {
  Eigen::MatrixXd not_pd(2, 2);
  not_pd << 1.0, 2.0, 2.0, 1.0;  // eigenvalues 3 and -1
  BOOST_CHECK_EXCEPTION(Gaussian(Eigen::VectorXd::Zero(2), not_pd), std::invalid_argument,
                        (MessageHas{"gaussian.covariance", "positive definite", "= -0.99999"}));
  Eigen::MatrixXd singular(2, 2);
  singular << 1.0, 1.0, 1.0, 1.0;
  BOOST_CHECK_EXCEPTION(Gaussian(Eigen::VectorXd::Zero(2), singular), std::invalid_argument,
                        (MessageHas{"gaussian.covariance"}));
  Eigen::MatrixXd asym(2, 2);
  asym << 1.0, 0.5, 0.0, 1.0;
  BOOST_CHECK_EXCEPTION(Gaussian(Eigen::VectorXd::Zero(2), asym), std::invalid_argument,
                        (MessageHas{"gaussian.covariance", "symmetric"}));
  BOOST_CHECK_EXCEPTION(Gaussian(Eigen::VectorXd::Zero(3), Eigen::MatrixXd::Identity(2, 2)), std::invalid_argument,
                        (MessageHas{"gaussian.covariance", "2x2", "3x3"}));
  Eigen::VectorXd nan_mean = Mean3();
  nan_mean(1) = kNan;
  BOOST_CHECK_EXCEPTION(Gaussian(nan_mean, Cov3()), std::invalid_argument,
                        (MessageHas{"gaussian.mean(1, 0)", "nan", "finite"}));
  Eigen::VectorXd inf_mean = Mean3();
  inf_mean(2) = kInf;
  BOOST_CHECK_EXCEPTION(Gaussian(inf_mean, Cov3()), std::invalid_argument, (MessageHas{"gaussian.mean(2, 0)", "inf"}));
  Eigen::MatrixXd nan_cov = Cov3();
  nan_cov(0, 0) = kNan;
  BOOST_CHECK_EXCEPTION(Gaussian(Mean3(), nan_cov), std::invalid_argument, (MessageHas{"gaussian.covariance"}));

  Eigen::MatrixXd bad_factor = Eigen::MatrixXd::Identity(3, 3);
  bad_factor(1, 1) = -0.5;
  BOOST_CHECK_EXCEPTION(Gaussian::FromCholesky(Mean3(), bad_factor), std::invalid_argument,
                        (MessageHas{"gaussian.cholesky(1, 1)", "-0.5"}));
  BOOST_CHECK_EXCEPTION(Gaussian::FromCholesky(Mean3(), Eigen::MatrixXd::Identity(2, 2)), std::invalid_argument,
                        (MessageHas{"gaussian.cholesky"}));

  const Gaussian g(Mean3(), Cov3());
  BOOST_CHECK_EXCEPTION(g.LogDensity(Eigen::MatrixXd::Zero(4, 2)), std::invalid_argument, (MessageHas{"x size"}));
  BOOST_CHECK_EXCEPTION(g.KL(Gaussian(Eigen::VectorXd::Zero(2), Eigen::MatrixXd::Identity(2, 2))),
                        std::invalid_argument, (MessageHas{"other.dim()"}));
}

BOOST_AUTO_TEST_CASE(from_cholesky_matches_constructor) {
  const Gaussian a(Mean3(), Cov3());
  const Gaussian b = Gaussian::FromCholesky(Mean3(), a.cholesky());
  BOOST_TEST(RelativeError(b.covariance(), Cov3()) <= 1e-14);
  BOOST_TEST(b.log_det_covariance() == a.log_det_covariance(), tt::tolerance(1e-14));
  // The strict upper triangle of the argument is ignored.
  Eigen::MatrixXd with_upper = a.cholesky();
  with_upper(0, 2) = 5.0;
  const Gaussian c = Gaussian::FromCholesky(Mean3(), with_upper);
  BOOST_TEST(RelativeError(c.covariance(), Cov3()) <= 1e-14);
}

BOOST_AUTO_TEST_CASE(log_density_1d_matches_hand_formula) {
  const double mu = 0.7, var = 2.3;
  const Gaussian g(Eigen::VectorXd::Constant(1, mu), Eigen::MatrixXd::Constant(1, 1, var));
  Eigen::MatrixXd x(4, 1);
  x << -1.0, 0.7, 3.0, 25.0;
  const Eigen::VectorXd lp = g.LogDensity(x);
  for (int i = 0; i < 4; ++i) {
    const double expected = -0.5 * std::log(2 * kPi * var) - (x(i, 0) - mu) * (x(i, 0) - mu) / (2 * var);
    BOOST_TEST(lp(i) == expected, tt::tolerance(1e-13));
  }
}

BOOST_AUTO_TEST_CASE(log_density_3d_matches_hand_formula) {
  const Gaussian g(Mean3(), Cov3());
  Rng rng(7);
  const Eigen::MatrixXd x = 2.0 * rng.StandardNormal(5, 3);
  const Eigen::VectorXd lp = g.LogDensity(x);
  for (int i = 0; i < 5; ++i)
    BOOST_TEST(lp(i) == HandLogDensity(x.row(i).transpose(), Mean3(), Cov3()), tt::tolerance(1e-12));
}

BOOST_AUTO_TEST_CASE(entropy_closed_form) {
  const Gaussian g(Mean3(), Cov3());
  const double expected = 0.5 * std::log(std::pow(2 * kPi * std::exp(1.0), 3) * Cov3().determinant());
  BOOST_TEST(g.Entropy() == expected, tt::tolerance(1e-13));
  const Gaussian g1(Eigen::VectorXd::Zero(1), Eigen::MatrixXd::Constant(1, 1, 0.25));
  BOOST_TEST(g1.Entropy() == 0.5 * std::log(2 * kPi * std::exp(1.0) * 0.25), tt::tolerance(1e-13));
}

BOOST_AUTO_TEST_CASE(kl_closed_form_and_self) {
  const Gaussian p(Mean3(), Cov3());
  Eigen::MatrixXd S2(3, 3);
  S2 << 1.0, -0.2, 0.1,  //
      -0.2, 1.5, 0.3,    //
      0.1, 0.3, 0.9;
  Eigen::VectorXd m2(3);
  m2 << -0.3, 0.4, 1.1;
  const Gaussian q(m2, S2);
  BOOST_TEST(p.KL(q) == HandKL(Mean3(), Cov3(), m2, S2), tt::tolerance(1e-12));
  BOOST_TEST(q.KL(p) == HandKL(m2, S2, Mean3(), Cov3()), tt::tolerance(1e-12));
  BOOST_TEST(p.KL(q) != q.KL(p), tt::tolerance(1e-6));  // KL is not symmetric here
  BOOST_CHECK_SMALL(p.KL(p), 1e-12);
  BOOST_CHECK_SMALL(q.KL(Gaussian(m2, S2)), 1e-12);
}

BOOST_AUTO_TEST_CASE(kl_matches_monte_carlo) {
  const Gaussian p(Mean3(), Cov3());
  Eigen::MatrixXd S2 = 0.8 * Cov3();
  S2(0, 0) += 0.5;
  Eigen::VectorXd m2 = Mean3();
  m2(1) += 0.6;
  const Gaussian q(m2, S2);
  Rng rng(2024);
  const int n = 200000;
  const Eigen::MatrixXd x = p.Sample(n, rng);
  const Eigen::VectorXd diff = p.LogDensity(x) - q.LogDensity(x);
  const double mean = diff.mean();
  const double sd = std::sqrt((diff.array() - mean).square().sum() / (n - 1));
  const double se = sd / std::sqrt(static_cast<double>(n));
  BOOST_TEST_MESSAGE("KL closed form " << p.KL(q) << ", Monte Carlo " << mean << " +- " << se);
  BOOST_TEST(std::abs(mean - p.KL(q)) <= 4.0 * se);
  BOOST_TEST(p.KL(q) > 0.05);  // the test would be vacuous for a tiny KL
}

BOOST_AUTO_TEST_CASE(sample_moments_converge) {
  const Gaussian g(Mean3(), Cov3());
  Rng rng(99);
  const int n = 100000;
  const Eigen::MatrixXd x = g.Sample(n, rng);
  const Eigen::VectorXd mean = x.colwise().mean().transpose();
  const Eigen::MatrixXd c = x.rowwise() - mean.transpose();
  const Eigen::MatrixXd cov = c.transpose() * c / (n - 1);
  const Eigen::MatrixXd S = Cov3();
  for (int i = 0; i < 3; ++i) {
    BOOST_TEST(std::abs(mean(i) - Mean3()(i)) <= 5.0 * std::sqrt(S(i, i) / n));
    for (int j = 0; j < 3; ++j) {
      const double se = std::sqrt((S(i, i) * S(j, j) + S(i, j) * S(i, j)) / n);
      BOOST_TEST(std::abs(cov(i, j) - S(i, j)) <= 5.0 * se);
    }
  }
}

BOOST_AUTO_TEST_CASE(sampling_is_deterministic_per_seed) {
  const Gaussian g(Mean3(), Cov3());
  Rng a(5), b(5), c(6);
  const Eigen::MatrixXd xa = g.Sample(10, a), xb = g.Sample(10, b), xc = g.Sample(10, c);
  BOOST_TEST((xa.array() == xb.array()).all());
  BOOST_TEST(!(xa.array() == xc.array()).all());
  // Samples are mean + L z with z the generator's standard normals in row order.
  Rng r(5);
  const Eigen::MatrixXd z = r.StandardNormal(10, 3);
  const Eigen::MatrixXd expected = (z * g.cholesky().transpose()).rowwise() + Mean3().transpose();
  BOOST_TEST(RelativeError(xa, expected) <= 1e-15);
}

BOOST_AUTO_TEST_SUITE_END()

// ------------------------------------------------------------------------------------------ LinearGaussian

BOOST_AUTO_TEST_SUITE(linear_gaussian)

namespace {
Eigen::MatrixXd Gain() {
  Eigen::MatrixXd k(3, 2);
  k << 1.0, -0.5,  //
      0.2, 0.3,    //
      -0.7, 1.1;
  return k;
}
Eigen::MatrixXd Contexts() {
  Eigen::MatrixXd c(4, 2);
  c << 0.0, 0.0,  //
      1.0, 2.0,   //
      -1.5, 0.5,  //
      3.0, -2.0;
  return c;
}
}  // namespace

BOOST_AUTO_TEST_CASE(constructor_and_sizes) {
  const LinearGaussian lg(Gain(), Mean3(), Cov3());
  BOOST_TEST(lg.dim() == 3);
  BOOST_TEST(lg.context_dim() == 2);
  BOOST_TEST(RelativeError(lg.covariance(), Cov3()) <= 1e-14);
  BOOST_TEST(RelativeError(Eigen::MatrixXd(lg.precision() * Cov3()), Eigen::MatrixXd::Identity(3, 3)) <= 1e-13);
  BOOST_TEST(lg.log_det_covariance() == std::log(Cov3().determinant()), tt::tolerance(1e-12));
  const Eigen::MatrixXd m = lg.Mean(Contexts());
  BOOST_TEST(m.rows() == 4);
  BOOST_TEST(m.cols() == 3);
  for (int i = 0; i < 4; ++i) {
    const Eigen::VectorXd expected = Gain() * Contexts().row(i).transpose() + Mean3();
    BOOST_TEST(RelativeError(Eigen::VectorXd(m.row(i).transpose()), expected) <= 1e-15);
  }
  const LinearGaussian fc = LinearGaussian::FromCholesky(Gain(), Mean3(), lg.cholesky());
  BOOST_TEST(RelativeError(fc.covariance(), Cov3()) <= 1e-14);
  BOOST_TEST(RelativeError(fc.gain(), Gain()) == 0.0);
}

BOOST_AUTO_TEST_CASE(rejects_bad_input_naming_the_field) {
  BOOST_CHECK_EXCEPTION(LinearGaussian(Eigen::MatrixXd::Zero(2, 2), Mean3(), Cov3()), std::invalid_argument,
                        (MessageHas{"linear_gaussian.gain size", "2x2"}));
  Eigen::MatrixXd not_pd = Cov3();
  not_pd(2, 2) = -1.0;
  BOOST_CHECK_EXCEPTION(LinearGaussian(Gain(), Mean3(), not_pd), std::invalid_argument,
                        (MessageHas{"linear_gaussian.covariance", "positive definite"}));
  Eigen::VectorXd nan_offset = Mean3();
  nan_offset(0) = kNan;
  BOOST_CHECK_EXCEPTION(LinearGaussian(Gain(), nan_offset, Cov3()), std::invalid_argument,
                        (MessageHas{"linear_gaussian.offset(0, 0)", "nan"}));
  Eigen::MatrixXd inf_gain = Gain();
  inf_gain(2, 1) = -kInf;
  BOOST_CHECK_EXCEPTION(LinearGaussian(inf_gain, Mean3(), Cov3()), std::invalid_argument,
                        (MessageHas{"linear_gaussian.gain(2, 1)", "-inf"}));
  const LinearGaussian lg(Gain(), Mean3(), Cov3());
  BOOST_CHECK_EXCEPTION(lg.Mean(Eigen::MatrixXd::Zero(4, 3)), std::invalid_argument, (MessageHas{"contexts size"}));
  BOOST_CHECK_EXCEPTION(lg.LogDensity(Contexts(), Eigen::MatrixXd::Zero(3, 3)), std::invalid_argument,
                        (MessageHas{"theta size"}));
  BOOST_CHECK_EXCEPTION(lg.ExpectedKL(lg, Eigen::MatrixXd(0, 2)), std::invalid_argument,
                        (MessageHas{"contexts.rows()"}));
}

BOOST_AUTO_TEST_CASE(log_density_entropy_and_kl_are_conditional_gaussian_ones) {
  const LinearGaussian p(Gain(), Mean3(), Cov3());
  Eigen::MatrixXd S2(3, 3);
  S2 << 1.0, -0.2, 0.1,  //
      -0.2, 1.5, 0.3,    //
      0.1, 0.3, 0.9;
  Eigen::VectorXd k2(3);
  k2 << -0.3, 0.4, 1.1;
  const Eigen::MatrixXd K2 = 0.5 * Gain().reverse();
  const LinearGaussian q(K2, k2, S2);

  Rng rng(3);
  const Eigen::MatrixXd theta = 2.0 * rng.StandardNormal(4, 3);
  const Eigen::VectorXd lp = p.LogDensity(Contexts(), theta);
  double expected_kl = 0;
  for (int i = 0; i < 4; ++i) {
    const Eigen::VectorXd c = Contexts().row(i).transpose();
    const Eigen::VectorXd mp = Gain() * c + Mean3(), mq = K2 * c + k2;
    BOOST_TEST(lp(i) == HandLogDensity(theta.row(i).transpose(), mp, Cov3()), tt::tolerance(1e-12));
    expected_kl += HandKL(mp, Cov3(), mq, S2) / 4.0;
  }
  BOOST_TEST(p.Entropy() == Gaussian(Mean3(), Cov3()).Entropy(), tt::tolerance(1e-14));
  BOOST_TEST(p.ExpectedKL(q, Contexts()) == expected_kl, tt::tolerance(1e-12));
  BOOST_CHECK_SMALL(p.ExpectedKL(p, Contexts()), 1e-12);
}

BOOST_AUTO_TEST_CASE(conditional_samples_converge) {
  const LinearGaussian lg(Gain(), Mean3(), Cov3());
  Rng rng(11);
  const int n = 100000;
  // Contexts spread out: the residuals theta - (K c + k) must be N(0, Sigma) whatever c is.
  const Eigen::MatrixXd contexts = 3.0 * rng.StandardNormal(n, 2);
  const Eigen::MatrixXd theta = lg.Sample(contexts, rng);
  BOOST_TEST(theta.rows() == n);
  const Eigen::MatrixXd resid = theta - lg.Mean(contexts);
  const Eigen::VectorXd mean = resid.colwise().mean().transpose();
  const Eigen::MatrixXd cov = resid.transpose() * resid / n;
  const Eigen::MatrixXd S = Cov3();
  for (int i = 0; i < 3; ++i) {
    BOOST_TEST(std::abs(mean(i)) <= 5.0 * std::sqrt(S(i, i) / n));
    for (int j = 0; j < 3; ++j)
      BOOST_TEST(std::abs(cov(i, j) - S(i, j)) <= 5.0 * std::sqrt((S(i, i) * S(j, j) + S(i, j) * S(i, j)) / n));
  }
  // And the regression of theta on [c, 1] recovers the gain and the offset.
  Eigen::MatrixXd X(n, 3);
  X.leftCols(2) = contexts;
  X.col(2).setOnes();
  const Eigen::MatrixXd beta = (X.transpose() * X).ldlt().solve(X.transpose() * theta);  // 3 x 3
  BOOST_TEST(RelativeError(Eigen::MatrixXd(beta.topRows(2).transpose()), Gain()) <= 0.02);
  BOOST_TEST(RelativeError(Eigen::VectorXd(beta.row(2).transpose()), Mean3()) <= 0.02);
}

BOOST_AUTO_TEST_SUITE_END()

// -------------------------------------------------------------------------------------------- Categorical

BOOST_AUTO_TEST_SUITE(categorical)

BOOST_AUTO_TEST_CASE(normalisation) {
  Eigen::VectorXd w(4);
  w << 1, 2, 3, 4;
  const Categorical c = Categorical::FromProbabilities(w);
  BOOST_TEST(c.size() == 4);
  for (int i = 0; i < 4; ++i) BOOST_TEST(c.probabilities()(i) == w(i) / 10.0, tt::tolerance(1e-14));
  const Categorical l = Categorical::FromLogits(Eigen::VectorXd(w.array().log() + 123.0));
  for (int i = 0; i < 4; ++i) BOOST_TEST(l.log_probabilities()(i) == std::log(w(i) / 10.0), tt::tolerance(1e-13));
  const Categorical u = Categorical::Uniform(7);
  BOOST_TEST(u.Entropy() == std::log(7.0), tt::tolerance(1e-14));
  for (int i = 0; i < 7; ++i) BOOST_TEST(u.probabilities()(i) == 1.0 / 7.0, tt::tolerance(1e-14));
}

BOOST_AUTO_TEST_CASE(entropy_and_kl_match_hand_formulas) {
  Eigen::VectorXd p(4), q(4);
  p << 0.1, 0.2, 0.3, 0.4;
  q << 0.25, 0.25, 0.4, 0.1;
  const Categorical cp = Categorical::FromProbabilities(p), cq = Categorical::FromProbabilities(q);
  double h = 0, kl = 0;
  for (int i = 0; i < 4; ++i) {
    h -= p(i) * std::log(p(i));
    kl += p(i) * std::log(p(i) / q(i));
  }
  BOOST_TEST(cp.Entropy() == h, tt::tolerance(1e-13));
  BOOST_TEST(cp.KL(cq) == kl, tt::tolerance(1e-12));
  BOOST_CHECK_SMALL(cp.KL(cp), 1e-15);
  BOOST_CHECK_EXCEPTION(cp.KL(Categorical::Uniform(3)), std::invalid_argument, (MessageHas{"other.size()"}));
}

BOOST_AUTO_TEST_CASE(minus_infinity_log_probabilities) {
  Eigen::VectorXd lw(3);
  lw << 0.0, -kInf, std::log(3.0);
  const Categorical c = Categorical::FromLogits(lw);
  BOOST_TEST(c.probabilities()(0) == 0.25, tt::tolerance(1e-14));
  BOOST_TEST(c.probabilities()(1) == 0.0);
  BOOST_TEST(c.probabilities()(2) == 0.75, tt::tolerance(1e-14));
  BOOST_TEST(std::isinf(c.log_probabilities()(1)));
  BOOST_TEST(c.log_probabilities()(1) < 0);
  BOOST_TEST(c.Entropy() == -(0.25 * std::log(0.25) + 0.75 * std::log(0.75)), tt::tolerance(1e-13));
  // Mass where the other has none: infinite KL; no mass where the other has some: finite.
  const Categorical u = Categorical::Uniform(3);
  BOOST_TEST(std::isinf(u.KL(c)));
  BOOST_TEST(c.KL(u) == 0.25 * std::log(0.25 * 3) + 0.75 * std::log(0.75 * 3), tt::tolerance(1e-13));
  // An impossible outcome is never drawn.
  Rng rng(4);
  for (int k : c.Sample(20000, rng)) BOOST_TEST_REQUIRE(k != 1);
  // Tiny probabilities are kept in log space.
  Eigen::VectorXd tiny(2);
  tiny << 0.0, -800.0;
  const Categorical t = Categorical::FromLogits(tiny);
  BOOST_TEST(t.log_probabilities()(1) == -800.0, tt::tolerance(1e-13));
  BOOST_TEST(std::isfinite(t.Entropy()));
  BOOST_TEST(t.KL(Categorical::Uniform(2)) == std::log(2.0), tt::tolerance(1e-12));
}

BOOST_AUTO_TEST_CASE(rejects_bad_input) {
  Eigen::VectorXd nan_logits(3);
  nan_logits << 0.0, kNan, 1.0;
  BOOST_CHECK_EXCEPTION(Categorical::FromLogits(nan_logits), std::invalid_argument,
                        (MessageHas{"categorical.log_weights(1)", "nan"}));
  Eigen::VectorXd inf_logits(2);
  inf_logits << kInf, 0.0;
  BOOST_CHECK_EXCEPTION(Categorical::FromLogits(inf_logits), std::invalid_argument,
                        (MessageHas{"categorical.log_weights(0)", "inf"}));
  BOOST_CHECK_EXCEPTION(Categorical::FromLogits(Eigen::VectorXd::Constant(3, -kInf)), std::invalid_argument,
                        (MessageHas{"categorical.log_weights"}));
  BOOST_CHECK_EXCEPTION(Categorical::FromLogits(Eigen::VectorXd(0)), std::invalid_argument,
                        (MessageHas{"categorical.size"}));
  Eigen::VectorXd neg(3);
  neg << 0.5, 0.6, -0.1;
  BOOST_CHECK_EXCEPTION(Categorical::FromProbabilities(neg), std::invalid_argument,
                        (MessageHas{"categorical.probabilities(2)", "-0.1"}));
  BOOST_CHECK_EXCEPTION(Categorical::Uniform(0), std::invalid_argument, (MessageHas{"categorical.size", "0"}));
}

BOOST_AUTO_TEST_CASE(sampling_frequencies) {
  Eigen::VectorXd p(5);
  p << 0.05, 0.4, 0.15, 0.3, 0.1;
  const Categorical c = Categorical::FromProbabilities(p);
  Rng rng(8);
  const int n = 200000;
  std::vector<int> counts(5, 0);
  for (int k : c.Sample(n, rng)) {
    BOOST_TEST_REQUIRE(k >= 0);
    BOOST_TEST_REQUIRE(k < 5);
    ++counts[k];
  }
  for (int i = 0; i < 5; ++i) {
    const double freq = counts[i] / static_cast<double>(n);
    BOOST_TEST(std::abs(freq - p(i)) <= 5.0 * std::sqrt(p(i) * (1 - p(i)) / n));
  }
  Rng a(3), b(3);
  BOOST_TEST((c.Sample(100, a) == c.Sample(100, b)));
}

BOOST_AUTO_TEST_SUITE_END()

// ---------------------------------------------------------------------------------------------------- Rng

BOOST_AUTO_TEST_SUITE(rng)

BOOST_AUTO_TEST_CASE(same_seed_same_numbers) {
  Rng a(42), b(42), c(43);
  bool differs = false;
  for (int i = 0; i < 1000; ++i) {
    const double ua = a.Uniform(), ub = b.Uniform(), uc = c.Uniform();
    BOOST_TEST_REQUIRE(ua == ub);
    differs = differs || ua != uc;
    const double na = a.Normal(), nb = b.Normal();
    BOOST_TEST_REQUIRE(na == nb);
    BOOST_TEST_REQUIRE(a.UniformInt(17) == b.UniformInt(17));
  }
  BOOST_TEST(differs);
}

BOOST_AUTO_TEST_CASE(uniform_is_the_engine_with_53_bits) {
  // Documented: mt19937_64, 53 random bits, no <random> distribution involved.
  Rng r(12345);
  std::mt19937_64 ref(12345);
  for (int i = 0; i < 100; ++i) {
    const double expected = static_cast<double>(ref() >> 11) * 0x1.0p-53;
    BOOST_TEST_REQUIRE(r.Uniform() == expected);
  }
  // The standard fixes mt19937_64's 10000th output for the default seed.
  Rng d(5489);
  for (int i = 0; i < 9999; ++i) d.engine()();
  BOOST_TEST(d.engine()() == 9981545732273789042ULL);
}

BOOST_AUTO_TEST_CASE(standard_normal_is_row_major) {
  Rng a(9), b(9);
  const Eigen::MatrixXd m = a.StandardNormal(3, 4);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) BOOST_TEST_REQUIRE(m(r, c) == b.Normal());
}

BOOST_AUTO_TEST_CASE(distribution_moments) {
  Rng r(77);
  const int n = 200000;
  double su = 0, su2 = 0, sn = 0, sn2 = 0, sn4 = 0;
  double umin = 1, umax = 0;
  for (int i = 0; i < n; ++i) {
    const double u = r.Uniform();
    umin = std::min(umin, u);
    umax = std::max(umax, u);
    su += u;
    su2 += u * u;
    const double z = r.Normal();
    sn += z;
    sn2 += z * z;
    sn4 += z * z * z * z;
  }
  BOOST_TEST(umin >= 0.0);
  BOOST_TEST(umax < 1.0);
  BOOST_TEST(std::abs(su / n - 0.5) <= 5.0 * std::sqrt(1.0 / 12.0 / n));
  BOOST_TEST(std::abs(su2 / n - 1.0 / 3.0) <= 5.0 * std::sqrt((1.0 / 5.0 - 1.0 / 9.0) / n));
  BOOST_TEST(std::abs(sn / n) <= 5.0 / std::sqrt(static_cast<double>(n)));
  BOOST_TEST(std::abs(sn2 / n - 1.0) <= 5.0 * std::sqrt(2.0 / n));
  BOOST_TEST(std::abs(sn4 / n - 3.0) <= 5.0 * std::sqrt(96.0 / n));  // Var(z^4) = 105 - 9
}

BOOST_AUTO_TEST_CASE(uniform_int_range_and_frequencies) {
  Rng r(5);
  BOOST_TEST(r.UniformInt(1) == 0u);
  const int n = 60000, k = 6;
  std::vector<int> counts(k, 0);
  for (int i = 0; i < n; ++i) {
    const auto v = r.UniformInt(k);
    BOOST_TEST_REQUIRE(v < static_cast<std::uint64_t>(k));
    ++counts[v];
  }
  const double p = 1.0 / k;
  for (int c : counts) BOOST_TEST(std::abs(c / static_cast<double>(n) - p) <= 5.0 * std::sqrt(p * (1 - p) / n));
}

BOOST_AUTO_TEST_CASE(split_is_deterministic_and_independent) {
  Rng a(100), b(100);
  Rng ca = a.Split(), cb = b.Split();
  Rng ca2 = a.Split();
  Rng fresh(100);
  std::vector<double> child, child2, parent, reference;
  for (int i = 0; i < 50; ++i) {
    const double x = ca.Uniform();
    BOOST_TEST_REQUIRE(x == cb.Uniform());  // same parent state, same child
    child.push_back(x);
    child2.push_back(ca2.Uniform());
    parent.push_back(a.Uniform());
    reference.push_back(fresh.Uniform());
  }
  BOOST_TEST((child != child2));      // successive splits give different streams
  BOOST_TEST((child != parent));      // the child is not the parent's continuation
  BOOST_TEST((child != reference));   // nor the parent's seed restarted
  BOOST_TEST((parent != reference));  // the parent advanced
}

BOOST_AUTO_TEST_SUITE_END()

// -------------------------------------------------------------------------------------------- linalg helpers

BOOST_AUTO_TEST_SUITE(linalg)

BOOST_AUTO_TEST_CASE(log_sum_exp) {
  Eigen::VectorXd v(3);
  v << 1000.0, 1000.0, -kInf;
  BOOST_TEST(moeps::LogSumExp(v) == 1000.0 + std::log(2.0), tt::tolerance(1e-15));
  BOOST_TEST(std::isinf(moeps::LogSumExp(Eigen::VectorXd::Constant(2, -kInf))));
  Eigen::MatrixXd m(2, 3);
  m << 0.0, std::log(2.0), std::log(3.0),  //
      -800.0, -800.0, -kInf;
  const Eigen::VectorXd r = moeps::LogSumExpRows(m);
  BOOST_TEST(r(0) == std::log(6.0), tt::tolerance(1e-14));
  BOOST_TEST(r(1) == -800.0 + std::log(2.0), tt::tolerance(1e-14));
}

BOOST_AUTO_TEST_CASE(cholesky_or_throw) {
  const Eigen::MatrixXd L = moeps::CholeskyOrThrow("x.cov", Cov3());
  BOOST_TEST(RelativeError(Eigen::MatrixXd(L * L.transpose()), Cov3()) <= 1e-14);
  BOOST_TEST(moeps::LogDetFromCholesky(L) == std::log(Cov3().determinant()), tt::tolerance(1e-12));
  BOOST_CHECK_EXCEPTION(moeps::CholeskyOrThrow("x.cov", -Cov3()), std::invalid_argument,
                        (MessageHas{"x.cov", "not positive definite"}));
}

BOOST_AUTO_TEST_SUITE_END()
