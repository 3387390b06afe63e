#include "moeps/objectives/kl_projection.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "moeps/common/check.h"
#include "moeps/common/numbers.h"
#include "moeps/models/linalg.h"

namespace moeps {

namespace {

// u - log(1 + u) for u > -1, without the cancellation of the plain difference near u = 0 (where it is u^2 / 2):
// the alternating series u^2/2 - u^3/3 + ... below |u| = 1/16, whose terms fall by 16x each.
double UMinusLog1p(double u) {
  if (std::abs(u) >= 0.0625) return u - std::log1p(u);
  double term = u * u, sum = 0.0;
  for (int k = 2; k < 40; ++k) {
    const double add = term / k;
    sum += (k % 2 == 0) ? add : -add;
    if (std::abs(add) <= 1e-18 * std::abs(sum)) break;
    term *= u;
  }
  return sum;
}

void RequireSquare(const std::string& field, const Eigen::Ref<const Eigen::MatrixXd>& m) {
  MOEPS_REQUIRE(m.rows() == m.cols() && m.rows() >= 1, field + " shape", ShapeString(m.rows(), m.cols()),
                "must be square and non-empty");
  RequireFinite(field, m);
}

Eigen::MatrixXd Sym(const Eigen::MatrixXd& a) { return 0.5 * (a + a.transpose()); }

}  // namespace

bool KlProjectionOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& field, double v, const std::string& rule) {
    if (why) *why = FieldMessage(field, v, rule);
    return false;
  };
  if (!(std::isfinite(epsilon_mean) && epsilon_mean > 0.0))
    return fail("epsilon_mean", epsilon_mean, "must be finite and > 0");
  if (!(std::isfinite(epsilon_cov) && epsilon_cov > 0.0))
    return fail("epsilon_cov", epsilon_cov, "must be finite and > 0");
  if (!(std::isfinite(start_eta) && start_eta >= 0.0)) return fail("start_eta", start_eta, "must be finite and >= 0");
  std::string inner;
  if (!solver.IsValid(&inner)) {
    if (why) *why = "solver: " + inner;
    return false;
  }
  if (!IsBackendAvailable(solver.backend)) {
    if (why) *why = FieldMessage("solver.backend", ToString(solver.backend), "is not built into this moeps");
    return false;
  }
  return true;
}

// ---------------------------------------------------------------- the dual

KlCovarianceDual::KlCovarianceDual(const Eigen::VectorXd& s, double epsilon)
    : s_(s), sm1_(s.array() - 1.0), epsilon_(epsilon) {
  MOEPS_REQUIRE(s.size() >= 1, "s.size()", s.size(), "must be >= 1");
  for (Eigen::Index i = 0; i < s.size(); ++i)
    MOEPS_REQUIRE(std::isfinite(s(i)) && s(i) > 0.0, "s(" + std::to_string(i) + ")", s(i),
                  "must be finite and > 0 (eigenvalues of the whitened covariance)");
  MOEPS_REQUIRE(std::isfinite(epsilon) && epsilon > 0.0, "epsilon", epsilon, "must be finite and > 0");
}

bool KlCovarianceDual::Evaluate(const double* x, double* value, double* gradient) const {
  const double eta = x[0];
  if (!(eta >= 0.0) || !std::isfinite(eta)) return false;
  double logt = 0.0, kl2 = 0.0;  // sum log t_i, sum (t_i - 1 - log t_i)
  for (Eigen::Index i = 0; i < s_.size(); ++i) {
    const double u = sm1_(i) / (1.0 + eta * s_(i));  // t_i - 1
    logt += std::log1p(u);
    kl2 += UMinusLog1p(u);
  }
  if (value) *value = eta * epsilon_ + 0.5 * (1.0 + eta) * logt;
  if (gradient) gradient[0] = epsilon_ - 0.5 * kl2;
  return std::isfinite(logt) && std::isfinite(kl2);
}

bool KlCovarianceDual::SecondDerivative(const double* x, int i, double* d2) const {
  const double eta = x[0];
  if (i != 0 || !(eta >= 0.0) || !std::isfinite(eta)) return false;
  double sum = 0.0;
  for (Eigen::Index j = 0; j < s_.size(); ++j) {
    const double u = sm1_(j) / (1.0 + eta * s_(j));
    sum += u * u;
  }
  *d2 = 0.5 * sum / (1.0 + eta);
  return std::isfinite(*d2);
}

