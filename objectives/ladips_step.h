// LaDiPS, RECONSTRUCTED (docs/formulas.md Sec. 14). LaDiPS (End, Akrour, Peters & Neumann, ICRA 2017) is a
// baseline of the SVSL paper. Its primary text was not available to us: this is a reconstruction from the SVSL
// paper's description of it (a hierarchical policy of a gating and sub-policies, learned as independent
// KL-bounded problems per layer; MORE rather than REPS for the sub-policies; experience shared between the
// options; the gating's entropy bounded from below by a constant) and the settings of SVSL's Table 3. It is not
// a reproduction of the authors' algorithm, and results obtained with it say nothing about theirs.
//
// The model is moeps::Mixture with its Gaussian gating pi(o | c) ~ pi(o) N(c | mu_o, Gamma_o) and linear-Gaussian
// options pi(theta | c, o) = N(K_o c + k_o, Sigma_o). One step, from samples (c_i, theta_i, R_i) with the log
// density log q_i of the mixture that drew theta_i at c_i:
//   1. Each option: contextual MORE (objectives/more_step.h) with KL bound epsilon on every sample, weighted by
//      w_io ~ pi(o | c_i) pi(theta_i | c_i, o) / q_i. For samples of the current mixture this is the
//      responsibility pi(o | c_i, theta_i) (intra-option learning: every sample teaches every option in
//      proportion to how likely the option was to produce it); for older samples it is the importance weight
//      of the option's joint p(c) pi(o | c) pi(theta | c, o) against the mixture that drew them.
//   2. The gating: the value of option o at c is its surrogate's expectation under the new option,
//      V_o(c) = E_{theta ~ pi_new(.|c,o)} R_hat_o(c, theta), a quadratic in c whose curvature is made concave
//      (negative eigenvalues of its Hessian set to 0) so that it cannot grow away from the option's data. Then
//        max  mean_i sum_o pi(o | c_i) V_o(c_i)
//        s.t. mean_i KL(pi(. | c_i) || pi_old(. | c_i)) <= epsilon_gating,  mean_i H[pi(. | c_i)] >= alpha
//      over the step's contexts c_i ~ p(c), whose solution is pi(o | c) ~ pi_old(o | c)^(eta/s) exp(V_o(c) / s)
//      with s = eta + omega and (eta, omega) minimising the convex dual LadipsGatingDual. Since log pi_old(o | c)
//      and V_o(c) are quadratics in c, so is the new log-gating: it is again a Gaussian gating, computed in
//      closed form (the precision (eta Gamma_o^-1 + B_o) / s, B_o the negated Hessian of V_o), so both bounds
//      hold exactly for the mixture that is returned, on the step's contexts. (A locality penalty keeps the
//      gating covariances bounded: LadipsOptions::gating_covariance_cap.)
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "moeps/models/mixture.h"
#include "moeps/objectives/step.h"
#include "moeps/objectives/surrogate.h"
#include "moeps/solvers/dual_problem.h"
#include "moeps/solvers/solver.h"

