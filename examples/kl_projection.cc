// The KL trust-region projection of a Gaussian proposal (as a policy network would output it) onto the region
// around the old policy: the covariance through its 1-D dual, then the gradient of a loss with respect to the
// proposal by implicit differentiation, checked here against a central finite difference.
#include <cmath>
#include <cstdio>

#include <moeps/objectives/kl_projection.h>

int main() {
  const int d = 4;
  Eigen::MatrixXd old_cov = Eigen::MatrixXd::Identity(d, d);
  Eigen::MatrixXd cov = Eigen::MatrixXd::Identity(d, d);
  for (int i = 0; i < d; ++i) cov(i, i) = 0.5 + 0.5 * i;  // far outside a small trust region
  cov(0, 1) = cov(1, 0) = 0.2;

  moeps::KlProjectionOptions o;  // epsilon_mean, epsilon_cov, solver (exact Newton by default)
  o.epsilon_cov = 0.01;
  moeps::KlProjection projection(o);
  const moeps::CovarianceProjection p = projection.ProjectCovariance(cov, old_cov);
  std::printf("eta = %.6f, KL before %.4f, after %.10f (bound %.2f), %d dual evaluations\n", p.eta, p.kl_before,
              p.kl_after, o.epsilon_cov, p.summary.evaluations);

  // l(Sigma) = sum of the projected covariance's entries; dl/dSigma_00 analytically and by differences.
  const Eigen::MatrixXd ones = Eigen::MatrixXd::Ones(d, d);
  const Eigen::MatrixXd grad = projection.CovarianceBackward(p, ones);
  const double h = 1e-6;
  Eigen::MatrixXd plus = cov, minus = cov;
  plus(0, 0) += h;
  minus(0, 0) -= h;
  const double fd = (projection.ProjectCovariance(plus, old_cov).covariance.sum() -
                     projection.ProjectCovariance(minus, old_cov).covariance.sum()) /
                    (2 * h);
  std::printf("dl/dSigma_00: backward %.8f, finite difference %.8f\n", grad(0, 0), fd);

  const bool ok = p.active && !p.fallback && std::abs(moeps::KlCovariance(p.covariance, old_cov) - 0.01) < 1e-9 &&
                  std::abs(grad(0, 0) - fd) < 1e-6 && projection.stats().fallbacks == 0;
  std::printf("kl_projection: %s\n", ok ? "OK" : "FAILED");
  return ok ? 0 : 1;
}