void KlCovarianceDual::InitialPoint(double* x) const { x[0] = ColdStartEta(); }

bool KlCovarianceDual::DivergenceBound(int i, double* bound) const {
  if (i != 0) return false;
  *bound = epsilon_;
  return true;
}

double KlCovarianceDual::Kl(double eta) const {
  double kl2 = 0.0;
  for (Eigen::Index i = 0; i < s_.size(); ++i) kl2 += UMinusLog1p(sm1_(i) / (1.0 + eta * s_(i)));
  return 0.5 * kl2;
}

Eigen::VectorXd KlCovarianceDual::Eigenvalues(double eta) const {
  return (1.0 + (sm1_.array() / (1.0 + eta * s_.array()))).matrix();
}

double KlCovarianceDual::ColdStartEta() const {
  const double q = (sm1_.array() / s_.array()).square().sum();
  const double eta = std::sqrt(q / (4.0 * epsilon_));
  return std::clamp(std::isfinite(eta) ? eta : 1.0, 1e-6, 1e12);
}

double KlCovariance(const Eigen::Ref<const Eigen::MatrixXd>& s, const Eigen::Ref<const Eigen::MatrixXd>& t) {
  RequireSquare("S", s);
  RequireSquare("T", t);
  MOEPS_REQUIRE(s.rows() == t.rows(), "S rows", s.rows(), "must equal T's, " + std::to_string(t.rows()));
  const Eigen::MatrixXd ls = CholeskyOrThrow("S", s), lt = CholeskyOrThrow("T", t);
  const Eigen::MatrixXd w = lt.triangularView<Eigen::Lower>().solve(ls);
  return 0.5 * (w.squaredNorm() - static_cast<double>(s.rows()) + LogDetFromCholesky(lt) - LogDetFromCholesky(ls));
}

// ---------------------------------------------------------------- the projection

KlProjection::KlProjection(KlProjectionOptions options) : options_(std::move(options)) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument("KlProjectionOptions: " + why);
}

MeanProjection KlProjection::ProjectMeans(const Eigen::Ref<const Eigen::MatrixXd>& means,
                                          const Eigen::Ref<const Eigen::MatrixXd>& old_means,
                                          const Eigen::Ref<const Eigen::MatrixXd>& old_cholesky) {
  RequireSquare("old_cholesky", old_cholesky);
  const Eigen::Index d = old_cholesky.rows();
  RequireRows("means", means, -1, d);
  RequireRows("old_means", old_means, means.rows(), d);
  RequireFinite("means", means);
  RequireFinite("old_means", old_means);
  for (Eigen::Index i = 0; i < d; ++i)
    MOEPS_REQUIRE(old_cholesky(i, i) > 0.0, "old_cholesky(" + std::to_string(i) + "," + std::to_string(i) + ")",
                  old_cholesky(i, i), "must be > 0 (a lower Cholesky factor)");
  const Eigen::Index n = means.rows();
  MeanProjection p;
  p.means = means;
  p.kl.resize(n);
  p.scale = Eigen::VectorXd::Ones(n);
  const Eigen::MatrixXd delta = means - old_means;
  p.whitened = old_cholesky.triangularView<Eigen::Lower>().solve(delta.transpose()).transpose();
  const double eps = options_.epsilon_mean;
  for (Eigen::Index r = 0; r < n; ++r) {
    p.kl(r) = 0.5 * p.whitened.row(r).squaredNorm();
    if (p.kl(r) > eps) {
      p.scale(r) = std::sqrt(eps / p.kl(r));
      p.means.row(r) = old_means.row(r) + p.scale(r) * delta.row(r);
      ++p.active;
    }
  }
  stats_.mean_rows += n;
  stats_.mean_active += p.active;
  return p;
}

