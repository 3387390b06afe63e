// CeresQuadratic (surrogate_ceres.h): the ridge model of surrogate_ridge.cc solved by Ceres with analytic
// Jacobians, one residual block per sample so that the robust loss acts on each sample's residual.
#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <ceres/ceres.h>
#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "moeps/objectives/surrogate_ceres.h"
#include "moeps/objectives/surrogate_ridge.h"
#include "moeps/solvers/check.h"

namespace moeps {

namespace {

using Options = CeresQuadraticOptions;

ceres::Solver::Options SolverOptions(const Options& o) {
  ceres::Solver::Options s;
  switch (o.linear_solver) {
    case Options::LinearSolver::kDenseQr: s.linear_solver_type = ceres::DENSE_QR; break;
    case Options::LinearSolver::kDenseNormalCholesky: s.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY; break;
    case Options::LinearSolver::kSparseNormalCholesky:
      s.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
      s.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
      break;
    case Options::LinearSolver::kCgnr: s.linear_solver_type = ceres::CGNR; break;
  }
  s.max_num_iterations = o.max_iterations;
  s.function_tolerance = o.function_tolerance;
  s.gradient_tolerance = o.gradient_tolerance;
  s.parameter_tolerance = o.parameter_tolerance;
  s.num_threads = o.num_threads;
  s.minimizer_progress_to_stdout = false;
  s.logging_type = ceres::SILENT;
  return s;
}

// Owned by the caller (the Problem only holds ScaledLoss wrappers of it); nullptr for the squared loss.
std::unique_ptr<ceres::LossFunction> MakeLoss(const Options& o) {
  switch (o.loss) {
    case Options::Loss::kSquared: return nullptr;
    case Options::Loss::kHuber: return std::make_unique<ceres::HuberLoss>(o.loss_scale);
    case Options::Loss::kCauchy: return std::make_unique<ceres::CauchyLoss>(o.loss_scale);
    case Options::Loss::kSoftLOne: return std::make_unique<ceres::SoftLOneLoss>(o.loss_scale);
  }
  return nullptr;
}

// Free model, one sample: r = s (f^T beta + b - t) with f the z-scored features of the sample, t its
// standardised target, s = sqrt(w) for the squared loss (otherwise w sits in a ScaledLoss and s = 1).
class FreeSampleCost final : public ceres::CostFunction {
 public:
  FreeSampleCost(const double* features, int num_features, double target, double scale)
      : f_(features), nf_(num_features), t_(target), s_(scale) {
    set_num_residuals(1);
    mutable_parameter_block_sizes()->push_back(num_features);
    mutable_parameter_block_sizes()->push_back(1);
  }
  bool Evaluate(double const* const* p, double* r, double** jac) const override {
    double m = p[1][0];
    for (int i = 0; i < nf_; ++i) m += f_[i] * p[0][i];
    r[0] = s_ * (m - t_);
    if (jac) {
      if (jac[0])
        for (int i = 0; i < nf_; ++i) jac[0][i] = s_ * f_[i];
      if (jac[1]) jac[1][0] = s_;
    }
    return true;
  }

 private:
  const double* f_;
  int nf_;
  double t_, s_;
};

// Concave model, one sample: r = s (-1/2 |L^T z|^2 + a^T z + a0 - t), L lower triangular packed by rows
// (L_ik, k <= i, at i(i+1)/2 + k). With u = L^T z: dr/dL_ik = -s u_k z_i, dr/da = s z, dr/da0 = s.
class ConcaveSampleCost final : public ceres::CostFunction {
 public:
  ConcaveSampleCost(const double* z, int dim, double target, double scale)
      : z_(z), d_(dim), t_(target), s_(scale) {
    set_num_residuals(1);
    mutable_parameter_block_sizes()->push_back(dim * (dim + 1) / 2);
    mutable_parameter_block_sizes()->push_back(dim);
    mutable_parameter_block_sizes()->push_back(1);
  }
  bool Evaluate(double const* const* p, double* r, double** jac) const override {
    const double* L = p[0];
    // u on the stack for the usual sizes (blocks may be evaluated concurrently: no shared scratch).
    constexpr int kStack = 64;
    double stack[kStack];
    std::vector<double> heap(d_ > kStack ? d_ : 0);
    double* u = d_ > kStack ? heap.data() : stack;
    std::fill(u, u + d_, 0.0);
    for (int i = 0, idx = 0; i < d_; ++i)
      for (int k = 0; k <= i; ++k) u[k] += L[idx++] * z_[i];
    double m = p[2][0];
    for (int k = 0; k < d_; ++k) m += p[1][k] * z_[k] - 0.5 * u[k] * u[k];
    r[0] = s_ * (m - t_);
    if (jac) {
      if (jac[0])
        for (int i = 0, idx = 0; i < d_; ++i)
          for (int k = 0; k <= i; ++k) jac[0][idx++] = -s_ * u[k] * z_[i];
      if (jac[1])
        for (int k = 0; k < d_; ++k) jac[1][k] = s_ * z_[k];
      if (jac[2]) jac[2][0] = s_;
    }
    return true;
  }

