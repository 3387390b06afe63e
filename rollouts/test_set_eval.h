// The periodic evaluation of a whole skill library during training (the papers' reward and success curves): a
// fixed set of test contexts, drawn once uniformly in the task's context box from their own stream, and per test
// context one draw of the `moeps eval` protocol (rollouts/skill_eval.h): a component o ~ pi(o|c) from the gating,
// whose mean K_o c + k_o is executed; a success is a draw within the task's success distance without collision.
// The gating draws restart from the same seed at every evaluation, so the result depends only on the model (and
// the fixed seeds): a resumed run reproduces it, and points of one curve share their random numbers.
// Test contexts the task reports as outside its valid region are left out of both numbers.
#pragma once

#include <cstdint>
#include <functional>

#include <Eigen/Core>

#include "moeps/models/mixture.h"
#include "moeps/rollouts/task.h"

namespace moeps {

// Evaluates a batch as Task::Evaluate does (e.g. through a RolloutEngine or an MPI evaluator).
using BatchEvaluate =
    std::function<void(const Eigen::MatrixXd& contexts, const Eigen::MatrixXd& theta, TaskOutcome* out)>;

struct TestSetResult {
  double mean_reward = 0;   // over the valid test contexts
  double success_rate = 0;  // the fraction of valid test contexts whose draw succeeded
  int contexts = 0;         // valid test contexts
  long unstable = 0;        // episodes the task ended for an unstable simulation (TaskOutcome::unstable)
};

// n x m contexts uniform in [task.context_lower(), task.context_upper()], from Rng(seed). n >= 1.
Eigen::MatrixXd DrawTestContexts(const Task& task, int n, std::uint64_t seed);

// One gating draw per row of `contexts` from Rng(draw_seed), the drawn component's mean executed through
// `evaluate` (task.Evaluate when empty). std::invalid_argument if the model does not fit the task, the contexts
// have the wrong width or no row, or no test context is valid.
TestSetResult EvaluateOnTestSet(const Mixture& model, const Task& task, const Eigen::MatrixXd& contexts,
                                std::uint64_t draw_seed, const BatchEvaluate& evaluate = nullptr);

}  // namespace moeps
