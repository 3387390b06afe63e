// The KL trust-region projection (objectives/kl_projection.h): identity inside the bound, KL = epsilon when
// active, the dual's derivatives, every backend on the same multiplier, backward passes against central finite
// differences with the multiplier re-solved, fallbacks counted, bad input named.
#define BOOST_TEST_MODULE projection
#include <boost/test/data/monomorphic.hpp>
#include <boost/test/data/test_case.hpp>
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/QR>

#include "moeps/models/linalg.h"
#include "moeps/objectives/kl_projection.h"
#include "moeps/solvers/dual_problem.h"
#include "moeps/solvers/solver.h"
#include "moeps/validation/checks.h"
#include "test_util.h"

namespace bdata = boost::unit_test::data;
using moeps::CovarianceProjection;
using moeps::KlProjection;
using moeps::KlProjectionOptions;
using moeps_test::MessageHas;

namespace {

Eigen::MatrixXd CholeskyOrThrowForTest(const Eigen::MatrixXd& s) { return moeps::CholeskyOrThrow("test matrix", s); }

// exp of a symmetric matrix through its eigendecomposition.
Eigen::MatrixXd SymmetricExp(const Eigen::MatrixXd& a) {
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(a);
  return eig.eigenvectors() * eig.eigenvalues().array().exp().matrix().asDiagonal() * eig.eigenvectors().transpose();
}

Eigen::MatrixXd RandomMatrix(int r, int c, std::mt19937_64& g) {
  std::normal_distribution<double> n;
  Eigen::MatrixXd m(r, c);
  for (int j = 0; j < c; ++j)
    for (int i = 0; i < r; ++i) m(i, j) = n(g);
  return m;
}

// A random SPD matrix with eigenvalues spread over [lo, hi] in a random basis.
Eigen::MatrixXd RandomSpd(int d, double lo, double hi, std::mt19937_64& g) {
  const Eigen::MatrixXd q = Eigen::HouseholderQR<Eigen::MatrixXd>(RandomMatrix(d, d, g)).householderQ();
  std::uniform_real_distribution<double> u(std::log(lo), std::log(hi));
  Eigen::VectorXd ev(d);
  for (int i = 0; i < d; ++i) ev(i) = std::exp(u(g));
  const Eigen::MatrixXd s = q * ev.asDiagonal() * q.transpose();
  return 0.5 * (s + s.transpose());
}

Eigen::MatrixXd RandomSymmetric(int d, std::mt19937_64& g) {
  const Eigen::MatrixXd a = RandomMatrix(d, d, g);
  return 0.5 * (a + a.transpose());
}

KlProjectionOptions Options(double eps_mean, double eps_cov, const std::string& backend = "exact") {
  KlProjectionOptions o;
  o.epsilon_mean = eps_mean;
  o.epsilon_cov = eps_cov;
  o.solver.backend = moeps::ParseSolverBackend(backend);
  return o;
}

// sum_ij W_ij Sigma~_ij as a function of Sigma (the projection re-solved at every call).
double Loss(KlProjection* p, const Eigen::MatrixXd& sigma, const Eigen::MatrixXd& old, const Eigen::MatrixXd& w,
            bool diagonal) {
  const CovarianceProjection r =
      diagonal ? p->ProjectVariances(sigma.diagonal(), old.diagonal()) : p->ProjectCovariance(sigma, old);
  BOOST_REQUIRE(!r.fallback);
  return (w.array() * r.covariance.array()).sum();
}

// Central differences of Loss along the symmetric directions E_ij + E_ji (E_ii on the diagonal), against the
// analytic <dl/dSigma, E>. Returns the largest error relative to the gradient's largest entry.
double BackwardError(int d, bool diagonal, double eps, unsigned seed) {
  std::mt19937_64 g(seed);
  const Eigen::MatrixXd old =
      diagonal ? Eigen::MatrixXd(RandomSpd(d, 0.2, 3.0, g).diagonal().asDiagonal()) : RandomSpd(d, 0.2, 3.0, g);
  Eigen::MatrixXd sigma =
      diagonal ? Eigen::MatrixXd(RandomSpd(d, 0.01, 20.0, g).diagonal().asDiagonal()) : RandomSpd(d, 0.1, 5.0, g);
  KlProjection p(Options(0.01, eps));
  const CovarianceProjection r =
      diagonal ? p.ProjectVariances(sigma.diagonal(), old.diagonal()) : p.ProjectCovariance(sigma, old);
  BOOST_REQUIRE(r.active);
  const Eigen::MatrixXd w = RandomSymmetric(d, g);
  const Eigen::MatrixXd grad = p.CovarianceBackward(r, w);
  double worst = 0.0;
  const double scale = std::max(grad.cwiseAbs().maxCoeff(), 1e-12);
  for (int j = 0; j < d; ++j) {
    for (int i = j; i < d; ++i) {
      if (diagonal && i != j) continue;
      Eigen::MatrixXd e = Eigen::MatrixXd::Zero(d, d);
      e(i, j) = 1.0;
      e(j, i) = 1.0;
      const double h = 1e-5 * std::sqrt(sigma(i, i) * sigma(j, j));
      const double fd =
          (Loss(&p, sigma + h * e, old, w, diagonal) - Loss(&p, sigma - h * e, old, w, diagonal)) / (2 * h);
      const double an = (grad.array() * e.array()).sum();
      worst = std::max(worst, std::abs(fd - an) / scale);
    }
  }
  return worst;
}

}  // namespace

