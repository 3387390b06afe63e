#include "moeps/objectives/surrogate_ridge.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "moeps/common/check.h"
#include "moeps/models/kernels.h"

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

void AddGramLower(const Eigen::MatrixXd& features, Eigen::MatrixXd* normal, GramWorkspace* ws) {
  MOEPS_REQUIRE(normal->rows() == features.cols() && normal->cols() == features.cols(), "normal.rows()", normal->rows(),
                "must equal x.cols() (" + std::to_string(features.cols()) + ") and normal.cols()");
  kernels::GramLower(features.rows(), static_cast<int>(features.cols()), features.data(), features.outerStride(),
                     normal->data(), normal->outerStride(), &ws->pack);
}

namespace {

// Buffers reused across fits on the same thread, so a step at a fixed size allocates nothing here
// (and, without a malloc tuned to keep freed memory, does not page-fault its N x F feature matrix back in).
// They only grow: the memory held is that of the largest fit this thread has done.
struct RidgeWorkspace {
  Eigen::MatrixXd features;  // N x F-1, one column per standardised, sqrt(weight)-scaled feature
  Eigen::MatrixXd normal;    // F-1 x F-1, lower triangle
  Eigen::VectorXd sqrt_w, yw, mean, inv_std, rhs, beta;
  GramWorkspace gram;  // the packing buffers of the normal-equations product
};

// |v|^2 as an array expression. Not v.squaredNorm(): its out-of-line instance for VectorXd is also defined,
// compiled for 16-byte alignment, in the static libceres.a, and the linker keeps one of the two; ours, built
// with -march=native, uses 64-byte aligned AVX-512 loads and crashed Ceres' conjugate-gradient solver.
double SumOfSquares(const Eigen::VectorXd& v) { return v.array().square().sum(); }

RidgeWorkspace& Workspace() {
  thread_local RidgeWorkspace ws;
  return ws;
}

// Resizes only when the size changes (Eigen's resize is a no-op for an unchanged size).
void ResizeIfNeeded(Eigen::MatrixXd* m, Eigen::Index rows, Eigen::Index cols) {
  if (m->rows() != rows || m->cols() != cols) m->resize(rows, cols);
}

}  // namespace

