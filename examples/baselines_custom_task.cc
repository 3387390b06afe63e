// SVSL's two baselines on a tiny custom task: episodic HiREPS and LaDiPS (as reconstructed from the SVSL paper's
// description; not the authors' algorithm). Like SvslTrainer, both trainers know distributions and samples, not
// tasks: a task is a context sampler and an evaluator of (context, parameter) rows. They live in moeps::core.
//
// The task has two solutions per context: c in [-1, 1], theta in R^2, reward -min(|theta - (c, 0.5)|^2,
// |theta - (-c, -0.5)|^2); a success is a reward above -0.05. Six options from the start, 200 rollouts per
// iteration; a few seconds for both.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include <moeps/models/random.h>
#include <moeps/objectives/hireps_trainer.h>
#include <moeps/objectives/ladips_trainer.h>

namespace {

double Reward(double c, double t0, double t1) {
  return -std::min(std::pow(t0 - c, 2) + std::pow(t1 - 0.5, 2), std::pow(t0 + c, 2) + std::pow(t1 + 0.5, 2));
}

// Rewards and successes of a batch (what a simulator would return); every row counts as an environment sample.
void Evaluate(const Eigen::MatrixXd& c, const Eigen::MatrixXd& theta, moeps::HirepsSamples* out) {
  const Eigen::Index n = c.rows();
  out->reward.resize(n);
  out->success.resize(n);
  out->simulated = Eigen::VectorXi::Ones(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    out->reward[i] = Reward(c(i, 0), theta(i, 0), theta(i, 1));
    out->success[i] = out->reward[i] > -0.05 ? 1 : 0;
  }
}

Eigen::MatrixXd SampleContexts(int n, moeps::Rng& rng) {
  Eigen::MatrixXd c(n, 1);
  for (int i = 0; i < n; ++i) c(i, 0) = -1.0 + 2.0 * rng.Uniform();
  return c;
}

// The trained library in use: on a grid of contexts each option the gating picks executes its mean. Reports
// the mean reward, the success rate and how many contexts are solved by each of the two solutions.
struct Use {
  double reward = 0, success = 0;
  int upper = 0, lower = 0;  // successes near (c, 0.5) and near (-c, -0.5)
};

Use Inspect(const moeps::Mixture& model) {
  const Eigen::MatrixXd contexts = Eigen::VectorXd::LinSpaced(41, -1.0, 1.0);
  moeps::Rng rng(0);
  const Eigen::MatrixXd theta = model.Act(contexts, rng, /*use_mean=*/true);
  Use u;
  for (Eigen::Index i = 0; i < contexts.rows(); ++i) {
    const double r = Reward(contexts(i, 0), theta(i, 0), theta(i, 1));
    u.reward += r / static_cast<double>(contexts.rows());
    if (r > -0.05) {
      u.success += 1.0 / static_cast<double>(contexts.rows());
      (theta(i, 1) > 0 ? u.upper : u.lower) += 1;
    }
  }
  return u;
}

// Runs a trainer to its end; returns whether the library it learned is clearly better than its start.
template <class Trainer>
bool Train(const char* name, Trainer trainer) {
  const Use before = Inspect(trainer.model());
  while (!trainer.Done()) trainer.Step();
  const Use after = Inspect(trainer.model());
  std::printf(
      "%-7s %d options left, %ld env samples: reward %.4f -> %.4f, success %.2f -> %.2f "
      "(solved near (c, 0.5): %d contexts, near (-c, -0.5): %d)\n",
      name, trainer.model().size(), trainer.env_samples(), before.reward, after.reward, before.success, after.success,
      after.upper, after.lower);
  return after.reward > before.reward + 0.2 && after.success >= 0.5;
}

}  // namespace

int main() {
  const Eigen::VectorXd lo = Eigen::VectorXd::Constant(1, -1.0), hi = Eigen::VectorXd::Constant(1, 1.0);

  moeps::HirepsConfig h;  // the planar reacher's bounds (epsilon 0.5, kappa 0.99) at a toy's size
  h.task = "toy";
  h.seed = 1;
  h.options = 6;
  h.iterations = 60;
  h.samples = 200;
  h.features = 10;
  const bool hireps_ok =
      Train("HiREPS", moeps::HirepsTrainer(h, lo, hi, /*parameter_dim=*/2, SampleContexts, Evaluate));

  moeps::LadipsConfig l;  // the beer-pong bounds (epsilon 0.1, epsilon_gating 0.05) at a toy's size
  l.task = "toy";
  l.seed = 1;
  l.options = 6;
  l.iterations = 60;
  l.samples = 200;
  l.gating_entropy_min = std::log(2.0);  // must stay below log(options)
  const bool ladips_ok =
      Train("LaDiPS", moeps::LadipsTrainer(l, lo, hi, /*parameter_dim=*/2, SampleContexts, Evaluate));

  const bool ok = hireps_ok && ladips_ok;
  std::printf("baselines_custom_task: %s\n", ok ? "OK" : "FAILED");
  return ok ? 0 : 1;
}