// ---------------------------------------------------------------- the dual

BOOST_AUTO_TEST_CASE(dual_gradient_and_second_derivative_match_finite_differences) {
  std::mt19937_64 g(1);
  for (int d : {1, 4, 12}) {
    Eigen::VectorXd s(d);
    std::uniform_real_distribution<double> u(-3.0, 3.0);
    for (int i = 0; i < d; ++i) s(i) = std::exp(u(g));
    const moeps::KlCovarianceDual dual(s, 1e-3);
    for (double eta : {1e-3, 0.3, 4.0, 250.0}) {
      const auto check = moeps::CheckGradient(dual, {eta}, 1e-6, 1e-12);
      BOOST_TEST_CONTEXT("d " << d << " eta " << eta) {
        BOOST_TEST(check.evaluated);
        BOOST_TEST(check.max_relative_error < 1e-6);
        double gp = 0, gm = 0, d2 = 0;
        const double h = 1e-5 * eta, xp = eta + h, xm = eta - h;
        BOOST_REQUIRE(dual.Evaluate(&xp, nullptr, &gp));
        BOOST_REQUIRE(dual.Evaluate(&xm, nullptr, &gm));
        BOOST_REQUIRE(dual.SecondDerivative(&eta, 0, &d2));
        BOOST_TEST(d2 >= 0.0);
        BOOST_TEST(std::abs((gp - gm) / (2 * h) - d2) <= 1e-6 * std::max(d2, 1e-12));
        // g'(eta) = eps - KL(Sigma~(eta) || Sigma_old)
        double g0 = 0;
        BOOST_REQUIRE(dual.Evaluate(&eta, nullptr, &g0));
        BOOST_TEST(std::abs(g0 - (1e-3 - dual.Kl(eta))) <= 1e-15);
      }
    }
  }
  const moeps::KlCovarianceDual dual(Eigen::VectorXd::Constant(2, 3.0), 1e-3);
  const double negative = -1e-9;
  double v = 0;
  BOOST_TEST(!dual.Evaluate(&negative, &v, nullptr));
  BOOST_CHECK_EXCEPTION(moeps::KlCovarianceDual(Eigen::VectorXd::Constant(2, -1.0), 1e-3), std::invalid_argument,
                        MessageHas({"s(0)", "-1"}));
}

BOOST_AUTO_TEST_CASE(kl_covariance_is_the_closed_form) {
  std::mt19937_64 g(2);
  const Eigen::MatrixXd a = RandomSpd(5, 0.3, 2.0, g), b = RandomSpd(5, 0.3, 2.0, g);
  const double direct = 0.5 * ((b.inverse() * a).trace() - 5.0 + std::log(b.determinant()) - std::log(a.determinant()));
  BOOST_TEST(std::abs(moeps::KlCovariance(a, b) - direct) <= 1e-12 * std::abs(direct));
  BOOST_TEST(std::abs(moeps::KlCovariance(a, a)) <= 1e-14);
}