namespace moeps {

class ThreadPool;

struct LadipsOptions {
  double epsilon = 0.1;                      // KL bound of each option's contextual MORE step
  double epsilon_gating = 0.05;              // KL bound of the gating, averaged over the step's contexts
  double gating_entropy_min = std::log(30);  // alpha: lower bound of the gating's mean entropy, nats
  // An option whose effective number of samples (sum w)^2 / sum w^2 is below this keeps its parameters (its
  // value in the gating step is then its weighted mean reward).
  double min_effective_samples = 10.0;
  // Samples whose weight for an option is below this fraction of the option's largest are left out of its fit.
  double weight_trim = 1e-12;
  // The contexts over which an option's KL bound is averaged: those of the samples whose weight is at least
  // this fraction of the option's largest.
  double kl_context_fraction = 1e-2;
  // A gating step whose achieved KL exceeds epsilon_gating (1 + kl_slack), or whose mean entropy falls below
  // alpha - entropy_slack * max(1, |alpha|), is rejected (the old gating is kept).
  double kl_slack = 1e-3;
  double entropy_slack = 1e-6;
  // No gating covariance may grow beyond (gating_covariance_cap x the spread of the step's contexts)^2 in any
  // direction. The entropy bound flattens every gating by the power eta / (eta + omega) < 1, and an option whose
  // value has no curvature (too few samples, or a flat surrogate) would flatten without end: its Gaussian form
  // then needs an ever farther mean and larger covariance, and loses every digit. Where the cap would be passed
  // the option's value gets a locality penalty -beta_o |c - mu_o|^2 / 2 (zero at its own mean, lower away from
  // it) with beta_o just large enough, and the dual is solved again with it (up to four rounds); the bounds
  // still hold exactly for the values used.
  double gating_covariance_cap = 30.0;
  // The new gating is refused (the old kept) when its closed form differs from the dual's tilted gating by more
  // than this in some log pi(o | c) where either has mass: then the Gaussian form has lost the digits the
  // bounds were checked with. That happens when eta + omega is tiny (the KL bound inactive, the entropy bound
  // not reached) and the options' value gradients, divided by it, move the gatings' means without end.
  double gating_error_max = 1e-4;
  double ridge = 1e-6;                   // ridge of the options' quadratic surrogate fits (whitened coordinates)
  SolverOptions solver;                  // both duals: the options' and the gating's
  bool IsValid(std::string* why) const;  // "ladips.<field> = value: rule"
};

// The gating's dual in (eta, omega) over N contexts and K options:
//   g = eta epsilon_gating - omega alpha + (1/N) sum_i s log sum_o exp((eta l_io + V_io) / s),   s = eta + omega,
// with l_io = log pi_old(o | c_i) (normalised rows) and V_io the options' values. Its gradient is
// (epsilon_gating - mean_i KL_i, mean_i H_i - alpha) at the tilted rows; its Hessian is mean_i Cov_i(v) / s with
// v_o = (l_io - u_io, -u_io), u_io = (eta l_io + V_io) / s.
class LadipsGatingDual final : public DualProblem {
 public:
  LadipsGatingDual(const Eigen::Ref<const Eigen::MatrixXd>& log_gating, const Eigen::Ref<const Eigen::MatrixXd>& values,
                   double epsilon_gating, double alpha);
  int NumVariables() const override { return 2; }
  bool Evaluate(const double* x, double* value, double* gradient) const override;
  void Bounds(double* lower, double* upper) const override;  // eta >= 1e-12, omega >= 0
  void InitialPoint(double* x) const override;               // eta = std(V) (1 if 0), omega = 0
  bool Hessian(const double* x, double* hessian) const override;
  // The Hessian's diagonal entry: the exact solver's inner Newton step on eta needs it (a secant there stalls
  // where the KL falls steeply as eta shrinks, which happens when the old gating gives some options almost no
  // probability at some contexts).
  bool SecondDerivative(const double* x, int i, double* d2) const override;
  double GradientScale(int i) const override;
  bool DivergenceBound(int i, double* bound) const override;
  std::string VariableName(int i) const override { return i == 0 ? "eta" : "omega"; }

  // The tilted gating log pi(o | c_i) at x (N x K, normalised rows); false outside the domain.
  bool LogGating(const double* x, Eigen::MatrixXd* log_pi) const;
  // mean_i KL(pi(.|c_i) || pi_old(.|c_i)) and mean_i H[pi(.|c_i)] of a gating given by its log rows.
  double MeanKl(const Eigen::Ref<const Eigen::MatrixXd>& log_pi) const;
  static double MeanEntropy(const Eigen::Ref<const Eigen::MatrixXd>& log_pi);

