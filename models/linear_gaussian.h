// Linear-conditional Gaussian pi(theta | c) = N(theta | K c + k, Sigma), K d x m, Sigma by its lower
// Cholesky factor. SVSL's component pi(theta|c,o) (paper Sec. 3, docs/formulas.md Sec. 1); contextual MORE's q.
// Contexts and parameters are rows: C is N x m, Theta is N x d.
#pragma once

#include <Eigen/Core>

#include "moeps/models/random.h"

namespace moeps {

class LinearGaussian {
 public:
  LinearGaussian() = default;
  // Throws std::invalid_argument on size mismatch, non-finite entries or a covariance that is not PD.
  LinearGaussian(const Eigen::MatrixXd& gain, const Eigen::VectorXd& offset, const Eigen::MatrixXd& covariance);
  static LinearGaussian FromCholesky(const Eigen::MatrixXd& gain, const Eigen::VectorXd& offset,
                                     const Eigen::MatrixXd& cholesky);

  int dim() const { return static_cast<int>(offset_.size()); }        // d
  int context_dim() const { return static_cast<int>(gain_.cols()); }  // m
  const Eigen::MatrixXd& gain() const { return gain_; }               // K
  const Eigen::VectorXd& offset() const { return offset_; }           // k
  const Eigen::MatrixXd& cholesky() const { return chol_; }
  Eigen::MatrixXd covariance() const { return chol_ * chol_.transpose(); }
  Eigen::MatrixXd precision() const;
  double log_det_covariance() const { return log_det_; }

  // N x d conditional means K c_i + k.
  Eigen::MatrixXd Mean(const Eigen::Ref<const Eigen::MatrixXd>& contexts) const;
  // One draw per context row.
  Eigen::MatrixXd Sample(const Eigen::Ref<const Eigen::MatrixXd>& contexts, Rng& rng) const;
  // log N(theta_i | K c_i + k, Sigma) per row.
  Eigen::VectorXd LogDensity(const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                             const Eigen::Ref<const Eigen::MatrixXd>& theta) const;
  // Entropy of pi(theta|c) (the same for every c).
  double Entropy() const;
  // (1/N) sum_i KL(this(.|c_i) || other(.|c_i)).
  double ExpectedKL(const LinearGaussian& other, const Eigen::Ref<const Eigen::MatrixXd>& contexts) const;

 private:
  Eigen::MatrixXd gain_;
  Eigen::VectorXd offset_;
  Eigen::MatrixXd chol_;
  double log_det_ = 0.0;
};

}  // namespace moeps