// ---------------------------------------------------------------- covariance projection

BOOST_AUTO_TEST_CASE(inside_the_bound_the_projection_is_the_identity) {
  std::mt19937_64 g(3);
  const Eigen::MatrixXd old = RandomSpd(6, 0.5, 2.0, g);
  const Eigen::MatrixXd sigma = old + 1e-3 * RandomSpd(6, 0.5, 1.0, g);
  KlProjection p(Options(0.01, 0.01));
  BOOST_REQUIRE(moeps::KlCovariance(sigma, old) < 0.01);
  const CovarianceProjection r = p.ProjectCovariance(sigma, old);
  BOOST_TEST(!r.active);
  BOOST_TEST(r.eta == 0.0);
  BOOST_TEST((r.covariance.array() == sigma.array()).all());
  const Eigen::MatrixXd w = RandomSymmetric(6, g);
  BOOST_TEST((p.CovarianceBackward(r, w).array() == w.array()).all());
  const CovarianceProjection rv = p.ProjectVariances(sigma.diagonal(), old.diagonal());
  BOOST_TEST(!rv.active);
  BOOST_TEST((rv.covariance.diagonal().array() == sigma.diagonal().array()).all());
  BOOST_TEST(p.stats().covariance_calls == 2);
  BOOST_TEST(p.stats().covariance_active == 0);
}

BOOST_DATA_TEST_CASE(an_active_projection_lands_on_the_bound_for_every_backend, bdata::make(moeps_test::BackendNames()),
                     backend) {
  std::mt19937_64 g(4);
  for (int d : {1, 3, 7, 20}) {
    for (double eps : {5e-4, 0.05}) {
      const Eigen::MatrixXd old = RandomSpd(d, 0.2, 4.0, g), sigma = RandomSpd(d, 0.05, 8.0, g);
      KlProjection p(Options(0.01, eps, backend));
      KlProjection exact(Options(0.01, eps));
      const CovarianceProjection r = p.ProjectCovariance(sigma, old), e = exact.ProjectCovariance(sigma, old);
      BOOST_TEST_CONTEXT(backend << " d " << d << " eps " << eps) {
        BOOST_REQUIRE(r.active);
        BOOST_TEST(!r.fallback);
        BOOST_TEST(r.eta > 0.0);
        BOOST_TEST(std::abs(r.kl_after - eps) <= 1e-9 * eps);
        // Independent of the whitened computation: KL of the returned matrix, and the precision interpolation.
        BOOST_TEST(std::abs(moeps::KlCovariance(r.covariance, old) - eps) <= 1e-8 * eps);
        const Eigen::MatrixXd q = (r.eta * old.inverse() + sigma.inverse()) / (1.0 + r.eta);
        BOOST_TEST(moeps_test::RelativeError(r.covariance.inverse(), q) <= 1e-9);
        BOOST_TEST(moeps_test::RelativeError(r.cholesky * r.cholesky.transpose(), r.covariance) <= 1e-13);
        BOOST_TEST(std::abs(r.eta - e.eta) <= 1e-8 * e.eta);
        BOOST_TEST(moeps::KlCovariance(r.covariance, sigma) < moeps::KlCovariance(old, sigma));
      }
      // Diagonal form on the diagonals.
      const CovarianceProjection v = p.ProjectVariances(sigma.diagonal(), old.diagonal());
      if (moeps::KlCovariance(Eigen::MatrixXd(sigma.diagonal().asDiagonal()),
                              Eigen::MatrixXd(old.diagonal().asDiagonal())) > eps) {
        BOOST_TEST(v.active);
        BOOST_TEST(std::abs(v.kl_after - eps) <= 1e-9 * eps);
        BOOST_TEST(std::abs(moeps::KlCovariance(v.covariance, Eigen::MatrixXd(old.diagonal().asDiagonal())) - eps) <=
                   1e-8 * eps);
        BOOST_TEST((v.covariance.array() == Eigen::MatrixXd(v.covariance.diagonal().asDiagonal()).array()).all());
      }
    }
  }
}