 private:
  const double* z_;
  int d_;
  double t_, s_;
};

// sqrt(lambda) times the parameters of the given blocks (the ridge as extra residuals).
class RidgeCost final : public ceres::CostFunction {
 public:
  RidgeCost(std::vector<int> block_sizes, double sqrt_lambda) : s_(sqrt_lambda) {
    int n = 0;
    for (int b : block_sizes) {
      mutable_parameter_block_sizes()->push_back(b);
      n += b;
    }
    set_num_residuals(n);
  }
  bool Evaluate(double const* const* p, double* r, double** jac) const override {
    const auto& sizes = parameter_block_sizes();
    const int n = num_residuals();
    for (int b = 0, row = 0; b < static_cast<int>(sizes.size()); row += sizes[b], ++b) {
      for (int i = 0; i < sizes[b]; ++i) r[row + i] = s_ * p[b][i];
      if (jac && jac[b]) {
        Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> J(jac[b], n, sizes[b]);
        J.setZero();
        J.block(row, 0, sizes[b], sizes[b]).diagonal().setConstant(s_);
      }
    }
    return true;
  }

 private:
  double s_;
};

// Inverse of ModelFromCoefficients.
Eigen::VectorXd CoefficientsFromModel(const QuadraticModel& m) {
  const int d = m.dim();
  Eigen::VectorXd beta(d * (d + 1) / 2 + d);
  Eigen::Index k = 0;
  for (int i = 0; i < d; ++i)
    for (int j = i; j < d; ++j) beta(k++) = i == j ? -0.5 * m.A(i, i) : -m.A(i, j);
  beta.tail(d) = m.a;
  return beta;
}

bool IsPositiveDefinite(const Eigen::MatrixXd& a) {
  Eigen::LLT<Eigen::MatrixXd> llt(a);
  return llt.info() == Eigen::Success && (llt.matrixLLT().diagonal().array() > 0).all();
}

}  // namespace

CeresQuadratic::CeresQuadratic(CeresQuadraticOptions options) : options_(options) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument(why);
  // Catch what this Ceres cannot do (e.g. sparse_normal_cholesky without SuiteSparse) here, not at Fit().
  if (!SolverOptions(options_).IsValid(&why))
    ThrowInvalid("surrogate.ceres.linear_solver", ToString(options_.linear_solver), "Ceres rejects it: " + why);
}

