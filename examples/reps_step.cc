// One REPS step on a categorical distribution: the new probabilities are the old ones reweighted by
// exp(reward / eta), with eta chosen (through the dual) so that KL(new || old) = epsilon.
#include <cmath>
#include <cstdio>

#include <moeps/models/categorical.h>
#include <moeps/objectives/reps_step.h>

int main() {
  const moeps::Categorical old = moeps::Categorical::Uniform(4);
  const Eigen::VectorXd rewards = (Eigen::VectorXd(4) << 0.0, 1.0, 2.0, 3.0).finished();

  moeps::StepOptions so;
  so.epsilon = 0.05;
  const moeps::RepsStep step(so);
  const auto res = step.Update(old, rewards);
  std::printf("%s\n", res.summary.BriefReport().c_str());

  const Eigen::VectorXd p = res.distribution.probabilities();
  std::printf("p = [%.4f %.4f %.4f %.4f], eta = %.4f\n", p[0], p[1], p[2], p[3], res.summary.eta);
  // The closed form p_i ~ exp(r_i / eta) with the returned eta, and KL on the bound.
  Eigen::VectorXd w = (rewards.array() / res.summary.eta).exp();
  w /= w.sum();
  const double kl = res.distribution.KL(old);
  bool ok = res.summary.accepted && (p - w).cwiseAbs().maxCoeff() < 1e-9 && std::abs(kl - so.epsilon) < 1e-6;
  for (int i = 0; i + 1 < 4; ++i) ok = ok && p[i] < p[i + 1];
  std::printf("KL = %.6f (bound %.2f)\nreps_step: %s\n", kl, so.epsilon, ok ? "OK" : "FAILED");
  return ok ? 0 : 1;
}
