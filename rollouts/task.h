// A contextual episodic task: given contexts c (N x m) and parameters theta (N x d), one reward per row and
// per-sample facts. The task owns its context box and its punishment for contexts outside it: the punishment is
// part of the task's reward, not of the algorithm (docs/formulas.md Sec. 4).
//
// Evaluate() is deterministic (no random draws) and thread-safe (const). Rows are independent, so a caller may
// split a batch over threads; the result does not depend on the split.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "moeps/models/random.h"

namespace moeps {

// Per-sample outcome of a batch. All vectors have one entry per row of the batch.
struct TaskOutcome {
  Eigen::VectorXd reward;         // the task reward R(c, theta), punishments included
  Eigen::VectorXd distance;       // task distance to the goal (end effector to target for reachers)
  Eigen::VectorXi collision;      // 1 if the episode collided (e.g. a link hit an obstacle), else 0
  Eigen::VectorXi context_valid;  // 1 if c lies inside the task's context box, else 0
  // Simulated tasks: 1 if the row was simulated and counts as an environment sample (a trajectory
  // rejected before simulation gets the task's punishment and 0 here); 1 everywhere for analytic tasks.
  Eigen::VectorXi simulated;
  // 1 if the simulation became unstable (NaN/Inf, divergence, a MuJoCo warning) and the episode was ended with
  // the task's punishment.
  Eigen::VectorXi unstable;
  // 1 where the task's own success test passed, for tasks whose success is not a distance test (beer pong: the
  // ball on the cup floor at the last step); such tasks override Task::Success to read it. Resize() sets 0.
  Eigen::VectorXi success;
  void Resize(Eigen::Index n);
};

// Per-thread evaluation state of a task (e.g. one MuJoCo mjData per worker). A worker is used by one thread at a
// time; different workers of one task may run concurrently. Results must not depend on which worker evaluates a
// row.
class TaskWorker {
 public:
  virtual ~TaskWorker() = default;
  virtual void Evaluate(const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                        const Eigen::Ref<const Eigen::MatrixXd>& theta, TaskOutcome* out) = 0;
};

class Task {
 public:
  virtual ~Task() = default;
  virtual std::string name() const = 0;
  virtual int context_dim() const = 0;    // m
  virtual int parameter_dim() const = 0;  // d
  // The valid context box [lower, upper] (m each).
  virtual const Eigen::VectorXd& context_lower() const = 0;
  virtual const Eigen::VectorXd& context_upper() const = 0;
  // Success = distance <= success_distance() and no collision (the task's own definition, see Success()).
  virtual double success_distance() const = 0;
  // The task's one success test, per row of an outcome of Evaluate(): 1 where the row succeeded, else 0. The
  // default is distance <= success_distance() and no collision; the trainer's evaluators and the evaluation
  // protocol all ask this instead of repeating the test.
  virtual Eigen::VectorXi Success(const TaskOutcome& outcome) const;
  // What Success() tests, in words for reports and pictures ("within 0.1 (no collision)").
  virtual std::string SuccessDescription() const;
  // contexts N x m, theta N x d, all finite (std::invalid_argument naming the field otherwise).
  virtual void Evaluate(const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                        const Eigen::Ref<const Eigen::MatrixXd>& theta, TaskOutcome* out) const = 0;

  bool InContextBox(const Eigen::Ref<const Eigen::VectorXd>& c) const;
  // True if c lies in the task's valid context region, the support of its context distribution p(c). The
  // default is the box; a task whose region is smaller (the 5-link reacher's disk) overrides it.
  virtual bool ContextInRegion(const Eigen::Ref<const Eigen::VectorXd>& c) const { return InContextBox(c); }
  // The input rules of Evaluate() for a batch (m and d columns, as many theta rows as contexts, all finite):
  // std::invalid_argument naming the field, its shape or first non-finite entry, and the rule. Every task
  // evaluator (the tasks, their workers, the rollout engine, the MPI evaluator) checks its input with this.
  void RequireBatch(const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                    const Eigen::Ref<const Eigen::MatrixXd>& theta) const;

  // A worker for one thread. The default forwards to Evaluate() (analytic tasks are stateless).
  virtual std::unique_ptr<TaskWorker> MakeWorker() const;

  // True if a row's outcome is a function of its (context, theta) alone (no noise, no dependence on the row's
  // position or on earlier rows). The evaluation protocol then simulates each distinct executed row once and
  // copies its outcome to the repeats (rollouts/skill_eval.h). The default, false, is the safe answer for a task
  // that draws noise; every task moeps ships is deterministic and says so.
  virtual bool deterministic() const { return false; }
};

// n contexts from the task's context distribution p(c): uniform in the box, rejected until ContextInRegion
// (Di-SkilL's samplers; the reacher's goal uniform on its disk). Row by row from rng, so the first rows do not
// depend on n. std::runtime_error if 10^6 draws in a row all fall outside the region.
Eigen::MatrixXd SampleTaskContexts(const Task& task, int n, Rng& rng);

// The tasks moeps knows by name ("planar-reacher", ...). Throws std::invalid_argument naming the unknown name
// and listing the known ones.
std::unique_ptr<Task> MakeTask(const std::string& name);
std::vector<std::string> TaskNames();

}  // namespace moeps
