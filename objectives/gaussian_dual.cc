#include "moeps/objectives/gaussian_dual.h"

#include <cmath>
#include <limits>

#include "moeps/models/linalg.h"
#include "moeps/common/check.h"

#include <Eigen/Eigenvalues>

namespace moeps {

namespace {
// tr(X^T Y S) + 2 x^T Y cbar + x^T y: E_c[(X c + x)^T (Y c + y)] from the context moments.
// The small products here and below are coefficient-based (lazyProduct): at d <= ~25 Eigen's blocked GEMM
// spends more on packing than on arithmetic, and the dual's set-up is a fixed cost of every step.
double ExpectedBilinear(const Eigen::MatrixXd& X, const Eigen::VectorXd& x, const Eigen::MatrixXd& Y,
                        const Eigen::VectorXd& y, const Eigen::MatrixXd& S, const Eigen::VectorXd& cbar) {
  double out = x.dot(y);
  if (S.size() > 0) {
    const Eigen::MatrixXd XtY = X.transpose().lazyProduct(Y);
    out += XtY.cwiseProduct(S).sum();
    out += x.dot(Y * cbar) + y.dot(X * cbar);
  }
  return out;
}

// RequireFinite with a vectorised test first (0 * x is NaN exactly where x is not finite).
void CheckFinite(const char* field, const Eigen::Ref<const Eigen::MatrixXd>& x) {
  if (!((x.array() * 0.0).sum() == 0.0)) RequireFinite(field, x);
}
}  // namespace

GaussianStepDual::GaussianStepDual(const LinearGaussian& old, const ContextualQuadraticModel& s,
                                   const Eigen::Ref<const Eigen::MatrixXd>& contexts, double epsilon,
                                   double entropy_bonus, bool with_entropy_bound, double entropy_min)
    : d_(old.dim()),
      m_(old.context_dim()),
      old_(old),
      epsilon_(epsilon),
      tau_(entropy_bonus),
      with_entropy_(with_entropy_bound) {
  MOEPS_REQUIRE(epsilon > 0 && std::isfinite(epsilon), "step.epsilon", epsilon, "must be positive and finite");
  MOEPS_REQUIRE(entropy_bonus >= 0 && std::isfinite(entropy_bonus), "step.entropy_bonus", entropy_bonus,
                "must be >= 0 and finite");
  if (with_entropy_bound) MOEPS_REQUIRE(std::isfinite(entropy_min), "step.entropy_min", entropy_min, "must be finite");
  RequireRows("surrogate.A", s.A, d_, d_);
  RequireRows("surrogate.B", s.B, d_, m_);
  RequireRows("surrogate.a", s.a, d_, 1);
  RequireRows("surrogate.F", s.F, m_, m_);
  RequireRows("surrogate.f", s.f, m_, 1);
  CheckFinite("surrogate.A", s.A);
  CheckFinite("surrogate.B", s.B);
  CheckFinite("surrogate.a", s.a);
  CheckFinite("surrogate.F", s.F);
  CheckFinite("surrogate.f", s.f);
  MOEPS_REQUIRE(std::isfinite(s.f0), "surrogate.f0", s.f0, "must be finite");
  RequireRows("contexts", contexts, -1, m_);
  MOEPS_REQUIRE(contexts.rows() >= 1, "contexts.rows()", contexts.rows(), "must be >= 1");
  CheckFinite("contexts", contexts);

  const double n = static_cast<double>(contexts.rows());
  const Eigen::VectorXd cbar = contexts.colwise().sum().transpose() / n;
  const Eigen::MatrixXd S = contexts.transpose().lazyProduct(contexts) / n;
  const Eigen::MatrixXd A = 0.5 * (s.A + s.A.transpose());
  const Eigen::MatrixXd& K = old.gain();
  const Eigen::VectorXd& k = old.offset();
  const Eigen::MatrixXd& L = old.cholesky();

  // Centred, whitened surrogate.
  const Eigen::MatrixXd AL = A.lazyProduct(L);
  const Eigen::MatrixXd Aw = L.transpose().lazyProduct(AL);
  const Eigen::MatrixXd AK = A.lazyProduct(K);
  const Eigen::MatrixXd BmAK = s.B - AK;
  const Eigen::MatrixXd Bw = L.transpose().lazyProduct(BmAK);
  const Eigen::VectorXd aw = L.transpose() * (s.a - A * k);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(0.5 * (Aw + Aw.transpose()));
  MOEPS_CHECK(eig.info() == Eigen::Success, "eigen-decomposition of the whitened surrogate curvature");
  lambda_ = eig.eigenvalues();
  U_ = eig.eigenvectors();
  Bh_ = U_.transpose().lazyProduct(Bw);
  ah_ = U_.transpose() * aw;
  s_.resize(d_);
  for (int i = 0; i < d_; ++i) {
    double si = ah_(i) * ah_(i);
    if (m_ > 0) si += Bh_.row(i) * S * Bh_.row(i).transpose() + 2.0 * ah_(i) * Bh_.row(i).dot(cbar);
    s_(i) = std::max(0.0, si);
  }
  half_logdet_old_ = 0.5 * old.log_det_covariance();
  entropy_min_w_ = with_entropy_ ? entropy_min - half_logdet_old_ : 0.0;

  // The constant between the centred dual and g: E[f~(c)] + tau/2 log|Sigma_old|, with
  // f~(c) = f(c) - 1/2 m^T A m + m^T (B c + a) the reward at the old mean, m = K c + k.
  const double mean_f = s.f0 + (m_ > 0 ? (-0.5 * s.F.cwiseProduct(S).sum() + s.f.dot(cbar)) : 0.0);
  const double mAm = ExpectedBilinear(K, k, AK, A * k, S, cbar);
  const double mBa = ExpectedBilinear(K, k, s.B, s.a, S, cbar);
  value_offset_ = mean_f - 0.5 * mAm + mBa + tau_ * half_logdet_old_;
}

bool GaussianStepDual::InDomain(double eta, double omega, double* T) const {
  if (!(eta >= 0) || !(omega >= 0) || !std::isfinite(eta) || !std::isfinite(omega)) return false;
  *T = eta + omega + tau_;
  if (!(*T > 0)) return false;
  const double lmin = MinCurvature();
  // eta Lambda + A positive definite, with a margin against the eigenvalues' own rounding.
  const double margin = 1e-13 * std::max(1.0, lambda_.size() ? lambda_.cwiseAbs().maxCoeff() : 0.0);
  return d_ == 0 || eta + lmin > margin;
}

bool GaussianStepDual::KlAndEntropy(double eta, double omega, double* kl, double* entropy) const {
  double T;
  if (!InDomain(eta, omega, &T)) return false;
  double tr = 0, quad = 0, logdet_p = 0;
  for (int i = 0; i < d_; ++i) {
    const double p = eta + lambda_(i);
    tr += 1.0 / p;
    quad += s_(i) / (p * p);
    logdet_p += std::log(p);
  }
  const double logdet_new = d_ * std::log(T) - logdet_p;  // whitened
  *kl = std::max(0.0, 0.5 * (T * tr - d_ - logdet_new + quad));
  *entropy = 0.5 * (d_ * (kLog2Pi + 1.0) + logdet_new) + half_logdet_old_;
  return std::isfinite(*kl) && std::isfinite(*entropy);
}

bool GaussianStepDual::Evaluate(const double* x, double* value, double* gradient) const {
  const double eta = x[0];
  const double omega = with_entropy_ ? x[1] : 0.0;
  double T;
  if (!InDomain(eta, omega, &T)) return false;
  double vpv = 0, logdet_p = 0, tr = 0, quad = 0;
  for (int i = 0; i < d_; ++i) {
    const double p = eta + lambda_(i);
    vpv += s_(i) / p;
    logdet_p += std::log(p);
    tr += 1.0 / p;
    quad += s_(i) / (p * p);
  }
  const double logdet_new = d_ * std::log(T) - logdet_p;
  // eta eps - omega H'_min + 1/2 E v'P'^-1 v' + 1/2 T (d log 2pi + log|Sigma'_new|) - 1/2 eta d log 2pi
  double g = eta * epsilon_ + 0.5 * vpv + 0.5 * T * logdet_new + 0.5 * (omega + tau_) * d_ * kLog2Pi;
  if (with_entropy_) g -= omega * entropy_min_w_;
  *value = g;
  if (gradient) {
    const double kl = std::max(0.0, 0.5 * (T * tr - d_ - logdet_new + quad));
    gradient[0] = epsilon_ - kl;
    if (with_entropy_) gradient[1] = 0.5 * (d_ * (kLog2Pi + 1.0) + logdet_new) - entropy_min_w_;
  }
  return std::isfinite(g);
}

bool GaussianStepDual::DualValue(double eta, double omega, double* value) const {
  double x[2] = {eta, omega};
  double v;
  if (!Evaluate(x, &v, nullptr)) return false;
  *value = v + value_offset_;
  return true;
}

bool GaussianStepDual::SecondDerivative(const double* x, int i, double* d2) const {
  if (i != 0) return false;
  const double eta = x[0];
  const double omega = with_entropy_ ? x[1] : 0.0;
  double T;
  if (!InDomain(eta, omega, &T)) return false;
  const double tau = tau_ + omega;
  // Var_q(tau log q_old - r) = 1/2 T^2 sum ((lambda_i - tau)/p_i)^2 + T (eta + tau)^2 sum s_i / p_i^3.
  double a = 0, b = 0;
  for (int j = 0; j < d_; ++j) {
    const double p = eta + lambda_(j);
    const double r = (lambda_(j) - tau) / p;
    a += r * r;
    b += s_(j) / (p * p * p);
  }
  const double var = 0.5 * T * T * a + T * (eta + tau) * (eta + tau) * b;
  *d2 = var / (T * T * T);
  return std::isfinite(*d2);
}

bool GaussianStepDual::Hessian(const double* x, double* h) const {
  double d2;
  if (!SecondDerivative(x, 0, &d2)) return false;
  if (!with_entropy_) {
    h[0] = d2;
    return true;
  }
  double T;
  if (!InDomain(x[0], x[1], &T)) return false;
  double tr = 0;
  for (int i = 0; i < d_; ++i) tr += 1.0 / (x[0] + lambda_(i));
  h[0] = d2;
  h[1] = h[2] = 0.5 * (d_ / T - tr);
  h[3] = 0.5 * d_ / T;
  return true;
}

double GaussianStepDual::ColdStartEta() const {
  double grad2 = 0, curv2 = 0;
  for (int i = 0; i < d_; ++i) {
    grad2 += s_(i);
    curv2 += (lambda_(i) - tau_) * (lambda_(i) - tau_);
  }
  double eta = std::sqrt((0.5 * grad2 + 0.25 * curv2) / epsilon_);
  eta = std::max(eta, -1.5 * MinCurvature());
  return std::isfinite(eta) && eta > 1e-12 ? eta : 1.0;
}

void GaussianStepDual::InitialPoint(double* x) const {
  x[0] = ColdStartEta();
  if (with_entropy_) x[1] = 0.0;
}

bool GaussianStepDual::DivergenceBound(int i, double* bound) const {
  if (i != 0) return false;
  *bound = epsilon_;
  return true;
}

bool GaussianStepDual::NewDistribution(double eta, double omega, LinearGaussian* out) const {
  double T;
  if (!InDomain(eta, omega, &T)) return false;
  const Eigen::ArrayXd inv_p = (eta + lambda_.array()).inverse();
  // Whitened: Sigma' = T U diag(1/p) U^T, K' = U diag(1/p) Bh, k' = U diag(1/p) ah; then theta = L theta' + K c + k.
  const Eigen::MatrixXd& L = old_.cholesky();
  const Eigen::MatrixXd LU = L.lazyProduct(U_);
  const Eigen::MatrixXd LUD = LU * (T * inv_p).matrix().asDiagonal();
  Eigen::MatrixXd cov = LUD.lazyProduct(LU.transpose());
  cov = 0.5 * (cov + cov.transpose());
  Eigen::LLT<Eigen::MatrixXd> llt(cov);
  if (llt.info() != Eigen::Success) return false;
  const Eigen::MatrixXd chol = llt.matrixL();
  if (!chol.allFinite() || !(chol.diagonal().array() > 0).all()) return false;
  const Eigen::MatrixXd DBh = inv_p.matrix().asDiagonal() * Bh_;
  const Eigen::MatrixXd gain = old_.gain() + LU.lazyProduct(DBh);
  const Eigen::VectorXd offset = old_.offset() + LU * (inv_p * ah_.array()).matrix();
  if (!gain.allFinite() || !offset.allFinite()) return false;
  *out = LinearGaussian::FromCholesky(gain, offset, chol);
  return true;
}

// ---------------------------------------------------------------------------------------------- categorical

CategoricalStepDual::CategoricalStepDual(const Eigen::VectorXd& log_q_old, const Eigen::VectorXd& rewards,
                                         double epsilon, double entropy_bonus, bool with_entropy_bound,
                                         double entropy_min)
    : lq_(log_q_old),
      r_(rewards),
      epsilon_(epsilon),
      tau_(entropy_bonus),
      entropy_min_(entropy_min),
      with_entropy_(with_entropy_bound) {
  MOEPS_REQUIRE(epsilon > 0 && std::isfinite(epsilon), "step.epsilon", epsilon, "must be positive and finite");
  MOEPS_REQUIRE(entropy_bonus >= 0 && std::isfinite(entropy_bonus), "step.entropy_bonus", entropy_bonus,
                "must be >= 0 and finite");
  MOEPS_REQUIRE(rewards.size() == log_q_old.size(), "rewards.size()", rewards.size(),
                "must equal the number of outcomes (" + std::to_string(log_q_old.size()) + ")");
  RequireFinite("rewards", rewards);
  for (Eigen::Index i = 0; i < lq_.size(); ++i) {
    MOEPS_REQUIRE(!std::isnan(lq_(i)) && lq_(i) <= 1e-12, "log_q_old(" + std::to_string(i) + ")", lq_(i),
                  "must be a log-probability");
    if (std::isfinite(lq_(i))) support_.push_back(static_cast<int>(i));
  }
  MOEPS_REQUIRE(!support_.empty(), "log_q_old", "all -inf", "needs at least one outcome with positive probability");
  // Rewards are centred on their q_old-mean: a constant shift moves g by the same constant only, and a
  // small |g| keeps value-based line searches precise.
  double mean = 0, mass = 0;
  for (int j : support_) {
    mean += std::exp(lq_(j)) * r_(j);
    mass += std::exp(lq_(j));
  }
  value_offset_ = mean / mass;
  r_.array() -= value_offset_;
}

namespace {
struct CatWork {
  double T, lse;
  Eigen::VectorXd z;  // on the support
};
}  // namespace

static bool CategoricalPrepare(const Eigen::VectorXd& lq, const Eigen::VectorXd& r, const std::vector<int>& sup,
                               double eta, double omega, double tau, CatWork* w) {
  if (!(eta >= 0) || !(omega >= 0) || !std::isfinite(eta) || !std::isfinite(omega)) return false;
  w->T = eta + omega + tau;
  if (!(w->T > 0)) return false;
  w->z.resize(sup.size());
  for (size_t j = 0; j < sup.size(); ++j) w->z(j) = (eta * lq(sup[j]) + r(sup[j])) / w->T;
  w->lse = LogSumExp(w->z);
  return std::isfinite(w->lse);
}

bool CategoricalStepDual::Evaluate(const double* x, double* value, double* gradient) const {
  const double eta = x[0], omega = with_entropy_ ? x[1] : 0.0;
  CatWork w;
  if (!CategoricalPrepare(lq_, r_, support_, eta, omega, tau_, &w)) return false;
  *value = eta * epsilon_ - (with_entropy_ ? omega * entropy_min_ : 0.0) + w.T * w.lse;
  if (gradient) {
    double kl = 0, h = 0;
    for (size_t j = 0; j < support_.size(); ++j) {
      const double lqn = w.z(j) - w.lse;
      const double q = std::exp(lqn);
      kl += q * (lqn - lq_(support_[j]));
      h -= q * lqn;
    }
    gradient[0] = epsilon_ - std::max(0.0, kl);
    if (with_entropy_) gradient[1] = h - entropy_min_;
  }
  return std::isfinite(*value);
}

bool CategoricalStepDual::SecondDerivative(const double* x, int i, double* d2) const {
  if (i != 0) return false;
  const double eta = x[0], omega = with_entropy_ ? x[1] : 0.0;
  CatWork w;
  if (!CategoricalPrepare(lq_, r_, support_, eta, omega, tau_, &w)) return false;
  const double tau = tau_ + omega;
  double mean = 0, second = 0;
  for (size_t j = 0; j < support_.size(); ++j) {
    const double q = std::exp(w.z(j) - w.lse);
    const double u = tau * lq_(support_[j]) - r_(support_[j]);
    mean += q * u;
    second += q * u * u;
  }
  *d2 = std::max(0.0, second - mean * mean) / (w.T * w.T * w.T);
  return std::isfinite(*d2);
}

bool CategoricalStepDual::Hessian(const double* x, double* h) const {
  double d2;
  if (!SecondDerivative(x, 0, &d2)) return false;
  h[0] = d2;
  if (!with_entropy_) return true;
  CatWork w;
  if (!CategoricalPrepare(lq_, r_, support_, x[0], x[1], tau_, &w)) return false;
  double ez = 0, el = 0, ezz = 0, ezl = 0;
  for (size_t j = 0; j < support_.size(); ++j) {
    const double q = std::exp(w.z(j) - w.lse);
    const double l = lq_(support_[j]);
    ez += q * w.z(j);
    el += q * l;
    ezz += q * w.z(j) * w.z(j);
    ezl += q * w.z(j) * l;
  }
  const double var_z = std::max(0.0, ezz - ez * ez);
  const double cov_zl = ezl - ez * el;
  h[1] = h[2] = (var_z - cov_zl) / w.T;
  h[3] = var_z / w.T;
  return true;
}

void CategoricalStepDual::InitialPoint(double* x) const {
  // KL ~ 1/2 Var_{q_old}(r - tau log q_old) / eta^2 for small steps.
  double mean = 0, second = 0;
  for (int j : support_) {
    const double q = std::exp(lq_(j));
    const double u = r_(j) - tau_ * lq_(j);
    mean += q * u;
    second += q * u * u;
  }
  const double var = std::max(0.0, second - mean * mean);
  const double eta = std::sqrt(0.5 * var / epsilon_);
  x[0] = std::isfinite(eta) && eta > 1e-12 ? eta : 1.0;
  if (with_entropy_) x[1] = 0.0;
}

bool CategoricalStepDual::DivergenceBound(int i, double* bound) const {
  if (i != 0) return false;
  *bound = epsilon_;
  return true;
}

bool CategoricalStepDual::NewLogProbabilities(double eta, double omega, Eigen::VectorXd* log_q) const {
  CatWork w;
  if (!CategoricalPrepare(lq_, r_, support_, eta, omega, tau_, &w)) return false;
  log_q->setConstant(lq_.size(), -std::numeric_limits<double>::infinity());
  for (size_t j = 0; j < support_.size(); ++j) (*log_q)(support_[j]) = w.z(j) - w.lse;
  return true;
}

}  // namespace moeps