 private:
  // The tilted gating at x: s = eta + omega, u = (eta l + V) / s, its row log-sum-exps, log pi and pi (each
  // entry's exp taken once). False outside the domain or if a row's log-sum-exp is not finite.
  struct Tilted {
    double s = 0;
    Eigen::MatrixXd u, p, log_pi;
    Eigen::VectorXd lse, mx, sums;
    Eigen::ArrayXXd a, b;  // the Hessian's per-entry arrays
  };
  bool Tilt(const double* x, Tilted* t) const;
  // This thread's Tilted. Every evaluation fills N x K arrays; fresh ones each time cost more in page faults
  // (the allocator hands large blocks back to the system when they are freed) than the arithmetic itself, so
  // each thread keeps one set and refills it. Evaluate, Hessian and SecondDerivative never nest.
  static Tilted& Scratch();

  Eigen::MatrixXd l_, v_;
  double epsilon_, alpha_, eta0_;
};

struct LadipsStepSummary {
  bool accepted = false;  // the gating step; false: the old gating was kept (message says why)
  std::string message;
  int options = 0;
  int experts_updated = 0;   // options whose contextual MORE step was accepted
  int experts_kept = 0;      // options left unchanged for too few effective samples
  int experts_rejected = 0;  // options whose MORE step failed (each reason is in expert_messages)
  std::vector<std::string> expert_messages;
  double mean_effective_samples = 0;  // over the options
  double mean_expert_kl = 0;          // over the updated options
  double mean_r_squared = 0;          // of the updated options' surrogates
  double eta = 0, omega = 0;          // the gating's multipliers
  double gating_kl = 0;               // achieved, by the returned mixture, on the step's contexts
  double gating_entropy_before = 0, gating_entropy_after = 0;
  double gating_entropy_min = 0;  // alpha
  double gating_error = 0;        // max |log pi_returned - log pi_dual| over the step's contexts and options
  int gating_capped = 0;          // options given a locality penalty (gating_covariance_cap)
  // How far the options' values V_o(c) (the gating's rewards) lie apart where the gating uses them: per context
  // their standard deviation over the options weighted by the old gating pi_old(o | c), averaged over the
  // step's contexts (0 for one option). Holding the entropy bound takes a temperature eta + omega that grows
  // with it.
  double value_spread = 0;
  SolverSummary solver;  // the gating's dual
  // Warm starts for the next step: the options' (eta, omega) pairs, then the gating's.
  std::vector<double> warm;
  std::string BriefReport() const;
};

// One LaDiPS step. contexts N x m, theta N x d, rewards N, log_behaviour N (log q_i), gating_contexts M x m (the
// step's contexts, drawn from p(c)); warm_start: a previous step's `warm` (used if it has 2 K + 2 entries). *out
// receives the new mixture (the old gating if the gating step is rejected; an option's old expert where its step
// was not taken). pool: the options' steps run on it when given (the result does not depend on it).
LadipsStepSummary LadipsUpdate(const Mixture& old, const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                               const Eigen::Ref<const Eigen::MatrixXd>& theta,
                               const Eigen::Ref<const Eigen::VectorXd>& rewards,
                               const Eigen::Ref<const Eigen::VectorXd>& log_behaviour,
                               const Eigen::Ref<const Eigen::MatrixXd>& gating_contexts, const LadipsOptions& options,
                               const std::vector<double>* warm_start, Mixture* out, ThreadPool* pool = nullptr);

// V(c) = E_{theta ~ expert(.|c)} r(c, theta) for a contextual quadratic r, written -1/2 c^T B c + b^T c + b0 (B
// symmetric, not yet made concave).
struct ContextQuadratic {
  Eigen::MatrixXd B;
  Eigen::VectorXd b;
  double b0 = 0;
  Eigen::VectorXd Evaluate(const Eigen::Ref<const Eigen::MatrixXd>& contexts) const;
};
ContextQuadratic ExpectedSurrogateValue(const ContextualQuadraticModel& r, const LinearGaussian& expert);

}  // namespace moeps
