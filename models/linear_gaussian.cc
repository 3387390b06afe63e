#include "moeps/models/linear_gaussian.h"

#include "moeps/models/gaussian.h"
#include "moeps/models/linalg.h"
#include "moeps/common/check.h"

namespace moeps {

LinearGaussian::LinearGaussian(const Eigen::MatrixXd& gain, const Eigen::VectorXd& offset,
                               const Eigen::MatrixXd& covariance) {
  RequireFinite("linear_gaussian.offset", offset);
  RequireRows("linear_gaussian.gain", gain, offset.size(), -1);
  RequireFinite("linear_gaussian.gain", gain);
  RequireRows("linear_gaussian.covariance", covariance, offset.size(), offset.size());
  chol_ = CholeskyOrThrow("linear_gaussian.covariance", covariance);
  gain_ = gain;
  offset_ = offset;
  log_det_ = LogDetFromCholesky(chol_);
}

LinearGaussian LinearGaussian::FromCholesky(const Eigen::MatrixXd& gain, const Eigen::VectorXd& offset,
                                            const Eigen::MatrixXd& cholesky) {
  RequireRows("linear_gaussian.gain", gain, offset.size(), -1);
  RequireFinite("linear_gaussian.gain", gain);
  const Gaussian g = Gaussian::FromCholesky(offset, cholesky);  // checks offset and the factor
  LinearGaussian lg;
  lg.gain_ = gain;
  lg.offset_ = offset;
  lg.chol_ = g.cholesky();
  lg.log_det_ = g.log_det_covariance();
  return lg;
}

Eigen::MatrixXd LinearGaussian::precision() const {
  const Eigen::MatrixXd inv_l = chol_.triangularView<Eigen::Lower>().solve(Eigen::MatrixXd::Identity(dim(), dim()));
  return inv_l.transpose() * inv_l;
}

Eigen::MatrixXd LinearGaussian::Mean(const Eigen::Ref<const Eigen::MatrixXd>& contexts) const {
  RequireRows("contexts", contexts, -1, context_dim());
  return (contexts * gain_.transpose()).rowwise() + offset_.transpose();
}

Eigen::MatrixXd LinearGaussian::Sample(const Eigen::Ref<const Eigen::MatrixXd>& contexts, Rng& rng) const {
  const Eigen::MatrixXd z = rng.StandardNormal(static_cast<int>(contexts.rows()), dim());
  return Mean(contexts) + z * chol_.transpose();
}

Eigen::VectorXd LinearGaussian::LogDensity(const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                                           const Eigen::Ref<const Eigen::MatrixXd>& theta) const {
  RequireRows("theta", theta, contexts.rows(), dim());
  const Eigen::MatrixXd centred = (theta - Mean(contexts)).transpose();
  const Eigen::MatrixXd z = chol_.triangularView<Eigen::Lower>().solve(centred);
  return (-0.5 * z.colwise().squaredNorm().array() - 0.5 * (dim() * kLog2Pi + log_det_)).matrix().transpose();
}

double LinearGaussian::Entropy() const { return 0.5 * (dim() * (kLog2Pi + 1.0) + log_det_); }

double LinearGaussian::ExpectedKL(const LinearGaussian& other,
                                  const Eigen::Ref<const Eigen::MatrixXd>& contexts) const {
  MOEPS_REQUIRE(other.dim() == dim(), "other.dim()", other.dim(), "must equal dim() = " + std::to_string(dim()));
  MOEPS_REQUIRE(other.context_dim() == context_dim(), "other.context_dim()", other.context_dim(),
                "must equal context_dim() = " + std::to_string(context_dim()));
  MOEPS_REQUIRE(contexts.rows() >= 1, "contexts.rows()", contexts.rows(), "must be >= 1");
  const auto lo = other.chol_.triangularView<Eigen::Lower>();
  const Eigen::MatrixXd m = lo.solve(chol_);
  const Eigen::MatrixXd dm = lo.solve((other.Mean(contexts) - Mean(contexts)).transpose());
  return 0.5 * (m.squaredNorm() + dm.squaredNorm() / contexts.rows() - dim() + other.log_det_ - log_det_);
}

}  // namespace moeps
