// The KL trust-region projection of a Gaussian (the differentiable trust-region layers that Di-SkilL and BBRL
// put between a policy network and its loss; docs/formulas.md Sec. 10).
//
// A network proposes N(mu, Sigma); the previous policy is N(mu_old, Sigma_old). The projection returns the
// Gaussian nearest to the proposal inside the trust region around the old one, mean and covariance separately
// ("decoupled"), with the same divergence in objective and constraint:
//
//   mean:        min_m  KL_mu(m || mu)           s.t.  KL_mu(m || mu_old) <= eps_mu,
//                KL_mu(a || b) = 1/2 (a - b)^T Sigma_old^-1 (a - b)                      (closed form)
//   covariance:  min_S  KL_Sigma(S || Sigma)     s.t.  KL_Sigma(S || Sigma_old) <= eps_Sigma,
//                KL_Sigma(S || T) = 1/2 [tr(T^-1 S) - d + log|T| - log|S|]            (a 1-D dual in eta)
//
// Either part that already satisfies its bound is returned unchanged, and its backward pass is the identity.
//
// Mean. With m0 = KL_mu(mu || mu_old) > eps_mu the answer lies on the segment to mu_old:
// mu~ = mu_old + sqrt(eps_mu / m0) (mu - mu_old), so KL_mu(mu~ || mu_old) = eps_mu exactly (up to rounding).
//
// Covariance. Stationarity of the Lagrangian gives the precision interpolation
// Sigma~(eta)^-1 = (eta Sigma_old^-1 + Sigma^-1) / (1 + eta), eta >= 0 the multiplier, and the dual
// (to be minimised; constants dropped)
//   g(eta)   = eta eps + 1/2 (1 + eta) sum_i log t_i(eta),
//   g'(eta)  = eps - KL_Sigma(Sigma~(eta) || Sigma_old),
//   g''(eta) = 1/2 sum_i (t_i - 1)^2 / (1 + eta)  >= 0,
// where, whitened by the old covariance (Sigma_old = L L^T, L^-1 Sigma L^-T = U diag(s) U^T computed once),
// t_i = (1 + eta) s_i / (1 + eta s_i) are the eigenvalues of L^-1 Sigma~ L^-T, and
// KL_Sigma(Sigma~ || Sigma_old) = 1/2 sum_i (t_i - 1 - log t_i). One evaluation costs O(d) after the O(d^3)
// set-up, and t_i - 1 = (s_i - 1) / (1 + eta s_i) is formed without cancellation. The dual is a DualProblem
// solved by the solver layer: the exact Newton backend by default (it works on log KL against log eta through
// DivergenceBound), NLopt's L-BFGS as the reference implementation used, or Ipopt.
//
// Backward (implicit differentiation). For a loss l with G = dl/dSigma~ (symmetrised), the gradient with
// respect to Sigma follows from Q = Sigma~^-1 = (eta Lambda_old + Lambda) / e, e = 1 + eta, and the active
// constraint KL_Sigma(Sigma~(eta(Lambda), Lambda) || Sigma_old) = eps, which fixes eta as a function of Lambda:
//   dl/dQ = -Sigma~ G Sigma~,  dl/deta = <dl/dQ, (Lambda_old - Q) / e>,  F = Sigma~ - Sigma~ Lambda_old Sigma~,
//   deta/dLambda = -F / <F, Lambda_old - Q>,  dl/dLambda = dl/deta deta/dLambda + dl/dQ / e,
//   dl/dSigma = -Lambda (dl/dLambda) Lambda.
// All of it is computed in the whitened eigenbasis above, where every matrix but G is diagonal.
//
// Diagonal covariances (Di-SkilL's "diag" experts) use the same dual with s_i = var_i / var_old,i.
//
// Failures never reach the caller as NaN: if the solver cannot find eta, or the projected covariance is not
// positive definite, the covariance part returns Sigma_old (the reference's fallback to the old Cholesky
// factor), says so in `fallback`, and the projection's statistics count it.
#pragma once

#include <string>

#include <Eigen/Core>

