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
#include "moeps/common/check.h"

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

// The concave model's factor L = M diag(exp(theta)), M unit lower triangular, packed by rows in one block:
// entry (i, k), k <= i, at i(i+1)/2 + k holds M_ik below the diagonal and theta_k on it. So A = L L^T =
// sum_k exp(2 theta_k) m_k m_k^T: a direction of A leaves the model as theta_k -> -inf, with M bounded.
// (With the plain entries of L the Jacobian of a vanishing column vanishes with it, and Levenberg-Marquardt
// crawls towards the rank-deficient A that a non-concave data set calls for.)
inline int Packed(int i, int k) { return i * (i + 1) / 2 + k; }
constexpr double kMaxLogDiagonal = 300.0;  // exp(2 theta) stays finite

Eigen::MatrixXd FactorFromPacked(const double* p, int d) {
  Eigen::MatrixXd L = Eigen::MatrixXd::Zero(d, d);
  for (int k = 0; k < d; ++k) {
    const double e = std::exp(p[Packed(k, k)]);
    L(k, k) = e;
    for (int i = k + 1; i < d; ++i) L(i, k) = p[Packed(i, k)] * e;
  }
  return L;
}

// Concave model, one sample: r = s (-1/2 sum_k exp(2 theta_k) v_k^2 + a^T z + a0 - t) with v = M^T z, so
// dr/dtheta_k = -s exp(2 theta_k) v_k^2, dr/dM_ik = -s exp(2 theta_k) v_k z_i, dr/da = s z, dr/da0 = s.
class ConcaveSampleCost final : public ceres::CostFunction {
 public:
  ConcaveSampleCost(const double* z, int dim, double target, double scale) : z_(z), d_(dim), t_(target), s_(scale) {
    set_num_residuals(1);
    mutable_parameter_block_sizes()->push_back(dim * (dim + 1) / 2);
    mutable_parameter_block_sizes()->push_back(dim);
    mutable_parameter_block_sizes()->push_back(1);
  }
  bool Evaluate(double const* const* p, double* r, double** jac) const override {
    const double* f = p[0];
    // Scratch on the stack for the usual sizes (blocks may be evaluated concurrently: nothing shared).
    constexpr int kStack = 64;
    double stack[2 * kStack];
    std::vector<double> heap(d_ > kStack ? 2 * d_ : 0);
    double* v = d_ > kStack ? heap.data() : stack;
    double* e2 = v + d_;  // exp(2 theta_k)
    double m = p[2][0];
    for (int k = 0; k < d_; ++k) {
      const double theta = f[Packed(k, k)];
      if (!(theta <= kMaxLogDiagonal)) return false;
      e2[k] = std::exp(2.0 * theta);
      double vk = z_[k];
      for (int i = k + 1; i < d_; ++i) vk += f[Packed(i, k)] * z_[i];
      v[k] = vk;
      m += p[1][k] * z_[k] - 0.5 * e2[k] * vk * vk;
    }
    r[0] = s_ * (m - t_);
    if (jac) {
      if (jac[0])
        for (int k = 0; k < d_; ++k) {
          const double g = -s_ * e2[k] * v[k];
          jac[0][Packed(k, k)] = g * v[k];
          for (int i = k + 1; i < d_; ++i) jac[0][Packed(i, k)] = g * z_[i];
        }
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

// The concave fit's ridge: sqrt(lambda) times the entries of L = M diag(exp(theta)) and of a.
class ConcaveRidgeCost final : public ceres::CostFunction {
 public:
  ConcaveRidgeCost(int dim, double sqrt_lambda) : d_(dim), s_(sqrt_lambda) {
    const int nq = dim * (dim + 1) / 2;
    mutable_parameter_block_sizes()->push_back(nq);
    mutable_parameter_block_sizes()->push_back(dim);
    set_num_residuals(nq + dim);
  }
  bool Evaluate(double const* const* p, double* r, double** jac) const override {
    const int nq = d_ * (d_ + 1) / 2, nr = nq + d_;
    const double* f = p[0];
    if (jac && jac[0]) std::fill(jac[0], jac[0] + nr * nq, 0.0);
    if (jac && jac[1]) std::fill(jac[1], jac[1] + nr * d_, 0.0);
    for (int k = 0; k < d_; ++k) {
      const int kk = Packed(k, k);
      if (!(f[kk] <= kMaxLogDiagonal)) return false;
      const double e = std::exp(f[kk]);
      r[kk] = s_ * e;  // L_kk
      if (jac && jac[0]) jac[0][kk * nq + kk] = s_ * e;
      for (int i = k + 1; i < d_; ++i) {
        const int ik = Packed(i, k);
        r[ik] = s_ * f[ik] * e;  // L_ik = M_ik exp(theta_k)
        if (jac && jac[0]) {
          jac[0][ik * nq + ik] = s_ * e;
          jac[0][ik * nq + kk] = s_ * f[ik] * e;
        }
      }
    }
    for (int k = 0; k < d_; ++k) {
      r[nq + k] = s_ * p[1][k];
      if (jac && jac[1]) jac[1][(nq + k) * d_ + k] = s_;
    }
    return true;
  }

 private:
  int d_;
  double s_;
};

// The free fit's ridge: sqrt(lambda) times the z-scored coefficients.
class RidgeCost final : public ceres::CostFunction {
 public:
  RidgeCost(int size, double sqrt_lambda) : s_(sqrt_lambda) {
    mutable_parameter_block_sizes()->push_back(size);
    set_num_residuals(size);
  }
  bool Evaluate(double const* const* p, double* r, double** jac) const override {
    const int n = num_residuals();
    for (int i = 0; i < n; ++i) r[i] = s_ * p[0][i];
    if (jac && jac[0]) {
      std::fill(jac[0], jac[0] + n * n, 0.0);
      for (int i = 0; i < n; ++i) jac[0][i * n + i] = s_;
    }
    return true;
  }

 private:
  double s_;
};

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

QuadraticFit CeresQuadratic::DoFit(const Eigen::Ref<const Eigen::MatrixXd>& z,
                                   const Eigen::Ref<const Eigen::VectorXd>& y,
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
    ceres::LossFunction* rho = loss ? new ceres::ScaledLoss(loss.get(), w(s), ceres::DO_NOT_TAKE_OWNERSHIP) : nullptr;
    problem.AddResidualBlock(cost, rho, blocks);
  };
  const double sqrt_lambda = std::sqrt(options_.ridge * wsum);

  // Free model state (z-scored features) and concave model state.
  Eigen::MatrixXd f;
  Eigen::VectorXd fmean, fstd, beta, lpacked, lin;
  double bias = 0.0;
  Eigen::MatrixXd zt;
  int start_iterations = 0;                       // concave with a robust loss: the free fit's
  Eigen::PermutationMatrix<Eigen::Dynamic> perm;  // concave: the fit runs in coordinates P z
  // Sets the concave parameters to represent (A, a) given in the original coordinates (A positive
  // semidefinite, standardised units). Symmetric pivoting (largest pivot first) puts A's (near-)null
  // directions last in the triangular factor, where a vanishing theta_k removes them; in an order that does
  // not match the answer the fit has to trade pivots, which Levenberg-Marquardt does slowly.
  auto set_concave_point = [&](const Eigen::MatrixXd& A, const Eigen::VectorXd& a) {
    const double dmin = 1e-12 * std::max(1.0, A.diagonal().maxCoeff());
    Eigen::LDLT<Eigen::MatrixXd> ldlt(A + dmin * Eigen::MatrixXd::Identity(dim, dim));  // jitter: A may be singular
    perm = Eigen::PermutationMatrix<Eigen::Dynamic>(ldlt.transpositionsP());
    const Eigen::MatrixXd M0 = ldlt.matrixL();
    const Eigen::VectorXd d0 = ldlt.vectorD();
    MOEPS_CHECK(M0.allFinite() && d0.allFinite(), "pivoted LDLT of a positive semidefinite matrix");
    lpacked.resize(nq);
    for (int k = 0; k < dim; ++k) {
      lpacked(Packed(k, k)) = 0.5 * std::log(std::max(d0(k), dmin));
      for (int i = k + 1; i < dim; ++i) lpacked(Packed(i, k)) = M0(i, k);
    }
    lin = perm * a;
    zt.resize(dim, n);  // keeps its storage across restarts: the cost functions point into it
    zt.noalias() = (z * perm.transpose()).transpose();  // permuted samples P z_n, one per column
  };

  if (!options_.concave) {
    QuadraticFeatures(z, &f);  // nf x n, one sample per column
    fmean = (f * w) / wsum;
    f.colwise() -= fmean;
    fstd = ((f.array().square().matrix() * w) / wsum).array().sqrt();
    for (int i = 0; i < nf; ++i) {
      fstd(i) = fstd(i) > 1e-300 ? fstd(i) : 0.0;
      f.row(i) *= fstd(i) > 0 ? 1.0 / fstd(i) : 0.0;  // a constant feature drops out (coefficient 0)
    }
    // The squared loss starts from its answer, the weighted ridge solution of the same z-scored system (Ceres
    // confirms it in one step). A robust loss starts from beta = 0, the weighted mean: a redescending loss
    // (Cauchy) started from the least-squares fit stays in the basin the outliers dug; Huber and soft_l1
    // are convex and do not care.
    beta = Eigen::VectorXd::Zero(nf);
    if (!loss) {
      const Eigen::MatrixXd fw = f * w.cwiseSqrt().asDiagonal();
      Eigen::MatrixXd normal = Eigen::MatrixXd::Zero(nf, nf);
      normal.selfadjointView<Eigen::Lower>().rankUpdate(fw);
      normal.diagonal().array() += std::max(options_.ridge, 1e-12) * wsum;
      beta = normal.selfadjointView<Eigen::Lower>().ldlt().solve(fw * w.cwiseSqrt().cwiseProduct(t));
      if (!beta.allFinite()) beta.setZero();
    }
    std::vector<double*> blocks = {beta.data(), &bias};
    for (Eigen::Index s = 0; s < n; ++s) {
      if (!(w(s) > 0)) continue;
      add_sample(new FreeSampleCost(f.col(s).data(), nf, t(s), residual_scale(s)), s, blocks);
    }
    if (sqrt_lambda > 0) problem.AddResidualBlock(new RidgeCost(nf, sqrt_lambda), nullptr, beta.data());
  } else {
    // Start from the free fit (QuadraticRidge; with a robust loss this fitter's free fit) with its A
    // projected onto the positive definite matrices (standardised units), then refit the scale of that A and
    // the linear part by weighted least squares, with the robust loss's IRLS weights w rho'(r^2) at the free
    // fit: removing A's negative directions leaves the free a, a0 inconsistent, and far from the data when
    // outliers made A indefinite. On an exactly concave quadratic this start is the exact answer.
    QuadraticModel r;
    if (loss) {
      CeresQuadraticOptions free_options = options_;
      free_options.concave = false;
      const QuadraticFit free_fit = CeresQuadratic(free_options).Fit(z, y, w);
      r = free_fit.model;
      start_iterations = free_fit.diagnostics.solver_iterations;
    } else {
      QuadraticRidgeOptions ro;
      ro.ridge = options_.ridge;
      r = QuadraticRidge(ro).Fit(z, y, w).model;
    }
    Eigen::VectorXd irls = w;
    if (loss) {
      const Eigen::VectorXd rs = (r.Evaluate(z) - y) / ystd;
      for (Eigen::Index s = 0; s < n; ++s) {
        double out[3];
        loss->Evaluate(rs(s) * rs(s), out);
        irls(s) *= out[1];
      }
    }
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(0.5 * (r.A + r.A.transpose()) / ystd);
    const double floor = 1e-6 * std::max(1.0, eig.eigenvalues().maxCoeff());
    Eigen::MatrixXd a_psd =
        eig.eigenvectors() * eig.eigenvalues().cwiseMax(floor).asDiagonal() * eig.eigenvectors().transpose();
    a_psd = 0.5 * (a_psd + a_psd.transpose());
    const Eigen::VectorXd sw = irls.array().sqrt();
    Eigen::MatrixXd design(n, dim + 2);  // [-1/2 z^T A_psd z, z, 1], rows scaled by sqrt(irls)
    design.col(0) = -0.5 * ((z * a_psd).cwiseProduct(z)).rowwise().sum();
    design.middleCols(1, dim) = z;
    design.col(dim + 1).setOnes();
    design = sw.asDiagonal() * design;
    Eigen::VectorXd target = sw.cwiseProduct(t);
    Eigen::VectorXd sol = design.colPivHouseholderQr().solve(target);
    constexpr double kMinScale = 1e-3;  // keeps the start positive definite; the fit can still shrink it
    if (!(sol(0) >= kMinScale)) {
      target -= kMinScale * design.col(0);
      sol.tail(dim + 1) = design.rightCols(dim + 1).colPivHouseholderQr().solve(target);
      sol(0) = kMinScale;
    }
    set_concave_point(sol(0) * a_psd, sol.segment(1, dim));
    bias = sol(dim + 1);
    std::vector<double*> blocks = {lpacked.data(), lin.data(), &bias};
    for (Eigen::Index s = 0; s < n; ++s) {
      if (!(w(s) > 0)) continue;
      add_sample(new ConcaveSampleCost(zt.col(s).data(), dim, t(s), residual_scale(s)), s, blocks);
    }
    if (sqrt_lambda > 0)
      problem.AddResidualBlock(new ConcaveRidgeCost(dim, sqrt_lambda), nullptr, lpacked.data(), lin.data());
  }

  ceres::Solver::Options solver_options = SolverOptions(options_);
  ceres::Solver::Summary summary;
  int iterations = 0, restarts = 0, escapes = 0;  // iterations count this fit's Ceres runs only
  bool not_optimal = false;                       // concave: the last run converged on the factor but not in A
  if (!options_.concave) {
    ceres::Solve(solver_options, &problem, &summary);
    iterations = summary.num_successful_steps + summary.num_unsuccessful_steps;
  } else {
    // Levenberg-Marquardt on the factor stalls in two ways, both handled between short Ceres runs:
    // (i) a pivot order that no longer fits the iterate makes it trade pivots slowly -> re-pivot every
    // kRoundIterations; (ii) a direction whose theta_k went to -inf cannot come back although the data want
    // it (a stationary point of the factor, not of the problem in A) -> on convergence check optimality in
    // A, i.e. G = dcost/dA positive semidefinite, and otherwise step along G's most negative eigenvector.
    constexpr int kRoundIterations = 20;
    auto current = [&](Eigen::MatrixXd* A, Eigen::VectorXd* a) {
      const Eigen::MatrixXd L = perm.transpose() * FactorFromPacked(lpacked.data(), dim);
      *A = L * L.transpose();
      *a = perm.transpose() * lin;
    };
    // Returns false if (A, a) is optimal w.r.t. A; otherwise moves A along the most negative direction of G
    // by the step that minimises the (IRLS-weighted) quadratic model of the cost along it.
    auto escape = [&](Eigen::MatrixXd* A, const Eigen::VectorXd& a, double cost) {
      Eigen::VectorXd c(n), rho1(n);  // dcost/dmodel and rho' per sample
      const Eigen::VectorXd r = (-0.5 * ((z * *A).cwiseProduct(z)).rowwise().sum() + z * a).array() + bias - t.array();
      for (Eigen::Index s = 0; s < n; ++s) {
        double out[3] = {0.0, 1.0, 0.0};
        if (loss) loss->Evaluate(r(s) * r(s), out);
        rho1(s) = w(s) * out[1];
        c(s) = rho1(s) * r(s);
      }
      Eigen::MatrixXd G = -0.5 * z.transpose() * c.asDiagonal() * z;  // + the ridge: 1/2 lambda tr(A)
      G.diagonal().array() += 0.5 * options_.ridge * wsum;
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eg(G);
      const double lambda = eg.eigenvalues()(0);
      if (!(lambda < 0)) return false;
      const Eigen::VectorXd v = eg.eigenvectors().col(0);
      const Eigen::VectorXd q = 0.5 * (z * v).array().square();  // -dmodel/dalpha along A + alpha v v^T
      const double h = q.array().square().matrix().dot(rho1);
      if (!(h > 0) || 0.5 * lambda * lambda / h <= options_.function_tolerance * std::max(cost, 1e-300)) return false;
      *A += (-lambda / h) * v * v.transpose();
      return true;
    };
    for (;;) {
      solver_options.max_num_iterations = std::min(kRoundIterations, options_.max_iterations - iterations);
      ceres::Solve(solver_options, &problem, &summary);
      iterations += summary.num_successful_steps + summary.num_unsuccessful_steps;
      if (summary.termination_type == ceres::FAILURE) break;
      Eigen::MatrixXd A;
      Eigen::VectorXd a;
      current(&A, &a);
      not_optimal = summary.termination_type == ceres::CONVERGENCE && escape(&A, a, summary.final_cost);
      if (summary.termination_type == ceres::CONVERGENCE && !not_optimal) break;
      escapes += not_optimal;
      if (iterations >= options_.max_iterations) break;
      set_concave_point(A, a);
      ++restarts;
    }
  }

  if (!options_.concave) {
    // coefficient_i = ystd * beta_i / fstd_i; bias = ymean + ystd * b - sum_i coefficient_i fmean_i.
    Eigen::VectorXd coef(nf);
    for (int i = 0; i < nf; ++i) coef(i) = fstd(i) > 0 ? ystd * beta(i) / fstd(i) : 0.0;
    fit.model = ModelFromCoefficients(dim, coef, ymean + ystd * bias - coef.dot(fmean));
  } else {
    const Eigen::MatrixXd L = perm.transpose() * FactorFromPacked(lpacked.data(), dim);  // A = P^T L L^T P
    fit.model.A = ystd * L * L.transpose();
    fit.model.A = 0.5 * (fit.model.A + fit.model.A.transpose());
    fit.model.a = ystd * (perm.transpose() * lin);
    fit.model.a0 = ymean + ystd * bias;
  }

  // Weighted R^2 on the fitted samples (scale-free, so the same on the standardised targets).
  const Eigen::VectorXd resid = fit.model.Evaluate(z) - y;
  fit.diagnostics.r_squared = 1.0 - resid.array().square().matrix().dot(w) / (wsum * ystd * ystd);
  fit.diagnostics.concave = IsPositiveDefinite(fit.model.A);
  fit.diagnostics.solver_iterations = start_iterations + iterations;
  const bool converged =
      (summary.termination_type == ceres::CONVERGENCE || summary.termination_type == ceres::USER_SUCCESS) &&
      !not_optimal;
  std::string status = ceres::TerminationTypeToString(summary.termination_type);
  if (not_optimal) status = "NO_CONVERGENCE (stationary in the factor, not in A, when the iterations ran out)";
  fit.diagnostics.message = std::string(converged ? "" : "not converged, last iterate returned: ") + status + ": " +
                            summary.message + " (" + summary.BriefReport() + ")";
  if (options_.concave)
    fit.diagnostics.message += "; " + std::to_string(restarts) + " re-pivots, " + std::to_string(escapes) +
                               " escapes from factor-only stationary points";
  return fit;
}

}  // namespace moeps
