// Tests of the rollout engine (rollouts/rollout_engine.h): identical results for any thread count, one worker per
// thread, exceptions carried to the caller, concurrent callers, counters.
#define BOOST_TEST_MODULE rollout_engine
#include <boost/test/unit_test.hpp>

#include <atomic>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <Eigen/Core>

#include "moeps/rollouts/planar_reacher.h"
#include "moeps/rollouts/rollout_engine.h"
#include "test_util.h"

using moeps::PlanarReacher;
using moeps::RolloutEngine;
using moeps::TaskOutcome;
using moeps_test::MessageHas;

namespace {

void RequireIdentical(const TaskOutcome& a, const TaskOutcome& b) {
  BOOST_REQUIRE(a.reward.size() == b.reward.size());
  // Bitwise: the same doubles, not merely close.
  BOOST_TEST((a.reward.array() == b.reward.array()).all());
  BOOST_TEST((a.distance.array() == b.distance.array()).all());
  BOOST_TEST((a.collision.array() == b.collision.array()).all());
  BOOST_TEST((a.context_valid.array() == b.context_valid.array()).all());
  BOOST_TEST((a.simulated.array() == b.simulated.array()).all());
  BOOST_TEST((a.unstable.array() == b.unstable.array()).all());
}

// A task whose worker throws on rows with theta(0) == 42, and counts the workers made.
class ThrowingTask : public moeps::Task {
 public:
  class Worker : public moeps::TaskWorker {
   public:
    void Evaluate(const Eigen::Ref<const Eigen::MatrixXd>& c, const Eigen::Ref<const Eigen::MatrixXd>& th,
                  TaskOutcome* out) override {
      out->Resize(c.rows());
      for (Eigen::Index i = 0; i < c.rows(); ++i) {
        if (th(i, 0) == 42.0) throw std::runtime_error("worker failure at theta 42");
        out->reward(i) = th(i, 0) + c(i, 0);
        out->distance(i) = 0.0;
        out->collision(i) = 0;
        out->context_valid(i) = 1;
        out->simulated(i) = th(i, 0) > 0.0;
        out->unstable(i) = th(i, 0) > 0.9;
      }
    }
  };
  std::string name() const override { return "throwing"; }
  int context_dim() const override { return 1; }
  int parameter_dim() const override { return 1; }
  const Eigen::VectorXd& context_lower() const override { return lo_; }
  const Eigen::VectorXd& context_upper() const override { return hi_; }
  double success_distance() const override { return 0.1; }
  void Evaluate(const Eigen::Ref<const Eigen::MatrixXd>& c, const Eigen::Ref<const Eigen::MatrixXd>& th,
                TaskOutcome* out) const override {
    Worker().Evaluate(c, th, out);
  }
  std::unique_ptr<moeps::TaskWorker> MakeWorker() const override {
    ++workers_made;
    return std::make_unique<Worker>();
  }
  mutable std::atomic<int> workers_made{0};

 private:
  Eigen::VectorXd lo_ = Eigen::VectorXd::Zero(1), hi_ = Eigen::VectorXd::Ones(1);
};

}  // namespace

BOOST_AUTO_TEST_CASE(identical_results_for_1_2_and_3_threads) {
  const PlanarReacher task;
  Eigen::MatrixXd c, th;
  moeps_test::ReacherBatch(1000, 7, &c, &th);
  TaskOutcome direct;
  task.Evaluate(c, th, &direct);
  BOOST_TEST(direct.collision.sum() > 0);         // the batch exercises collisions
  BOOST_TEST(direct.context_valid.sum() < 1000);  // and contexts outside the box
  for (int threads : {1, 2, 3}) {
    RolloutEngine engine(task, threads);
    BOOST_TEST(engine.threads() == threads);
    TaskOutcome out;
    engine.Evaluate(c, th, &out);
    RequireIdentical(out, direct);
    // Again (the pool is persistent) and with batch sizes that do not divide evenly.
    for (int n : {1, 2, 7, 999}) {
      TaskOutcome part;
      engine.Evaluate(c.topRows(n), th.topRows(n), &part);
      BOOST_TEST((part.reward.array() == direct.reward.head(n).array()).all());
    }
    TaskOutcome empty;
    engine.Evaluate(c.topRows(0), th.topRows(0), &empty);
    BOOST_TEST(empty.reward.size() == 0);
    const moeps::RolloutCounters k = engine.counters();
    BOOST_TEST(k.samples == 1000 + 1 + 2 + 7 + 999);
    BOOST_TEST(k.simulated == k.samples);  // an analytic task: every row counts
    BOOST_TEST(k.unstable == 0);
    BOOST_TEST(k.batches == 6);
    engine.ResetCounters();
    BOOST_TEST(engine.counters().samples == 0);
  }
}