#include "moeps/solvers/dual_problem.h"
#include "moeps/solvers/solver.h"

namespace moeps {

struct KlProjectionOptions {
  double epsilon_mean = 0.005;  // eps_mu: bound on KL_mu(mu~ || mu_old), per context
  double epsilon_cov = 0.0005;  // eps_Sigma: bound on KL_Sigma(Sigma~ || Sigma_old)
  SolverOptions solver;         // the covariance dual's solver (exact Newton by default)
  // Where the dual solve starts: 0 = the large-eta expansion (KlCovarianceDual::ColdStartEta); > 0 = that eta
  // on every call (the reference implementation starts NLopt's L-BFGS at 1 without warm starts).
  double start_eta = 0.0;
  // True if every field is in range; otherwise false with the field, its value and the rule in *why.
  bool IsValid(std::string* why) const;
};

// The covariance dual in eta for whitened eigenvalues s (s_i = eigenvalues of L_old^-1 Sigma L_old^-T > 0).
class KlCovarianceDual final : public DualProblem {
 public:
  KlCovarianceDual(const Eigen::VectorXd& s, double epsilon);
  int NumVariables() const override { return 1; }
  bool Evaluate(const double* x, double* value, double* gradient) const override;
  bool SecondDerivative(const double* x, int i, double* d2) const override;
  void InitialPoint(double* x) const override;
  double GradientScale(int) const override { return epsilon_; }
  bool DivergenceBound(int i, double* bound) const override;
  std::string VariableName(int) const override { return "eta"; }

  // KL_Sigma(Sigma~(eta) || Sigma_old) and the eigenvalues t(eta) of the whitened projected covariance.
  double Kl(double eta) const;
  Eigen::VectorXd Eigenvalues(double eta) const;
  // The start point: the large-eta expansion KL ~ 1/4 sum ((s_i - 1) / s_i)^2 / eta^2 solved for KL = eps.
  double ColdStartEta() const;

 private:
  Eigen::VectorXd s_, sm1_;  // s and s - 1
  double epsilon_;
};

// KL_Sigma(S || T) = 1/2 [tr(T^-1 S) - d + log|T| - log|S|] for symmetric positive definite S, T (throws
// std::invalid_argument naming the argument otherwise).
double KlCovariance(const Eigen::Ref<const Eigen::MatrixXd>& s, const Eigen::Ref<const Eigen::MatrixXd>& t);

// Projected means of a batch (one row per context; the old covariance is shared).
struct MeanProjection {
  Eigen::MatrixXd means;     // N x d, the projected means mu~
  Eigen::VectorXd kl;        // KL_mu(mu || mu_old) of each row before projecting
  Eigen::VectorXd scale;     // per row: 1 if inside the bound, else sqrt(eps_mu / kl) (mu~ = mu_old + scale delta)
  Eigen::MatrixXd whitened;  // N x d, L_old^-1 (mu - mu_old) per row (for the backward pass)
  int active = 0;            // rows that were projected
};

struct CovarianceProjection {
  Eigen::MatrixXd covariance;  // Sigma~ (for the diagonal form: a diagonal matrix)
  Eigen::MatrixXd cholesky;    // its lower Cholesky factor
  double eta = 0.0;            // the multiplier (0: inside the bound)
  double kl_before = 0.0;      // KL_Sigma(Sigma || Sigma_old)
  double kl_after = 0.0;       // KL_Sigma(Sigma~ || Sigma_old) (= eps_Sigma when active)
  bool active = false;         // the bound was violated and the dual was solved
  bool fallback = false;       // the solve failed: covariance = Sigma_old
  bool diagonal = false;
  SolverSummary summary;  // the dual solve (meaningful only when active)
  // The whitened eigenbasis of the solve, kept for Backward(): Sigma_old = L L^T, L^-1 Sigma L^-T = U diag(s) U^T.
  Eigen::MatrixXd old_cholesky, basis;
  Eigen::VectorXd s;
};

// What a KlProjection has done since it was made (or ResetStats()).
struct KlProjectionStats {
  long mean_rows = 0;          // rows given to ProjectMeans
  long mean_active = 0;        // of them projected
  long covariance_calls = 0;   // ProjectCovariance / ProjectVariances calls
  long covariance_active = 0;  // of them with the bound violated (a dual solved)
  long fallbacks = 0;          // of them returning Sigma_old because the solve failed
  long dual_evaluations = 0;   // Evaluate() calls of all dual solves, polishing included
  std::string last_failure;    // the brief report of the last fallback ("" if none)
};

class KlProjection {
 public:
  // Throws std::invalid_argument naming the field if the options are invalid (or the backend is not built).
  explicit KlProjection(KlProjectionOptions options);
  const KlProjectionOptions& options() const { return options_; }

