#include "moeps/rollouts/test_set_eval.h"

#include "moeps/common/check.h"
#include "moeps/models/random.h"
#include "moeps/rollouts/skill_eval.h"

namespace moeps {

Eigen::MatrixXd DrawTestContexts(const Task& task, int n, std::uint64_t seed) {
  MOEPS_REQUIRE(n >= 1, "test contexts", n, "must be >= 1");
  const Eigen::VectorXd& lo = task.context_lower();
  const Eigen::VectorXd& hi = task.context_upper();
  Rng rng(seed);
  Eigen::MatrixXd c(n, task.context_dim());
  for (int i = 0; i < n; ++i)  // row by row, so that the first rows do not depend on n
    for (int j = 0; j < c.cols(); ++j) c(i, j) = lo(j) + (hi(j) - lo(j)) * rng.Uniform();
  return c;
}

TestSetResult EvaluateOnTestSet(const Mixture& model, const Task& task, const Eigen::MatrixXd& contexts,
                                std::uint64_t draw_seed, const BatchEvaluate& evaluate) {
  RequireModelFitsTask(model, task);
  MOEPS_REQUIRE(contexts.rows() >= 1, "contexts.rows()", contexts.rows(), "must be >= 1");
  MOEPS_REQUIRE(contexts.cols() == task.context_dim(), "contexts.cols()", contexts.cols(),
                "must equal the task's context dimension " + std::to_string(task.context_dim()));
  Rng rng(draw_seed);
  const Eigen::MatrixXd theta = model.Act(contexts, rng, /*use_mean=*/true);
  TaskOutcome out;
  if (evaluate) evaluate(contexts, theta, &out);
  else task.Evaluate(contexts, theta, &out);
  const Eigen::VectorXi succeeded = task.Success(out);
  TestSetResult res;
  double reward = 0, success = 0;
  for (Eigen::Index r = 0; r < contexts.rows(); ++r) {
    if (out.unstable.size() > 0) res.unstable += out.unstable(r) != 0;
    if (!IsValidContext(out, r)) continue;
    ++res.contexts;
    reward += out.reward(r);
    success += succeeded(r) != 0;
  }
  MOEPS_REQUIRE(res.contexts > 0, "test contexts", contexts.rows(), "none lies in the task's valid region");
  res.mean_reward = reward / res.contexts;
  res.success_rate = success / res.contexts;
  return res;
}

}  // namespace moeps
