#include "moeps/rollouts/task.h"

#include <functional>
#include <utility>

#include "moeps/rollouts/beerpong.h"
#include "moeps/rollouts/planar_reacher.h"
#include "moeps/rollouts/reacher5.h"
#include "moeps/rollouts/table_tennis.h"
#include "moeps/rollouts/table_tennis_fg.h"
#include "moeps/models/linalg.h"
#include "moeps/common/check.h"
#include "moeps/common/numbers.h"

namespace moeps {

namespace {

// The registry: one line per task, in the order TaskNames() lists them.
const std::vector<std::pair<std::string, std::function<std::unique_ptr<Task>()>>>& Registry() {
  static const std::vector<std::pair<std::string, std::function<std::unique_ptr<Task>()>>> tasks = {
      {"planar-reacher", [] { return std::unique_ptr<Task>(new PlanarReacher()); }},
      // The public reference code's variant: the first joint is left out of |theta|^2 (docs/formulas.md Sec. 6).
      {"planar-reacher-reference",
       [] {
         PlanarReacherOptions o;
         o.penalize_first_joint = false;
         return std::unique_ptr<Task>(new PlanarReacher(o));
       }},
      // The MuJoCo 5-link reacher (rollouts/reacher5.h; std::runtime_error in a build without MuJoCo).
      {"reacher5-sparse", [] { return MakeReacher5(Reacher5SparseOptions()); }},
      {"reacher5-diskill", [] { return MakeReacher5(Reacher5DiskillOptions()); }},
      {"reacher5-svsl", [] { return MakeReacher5(Reacher5SvslOptions(Reacher5Reward::kEq17)); }},
      {"reacher5-svsl-eq15", [] { return MakeReacher5(Reacher5SvslOptions(Reacher5Reward::kEq15)); }},
      {"reacher5-svsl-eq16", [] { return MakeReacher5(Reacher5SvslOptions(Reacher5Reward::kEq16)); }},
      // SVSL's beer pong with the 7-DoF WAM (rollouts/beerpong.h), and its variant with the reference's two
      // defects corrected (qd_des / L, no -500 abort on a link touching the table).
      {"beerpong", [] { return MakeBeerpong(); }},
      {"beerpong-corrected",
       [] {
         BeerpongOptions o;
         o.name = "beerpong-corrected";
         o.corrected_velocity = true;
         o.table_contact_abort = false;
         return MakeBeerpong(o);
       }},
      // SVSL's 4-D table tennis with the WAM (rollouts/table_tennis.h; std::invalid_argument without MuJoCo).
      {"table-tennis-4d", [] { return MakeTableTennis(TableTennisOptions()); }},
      // Di-SkilL's fancy_gym variant (rollouts/table_tennis_fg.h): motors, ball first, a ProDMP.
      {"table-tennis-4d-fg", [] { return std::unique_ptr<Task>(std::make_unique<TableTennisFg>()); }},
      {"table-tennis-5d",
       [] {
         TableTennisFgOptions o;
         o.name = "table-tennis-5d";
         o.five_d = true;
         return std::unique_ptr<Task>(std::make_unique<TableTennisFg>(o));
       }},
  };
  return tasks;
}

}  // namespace

Eigen::VectorXi Task::Success(const TaskOutcome& outcome) const {
  MOEPS_REQUIRE(outcome.collision.size() == outcome.distance.size(), "outcome.collision size", outcome.collision.size(),
                "must equal the distance's " + std::to_string(outcome.distance.size()));
  return ((outcome.distance.array() <= success_distance()) && (outcome.collision.array() == 0)).cast<int>();
}

std::string Task::SuccessDescription() const {
  return "within " + FormatDouble(success_distance()) + " (no collision)";
}

void TaskOutcome::Resize(Eigen::Index n) {
  reward.resize(n);
  distance.resize(n);
  collision.resize(n);
  context_valid.resize(n);
  simulated.setOnes(n);
  unstable.setZero(n);
  success.setZero(n);
}

namespace {
class ForwardingWorker final : public TaskWorker {
 public:
  explicit ForwardingWorker(const Task& task) : task_(task) {}
  void Evaluate(const Eigen::Ref<const Eigen::MatrixXd>& contexts, const Eigen::Ref<const Eigen::MatrixXd>& theta,
                TaskOutcome* out) override {
    task_.Evaluate(contexts, theta, out);
  }

 private:
  const Task& task_;
};
}  // namespace

std::unique_ptr<TaskWorker> Task::MakeWorker() const { return std::make_unique<ForwardingWorker>(*this); }

bool Task::InContextBox(const Eigen::Ref<const Eigen::VectorXd>& c) const {
  MOEPS_REQUIRE(c.size() == context_dim(), "context.size()", c.size(),
                "must equal the task's context dimension " + std::to_string(context_dim()));
  return InBox(c, context_lower(), context_upper());
}

void Task::RequireBatch(const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                        const Eigen::Ref<const Eigen::MatrixXd>& theta) const {
  MOEPS_REQUIRE(contexts.cols() == context_dim(), "contexts", ShapeString(contexts.rows(), contexts.cols()),
                "must have the task's " + std::to_string(context_dim()) + " columns");
  MOEPS_REQUIRE(theta.cols() == parameter_dim(), "theta", ShapeString(theta.rows(), theta.cols()),
                "must have the task's " + std::to_string(parameter_dim()) + " columns");
  MOEPS_REQUIRE(theta.rows() == contexts.rows(), "theta", ShapeString(theta.rows(), theta.cols()),
                "must have as many rows as contexts (theta.rows() = " + std::to_string(theta.rows()) +
                    ", contexts.rows() = " + std::to_string(contexts.rows()) + ")");
  RequireFinite("contexts", contexts);
  RequireFinite("theta", theta);
}

std::unique_ptr<Task> MakeTask(const std::string& name) {
  for (const auto& entry : Registry())
    if (entry.first == name) return entry.second();
  const std::vector<std::string> names = TaskNames();
  ThrowInvalid("task", "'" + name + "'",
               "unknown task" + DidYouMean(name, names) + " (known tasks: " + JoinNames(names) + ")");
}

std::vector<std::string> TaskNames() {
  std::vector<std::string> names;
  for (const auto& entry : Registry()) names.push_back(entry.first);
  return names;
}

Eigen::MatrixXd SampleTaskContexts(const Task& task, int n, Rng& rng) {
  MOEPS_REQUIRE(n >= 0, "n", n, "must be >= 0");
  const Eigen::VectorXd& lo = task.context_lower();
  const Eigen::VectorXd& hi = task.context_upper();
  const Eigen::Index m = task.context_dim();
  Eigen::MatrixXd c(n, m);
  Eigen::VectorXd x(m);
  for (int i = 0; i < n; ++i) {
    int tries = 0;
    do {
      if (++tries > 1000000)
        throw std::runtime_error("SampleTaskContexts: 10^6 uniform draws in the box of '" + task.name() +
                                 "' all fell outside its context region");
      for (Eigen::Index j = 0; j < m; ++j) x(j) = lo(j) + (hi(j) - lo(j)) * rng.Uniform();
    } while (!task.ContextInRegion(x));
    c.row(i) = x.transpose();
  }
  return c;
}

}  // namespace moeps