BOOST_AUTO_TEST_CASE(concurrent_callers_get_their_own_results) {
  const PlanarReacher task;
  RolloutEngine engine(task, 2);
  const int callers = 4;
  std::vector<Eigen::MatrixXd> cs(callers), ths(callers);
  std::vector<TaskOutcome> expect(callers), got(callers);
  for (int i = 0; i < callers; ++i) {
    moeps_test::ReacherBatch(300 + 37 * i, 100 + i, &cs[i], &ths[i]);
    task.Evaluate(cs[i], ths[i], &expect[i]);
  }
  std::vector<std::thread> ts;
  for (int i = 0; i < callers; ++i)
    ts.emplace_back([&, i] {
      for (int rep = 0; rep < 5; ++rep) engine.Evaluate(cs[i], ths[i], &got[i]);
    });
  for (auto& t : ts) t.join();
  for (int i = 0; i < callers; ++i) RequireIdentical(got[i], expect[i]);
  BOOST_TEST(engine.counters().batches == 5 * callers);
}

BOOST_AUTO_TEST_CASE(one_worker_per_thread_and_counters) {
  ThrowingTask task;
  RolloutEngine engine(task, 3);
  BOOST_TEST(task.workers_made.load() == 3);
  Eigen::MatrixXd c = Eigen::MatrixXd::Constant(100, 1, 0.5), th(100, 1);
  for (int i = 0; i < 100; ++i) th(i, 0) = (i - 50) / 50.0;  // -1 .. 0.98
  TaskOutcome out;
  engine.Evaluate(c, th, &out);
  BOOST_TEST(engine.counters().simulated == 49);  // theta > 0: rows 51..99
  BOOST_TEST(engine.counters().unstable == 4);    // theta > 0.9: rows 96..99
  BOOST_TEST(task.workers_made.load() == 3);      // no workers made per call
}

BOOST_AUTO_TEST_CASE(exceptions_propagate_to_the_caller) {
  ThrowingTask task;
  for (int threads : {1, 2, 3}) {
    RolloutEngine engine(task, threads);
    Eigen::MatrixXd c = Eigen::MatrixXd::Constant(500, 1, 0.5), th = Eigen::MatrixXd::Zero(500, 1);
    th(321, 0) = 42.0;
    TaskOutcome out;
    BOOST_CHECK_EXCEPTION(engine.Evaluate(c, th, &out), std::runtime_error, MessageHas({"theta 42"}));
    // The pool stays usable.
    th(321, 0) = 0.0;
    engine.Evaluate(c, th, &out);
    BOOST_TEST((out.reward.array() == 0.5).all());
    // Input errors name the batch-global row, before any worker runs.
    th(417, 0) = std::nan("");
    BOOST_CHECK_EXCEPTION(engine.Evaluate(c, th, &out), std::invalid_argument, MessageHas({"theta(417, 0)"}));
    BOOST_CHECK_EXCEPTION(engine.Evaluate(c, Eigen::MatrixXd::Zero(500, 2), &out), std::invalid_argument,
                          MessageHas({"theta = 500 x 2"}));
    BOOST_CHECK_EXCEPTION(engine.Evaluate(c, Eigen::MatrixXd::Zero(499, 1), &out), std::invalid_argument,
                          MessageHas({"theta.rows() = 499"}));
  }
  BOOST_CHECK_EXCEPTION(RolloutEngine(task, 0), std::invalid_argument, MessageHas({"threads = 0"}));
}