  // means, old_means: N x d; old_cholesky: the lower Cholesky factor of Sigma_old (d x d).
  MeanProjection ProjectMeans(const Eigen::Ref<const Eigen::MatrixXd>& means,
                              const Eigen::Ref<const Eigen::MatrixXd>& old_means,
                              const Eigen::Ref<const Eigen::MatrixXd>& old_cholesky);
  // dl/dmu (N x d) from dl/dmu~ (N x d), for the projection p returned by ProjectMeans with that old_cholesky.
  Eigen::MatrixXd MeanBackward(const MeanProjection& p, const Eigen::Ref<const Eigen::MatrixXd>& old_cholesky,
                               const Eigen::Ref<const Eigen::MatrixXd>& grad_projected) const;

  // Full covariances (symmetric positive definite, d x d).
  CovarianceProjection ProjectCovariance(const Eigen::Ref<const Eigen::MatrixXd>& covariance,
                                         const Eigen::Ref<const Eigen::MatrixXd>& old_covariance);
  // Diagonal covariances given as variance vectors (d); the result's matrices are diagonal.
  CovarianceProjection ProjectVariances(const Eigen::Ref<const Eigen::VectorXd>& variances,
                                        const Eigen::Ref<const Eigen::VectorXd>& old_variances);
  // dl/dSigma (symmetric d x d; for the diagonal form, a diagonal matrix of dl/dvar) from G = dl/dSigma~ of the
  // projection p. Inactive projections pass G through (symmetrised); a fallback has no dependence on Sigma
  // (zero gradient).
  Eigen::MatrixXd CovarianceBackward(const CovarianceProjection& p,
                                     const Eigen::Ref<const Eigen::MatrixXd>& grad_projected) const;

  const KlProjectionStats& stats() const { return stats_; }
  void ResetStats() { stats_ = KlProjectionStats(); }

 private:
  // p holds the whitened eigenvalues; old_covariance is returned as it is on a fallback.
  CovarianceProjection Solve(CovarianceProjection p, const Eigen::MatrixXd& old_covariance);
  KlProjectionOptions options_;
  KlProjectionStats stats_;
};

// Backward passes of the Cholesky parameterisation the experts use (for callers that differentiate through
// Sigma = L L^T and L~ = chol(Sigma~)):
//   dl/dL from dl/dSigma for Sigma = L L^T (lower triangular result: (G + G^T) L, upper part zero);
//   dl/dSigma (symmetric) from dl/dL for L = chol(Sigma) (lower triangular G_L): from dSigma = dL L^T + L dL^T,
//   dL = L Phi(L^-1 dSigma L^-T) with Phi taking the lower triangle and half the diagonal, so
//   dl/dSigma = sym(L^-T Phi(L^T G_L) L^-1), sym(A) = (A + A^T) / 2.
Eigen::MatrixXd CovarianceToCholeskyGradient(const Eigen::Ref<const Eigen::MatrixXd>& cholesky,
                                             const Eigen::Ref<const Eigen::MatrixXd>& grad_covariance);
Eigen::MatrixXd CholeskyToCovarianceGradient(const Eigen::Ref<const Eigen::MatrixXd>& cholesky,
                                             const Eigen::Ref<const Eigen::MatrixXd>& grad_cholesky);

}  // namespace moeps
