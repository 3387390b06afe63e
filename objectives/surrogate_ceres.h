// CeresQuadratic: the quadratic surrogate of QuadraticRidge (same features, same standardisation, same ridge)
// fitted by Ceres, so that (i) a robust loss can discount the -30 punishment outliers and (ii) the model can be
// made concave by construction, A = L L^T with L lower triangular, instead of clamping eigenvalues afterwards
// (docs/formulas.md Sec. 3). No Ceres header here: the backend lives in fitter_ceres.cc; without Ceres (no_ceres.cc)
// constructing a CeresQuadratic throws std::invalid_argument.
//
// The concave fit is a nonconvex least-squares problem in L although convex in A. Where the best concave
// model is rank-deficient (data that are not concave: heavy outliers under the squared loss, large noise)
// Levenberg-Marquardt on L converges slowly; fitter_ceres.cc counters the known stalls (see there), but at
// D = 12 such fits often end at max_iterations, close to but not at the optimum, and say so in the message.
#pragma once

#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include "moeps/objectives/surrogate.h"
#include "moeps/common/check.h"

namespace moeps {

struct CeresQuadraticOptions {
  // Robust loss rho applied per sample. The cost is sum_n w_n rho(r_n^2) with r_n = model(z_n) - y_n on the
  // standardised targets: the weight multiplies the loss (as ceres::ScaledLoss does), so loss_scale means the
  // same thing whatever the weights' normalisation. For kSquared this is the weighted least squares of
  // QuadraticRidge exactly. Huber and soft_l1 are convex but bound the outliers' pull only to loss_scale, so
  // with few samples per feature they do not remove it; Cauchy (redescending) does, with a small loss_scale
  // (the outliers inflate the target std that loss_scale is measured in).
  enum class Loss { kSquared, kHuber, kCauchy, kSoftLOne };
  // The Ceres linear solver of each trust-region step. kSparseNormalCholesky uses SuiteSparse. The Jacobian
  // is dense: at D = 12 kDenseNormalCholesky is ~2x faster per iteration than kDenseQr, the sparse and
  // iterative (kCgnr, inexact steps: answers agree to ~1e-8) solvers 2-4x slower.
  enum class LinearSolver { kDenseQr, kDenseNormalCholesky, kSparseNormalCholesky, kCgnr };

  Loss loss = Loss::kSquared;
  double loss_scale = 1.0;  // where the robust loss bends, in units of the standardised target (its std is 1)
  // Fit A = L L^T (L lower triangular, D(D+1)/2 parameters) so that -1/2 z^T A z is concave by construction.
  // L is parametrised as M diag(exp(theta)), M unit lower triangular, so that directions of A can vanish;
  // the start is the free fit (QuadraticRidge, or this fitter's free fit for a robust loss) with A projected
  // onto the positive definite matrices.
  bool concave = false;
  // lambda times the weight sum on the squared non-bias parameters: the z-scored coefficients (as in
  // QuadraticRidge), or with concave = true the entries of L (i.e. lambda tr(A)) and of a, of the
  // standardised-target model.
  double ridge = 1e-10;
  LinearSolver linear_solver = LinearSolver::kDenseQr;
  int max_iterations = 200;           // Ceres iterations per fit (concave + robust: plus those of its free start)
  double function_tolerance = 1e-14;  // Ceres convergence tolerances (see ceres::Solver::Options)
  double gradient_tolerance = 1e-14;
  double parameter_tolerance = 1e-14;
  int num_threads = 1;  // threads Ceres uses to evaluate the residuals and Jacobians

  bool IsValid(std::string* why) const;
};

// "squared", "huber", "cauchy", "soft_l1" and "dense_qr", "dense_normal_cholesky", "sparse_normal_cholesky",
// "cgnr". The parsers throw std::invalid_argument naming the value.
std::string ToString(CeresQuadraticOptions::Loss loss);
std::string ToString(CeresQuadraticOptions::LinearSolver solver);
CeresQuadraticOptions::Loss ParseCeresLoss(const std::string& name);
CeresQuadraticOptions::LinearSolver ParseCeresLinearSolver(const std::string& name);

// Fits y ~ -1/2 z^T A z + a^T z + a0 by Ceres' Levenberg-Marquardt with analytic Jacobians, one residual per
// sample. Non-convergence is not an error: the last iterate is returned and diagnostics.message says so
// (Ceres' termination type, its message and brief report). Ceres prints nothing.
class CeresQuadratic final : public QuadraticFitter {
 public:
  // Throws std::invalid_argument if the options are invalid, if Ceres cannot run them (e.g. no SuiteSparse),
  // or if this build has no Ceres (MOEPS_WITH_CERES=OFF).
  explicit CeresQuadratic(CeresQuadraticOptions options = {});
  std::string name() const override { return "ceres"; }
  const CeresQuadraticOptions& options() const { return options_; }