Eigen::MatrixXd KlProjection::MeanBackward(const MeanProjection& p,
                                           const Eigen::Ref<const Eigen::MatrixXd>& old_cholesky,
                                           const Eigen::Ref<const Eigen::MatrixXd>& grad_projected) const {
  RequireSquare("old_cholesky", old_cholesky);
  RequireRows("grad_projected", grad_projected, p.means.rows(), p.means.cols());
  MOEPS_REQUIRE(old_cholesky.rows() == p.means.cols(), "old_cholesky rows", old_cholesky.rows(),
                "must equal the projection's dimension, " + std::to_string(p.means.cols()));
  Eigen::MatrixXd out = grad_projected;
  // mu~ = mu_old + c delta with c = sqrt(eps / m), m = 1/2 delta^T Lambda_old delta:
  // dl/dmu = c [g - Lambda_old delta (delta^T g) / (2 m)].
  for (Eigen::Index r = 0; r < out.rows(); ++r) {
    if (!(p.kl(r) > options_.epsilon_mean)) continue;
    const Eigen::VectorXd w = p.whitened.row(r).transpose();
    const Eigen::VectorXd lam_delta = old_cholesky.transpose().triangularView<Eigen::Upper>().solve(w);
    const Eigen::VectorXd delta = old_cholesky.triangularView<Eigen::Lower>() * w;
    const Eigen::VectorXd g = grad_projected.row(r).transpose();
    out.row(r) = (p.scale(r) * (g - lam_delta * (delta.dot(g) / (2.0 * p.kl(r))))).transpose();
  }
  return out;
}

CovarianceProjection KlProjection::ProjectCovariance(const Eigen::Ref<const Eigen::MatrixXd>& covariance,
                                                     const Eigen::Ref<const Eigen::MatrixXd>& old_covariance) {
  RequireSquare("covariance", covariance);
  RequireSquare("old_covariance", old_covariance);
  MOEPS_REQUIRE(covariance.rows() == old_covariance.rows(), "covariance rows", covariance.rows(),
                "must equal old_covariance's, " + std::to_string(old_covariance.rows()));
  CovarianceProjection p;
  p.cholesky = CholeskyOrThrow("covariance", covariance);
  p.covariance = Sym(covariance);  // the input itself when symmetric (bit for bit)
  p.old_cholesky = CholeskyOrThrow("old_covariance", old_covariance);
  // S = L^-1 Sigma L^-T = U diag(s) U^T.
  const auto lo = p.old_cholesky.triangularView<Eigen::Lower>();
  const Eigen::MatrixXd x = lo.solve(p.covariance);
  const Eigen::MatrixXd sw = Sym(lo.solve(x.transpose()));
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(sw);
  MOEPS_REQUIRE(eig.info() == Eigen::Success, "covariance", "(matrix)",
                "its whitened eigendecomposition failed (not finite?)");
  p.basis = eig.eigenvectors();
  p.s = eig.eigenvalues();
  if (!(p.s.minCoeff() > 0.0)) {
    // Positive definite by its Cholesky factor but not after whitening: the condition number is beyond double
    // precision. Treated as a failed solve (the old covariance), never as NaN.
    ++stats_.covariance_calls;
    ++stats_.covariance_active;
    ++stats_.fallbacks;
    stats_.last_failure = "whitened covariance has eigenvalue " + FormatDouble(p.s.minCoeff()) + " <= 0";
    p.active = p.fallback = true;
    p.covariance = Sym(old_covariance);
    p.cholesky = p.old_cholesky;
    p.summary.message = stats_.last_failure;
    return p;
  }
  p.diagonal = false;
  return Solve(std::move(p), Sym(old_covariance));
}