QuadraticFit QuadraticRidge::DoFit(const Eigen::Ref<const Eigen::MatrixXd>& z,
                                   const Eigen::Ref<const Eigen::VectorXd>& y,
                                   const Eigen::Ref<const Eigen::VectorXd>& w) const {
  const int dim = static_cast<int>(z.cols());
  const Eigen::Index n = z.rows();
  const Eigen::Index nf = dim * (dim + 1) / 2 + dim;  // without the bias
  const bool weighted = w.size() > 0;
  const double wsum = weighted ? w.sum() : static_cast<double>(n);
  RidgeWorkspace& ws = Workspace();
  ResizeIfNeeded(&ws.features, n, nf);
  ResizeIfNeeded(&ws.normal, nf, nf);
  ws.yw.resize(n);
  ws.mean.resize(nf);
  ws.inv_std.resize(nf);
  ws.rhs.resize(nf);
  if (weighted) ws.sqrt_w = w.cwiseSqrt();

  // Targets: weighted z-scoring, with the sqrt(weight) of each sample folded in.
  const double ymean = (weighted ? y.dot(w) : y.sum()) / wsum;
  const Eigen::ArrayXd yc = y.array() - ymean;
  double ystd = std::sqrt((weighted ? (yc.square() * w.array()).sum() : yc.square().sum()) / wsum);
  const bool flat = !(ystd > 1e-300);
  if (flat) ystd = 1.0;
  if (weighted) ws.yw = (ws.sqrt_w.array() * yc / ystd).matrix();
  else ws.yw = (yc / ystd).matrix();

  // Features [z_i z_j (i <= j), z_i] (the layout of QuadraticFeatures), built one column at a time and, while
  // the column is in cache, centred, scaled to unit weighted variance and sqrt(weight), and multiplied into
  // F^T W y: one sweep over the N x F matrix in all.
  Eigen::Index k = 0;
  auto feature = [&](auto&& values) {
    auto col = ws.features.col(k);
    col = values;
    const double mean = (weighted ? col.dot(w) : col.sum()) / wsum;
    col.array() -= mean;
    const double var = (weighted ? (col.array().square() * w.array()).sum() : col.squaredNorm()) / wsum;
    const double sd = std::sqrt(var);
    const double inv = sd > 1e-300 ? 1.0 / sd : 0.0;  // a constant feature drops out (coefficient 0)
    if (weighted) col.array() *= ws.sqrt_w.array() * inv;
    else col *= inv;
    ws.mean(k) = mean;
    ws.inv_std(k) = inv;
    ws.rhs(k) = col.dot(ws.yw);
    ++k;
  };
  for (int i = 0; i < dim; ++i)
    for (int j = i; j < dim; ++j) feature(z.col(i).cwiseProduct(z.col(j)));
  for (int i = 0; i < dim; ++i) feature(z.col(i));

  // (F F^T + lambda wsum I) beta = F y, lower triangle only; standardised features have diag(F F^T) = wsum.
  ws.normal.triangularView<Eigen::Lower>().setZero();
  AddGramLower(ws.features, &ws.normal, &ws.gram);
  const double lambda = options_.ridge * wsum;
  ws.normal.diagonal().array() += lambda;
  for (Eigen::Index i = 0; i < nf; ++i)
    if (ws.inv_std(i) == 0) ws.normal(i, i) = 1.0;

  QuadraticFit fit;
  fit.diagnostics.fitter = name();
  fit.diagnostics.num_samples = static_cast<int>(n);
  fit.diagnostics.num_features = static_cast<int>(nf + 1);
  fit.diagnostics.target_std = flat ? 0.0 : ystd;
  const double sst = SumOfSquares(ws.yw);
  double rss;
  // Cholesky in place (models/kernels.h): the lower triangle becomes L.
  if (kernels::CholeskyLower(static_cast<int>(nf), ws.normal.data(), ws.normal.outerStride())) {
    const Eigen::MatrixXd& factor = ws.normal;
    const auto lower = factor.triangularView<Eigen::Lower>();
    ws.beta = lower.solve(ws.rhs);
    lower.transpose().solveInPlace(ws.beta);
    // Weighted residual sum of squares from the normal equations (no pass over the samples):
    // |F^T b - y|^2 = y^T y - 2 b^T F y + b^T F F^T b, with b^T (F F^T + lambda I) b = |L^T b|^2. Constant
    // features have b_i = 0, so their diagonal entry 1 does not enter.
    const Eigen::VectorXd ltb = lower.transpose() * ws.beta;
    rss = sst - 2.0 * ws.beta.dot(ws.rhs) + SumOfSquares(ltb) - lambda * SumOfSquares(ws.beta);
  } else {
    // Only reachable with ridge = 0 and collinear features: rebuild the normal matrix (the Cholesky attempt
    // overwrote part of it) and fall back to a pivoting solve.
    ws.normal.setZero();
    AddGramLower(ws.features, &ws.normal, &ws.gram);
    ws.normal.diagonal().array() += lambda;
    for (Eigen::Index i = 0; i < nf; ++i)
      if (ws.inv_std(i) == 0) ws.normal(i, i) = 1.0;
    ws.beta = ws.normal.selfadjointView<Eigen::Lower>().ldlt().solve(ws.rhs);
    fit.diagnostics.message = "normal equations singular: LDLT fallback";
    rss = (ws.features * ws.beta - ws.yw).squaredNorm();
  }
  // Undo the scalings: coefficient_i = ystd * beta_i / std_i; bias = ymean - sum coefficient_i mean_i.
  const Eigen::VectorXd coef =
      flat ? Eigen::VectorXd::Zero(nf) : Eigen::VectorXd(ystd * ws.beta.cwiseProduct(ws.inv_std));
  const double bias = ymean - coef.dot(ws.mean);
  fit.model = ModelFromCoefficients(dim, coef, bias);
  // Weighted R^2 on the fitted samples, from the standardised system: 1 - rss / |y|^2.
  fit.diagnostics.r_squared = (flat || sst <= 0) ? 1.0 : 1.0 - std::max(0.0, rss) / sst;
  return fit;
}

}  // namespace moeps