 protected:
  QuadraticFit DoFit(const Eigen::Ref<const Eigen::MatrixXd>& z, const Eigen::Ref<const Eigen::VectorXd>& y,
                     const Eigen::Ref<const Eigen::VectorXd>& w) const override;

 private:
  CeresQuadraticOptions options_;
};

// ---------------------------------------------------------------------------------------------------------
// Defined here, not in a .cc, because both fitter_ceres.cc and no_ceres.cc need them.

inline std::string ToString(CeresQuadraticOptions::Loss loss) {
  switch (loss) {
    case CeresQuadraticOptions::Loss::kSquared: return "squared";
    case CeresQuadraticOptions::Loss::kHuber: return "huber";
    case CeresQuadraticOptions::Loss::kCauchy: return "cauchy";
    case CeresQuadraticOptions::Loss::kSoftLOne: return "soft_l1";
  }
  return "unknown(" + std::to_string(static_cast<int>(loss)) + ")";
}

inline std::string ToString(CeresQuadraticOptions::LinearSolver solver) {
  switch (solver) {
    case CeresQuadraticOptions::LinearSolver::kDenseQr: return "dense_qr";
    case CeresQuadraticOptions::LinearSolver::kDenseNormalCholesky: return "dense_normal_cholesky";
    case CeresQuadraticOptions::LinearSolver::kSparseNormalCholesky: return "sparse_normal_cholesky";
    case CeresQuadraticOptions::LinearSolver::kCgnr: return "cgnr";
  }
  return "unknown(" + std::to_string(static_cast<int>(solver)) + ")";
}

inline CeresQuadraticOptions::Loss ParseCeresLoss(const std::string& name) {
  using L = CeresQuadraticOptions::Loss;
  for (L l : {L::kSquared, L::kHuber, L::kCauchy, L::kSoftLOne})
    if (name == ToString(l)) return l;
  ThrowInvalid("surrogate.ceres.loss", name, "must be one of squared, huber, cauchy, soft_l1");
}

inline CeresQuadraticOptions::LinearSolver ParseCeresLinearSolver(const std::string& name) {
  using S = CeresQuadraticOptions::LinearSolver;
  for (S s : {S::kDenseQr, S::kDenseNormalCholesky, S::kSparseNormalCholesky, S::kCgnr})
    if (name == ToString(s)) return s;
  ThrowInvalid("surrogate.ceres.linear_solver", name,
               "must be one of dense_qr, dense_normal_cholesky, sparse_normal_cholesky, cgnr");
}

inline bool CeresQuadraticOptions::IsValid(std::string* why) const {
  auto fail = [why](const std::string& message) {
    if (why) *why = message;
    return false;
  };
  const int l = static_cast<int>(loss), s = static_cast<int>(linear_solver);
  if (l < 0 || l > static_cast<int>(Loss::kSoftLOne))
    return fail(FieldMessage("surrogate.ceres.loss", l, "is not a CeresQuadraticOptions::Loss"));
  if (!(loss_scale > 0) || !std::isfinite(loss_scale))
    return fail(FieldMessage("surrogate.ceres.loss_scale", loss_scale, "must be > 0 and finite"));
  if (!(ridge >= 0) || !std::isfinite(ridge))
    return fail(FieldMessage("surrogate.ceres.ridge", ridge, "must be >= 0 and finite"));
  if (s < 0 || s > static_cast<int>(LinearSolver::kCgnr))
    return fail(FieldMessage("surrogate.ceres.linear_solver", s, "is not a CeresQuadraticOptions::LinearSolver"));
  if (max_iterations < 1) return fail(FieldMessage("surrogate.ceres.max_iterations", max_iterations, "must be >= 1"));
  const std::pair<const char*, double> tolerances[] = {{"surrogate.ceres.function_tolerance", function_tolerance},
                                                       {"surrogate.ceres.gradient_tolerance", gradient_tolerance},
                                                       {"surrogate.ceres.parameter_tolerance", parameter_tolerance}};
  for (const auto& t : tolerances)
    if (!(t.second >= 0) || !std::isfinite(t.second))
      return fail(FieldMessage(t.first, t.second, "must be >= 0 and finite"));
  if (num_threads < 1) return fail(FieldMessage("surrogate.ceres.num_threads", num_threads, "must be >= 1"));
  return true;
}

}  // namespace moeps
