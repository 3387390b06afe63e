// The evaluation protocol of a skill library on a task (`moeps eval`; README "Evaluation protocol"):
// on a grid x grid of contexts over the task's valid box (1-D: a line of grid contexts; more than two
// dimensions: grid^2 contexts drawn uniformly from the box, a stream fixed by the seed), draw a component from
// the gating pi(o|c) `draws` times and execute its mean K_o c + k_o. A draw succeeds by the task's own test
// (Task::Success: for the reachers the task distance <= the task's success distance, 0.1 for the planar
// reacher, and nothing collided); success_rate_025 is distance <= 0.25 with no collision (a reacher measure).
// covered_fraction: the fraction of grid contexts whose success rate (within the task's distance) is >= 50 %.
// components_per_context: distinct components drawn per context, averaged. mixture_entropy: the expected
// entropy E_c H[pi(theta|c)] over the grid contexts (Monte Carlo, entropy_draws samples per context).
// punished_rate: the share of draws the task punished without simulating them (TaskOutcome::simulated = 0: beer
// pong's joint-limit, duration and context checks); unstable_rate: the share it ended for an unstable simulation.
// Both are 0 for a task that does not fill those fields (the analytic tasks).
// Grid contexts the task reports as outside its valid region (TaskOutcome::context_valid = 0, e.g. the corners
// of a disk's bounding square) are left out of every number (their success_grid cell is NaN).
#pragma once

#include <cstdint>
#include <string>

#include <Eigen/Core>

#include "moeps/models/mixture.h"
#include "moeps/rollouts/task.h"

namespace moeps {

struct SkillEvalOptions {
  int grid = 30;
  int draws = 100;
  int entropy_draws = 10;
  double loose_distance = 0.25;
  std::uint64_t seed = 0;
  int threads = 1;  // rollout engine workers (results do not depend on it)
  // For a deterministic task (Task::deterministic()) simulate each distinct (grid context, component) pair once
  // and copy its outcome to the other draws that picked the same component there: the same report, bit for bit,
  // from far fewer episodes (a context's draws mostly repeat a few components). false: every draw is evaluated.
  bool reuse_repeats = true;
  bool IsValid(std::string* why) const;
};

struct SkillEvalReport {
  double mean_reward = 0;
  double success_rate = 0;      // within the task's success distance, no collision
  double success_rate_025 = 0;  // within loose_distance, no collision
  double covered_fraction = 0;
  double components_per_context = 0;
  double mixture_entropy = 0;
  double collision_rate = 0;
  double punished_rate = 0;  // draws not simulated (rejected by the task's checks and given its punishment)
  double unstable_rate = 0;  // draws whose simulation became unstable
  double mean_distance = 0;
  int contexts = 0, draws = 0, components = 0;
  long episodes = 0;  // rows the task evaluated (fewer than contexts x draws when repeats were reused)
  // Per grid context (rows = y index, cols = x index), for pictures.
  Eigen::VectorXd xs, ys;
  Eigen::MatrixXd success_grid, components_grid;

  // One JSON object with every scalar field, on one line without a newline (common/json.h's rules: shortest
  // round-trip numbers, NaN and Inf as null).
  std::string Json() const;
  std::string Table() const;
};

SkillEvalReport EvaluateSkillLibrary(const Mixture& model, const Task& task, const SkillEvalOptions& options);

// The protocol's contexts (one row each, in the order of the report's per-context maps: row j * grid + i), as
// EvaluateSkillLibrary() builds them; its draws are model.Act(these contexts stacked `draws` times, Rng(seed),
// use_mean = true). Task-specific evaluations of the same draws (the table-tennis landing statistics of
// `moeps eval`) start from here. xs and ys (if given) receive the report's axes.
Eigen::MatrixXd SkillEvalContexts(const Task& task, const SkillEvalOptions& options, Eigen::VectorXd* xs = nullptr,
                                  Eigen::VectorXd* ys = nullptr);

// The pieces of the protocol that other evaluations share (rollouts/test_set_eval.h):
// std::invalid_argument unless the model has a component and the task's context and parameter dimensions.
void RequireModelFitsTask(const Mixture& model, const Task& task);
// One draw of the protocol: a success is a row within the task's success distance (or `distance` when given)
// that did not collide.
bool IsSuccessfulDraw(const TaskOutcome& out, Eigen::Index row, double distance);
// Whether row r's context lies in the task's valid region (an outcome without context_valid: every row).
bool IsValidContext(const TaskOutcome& out, Eigen::Index row);

}  // namespace moeps