CovarianceProjection KlProjection::ProjectVariances(const Eigen::Ref<const Eigen::VectorXd>& variances,
                                                    const Eigen::Ref<const Eigen::VectorXd>& old_variances) {
  MOEPS_REQUIRE(variances.size() >= 1, "variances.size()", variances.size(), "must be >= 1");
  MOEPS_REQUIRE(old_variances.size() == variances.size(), "old_variances.size()", old_variances.size(),
                "must equal variances.size(), " + std::to_string(variances.size()));
  for (Eigen::Index i = 0; i < variances.size(); ++i) {
    MOEPS_REQUIRE(std::isfinite(variances(i)) && variances(i) > 0.0, "variances(" + std::to_string(i) + ")",
                  variances(i), "must be finite and > 0");
    MOEPS_REQUIRE(std::isfinite(old_variances(i)) && old_variances(i) > 0.0, "old_variances(" + std::to_string(i) + ")",
                  old_variances(i), "must be finite and > 0");
  }
  CovarianceProjection p;
  p.diagonal = true;
  p.covariance = variances.asDiagonal();
  p.cholesky = variances.cwiseSqrt().asDiagonal();
  p.old_cholesky = old_variances.cwiseSqrt().asDiagonal();
  p.basis = Eigen::MatrixXd::Identity(variances.size(), variances.size());
  p.s = variances.cwiseQuotient(old_variances);
  return Solve(std::move(p), old_variances.asDiagonal());
}

CovarianceProjection KlProjection::Solve(CovarianceProjection p, const Eigen::MatrixXd& old_covariance) {
  ++stats_.covariance_calls;
  const double eps = options_.epsilon_cov;
  double kl2 = 0.0;
  for (Eigen::Index i = 0; i < p.s.size(); ++i) kl2 += UMinusLog1p(p.s(i) - 1.0);
  p.kl_before = 0.5 * kl2;
  p.kl_after = p.kl_before;
  if (!(p.kl_before > eps)) return p;  // inside the trust region: unchanged
  ++stats_.covariance_active;
  p.active = true;
  const KlCovarianceDual dual(p.s, eps);
  std::vector<double> x;
  if (options_.start_eta > 0.0) x.assign(1, options_.start_eta);
  p.summary = SolveDual(dual, options_.solver, &x);
  stats_.dual_evaluations += p.summary.evaluations + p.summary.polish_evaluations;
  auto fall_back = [&](const std::string& why) {
    ++stats_.fallbacks;
    stats_.last_failure = why;
    p.fallback = true;
    p.eta = 0.0;
    p.covariance = old_covariance;
    p.cholesky = p.old_cholesky;
    p.kl_after = 0.0;
    return p;
  };
  if (!p.summary.IsUsable() || x.size() != 1 || !(x[0] > 0.0))
    return fall_back("covariance dual not solved: " + p.summary.BriefReport());
  p.eta = x[0];
  const Eigen::VectorXd t = dual.Eigenvalues(p.eta);
  if (p.diagonal) {
    p.covariance = (old_covariance.diagonal().array() * t.array()).matrix().asDiagonal();
    p.cholesky = p.covariance.diagonal().cwiseSqrt().asDiagonal();
  } else {
    const Eigen::MatrixXd lu = p.old_cholesky * p.basis;
    p.covariance = Sym(lu * t.asDiagonal() * lu.transpose());
    Eigen::LLT<Eigen::MatrixXd> llt(p.covariance);
    if (llt.info() != Eigen::Success) return fall_back("projected covariance is not positive definite");
    p.cholesky = llt.matrixL();
  }
  p.kl_after = dual.Kl(p.eta);
  return p;
}