// The projection minimises KL(Sigma~ || Sigma) on the constraint set: every other matrix on the boundary
// KL(. || Sigma_old) = eps (here: the precision interpolations with other weights, pushed onto the boundary)
// is farther from Sigma.
BOOST_AUTO_TEST_CASE(the_projection_is_the_nearest_point_on_the_boundary) {
  std::mt19937_64 g(5);
  const int d = 5;
  const double eps = 0.02;
  const Eigen::MatrixXd old = RandomSpd(d, 0.3, 3.0, g), sigma = RandomSpd(d, 0.1, 6.0, g);
  KlProjection p(Options(0.01, eps));
  const CovarianceProjection r = p.ProjectCovariance(sigma, old);
  BOOST_REQUIRE(r.active);
  const double best = moeps::KlCovariance(r.covariance, sigma);
  const Eigen::MatrixXd lo = CholeskyOrThrowForTest(old);
  for (int trial = 0; trial < 50; ++trial) {
    // A random direction from the old covariance, scaled so that KL(. || old) = eps (bisection on the scale).
    const Eigen::MatrixXd dir = RandomSymmetric(d, g);
    double a = 0.0, b = 1.0;
    auto at = [&](double t) {
      const Eigen::MatrixXd x = lo * SymmetricExp(t * dir) * lo.transpose();
      return Eigen::MatrixXd(0.5 * (x + x.transpose()));
    };
    while (moeps::KlCovariance(at(b), old) < eps) b *= 2.0;
    for (int it = 0; it < 100; ++it) {
      const double mid = 0.5 * (a + b);
      (moeps::KlCovariance(at(mid), old) < eps ? a : b) = mid;
    }
    BOOST_TEST(moeps::KlCovariance(at(a), sigma) >= best * (1.0 - 1e-9));
  }
}

BOOST_AUTO_TEST_CASE(ill_conditioned_inputs_still_land_on_the_bound) {
  std::mt19937_64 g(6);
  for (int d : {2, 10}) {
    const Eigen::MatrixXd old = RandomSpd(d, 1e-6, 1e3, g), sigma = RandomSpd(d, 1e-7, 1e4, g);
    KlProjection p(Options(0.01, 1e-4));
    const CovarianceProjection r = p.ProjectCovariance(sigma, old);
    BOOST_TEST_CONTEXT("d " << d) {
      BOOST_REQUIRE(r.active);
      BOOST_TEST(!r.fallback);
      BOOST_TEST(r.covariance.allFinite());
      BOOST_TEST(std::abs(r.kl_after - 1e-4) <= 1e-9 * 1e-4);
    }
  }
}

BOOST_AUTO_TEST_CASE(a_failed_solve_returns_the_old_covariance_and_is_counted) {
  std::mt19937_64 g(7);
  const Eigen::MatrixXd old = RandomSpd(4, 0.3, 3.0, g), sigma = RandomSpd(4, 0.01, 30.0, g);
  KlProjectionOptions o = Options(0.01, 1e-4);
  o.solver.max_evaluations = 1;  // no backend reaches the bound in one evaluation
  o.solver.polish_iterations = 0;
  KlProjection p(o);
  const CovarianceProjection r = p.ProjectCovariance(sigma, old);
  BOOST_TEST(r.active);
  BOOST_TEST(r.fallback);
  BOOST_TEST((r.covariance.array() == Eigen::MatrixXd(0.5 * (old + old.transpose())).array()).all());
  BOOST_TEST(p.stats().fallbacks == 1);
  BOOST_TEST(!p.stats().last_failure.empty());
  BOOST_TEST(p.CovarianceBackward(r, RandomSymmetric(4, g)).cwiseAbs().maxCoeff() == 0.0);
}

BOOST_DATA_TEST_CASE(covariance_backward_matches_finite_differences,
                     bdata::make({2, 5, 9}) * bdata::make({false, true}), d, diagonal) {
  for (double eps : {1e-3, 0.05}) {
    BOOST_TEST_CONTEXT("eps " << eps) { BOOST_TEST(BackwardError(d, diagonal, eps, 10u + d) < 1e-6); }
  }
}

// ---------------------------------------------------------------- mean projection

