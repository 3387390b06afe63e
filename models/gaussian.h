// Gaussian N(mean, covariance), the covariance held by its lower Cholesky factor L (covariance = L L^T).
// Used for MORE's search distribution and SVSL's per-component context distributions pi(c|o).
// Samples are rows: an N x d matrix holds N samples of dimension d.
#pragma once

#include <Eigen/Core>

#include "moeps/models/random.h"

namespace moeps {

class Gaussian {
 public:
  Gaussian() = default;
  // Throws std::invalid_argument if sizes differ, an entry is not finite, or the covariance is not
  // symmetric positive definite (the message says which).
  Gaussian(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance);
  // From a lower-triangular Cholesky factor with a positive diagonal (checked).
  static Gaussian FromCholesky(const Eigen::VectorXd& mean, const Eigen::MatrixXd& cholesky);

  int dim() const { return static_cast<int>(mean_.size()); }
  const Eigen::VectorXd& mean() const { return mean_; }
  const Eigen::MatrixXd& cholesky() const { return chol_; }
  Eigen::MatrixXd covariance() const { return chol_ * chol_.transpose(); }
  Eigen::MatrixXd precision() const;
  double log_det_covariance() const { return log_det_; }

  // n x d samples.
  Eigen::MatrixXd Sample(int n, Rng& rng) const;
  // log N(x_i | mean, cov) for every row x_i of `x` (n x d).
  Eigen::VectorXd LogDensity(const Eigen::Ref<const Eigen::MatrixXd>& x) const;
  // 0.5 log det(2 pi e cov).
  double Entropy() const;
  // KL(this || other).
  double KL(const Gaussian& other) const;

 private:
  Eigen::VectorXd mean_;
  Eigen::MatrixXd chol_;
  double log_det_ = 0.0;
};

}  // namespace moeps
