// Di-SkilL and BBRL on Di-SkilL's form of the sparse 5-link reacher (rollouts/reacher5.h "reacher5-diskill"):
// short runs with the paper's networks and trust regions, fewer experts and samples, improve the return.
#define BOOST_TEST_MODULE reacher5_diskill
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <cstdio>
#include <memory>

#include <Eigen/Core>

#include "moeps/objectives/diskill/trainer.h"
#include "moeps/rollouts/task.h"
#include "moeps_config/config.h"

#if MOEPS_HAVE_MUJOCO
namespace {

struct Run {
  double first = 0, last = 0, test_before = 0, test_after = 0;
  long fallbacks = 0, rejected = 0, env_samples = 0, rows = 0;
};

Run Train(moeps::DiskillConfig config) {
  const std::unique_ptr<moeps::Task> task = moeps::MakeTask("reacher5-diskill");
  std::unique_ptr<moeps::TaskWorker> worker = task->MakeWorker();
  Run run;
  const moeps::ContextSampler sampler = [&task](int n, moeps::Rng& rng) {
    return moeps::SampleTaskContexts(*task, n, rng);
  };
  const moeps::EpisodeEvaluator evaluator = [&](const Eigen::MatrixXd& c, const Eigen::MatrixXd& th,
                                                moeps::EpisodeResults* out) {
    moeps::TaskOutcome o;
    worker->Evaluate(c, th, &o);
    out->reward = o.reward;
    out->success = task->Success(o);
    out->simulated = o.simulated;
    run.rows += o.reward.size();
  };
  moeps::DiskillTrainer t(config, task->context_dim(), task->parameter_dim(), sampler, evaluator);
  t.Evaluate(100, &run.test_before, nullptr);
  const long n = config.iterations;
  while (!t.Done()) {
    const moeps::DiskillIterationSummary s = t.Step();
    if (s.iteration <= 3) run.first += s.mean_reward / 3.0;
    if (s.iteration > n - 3) run.last += s.mean_reward / 3.0;
    run.fallbacks += s.projection_fallbacks;
    run.rejected += s.rejected_steps;
  }
  t.Evaluate(100, &run.test_after, nullptr);
  run.env_samples = t.env_samples();
  return run;
}

}  // namespace
#endif

BOOST_AUTO_TEST_CASE(short_diskill_and_bbrl_runs_improve_the_return) {
#if !MOEPS_HAVE_MUJOCO
  BOOST_TEST_MESSAGE("built without MuJoCo: skipped");
  return;
#else
  moeps::DiskillConfig d = moeps::DiskillConfig::Preset("reacher5-diskill");
  d.components = 2;
  d.samples_per_expert = 40;
  d.env_contexts = 500;
  d.iterations = 25;
  d.eval_every = 0;
  d.seed = 3;
  moeps::DiskillConfig b = moeps::DiskillConfig::Preset("reacher5-diskill-bbrl");
  b.samples_per_expert = 80;
  b.iterations = 25;
  b.eval_every = 0;
  b.seed = 3;
  for (const auto& [name, config] : {std::pair<const char*, moeps::DiskillConfig>{"Di-SkilL", d}, {"BBRL", b}}) {
    const Run r = Train(config);
    std::printf(
        "reacher5-diskill, %s (%d expert(s) x %d samples, %ld iterations): sampled return %.2f (iterations 1-3) -> "
        "%.2f (last 3); test return (100 contexts, means) %.2f -> %.2f; %ld fallbacks, %ld rejected steps\n",
        name, config.components, config.samples_per_expert, config.iterations, r.first, r.last, r.test_before,
        r.test_after, r.fallbacks, r.rejected);
    BOOST_TEST(r.last > r.first + 0.15 * std::abs(r.first));
    BOOST_TEST(r.test_after > r.test_before + 0.15 * std::abs(r.test_before));
    BOOST_TEST(r.fallbacks == 0);
    BOOST_TEST(r.rejected == 0);
    BOOST_TEST(r.env_samples == config.iterations * config.components * config.samples_per_expert);
  }
#endif
}
