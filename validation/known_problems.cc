#include "moeps/validation/known_problems.h"

#include <cmath>

#include <Eigen/QR>

#include "moeps/common/check.h"

namespace moeps::validation {

Eigen::MatrixXd RandomSpd(int dim, double lo, double hi, Rng& rng) {
  const Eigen::MatrixXd q = Eigen::HouseholderQR<Eigen::MatrixXd>(rng.StandardNormal(dim, dim)).householderQ();
  Eigen::VectorXd ev(dim);
  for (int i = 0; i < dim; ++i) ev(i) = lo + (hi - lo) * rng.Uniform();
  Eigen::MatrixXd s = q * ev.asDiagonal() * q.transpose();
  return 0.5 * (s + s.transpose());
}

namespace {

// Multipliers and the temperature of a spec.
void PickMultipliers(const KnownProblemSpec& spec, Rng& rng, double* eta, double* omega) {
  *eta = std::exp(std::log(0.5) + rng.Uniform() * std::log(200.0));  // in [0.5, 100]
  *omega = spec.entropy_active ? 0.2 + rng.Uniform() : 0.0;
}

void SetOptions(const KnownProblemSpec& spec, double epsilon, double entropy_old, double entropy_new, StepOptions* o) {
  o->epsilon = epsilon;
  o->entropy_bonus = spec.entropy_bonus;
  o->entropy_bound.enabled = spec.entropy_active;
  if (spec.entropy_active) {
    // H_min = gamma (H_old - h0) + h0 = H_new  =>  h0 = (H_new - gamma H_old) / (1 - gamma).
    o->entropy_bound.gamma = 0.99;
    o->entropy_bound.h0 = (entropy_new - 0.99 * entropy_old) / (1 - 0.99);
  }
}

}  // namespace

KnownMoreProblem MakeKnownMoreProblem(int dim, std::uint64_t seed, const KnownProblemSpec& spec) {
  KnownContextualMoreProblem c = MakeKnownContextualMoreProblem(dim, 0, 1, seed, spec);
  KnownMoreProblem p;
  p.old = Gaussian::FromCholesky(c.old.offset(), c.old.cholesky());
  p.expected = Gaussian::FromCholesky(c.expected.offset(), c.expected.cholesky());
  p.surrogate.A = c.surrogate.A;
  p.surrogate.a = c.surrogate.a;
  p.surrogate.a0 = c.surrogate.f0;
  p.options = c.options;
  p.eta = c.eta;
  p.omega = c.omega;
  return p;
}

KnownContextualMoreProblem MakeKnownContextualMoreProblem(int d, int m, int n, std::uint64_t seed,
                                                          const KnownProblemSpec& spec) {
  MOEPS_REQUIRE(d >= 1 && m >= 0 && n >= 1, "problem size",
                std::to_string(d) + "/" + std::to_string(m) + "/" + std::to_string(n),
                "needs dim >= 1, context_dim >= 0, num_contexts >= 1");
  Rng rng(seed);
  KnownContextualMoreProblem p;
  const Eigen::MatrixXd cov_old = RandomSpd(d, 0.3, 2.0, rng);
  const Eigen::MatrixXd K_old = 0.5 * rng.StandardNormal(d, m);
  const Eigen::VectorXd k_old = rng.StandardNormal(d, 1);
  p.old = LinearGaussian(K_old, k_old, cov_old);
  // The new distribution: a perturbation of the old one whose size is spec.step_size.
  const double s = spec.step_size;
  const Eigen::MatrixXd L = p.old.cholesky();
  const Eigen::MatrixXd E = RandomSpd(d, std::exp(-s), std::exp(s * 0.5), rng);
  const Eigen::MatrixXd cov_new = L * E * L.transpose();
  const Eigen::MatrixXd K_new = K_old + s * 0.3 * rng.StandardNormal(d, m);
  const Eigen::VectorXd k_new = k_old + s * L * rng.StandardNormal(d, 1);
  p.expected = LinearGaussian(K_new, k_new, 0.5 * (cov_new + cov_new.transpose()));
  p.contexts = m > 0 ? Eigen::MatrixXd(rng.StandardNormal(n, m).array() + 1.0) : Eigen::MatrixXd(1, 0);

  PickMultipliers(spec, rng, &p.eta, &p.omega);
  const double T = p.eta + p.omega + spec.entropy_bonus;
  const Eigen::MatrixXd Lambda = p.old.precision();
  const Eigen::MatrixXd P = T * p.expected.precision();
  p.surrogate.A = P - p.eta * Lambda;
  p.surrogate.A = 0.5 * (p.surrogate.A + p.surrogate.A.transpose());
  p.surrogate.B = P * K_new - p.eta * Lambda * K_old;
  p.surrogate.a = P * k_new - p.eta * Lambda * k_old;
  p.surrogate.F = m > 0 ? Eigen::MatrixXd(RandomSpd(m, 0.1, 1.0, rng)) : Eigen::MatrixXd(0, 0);
  p.surrogate.f = rng.StandardNormal(m, 1);
  p.surrogate.f0 = rng.Normal();
  SetOptions(spec, p.expected.ExpectedKL(p.old, p.contexts), p.old.Entropy(), p.expected.Entropy(), &p.options);
  return p;
}

KnownRepsProblem MakeKnownRepsProblem(int k, std::uint64_t seed, const KnownProblemSpec& spec) {
  MOEPS_REQUIRE(k >= 2, "outcomes", k, "must be >= 2");
  Rng rng(seed);
  KnownRepsProblem p;
  Eigen::VectorXd lo(k), ln(k);
  for (int i = 0; i < k; ++i) {
    lo(i) = rng.Normal();
    ln(i) = lo(i) + spec.step_size * rng.Normal();
  }
  p.old = Categorical::FromLogits(lo);
  p.expected = Categorical::FromLogits(ln);
  PickMultipliers(spec, rng, &p.eta, &p.omega);
  const double T = p.eta + p.omega + spec.entropy_bonus;
  // q_new ~ q_old^{eta/T} exp(r/T)  <=  r = T log q_new - eta log q_old (+ any constant).
  p.rewards = T * p.expected.log_probabilities() - p.eta * p.old.log_probabilities();
  p.rewards.array() += rng.Normal();
  SetOptions(spec, p.expected.KL(p.old), p.old.Entropy(), p.expected.Entropy(), &p.options);
  return p;
}

QuadraticSamples SampleQuadratic(const Gaussian& around, const QuadraticModel& reward, int n, std::uint64_t seed) {
  Rng rng(seed);
  QuadraticSamples s;
  s.theta = around.Sample(n, rng);
  s.contexts = Eigen::MatrixXd(n, 0);
  s.rewards = reward.Evaluate(s.theta);
  return s;
}

QuadraticSamples SampleContextualQuadratic(const LinearGaussian& around, const ContextualQuadraticModel& reward,
                                           const Eigen::MatrixXd& contexts, std::uint64_t seed) {
  Rng rng(seed);
  QuadraticSamples s;
  s.contexts = contexts;
  s.theta = around.Sample(contexts, rng);
  s.rewards = reward.Evaluate(s.contexts, s.theta);
  return s;
}

}  // namespace moeps::validation