BOOST_AUTO_TEST_CASE(means_land_on_the_bound_and_inside_rows_are_unchanged) {
  std::mt19937_64 g(8);
  const int d = 6, n = 40;
  const double eps = 0.01;
  const Eigen::MatrixXd old_cov = RandomSpd(d, 0.2, 3.0, g);
  const Eigen::MatrixXd l = CholeskyOrThrowForTest(old_cov);
  const Eigen::MatrixXd old_means = RandomMatrix(n, d, g);
  Eigen::MatrixXd means = old_means + 0.1 * RandomMatrix(n, d, g) * l.transpose();
  means.topRows(5) = old_means.topRows(5) + 1e-3 * RandomMatrix(5, d, g);  // inside
  KlProjection p(Options(eps, 1e-3));
  const moeps::MeanProjection r = p.ProjectMeans(means, old_means, l);
  int active = 0;
  for (int i = 0; i < n; ++i) {
    const Eigen::VectorXd delta = (means.row(i) - old_means.row(i)).transpose();
    const double kl = 0.5 * delta.dot(old_cov.ldlt().solve(delta));
    const Eigen::VectorXd dp = (r.means.row(i) - old_means.row(i)).transpose();
    const double klp = 0.5 * dp.dot(old_cov.ldlt().solve(dp));
    BOOST_TEST_CONTEXT("row " << i) {
      BOOST_TEST(std::abs(r.kl(i) - kl) <= 1e-12 * kl);
      if (kl > eps) {
        ++active;
        BOOST_TEST(std::abs(klp - eps) <= 1e-12 * eps);
      } else {
        BOOST_TEST((r.means.row(i).array() == means.row(i).array()).all());
      }
    }
  }
  BOOST_TEST(active == r.active);
  BOOST_TEST(active >= 30);
  BOOST_TEST(p.stats().mean_rows == n);
  BOOST_TEST(p.stats().mean_active == active);
}

BOOST_AUTO_TEST_CASE(mean_backward_matches_finite_differences) {
  std::mt19937_64 g(9);
  const int d = 4, n = 6;
  const Eigen::MatrixXd l = CholeskyOrThrowForTest(RandomSpd(d, 0.2, 3.0, g));
  const Eigen::MatrixXd old_means = RandomMatrix(n, d, g);
  Eigen::MatrixXd means = old_means + 0.3 * RandomMatrix(n, d, g);
  means.row(0) = old_means.row(0) + 1e-3 * RandomMatrix(1, d, g);  // an inactive row
  KlProjection p(Options(0.01, 1e-3));
  const Eigen::MatrixXd w = RandomMatrix(n, d, g);
  const moeps::MeanProjection r = p.ProjectMeans(means, old_means, l);
  const Eigen::MatrixXd grad = p.MeanBackward(r, l, w);
  BOOST_TEST((grad.row(0).array() == w.row(0).array()).all());
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < d; ++j) {
      const double h = 1e-6;
      Eigen::MatrixXd mp = means, mm = means;
      mp(i, j) += h;
      mm(i, j) -= h;
      const double fd = ((w.array() * p.ProjectMeans(mp, old_means, l).means.array()).sum() -
                         (w.array() * p.ProjectMeans(mm, old_means, l).means.array()).sum()) /
                        (2 * h);
      BOOST_TEST(std::abs(fd - grad(i, j)) <= 1e-7 * std::max(1.0, std::abs(grad(i, j))));
    }
}

// ---------------------------------------------------------------- Cholesky parameterisation

