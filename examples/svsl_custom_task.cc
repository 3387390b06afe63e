// A tiny custom task trained with SVSL (paper Algorithm 1): the trainer knows distributions and samples, not
// tasks, so a task is just a SampleEvaluator — rewards (and successes) for a batch of (context, parameter) rows.
//
// The task: context c in [-1, 1], parameters theta in R^2, reward -|theta - (c, 0.5)|^2; a success is a reward
// above -0.05. The budget is small (2 components, 70 iterations) so that it runs in a second or two.
#include <cmath>
#include <cstdio>
#include <vector>

#include <moeps/models/random.h>
#include <moeps/objectives/svsl/trainer.h>

namespace {
Eigen::VectorXd Reward(const Eigen::MatrixXd& c, const Eigen::MatrixXd& theta) {
  Eigen::VectorXd r(c.rows());
  for (int i = 0; i < c.rows(); ++i) r[i] = -(std::pow(theta(i, 0) - c(i, 0), 2) + std::pow(theta(i, 1) - 0.5, 2));
  return r;
}
}  // namespace

int main() {
  moeps::SvslConfig config = moeps::SvslConfig::Preset("planar-reacher");
  config.components = 2;
  config.iterations_per_component = 30;
  config.finetune_every = 10;
  config.prior_iterations = 10;
  config.buffer_component = 0;  // 1.5 x the surrogate's features for d = 2

  moeps::SvslRunSettings run;  // seed, threads, checkpoint spacing: not hyperparameters
  run.seed = 1;

  const Eigen::VectorXd lo = Eigen::VectorXd::Constant(1, -1.0), hi = Eigen::VectorXd::Constant(1, 1.0);
  moeps::SvslTrainer trainer(
      config, lo, hi, /*parameter_dim=*/2,
      [](const Eigen::MatrixXd& c, const Eigen::MatrixXd& theta, moeps::SampleEvaluation* out) {
        out->reward = Reward(c, theta);
        out->success = (out->reward.array() > -0.05).cast<int>();
      },
      run);
  double first_reward = 0;
  while (!trainer.done()) {
    const moeps::IterationMetrics m = trainer.Step();
    if (m.iteration == 1) first_reward = m.mean_reward;
  }

  // The trained library in use: for contexts on a grid, draw a component and take its mean action.
  const Eigen::MatrixXd contexts = Eigen::VectorXd::LinSpaced(41, -1.0, 1.0);
  moeps::Rng rng(0);
  const Eigen::MatrixXd theta = trainer.model().Act(contexts, rng, /*use_mean=*/true);
  const Eigen::VectorXd r = Reward(contexts, theta);
  const double success = (r.array() > -0.05).cast<double>().mean();
  std::printf("%d components; mean reward %.4f (first iteration's samples: %.4f), success %.2f, %ld env samples\n",
              trainer.model().size(), r.mean(), first_reward, success, trainer.env_samples());
  const bool ok = trainer.model().size() >= 1 && r.mean() > first_reward + 0.2 && success >= 0.5;
  std::printf("svsl_custom_task: %s\n", ok ? "OK" : "FAILED");
  return ok ? 0 : 1;
}
