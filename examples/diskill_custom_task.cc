// A tiny custom task trained with Di-SkilL (neural experts, energy-based curricula, KL projection layers): the
// trainer needs only a context sampler (the task's p(c)) and an episode evaluator (rewards for a batch of
// (context, parameter) rows), so any simulator can be plugged in.
//
// The task: contexts c uniform in [-1, 1]^2, parameters theta in R^2, two equally good answers per context
// (reward -min(|theta - (c + (1, 0))|^2, |theta - (c - (1, 0))|^2)); a success is a reward above -0.09. Small
// networks and budget (2 experts, 60 iterations), so that it runs in about a second.
#include <algorithm>
#include <cstdio>

#include <moeps/objectives/diskill/trainer.h>

int main() {
  moeps::DiskillConfig config = moeps::DiskillConfig::Preset("diskill");
  config.components = 2;
  config.samples_per_expert = 24;
  config.env_contexts = 300;
  config.iterations = 60;
  config.expert_epochs = config.critic_epochs = config.context_epochs = 30;
  config.expert_learning_rate = config.critic_learning_rate = 1e-3;
  config.expert_hidden = {16};
  config.critic_hidden = {16};
  config.context_hidden = {8};
  config.alpha = 1e-3;
  config.beta = 0.5;
  config.epsilon_cov = 0.005;
  config.eval_every = 0;
  config.seed = 1;

  const moeps::ContextSampler sampler = [](int n, moeps::Rng& rng) {
    Eigen::MatrixXd c(n, 2);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < 2; ++j) c(i, j) = 2.0 * rng.Uniform() - 1.0;
    return c;
  };
  const moeps::EpisodeEvaluator evaluator = [](const Eigen::MatrixXd& c, const Eigen::MatrixXd& theta,
                                               moeps::EpisodeResults* out) {
    out->reward.resize(c.rows());
    out->success.resize(c.rows());
    for (Eigen::Index i = 0; i < c.rows(); ++i) {
      const Eigen::RowVector2d a = c.row(i) + Eigen::RowVector2d(1, 0), b = c.row(i) - Eigen::RowVector2d(1, 0);
      out->reward(i) = -std::min((theta.row(i) - a).squaredNorm(), (theta.row(i) - b).squaredNorm());
      out->success(i) = out->reward(i) > -0.09 ? 1 : 0;
    }
  };
  moeps::DiskillTrainer trainer(config, /*context_dim=*/2, /*parameter_dim=*/2, sampler, evaluator);
  double before = 0, after = 0, success = 0;
  trainer.Evaluate(200, &before, nullptr);  // 200 contexts, an expert from the gating, its mean executed
  while (!trainer.Done()) {
    const moeps::DiskillIterationSummary s = trainer.Step();
    if (s.iteration % 20 == 0)
      std::printf("iteration %3ld: reward of the batch %.4f, %ld projection fallbacks\n", s.iteration, s.mean_reward,
                  s.projection_fallbacks);
  }
  trainer.Evaluate(200, &after, &success);
  std::printf("test reward %.4f -> %.4f, success %.3f (%ld environment samples)\n", before, after, success,
              trainer.env_samples());
  trainer.model().Save("diskill_model.txt");  // the versioned model file (moeps eval reads it)
  return after > before + 0.2 ? 0 : 1;
}