Eigen::MatrixXd KlProjection::CovarianceBackward(const CovarianceProjection& p,
                                                 const Eigen::Ref<const Eigen::MatrixXd>& grad_projected) const {
  const Eigen::Index d = p.covariance.rows();
  RequireRows("grad_projected", grad_projected, d, d);
  RequireFinite("grad_projected", grad_projected);
  Eigen::MatrixXd g = Sym(grad_projected);
  if (p.diagonal) g = Eigen::MatrixXd(g.diagonal().asDiagonal());
  if (!p.active) return g;
  if (p.fallback) return Eigen::MatrixXd::Zero(d, d);
  const double e = 1.0 + p.eta;
  const Eigen::VectorXd t = KlCovarianceDual(p.s, options_.epsilon_cov).Eigenvalues(p.eta);
  const Eigen::VectorXd u = t.array() - 1.0;
  const double su2 = u.squaredNorm();
  if (p.diagonal) {
    // The same steps with every matrix diagonal (L = diag(sqrt(var_old)), U = I): O(d).
    const Eigen::ArrayXd o = p.old_cholesky.diagonal().array().square();
    const Eigen::ArrayXd a = -t.array().square() * o * g.diagonal().array();
    const double dl_deta = (a * (u.array() / t.array())).sum() / e;
    const Eigen::ArrayXd m = a / e - dl_deta * t.array() * u.array() / su2;
    return Eigen::MatrixXd((-m / (p.s.array().square() * o)).matrix().asDiagonal());
  }
  // Whitened (Sigma' = L^-1 Sigma L^-T, Sigma_old' = I) and rotated into the eigenbasis, where Sigma~, Q and
  // Lambda are diagonal: G^ = U^T L^T G L U.
  const Eigen::MatrixXd lu = p.old_cholesky * p.basis;
  const Eigen::MatrixXd gh = lu.transpose() * g * lu;
  // dl/dQ = -Sigma~ G Sigma~ -> A_ij = -t_i t_j G^_ij; dl/deta = sum_i A_ii (1 - 1/t_i) / e.
  Eigen::MatrixXd a = -(t.asDiagonal() * gh * t.asDiagonal());
  double dl_deta = 0.0;
  for (Eigen::Index i = 0; i < d; ++i) dl_deta += a(i, i) * (u(i) / t(i)) / e;
  // F = Sigma~ - Sigma~^2 = diag(-t u); <F, I - Q> = -sum u^2; deta/dLambda = F / sum u^2.
  Eigen::MatrixXd m = a / e;
  for (Eigen::Index i = 0; i < d; ++i) m(i, i) += dl_deta * (-t(i) * u(i)) / su2;
  // dl/dSigma^ = -Lambda M Lambda with Lambda = diag(1/s); back to the original coordinates.
  Eigen::MatrixXd gs(d, d);
  for (Eigen::Index j = 0; j < d; ++j)
    for (Eigen::Index i = 0; i < d; ++i) gs(i, j) = -m(i, j) / (p.s(i) * p.s(j));
  // dl/dSigma = L^-T U gs U^T L^-1.
  const Eigen::MatrixXd ug = p.basis * gs * p.basis.transpose();
  const auto lo = p.old_cholesky.triangularView<Eigen::Lower>();
  const Eigen::MatrixXd y = lo.transpose().solve(ug);           // L^-T ug
  return Sym(lo.transpose().solve(y.transpose()).transpose());  // (L^-T (L^-T ug)^T)^T
}

// ---------------------------------------------------------------- Cholesky parameterisation

Eigen::MatrixXd CovarianceToCholeskyGradient(const Eigen::Ref<const Eigen::MatrixXd>& cholesky,
                                             const Eigen::Ref<const Eigen::MatrixXd>& grad_covariance) {
  RequireSquare("cholesky", cholesky);
  RequireRows("grad_covariance", grad_covariance, cholesky.rows(), cholesky.cols());
  const Eigen::MatrixXd full = (grad_covariance + grad_covariance.transpose()) * cholesky;
  return full.triangularView<Eigen::Lower>();
}

Eigen::MatrixXd CholeskyToCovarianceGradient(const Eigen::Ref<const Eigen::MatrixXd>& cholesky,
                                             const Eigen::Ref<const Eigen::MatrixXd>& grad_cholesky) {
  RequireSquare("cholesky", cholesky);
  RequireRows("grad_cholesky", grad_cholesky, cholesky.rows(), cholesky.cols());
  for (Eigen::Index i = 0; i < cholesky.rows(); ++i)
    MOEPS_REQUIRE(cholesky(i, i) > 0.0, "cholesky(" + std::to_string(i) + "," + std::to_string(i) + ")", cholesky(i, i),
                  "must be > 0 (a lower Cholesky factor)");
  const Eigen::MatrixXd gl = grad_cholesky.triangularView<Eigen::Lower>();
  Eigen::MatrixXd phi = (cholesky.transpose() * gl).triangularView<Eigen::Lower>();
  phi.diagonal() *= 0.5;
  const auto lo = cholesky.triangularView<Eigen::Lower>();
  const Eigen::MatrixXd y = lo.transpose().solve(phi);  // L^-T Phi
  // X = y L^-1, i.e. X^T = L^-T y^T.
  const Eigen::MatrixXd xt = lo.transpose().solve(y.transpose());
  return Sym(xt.transpose());
}

}  // namespace moeps
