// A short SVSL run on the MuJoCo 5-link reacher improves its reward (SVSL App. C.4), and the trainer counts
// only simulated rows as environment samples.
#define BOOST_TEST_MODULE reacher5_svsl
#include <boost/test/unit_test.hpp>

#include <cstdio>
#include <memory>

#include "moeps/objectives/svsl/trainer.h"
#include "moeps/rollouts/task.h"
#include "moeps_config/config.h"

using namespace moeps;

BOOST_AUTO_TEST_CASE(short_run_improves_the_reward) {
#if !MOEPS_HAVE_MUJOCO
  BOOST_TEST_MESSAGE("built without MuJoCo: skipped");
  return;
#else
  const std::unique_ptr<Task> task = MakeTask("reacher5-sparse");
  std::unique_ptr<TaskWorker> worker = task->MakeWorker();
  long simulated = 0, rows = 0;
  SvslConfig config = SvslConfig::Preset("reacher5-sparse");
  config.components = 1;
  config.iterations_per_component = 40;
  config.prior_iterations = 0;
  config.samples_component = 120;
  moeps::SvslRunSettings run;
  run.seed = 2;
  SvslTrainer trainer(
      config, task->context_lower(), task->context_upper(), task->parameter_dim(),
      [&](const Eigen::MatrixXd& c, const Eigen::MatrixXd& th, SampleEvaluation* out) {
        TaskOutcome o;
        worker->Evaluate(c, th, &o);
        out->reward = o.reward;
        out->simulated = o.simulated;
        out->success = (o.distance.array() <= task->success_distance()).cast<int>();
        simulated += o.simulated.sum();
        rows += o.reward.size();
      },
      run);
  double first = 0, last = 0;
  int n_last = 0;
  while (!trainer.done()) {
    const IterationMetrics m = trainer.Step();
    if (m.iteration <= 3) first += m.mean_reward / 3.0;
    if (m.iteration > trainer.total_iterations() - 5) {
      last += m.mean_reward;
      ++n_last;
    }
  }
  last /= n_last;
  std::printf(
      "reacher5-sparse, 1 component, 40 iterations: fresh-sample reward %.2f (iterations 1-3) -> %.2f "
      "(last 5); %ld of %ld rows simulated; %ld rejected steps\n",
      first, last, simulated, rows, trainer.rejected_total());
  // Measured: -208 -> -143 (seed 2, 31 % better; 72 of 5618 rows rejected before simulation). Asserted: >= 25 %.
  BOOST_TEST(last > first + 0.25 * std::abs(first));
  BOOST_TEST(trainer.rejected_total() == 0);
  BOOST_TEST(trainer.env_samples() == simulated);
#endif
}
