#include "moeps/objectives/surrogate_ridge.h"

#include <cmath>

#include <Eigen/Cholesky>

#include "moeps/solvers/check.h"

namespace moeps {

bool QuadraticRidgeOptions::IsValid(std::string* why) const {
  if (!(ridge >= 0) || !std::isfinite(ridge)) {
    if (why) *why = FieldMessage("surrogate.ridge", ridge, "must be >= 0 and finite");
    return false;
  }
  return true;
}

QuadraticRidge::QuadraticRidge(QuadraticRidgeOptions options) : options_(options) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument(why);
}

QuadraticFit QuadraticRidge::DoFit(const Eigen::Ref<const Eigen::MatrixXd>& z, const Eigen::Ref<const Eigen::VectorXd>& y,
                                   const Eigen::Ref<const Eigen::VectorXd>& w_in) const {
  const int dim = static_cast<int>(z.cols());
  const Eigen::Index n = z.rows();
  Eigen::MatrixXd f;  // features x samples
  QuadraticFeatures(z, &f);
  const Eigen::Index nf = f.rows();
  const Eigen::VectorXd w = w_in.size() > 0 ? Eigen::VectorXd(w_in) : Eigen::VectorXd::Ones(n);
  const double wsum = w.sum();

  // Weighted z-scoring of features and targets.
  const Eigen::VectorXd fmean = (f * w) / wsum;
  f.colwise() -= fmean;
  Eigen::VectorXd fstd = ((f.array().square().matrix() * w) / wsum).array().sqrt();
  const double ymean = y.dot(w) / wsum;
  Eigen::VectorXd yc = y.array() - ymean;
  double ystd = std::sqrt(yc.array().square().matrix().dot(w) / wsum);
  const bool flat = !(ystd > 1e-300);
  if (flat) ystd = 1.0;
  for (Eigen::Index i = 0; i < nf; ++i) fstd(i) = fstd(i) > 1e-300 ? fstd(i) : 0.0;
  const Eigen::VectorXd sw = w.array().sqrt();
  for (Eigen::Index i = 0; i < nf; ++i) {
    const double s = fstd(i) > 0 ? 1.0 / fstd(i) : 0.0;  // a constant feature drops out (coefficient 0)
    f.row(i) *= s;
  }
  f = f * sw.asDiagonal();
  const Eigen::VectorXd yw = yc.cwiseProduct(sw) / ystd;

  // (F F^T + lambda I) beta = F y, lower triangle only.
  Eigen::MatrixXd normal = Eigen::MatrixXd::Zero(nf, nf);
  normal.selfadjointView<Eigen::Lower>().rankUpdate(f);
  normal.diagonal().array() += options_.ridge * wsum;  // standardised features: diag(F F^T) = sum of weights
  for (Eigen::Index i = 0; i < nf; ++i)
    if (fstd(i) == 0) normal(i, i) = 1.0;
  const Eigen::VectorXd rhs = f * yw;
  Eigen::LLT<Eigen::MatrixXd, Eigen::Lower> llt(normal);
  QuadraticFit fit;
  fit.diagnostics.fitter = name();
  fit.diagnostics.num_samples = static_cast<int>(n);
  fit.diagnostics.num_features = static_cast<int>(nf + 1);
  fit.diagnostics.target_std = flat ? 0.0 : ystd;
  Eigen::VectorXd beta;
  if (llt.info() == Eigen::Success) {
    beta = llt.solve(rhs);
  } else {
    // Only reachable with ridge = 0 and collinear features: fall back to a rank-revealing solve.
    beta = normal.selfadjointView<Eigen::Lower>().ldlt().solve(rhs);
    fit.diagnostics.message = "normal equations singular: LDLT fallback";
  }
  // Undo the scalings: coefficient_i = ystd * beta_i / fstd_i; bias = ymean - sum coefficient_i fmean_i.
  Eigen::VectorXd coef(nf);
  for (Eigen::Index i = 0; i < nf; ++i) coef(i) = fstd(i) > 0 ? ystd * beta(i) / fstd(i) : 0.0;
  if (flat) coef.setZero();
  const double bias = ymean - coef.dot(fmean);
  fit.model = ModelFromCoefficients(dim, coef, bias);

  // Weighted R^2 on the fitted samples (residuals from the standardised system).
  const Eigen::VectorXd resid = f.transpose() * beta - yw;
  const double sse = resid.squaredNorm();
  const double sst = yw.squaredNorm();
  fit.diagnostics.r_squared = (flat || sst <= 0) ? 1.0 : 1.0 - sse / sst;
  return fit;
}

}  // namespace moeps
