#include "moeps/objectives/surrogate.h"

#include <cmath>

#include <Eigen/Cholesky>

#include "moeps/models/linalg.h"
#include "moeps/common/check.h"

namespace moeps {

Eigen::VectorXd QuadraticModel::Evaluate(const Eigen::Ref<const Eigen::MatrixXd>& x) const {
  RequireRows("x", x, -1, dim());
  return (-0.5 * ((x * A).cwiseProduct(x)).rowwise().sum() + x * a).array() + a0;
}

Eigen::VectorXd ContextualQuadraticModel::Evaluate(const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                                                   const Eigen::Ref<const Eigen::MatrixXd>& theta) const {
  RequireRows("contexts", contexts, -1, context_dim());
  RequireRows("theta", theta, contexts.rows(), dim());
  const Eigen::VectorXd tt = -0.5 * ((theta * A).cwiseProduct(theta)).rowwise().sum();
  const Eigen::VectorXd tc = ((contexts * B.transpose()).rowwise() + a.transpose()).cwiseProduct(theta).rowwise().sum();
  const Eigen::VectorXd cc = -0.5 * ((contexts * F).cwiseProduct(contexts)).rowwise().sum() + contexts * f;
  return (tt + tc + cc).array() + f0;
}

namespace {

// RequireFinite's check with a vectorised test first (0 * x is NaN exactly where x is not finite): the
// element-wise search that names the offending entry runs only when there is one.
void CheckFinite(const char* field, const Eigen::Ref<const Eigen::MatrixXd>& x) {
  if (!((x.array() * 0.0).sum() == 0.0)) RequireFinite(field, x);
}

}  // namespace

int QuadraticFeatureCount(int dim) { return dim * (dim + 1) / 2 + dim + 1; }
int RecommendedSampleCount(int dim) { return static_cast<int>(std::floor(1.5 * QuadraticFeatureCount(dim))); }

void ValidateSamples(const Eigen::Ref<const Eigen::MatrixXd>& x, const Eigen::Ref<const Eigen::VectorXd>& y,
                     const Eigen::Ref<const Eigen::VectorXd>& w, int min_samples) {
  MOEPS_REQUIRE(y.size() == x.rows(), "rewards.size()", y.size(),
                "must equal the number of samples (" + std::to_string(x.rows()) + ")");
  CheckFinite("samples", x);
  CheckFinite("rewards", y);
  if (w.size() > 0) {
    MOEPS_REQUIRE(w.size() == x.rows(), "weights.size()", w.size(),
                  "must equal the number of samples (" + std::to_string(x.rows()) + ")");
    CheckFinite("weights", w);
    for (Eigen::Index i = 0; i < w.size(); ++i)
      MOEPS_REQUIRE(w(i) >= 0, "weights(" + std::to_string(i) + ")", w(i), "must be >= 0");
  }
  const Eigen::Index positive = w.size() > 0 ? (w.array() > 0).count() : x.rows();
  MOEPS_REQUIRE(
      positive >= min_samples, "number of samples with positive weight", positive,
      "a quadratic in " + std::to_string(x.cols()) + " dimensions needs at least " + std::to_string(min_samples));
}

QuadraticFit QuadraticFitter::Fit(const Eigen::Ref<const Eigen::MatrixXd>& z,
                                  const Eigen::Ref<const Eigen::VectorXd>& y,
                                  const Eigen::Ref<const Eigen::VectorXd>& w) const {
  MOEPS_REQUIRE(z.cols() >= 1, "samples.cols()", z.cols(), "must be >= 1");
  ValidateSamples(z, y, w, QuadraticFeatureCount(static_cast<int>(z.cols())));
  return DoFit(z, y, w);
}

void QuadraticFeatures(const Eigen::Ref<const Eigen::MatrixXd>& z, Eigen::MatrixXd* f) {
  const Eigen::Index n = z.rows(), dim = z.cols();
  const Eigen::Index nf = dim * (dim + 1) / 2 + dim;
  const Eigen::MatrixXd zt = z.transpose();  // one contiguous column per sample
  f->resize(nf, n);
  for (Eigen::Index s = 0; s < n; ++s) {
    const auto zs = zt.col(s);
    auto col = f->col(s);
    Eigen::Index k = 0;
    for (Eigen::Index i = 0; i < dim; ++i) {
      col.segment(k, dim - i) = zs(i) * zs.tail(dim - i);
      k += dim - i;
    }
    col.tail(dim) = zs;
  }
}

QuadraticModel ModelFromCoefficients(int dim, const Eigen::Ref<const Eigen::VectorXd>& beta, double bias) {
  MOEPS_CHECK(beta.size() == dim * (dim + 1) / 2 + dim, "coefficient count");
  QuadraticModel m;
  m.A.resize(dim, dim);
  m.a.resize(dim);
  Eigen::Index k = 0;
  for (int i = 0; i < dim; ++i)
    for (int j = i; j < dim; ++j) {
      const double b = beta(k++);
      if (i == j) m.A(i, i) = -2.0 * b;
      else m.A(i, j) = m.A(j, i) = -b;
    }
  for (int i = 0; i < dim; ++i) m.a(i) = beta(k++);
  m.a0 = bias;
  return m;
}

namespace {

// The model in z = W (x - t) mapped back to x (docs/formulas.md Sec. 3): A_x = W^T A_z W, a_x = W^T a_z + A_x t,
// a0_x = a0 - a_z^T W t - 1/2 t^T A_x t. (Coefficient-based products: at these sizes Eigen's blocked GEMM
// costs more in packing than in arithmetic.)
QuadraticModel Unwhiten(const QuadraticModel& mz, const Eigen::MatrixXd& W, const Eigen::VectorXd& t) {
  QuadraticModel mx;
  const Eigen::MatrixXd AW = mz.A.lazyProduct(W);
  mx.A = W.transpose().lazyProduct(AW);
  mx.A = 0.5 * (mx.A + mx.A.transpose());
  mx.a = W.transpose() * mz.a + mx.A * t;
  mx.a0 = mz.a0 - mz.a.dot(W * t) - 0.5 * t.dot(mx.A * t);
  return mx;
}

// The inverse of a lower-triangular matrix by forward substitution, column by column.
Eigen::MatrixXd LowerInverse(const Eigen::MatrixXd& L) {
  const Eigen::Index n = L.rows();
  Eigen::MatrixXd inv = Eigen::MatrixXd::Zero(n, n);
  for (Eigen::Index j = 0; j < n; ++j) {
    inv(j, j) = 1.0 / L(j, j);
    for (Eigen::Index i = j + 1; i < n; ++i) {
      double s = 0;
      for (Eigen::Index k = j; k < i; ++k) s += L(i, k) * inv(k, j);
      inv(i, j) = -s / L(i, i);
    }
  }
  return inv;
}

// The whitened inputs, reused across fits on the same thread (a step at a fixed size allocates nothing here).
Eigen::MatrixXd& WhitenedBuffer(Eigen::Index rows, Eigen::Index cols) {
  thread_local Eigen::MatrixXd z;
  if (z.rows() != rows || z.cols() != cols) z.resize(rows, cols);
  return z;
}

bool IsPositiveDefinite(const Eigen::MatrixXd& a) {
  if (a.size() == 0) return true;
  Eigen::LLT<Eigen::MatrixXd> llt(a);
  return llt.info() == Eigen::Success && (llt.matrixLLT().diagonal().array() > 0).all();
}

}  // namespace

QuadraticFit FitGaussianSurrogate(const QuadraticFitter& fitter, const Gaussian& old,
                                  const Eigen::Ref<const Eigen::MatrixXd>& x,
                                  const Eigen::Ref<const Eigen::VectorXd>& y,
                                  const Eigen::Ref<const Eigen::VectorXd>& w) {
  RequireRows("samples", x, -1, old.dim());
  CheckFinite("samples", x);
  const Eigen::MatrixXd W = LowerInverse(old.cholesky());
  const Eigen::MatrixXd W_t = W.transpose();
  const Eigen::MatrixXd centred = x.rowwise() - old.mean().transpose();
  Eigen::MatrixXd& z = WhitenedBuffer(x.rows(), x.cols());
  z = centred.lazyProduct(W_t);
  QuadraticFit fit = fitter.Fit(z, y, w);
  fit.model = Unwhiten(fit.model, W, old.mean());
  fit.diagnostics.concave = IsPositiveDefinite(fit.model.A);
  return fit;
}

ContextualQuadraticFit FitContextualSurrogate(const QuadraticFitter& fitter, const LinearGaussian& old,
                                              const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                                              const Eigen::Ref<const Eigen::MatrixXd>& theta,
                                              const Eigen::Ref<const Eigen::VectorXd>& y,
                                              const Eigen::Ref<const Eigen::VectorXd>& w) {
  const int d = old.dim(), m = old.context_dim();
  RequireRows("contexts", contexts, -1, m);
  RequireRows("theta", theta, contexts.rows(), d);
  CheckFinite("contexts", contexts);
  CheckFinite("theta", theta);
  const Eigen::Index n = contexts.rows();
  MOEPS_REQUIRE(n >= 2, "number of samples", n, "must be >= 2");
  const bool weighted = w.size() > 0;
  if (weighted) ValidateSamples(contexts, y, w, 1);
  const double wsum = weighted ? w.sum() : static_cast<double>(n);
  MOEPS_REQUIRE(wsum > 0, "weights sum", wsum, "must be positive");

  // z = W (x - t) with x = [c; theta], W = [[Lc^-1, 0], [-L^-1 K, L^-1]], t = [cbar; K cbar + k], built
  // block by block: z_c = Lc^-1 (c - cbar), z_theta = L^-1 (theta - K c - k).
  Eigen::MatrixXd& z = WhitenedBuffer(n, m + d);
  auto zc = z.leftCols(m);
  auto zt = z.rightCols(d);
  // Context whitening from the weighted sample moments (a tiny jitter keeps it defined for degenerate sets).
  const Eigen::VectorXd cbar = weighted ? Eigen::VectorXd((contexts.transpose() * w) / wsum)
                                        : Eigen::VectorXd(contexts.colwise().mean().transpose());
  zc = contexts.rowwise() - cbar.transpose();
  Eigen::MatrixXd cov(m, m);
  for (int i = 0; i < m; ++i)
    for (int j = 0; j <= i; ++j) {
      const double cij = weighted ? (zc.col(i).array() * zc.col(j).array() * w.array()).sum()
                                  : (zc.col(i).array() * zc.col(j).array()).sum();
      cov(i, j) = cov(j, i) = cij / wsum;
    }
  const double jitter = 1e-12 * std::max(1.0, cov.trace() / std::max(1, m));
  cov.diagonal().array() += jitter;
  Eigen::LLT<Eigen::MatrixXd> lc(cov);
  MOEPS_REQUIRE(lc.info() == Eigen::Success, "contexts", "degenerate",
                "their sample covariance is not positive definite");
  const Eigen::MatrixXd Lc_inv = LowerInverse(lc.matrixL());
  const Eigen::MatrixXd L_inv = LowerInverse(old.cholesky());
  const Eigen::MatrixXd Lc_inv_t = Lc_inv.transpose();
  const Eigen::MatrixXd L_inv_t = L_inv.transpose();
  const Eigen::MatrixXd K_t = old.gain().transpose();
  thread_local Eigen::MatrixXd residual;  // N x d, reused like the whitened buffer
  residual = (theta - contexts.lazyProduct(K_t)).rowwise() - old.offset().transpose();
  zt = residual.lazyProduct(L_inv_t);
  if (m > 0) {
    const Eigen::MatrixXd centred = zc;
    zc = centred.lazyProduct(Lc_inv_t);
  }

  Eigen::MatrixXd W = Eigen::MatrixXd::Zero(m + d, m + d);
  W.topLeftCorner(m, m) = Lc_inv;
  W.bottomLeftCorner(d, m) = -L_inv.lazyProduct(old.gain());
  W.bottomRightCorner(d, d) = L_inv;
  Eigen::VectorXd t(m + d);
  t.head(m) = cbar;
  t.tail(d) = old.gain() * cbar + old.offset();

  QuadraticFit fit = fitter.Fit(z, y, w);
  const QuadraticModel joint = Unwhiten(fit.model, W, t);
  ContextualQuadraticFit out;
  out.diagnostics = fit.diagnostics;
  out.model.A = joint.A.bottomRightCorner(d, d);
  out.model.B = -joint.A.bottomLeftCorner(d, m);
  out.model.a = joint.a.tail(d);
  out.model.F = joint.A.topLeftCorner(m, m);
  out.model.f = joint.a.head(m);
  out.model.f0 = joint.a0;
  out.diagnostics.concave = IsPositiveDefinite(out.model.A);
  return out;
}

}  // namespace moeps
