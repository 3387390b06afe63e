#include "moeps/models/gaussian.h"

#include <cmath>

#include "moeps/models/linalg.h"
#include "moeps/common/check.h"

namespace moeps {

Gaussian::Gaussian(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance) {
  RequireFinite("gaussian.mean", mean);
  RequireRows("gaussian.covariance", covariance, mean.size(), mean.size());
  chol_ = CholeskyOrThrow("gaussian.covariance", covariance);
  mean_ = mean;
  log_det_ = LogDetFromCholesky(chol_);
}

Gaussian Gaussian::FromCholesky(const Eigen::VectorXd& mean, const Eigen::MatrixXd& cholesky) {
  RequireFinite("gaussian.mean", mean);
  RequireRows("gaussian.cholesky", cholesky, mean.size(), mean.size());
  RequireFinite("gaussian.cholesky", cholesky);
  for (Eigen::Index i = 0; i < cholesky.rows(); ++i) {
    MOEPS_REQUIRE(cholesky(i, i) > 0, "gaussian.cholesky(" + std::to_string(i) + ", " + std::to_string(i) + ")",
                  cholesky(i, i), "diagonal must be positive (covariance not positive definite)");
  }
  Gaussian g;
  g.mean_ = mean;
  g.chol_ = cholesky.triangularView<Eigen::Lower>();
  g.log_det_ = LogDetFromCholesky(g.chol_);
  return g;
}

Eigen::MatrixXd Gaussian::precision() const {
  const Eigen::MatrixXd inv_l = chol_.triangularView<Eigen::Lower>().solve(Eigen::MatrixXd::Identity(dim(), dim()));
  return inv_l.transpose() * inv_l;
}

Eigen::MatrixXd Gaussian::Sample(int n, Rng& rng) const {
  MOEPS_REQUIRE(n >= 0, "n", n, "must be >= 0");
  const Eigen::MatrixXd z = rng.StandardNormal(n, dim());
  return (z * chol_.transpose()).rowwise() + mean_.transpose();
}

Eigen::VectorXd Gaussian::LogDensity(const Eigen::Ref<const Eigen::MatrixXd>& x) const {
  RequireRows("x", x, -1, dim());
  const Eigen::MatrixXd centred = (x.rowwise() - mean_.transpose()).transpose();
  const Eigen::MatrixXd z = chol_.triangularView<Eigen::Lower>().solve(centred);
  return (-0.5 * z.colwise().squaredNorm().array() - 0.5 * (dim() * kLog2Pi + log_det_)).matrix().transpose();
}

double Gaussian::Entropy() const { return 0.5 * (dim() * (kLog2Pi + 1.0) + log_det_); }

double Gaussian::KL(const Gaussian& other) const {
  MOEPS_REQUIRE(other.dim() == dim(), "other.dim()", other.dim(), "must equal dim() = " + std::to_string(dim()));
  const auto lo = other.chol_.triangularView<Eigen::Lower>();
  const Eigen::MatrixXd m = lo.solve(chol_);                 // L_o^-1 L
  const Eigen::VectorXd dm = lo.solve(other.mean_ - mean_);  // L_o^-1 (mu_o - mu)
  return 0.5 * (m.squaredNorm() + dm.squaredNorm() - dim() + other.log_det_ - log_det_);
}

}  // namespace moeps