BOOST_AUTO_TEST_CASE(cholesky_gradients_match_finite_differences) {
  std::mt19937_64 g(11);
  const int d = 5;
  const Eigen::MatrixXd sigma = RandomSpd(d, 0.3, 3.0, g);
  const Eigen::MatrixXd l = CholeskyOrThrowForTest(sigma);
  const Eigen::MatrixXd w = RandomSymmetric(d, g);
  Eigen::MatrixXd wl = RandomMatrix(d, d, g);
  wl = Eigen::MatrixXd(wl.triangularView<Eigen::Lower>());
  // l(L) = <W, L L^T>: dl/dL against differences in each lower entry.
  const Eigen::MatrixXd gl = moeps::CovarianceToCholeskyGradient(l, w);
  // l(Sigma) = <W_L, chol(Sigma)>: dl/dSigma against symmetric differences.
  const Eigen::MatrixXd gs = moeps::CholeskyToCovarianceGradient(l, wl);
  for (int j = 0; j < d; ++j)
    for (int i = j; i < d; ++i) {
      const double h = 1e-6;
      Eigen::MatrixXd lp = l, lm = l;
      lp(i, j) += h;
      lm(i, j) -= h;
      const double fd =
          ((w.array() * (lp * lp.transpose()).array()).sum() - (w.array() * (lm * lm.transpose()).array()).sum()) /
          (2 * h);
      BOOST_TEST(std::abs(fd - gl(i, j)) <= 1e-7 * std::max(1.0, std::abs(gl(i, j))));
      Eigen::MatrixXd e = Eigen::MatrixXd::Zero(d, d);
      e(i, j) = e(j, i) = 1.0;
      const double fs = ((wl.array() * CholeskyOrThrowForTest(sigma + h * e).array()).sum() -
                         (wl.array() * CholeskyOrThrowForTest(sigma - h * e).array()).sum()) /
                        (2 * h);
      BOOST_TEST(std::abs(fs - (gs.array() * e.array()).sum()) <= 1e-7 * std::max(1.0, std::abs(fs)));
    }
  BOOST_TEST((gl.triangularView<Eigen::StrictlyUpper>().toDenseMatrix().array() == 0.0).all());
  BOOST_TEST(moeps_test::RelativeError(gs, gs.transpose()) <= 1e-15);
}

// ---------------------------------------------------------------- bad input

BOOST_AUTO_TEST_CASE(bad_input_is_rejected_by_name) {
  BOOST_CHECK_EXCEPTION(KlProjection(Options(0.0, 1e-3)), std::invalid_argument, MessageHas({"epsilon_mean", "0"}));
  BOOST_CHECK_EXCEPTION(KlProjection(Options(0.01, -1.0)), std::invalid_argument, MessageHas({"epsilon_cov", "-1"}));
  KlProjection p(Options(0.01, 1e-3));
  const Eigen::MatrixXd eye = Eigen::MatrixXd::Identity(3, 3);
  Eigen::MatrixXd bad = eye;
  bad(2, 2) = -1.0;
  BOOST_CHECK_EXCEPTION(p.ProjectCovariance(bad, eye), std::invalid_argument,
                        MessageHas({"covariance", "not positive definite"}));
  BOOST_CHECK_EXCEPTION(p.ProjectCovariance(eye, bad), std::invalid_argument,
                        MessageHas({"old_covariance", "not positive definite"}));
  BOOST_CHECK_EXCEPTION(p.ProjectCovariance(eye, Eigen::MatrixXd::Identity(2, 2)), std::invalid_argument,
                        MessageHas({"covariance rows", "3"}));
  Eigen::MatrixXd nan = eye;
  nan(0, 1) = std::nan("");
  BOOST_CHECK_EXCEPTION(p.ProjectCovariance(nan, eye), std::invalid_argument, MessageHas({"covariance"}));
  BOOST_CHECK_EXCEPTION(p.ProjectVariances(Eigen::Vector3d(1, 0, 1), Eigen::Vector3d::Ones()), std::invalid_argument,
                        MessageHas({"variances(1)", "0"}));
  BOOST_CHECK_EXCEPTION(p.ProjectMeans(Eigen::MatrixXd::Zero(2, 3), Eigen::MatrixXd::Zero(3, 3), eye),
                        std::invalid_argument, MessageHas({"old_means"}));
  BOOST_CHECK_EXCEPTION(p.ProjectMeans(Eigen::MatrixXd::Zero(2, 3), Eigen::MatrixXd::Zero(2, 3), -eye),
                        std::invalid_argument, MessageHas({"old_cholesky(0,0)", "-1"}));
}

// ---------------------------------------------------------------- moeps validate

BOOST_AUTO_TEST_CASE(the_validate_checks_of_the_projection_pass) {
  int found = 0;
  for (const auto& c : moeps::validation::RunCoreChecks()) {
    if (c.name.rfind("projection", 0) != 0) continue;
    ++found;
    BOOST_TEST_CONTEXT(c.name << ": " << c.detail) {
      BOOST_TEST(c.passed);
      BOOST_TEST(c.value <= c.tolerance);
    }
  }
  // KL at the bound, backward, MORE, fallbacks, the two mean checks; backends and the primal when built.
  BOOST_TEST(found >= 6);
}
