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
  Eigen::MatrixXd f;  // features x samples, one contiguous column per sample
  QuadraticFeatures(z, &f);
  const Eigen::Index nf = f.rows();
  const Eigen::VectorXd w = w_in.size() > 0 ? Eigen::VectorXd(w_in) : Eigen::VectorXd::Ones(n);
  const double wsum = w.sum();

  // Weighted z-scoring of features and targets: one pass for the means, one for the variances, one to
  // scale (each a sweep over contiguous columns); the sqrt(weight) of each sample is folded in.
  const Eigen::VectorXd fmean = (f * w) / wsum;
  Eigen::VectorXd fvar = Eigen::VectorXd::Zero(nf);
  for (Eigen::Index s = 0; s < n; ++s) {
    auto col = f.col(s);
    col -= fmean;
    fvar += w(s) * col.cwiseAbs2();
  }
  Eigen::VectorXd inv_std(nf);
  for (Eigen::Index i = 0; i < nf; ++i) {
    const double sd = std::sqrt(fvar(i) / wsum);
    inv_std(i) = sd > 1e-300 ? 1.0 / sd : 0.0;  // a constant feature drops out (coefficient 0)
  }
  const double ymean = y.dot(w) / wsum;
  double ystd = std::sqrt((y.array() - ymean).square().matrix().dot(w) / wsum);
  const bool flat = !(ystd > 1e-300);
  if (flat) ystd = 1.0;
  Eigen::VectorXd yw(n);
  for (Eigen::Index s = 0; s < n; ++s) {
    const double sw = std::sqrt(w(s));
    f.col(s).array() *= sw * inv_std.array();
    yw(s) = sw * (y(s) - ymean) / ystd;
  }

  // (F F^T + lambda wsum I) beta = F y, lower triangle only; standardised features have diag(F F^T) = wsum.
  Eigen::MatrixXd normal = Eigen::MatrixXd::Zero(nf, nf);
  normal.selfadjointView<Eigen::Lower>().rankUpdate(f);
  normal.diagonal().array() += options_.ridge * wsum;
  for (Eigen::Index i = 0; i < nf; ++i)
    if (inv_std(i) == 0) normal(i, i) = 1.0;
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
    // Only reachable with ridge = 0 and collinear features: fall back to a pivoting solve.
    beta = normal.selfadjointView<Eigen::Lower>().ldlt().solve(rhs);
    fit.diagnostics.message = "normal equations singular: LDLT fallback";
  }
  // Undo the scalings: coefficient_i = ystd * beta_i / std_i; bias = ymean - sum coefficient_i mean_i.
  Eigen::VectorXd coef = flat ? Eigen::VectorXd::Zero(nf) : Eigen::VectorXd(ystd * beta.cwiseProduct(inv_std));
  const double bias = ymean - coef.dot(fmean);
  fit.model = ModelFromCoefficients(dim, coef, bias);

  // Weighted R^2 on the fitted samples, from the standardised system: 1 - |F^T beta - y|^2 / |y|^2.
  const double sst = yw.squaredNorm();
  fit.diagnostics.r_squared = (flat || sst <= 0) ? 1.0 : 1.0 - (f.transpose() * beta - yw).squaredNorm() / sst;
  return fit;
}

}  // namespace moeps
