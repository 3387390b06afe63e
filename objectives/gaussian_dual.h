// The dual of one (contextual) MORE step (docs/formulas.md Sec. 2a/2b) as a DualProblem in (eta[, omega]).
//
// Old distribution N(theta | K c + k, Sigma = L L^T) (K has zero columns for plain MORE), surrogate
// r(c, theta) = -1/2 theta^T A theta + theta^T (B c + a) + f(c), context batch moments cbar = E[c], S = E[c c^T].
// With Lambda = Sigma^-1, T = eta + omega + tau, P = eta Lambda + A, v(c) = (eta Lambda K + B) c + eta Lambda k + a:
//   g(eta, omega) = eta eps - omega H_min - 1/2 eta E[m^T Lambda m + log|2 pi Sigma|]
//                   + 1/2 E[v^T P^-1 v] + 1/2 T log|2 pi T P^-1| + E[f(c)]
//   dg/deta = eps - E_c KL(q_new(.|c) || q_old(.|c)),   dg/domega = H(q_new) - H_min,
//   d2g/deta2 = E_c Var_q(tau' log q_old - r) / T^3  (tau' = tau + omega).
//
// Numerical practice: the dual is evaluated in coordinates centred on the old mean and whitened by L,
// theta' = L^-1 (theta - K c - k), where the old distribution is N(0, I) and the surrogate becomes
// A' = L^T A L, B' = L^T (B - A K), a' = L^T (a - A k). With A' = U diag(lambda) U^T computed once, every
// quantity above is a sum over the eigenvalues with weights s_i = E_c[(U^T (B' c + a'))_i^2]:
//   E v'^T P'^-1 v' = sum s_i / (eta + lambda_i),  log|P'| = sum log(eta + lambda_i), ...
// so one evaluation costs O(d) after an O(d^3 + d m^2) set-up, independent of the batch size, and the
// value carries no large eta-proportional terms that cancel. Evaluate() returns g minus the constant
// ValueOffset() (constants do not move the minimiser, and a small |g| keeps value-based line searches
// precise); DualValue() adds it back. Outside the domain (eta + lambda_min <= 0, T <= 0) Evaluate returns false.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "moeps/models/linear_gaussian.h"
#include "moeps/objectives/step.h"
#include "moeps/solvers/dual_problem.h"

namespace moeps {

class GaussianStepDual final : public DualProblem {
 public:
  // contexts: the batch for the expectations (N x m; for plain MORE pass a 1 x 0 matrix).
  // entropy_min: H_min, used only if with_entropy_bound.
  GaussianStepDual(const LinearGaussian& old, const ContextualQuadraticModel& surrogate,
                   const Eigen::Ref<const Eigen::MatrixXd>& contexts, double epsilon, double entropy_bonus,
                   bool with_entropy_bound, double entropy_min);

  int NumVariables() const override { return with_entropy_ ? 2 : 1; }
  bool Evaluate(const double* x, double* value, double* gradient) const override;
  bool SecondDerivative(const double* x, int i, double* d2) const override;
  // With the entropy multiplier: g_ww = d / (2T), g_ew = (d/T - sum 1/(eta + lambda_i)) / 2.
  bool Hessian(const double* x, double* hessian) const override;
  void InitialPoint(double* x) const override;
  double GradientScale(int i) const override { return i == 0 ? epsilon_ : 1.0; }
  bool DivergenceBound(int i, double* bound) const override;
  std::string VariableName(int i) const override { return i == 0 ? "eta" : "omega"; }

  // g(eta, omega) = Evaluate()'s value + ValueOffset(): the true dual value (= the primal optimum at the solution).
  double ValueOffset() const { return value_offset_; }
  bool DualValue(double eta, double omega, double* value) const;
  // The closed-form new distribution at (eta, omega); false if outside the domain.
  bool NewDistribution(double eta, double omega, LinearGaussian* out) const;
  // Sample-averaged KL and the entropy of the new distribution at (eta, omega).
  bool KlAndEntropy(double eta, double omega, double* kl, double* entropy) const;
  // A cold-start eta from the small-step expansion KL ~ (1/2 E|grad'|^2 + 1/4 |A' - tau I|_F^2) / eta^2.
  double ColdStartEta() const;
  // Smallest eigenvalue of the whitened curvature A' (negative: the surrogate is not concave; eta must exceed -it).
  double MinCurvature() const { return lambda_.size() ? lambda_.minCoeff() : 0.0; }

 private:
  bool InDomain(double eta, double omega, double* T) const;

  int d_, m_;
  LinearGaussian old_;
  Eigen::VectorXd lambda_;  // eigenvalues of A'
  Eigen::MatrixXd U_;       // eigenvectors of A'
  Eigen::MatrixXd Bh_;      // U^T B' (d x m)
  Eigen::VectorXd ah_;      // U^T a'
  Eigen::VectorXd s_;       // E_c[(Bh c + ah)_i^2]
  double epsilon_, tau_;
  double entropy_min_w_;  // H_min in whitened coordinates: H_min - 1/2 log|Sigma_old|
  double half_logdet_old_;
  bool with_entropy_;
  double value_offset_;
};

// The dual of one REPS step on a categorical (docs/formulas.md Sec. 2c):
//   g = eta eps - omega H_min + T LSE_o[(eta log q_old(o) + r_o) / T],  q_new(o) ~ q_old(o)^{eta/T} exp(r_o/T).
// Outcomes with q_old(o) = 0 stay at probability 0.
class CategoricalStepDual final : public DualProblem {
 public:
  CategoricalStepDual(const Eigen::VectorXd& log_q_old, const Eigen::VectorXd& rewards, double epsilon,
                      double entropy_bonus, bool with_entropy_bound, double entropy_min);
  int NumVariables() const override { return with_entropy_ ? 2 : 1; }
  bool Evaluate(const double* x, double* value, double* gradient) const override;
  bool SecondDerivative(const double* x, int i, double* d2) const override;
  // With z = (eta log q_old + r) / T: g_ww = Var_q(z) / T, g_ew = (Var_q(z) - Cov_q(z, log q_old)) / T.
  bool Hessian(const double* x, double* hessian) const override;
  void InitialPoint(double* x) const override;
  double GradientScale(int i) const override { return i == 0 ? epsilon_ : 1.0; }
  bool DivergenceBound(int i, double* bound) const override;
  std::string VariableName(int i) const override { return i == 0 ? "eta" : "omega"; }

  // log q_new at (eta, omega); false if outside the domain (T <= 0).
  bool NewLogProbabilities(double eta, double omega, Eigen::VectorXd* log_q) const;
  // g = Evaluate()'s value + ValueOffset() (the rewards are centred internally).
  double ValueOffset() const { return value_offset_; }

 private:
  Eigen::VectorXd lq_, r_;
  double value_offset_ = 0.0;
  std::vector<int> support_;
  double epsilon_, tau_, entropy_min_;
  bool with_entropy_;
};

}  // namespace moeps