QuadraticFit CeresQuadratic::DoFit(const Eigen::Ref<const Eigen::MatrixXd>& z, const Eigen::Ref<const Eigen::VectorXd>& y,
                                   const Eigen::Ref<const Eigen::VectorXd>& w_in) const {
  const int dim = static_cast<int>(z.cols());
  const Eigen::Index n = z.rows();
  const int nq = dim * (dim + 1) / 2, nf = nq + dim;
  // Weights rescaled to mean 1: the minimiser does not change (cost and ridge scale together) but the
  // absolute gradient tolerance then means the same for any normalisation of the caller's weights.
  Eigen::VectorXd w = w_in.size() > 0 ? Eigen::VectorXd(w_in) : Eigen::VectorXd::Ones(n);
  w *= static_cast<double>(n) / w.sum();
  const double wsum = static_cast<double>(n);

  QuadraticFit fit;
  fit.diagnostics.fitter = name();
  fit.diagnostics.num_samples = static_cast<int>(n);
  fit.diagnostics.num_features = nf + 1;

  const double ymean = y.dot(w) / wsum;
  const Eigen::VectorXd yc = y.array() - ymean;
  const double ystd = std::sqrt(yc.array().square().matrix().dot(w) / wsum);
  if (!(ystd > 1e-300)) {  // constant targets: the constant model, as QuadraticRidge returns
    fit.model = ModelFromCoefficients(dim, Eigen::VectorXd::Zero(nf), ymean);
    fit.diagnostics.r_squared = 1.0;
    fit.diagnostics.message = "targets constant: constant model, Ceres not run";
    return fit;
  }
  fit.diagnostics.target_std = ystd;
  const Eigen::VectorXd t = yc / ystd;

  std::unique_ptr<ceres::LossFunction> loss = MakeLoss(options_);  // outlives the Problem below
  ceres::Problem problem;
  // Squared loss: sqrt(w) in the residual. Robust: w * rho(r^2) through a ScaledLoss (residual scale 1).
  auto residual_scale = [&](Eigen::Index s) { return loss ? 1.0 : std::sqrt(w(s)); };
  auto add_sample = [&](ceres::CostFunction* cost, Eigen::Index s, const std::vector<double*>& blocks) {
    ceres::LossFunction* rho =
        loss ? new ceres::ScaledLoss(loss.get(), w(s), ceres::DO_NOT_TAKE_OWNERSHIP) : nullptr;
    problem.AddResidualBlock(cost, rho, blocks);
  };
  const double sqrt_lambda = std::sqrt(options_.ridge * wsum);

  // Free model state (z-scored features) and concave model state.
  Eigen::MatrixXd f;
  Eigen::VectorXd fmean, fstd, beta, lpacked, lin;
  double bias = 0.0;
  Eigen::MatrixXd zt;
  if (!options_.concave) {
    QuadraticFeatures(z, &f);  // nf x n, one sample per column
    fmean = (f * w) / wsum;
    f.colwise() -= fmean;
    fstd = ((f.array().square().matrix() * w) / wsum).array().sqrt();
    for (int i = 0; i < nf; ++i) {
      fstd(i) = fstd(i) > 1e-300 ? fstd(i) : 0.0;
      f.row(i) *= fstd(i) > 0 ? 1.0 / fstd(i) : 0.0;  // a constant feature drops out (coefficient 0)
    }
    beta = Eigen::VectorXd::Zero(nf);  // the squared loss is linear least squares: any start is fine
    std::vector<double*> blocks = {beta.data(), &bias};
    for (Eigen::Index s = 0; s < n; ++s) {
      if (!(w(s) > 0)) continue;
      add_sample(new FreeSampleCost(f.col(s).data(), nf, t(s), residual_scale(s)), s, blocks);
    }
    if (sqrt_lambda > 0) problem.AddResidualBlock(new RidgeCost({nf}, sqrt_lambda), nullptr, beta.data());
  } else {
    // Start from the ridge fit with its A projected onto the positive definite matrices (standardised units).
    QuadraticRidgeOptions ro;
    ro.ridge = options_.ridge;
    const QuadraticModel r = QuadraticRidge(ro).Fit(z, y, w).model;
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(0.5 * (r.A + r.A.transpose()) / ystd);
    const double floor = 1e-6 * std::max(1.0, eig.eigenvalues().maxCoeff());
    const Eigen::MatrixXd a_psd = eig.eigenvectors() * eig.eigenvalues().cwiseMax(floor).asDiagonal() *
                                  eig.eigenvectors().transpose();
    const Eigen::MatrixXd L0 = Eigen::LLT<Eigen::MatrixXd>(0.5 * (a_psd + a_psd.transpose())).matrixL();
    lpacked.resize(nq);
    for (int i = 0, idx = 0; i < dim; ++i)
      for (int k = 0; k <= i; ++k) lpacked(idx++) = L0(i, k);
    lin = r.a / ystd;
    bias = (r.a0 - ymean) / ystd;
    zt = z.transpose();  // one sample per column
    std::vector<double*> blocks = {lpacked.data(), lin.data(), &bias};
    for (Eigen::Index s = 0; s < n; ++s) {
      if (!(w(s) > 0)) continue;
      add_sample(new ConcaveSampleCost(zt.col(s).data(), dim, t(s), residual_scale(s)), s, blocks);
    }
    if (sqrt_lambda > 0)
      problem.AddResidualBlock(new RidgeCost({nq, dim}, sqrt_lambda), nullptr, lpacked.data(), lin.data());
  }

  ceres::Solver::Summary summary;
  ceres::Solve(SolverOptions(options_), &problem, &summary);

  if (!options_.concave) {
    // coefficient_i = ystd * beta_i / fstd_i; bias = ymean + ystd * b - sum_i coefficient_i fmean_i.
    Eigen::VectorXd coef(nf);
    for (int i = 0; i < nf; ++i) coef(i) = fstd(i) > 0 ? ystd * beta(i) / fstd(i) : 0.0;
    fit.model = ModelFromCoefficients(dim, coef, ymean + ystd * bias - coef.dot(fmean));
  } else {
    Eigen::MatrixXd L = Eigen::MatrixXd::Zero(dim, dim);
    for (int i = 0, idx = 0; i < dim; ++i)
      for (int k = 0; k <= i; ++k) L(i, k) = lpacked(idx++);
    fit.model.A = ystd * L * L.transpose();
    fit.model.A = 0.5 * (fit.model.A + fit.model.A.transpose());
    fit.model.a = ystd * lin;
    fit.model.a0 = ymean + ystd * bias;
  }

  // Weighted R^2 on the fitted samples (scale-free, so the same on the standardised targets).
  const Eigen::VectorXd resid = fit.model.Evaluate(z) - y;
  fit.diagnostics.r_squared = 1.0 - resid.array().square().matrix().dot(w) / (wsum * ystd * ystd);
  fit.diagnostics.concave = IsPositiveDefinite(fit.model.A);
  fit.diagnostics.solver_iterations = summary.num_successful_steps + summary.num_unsuccessful_steps;
  const bool converged =
      summary.termination_type == ceres::CONVERGENCE || summary.termination_type == ceres::USER_SUCCESS;
  fit.diagnostics.message = std::string(converged ? "" : "not converged, last iterate returned: ") +
                            ceres::TerminationTypeToString(summary.termination_type) + ": " + summary.message +
                            " (" + summary.BriefReport() + ")";
  return fit;
}

}  // namespace moeps
