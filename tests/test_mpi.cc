// Tests of the distributed evaluator (rollouts/mpi_rollouts.h). Run by ctest twice: alone (one process: the
// evaluator forwards to the local engine) and, when MPI is built, as `mpirun -n 2 test_mpi` (test_mpi_2ranks):
// rank 0 runs the test cases, rank 1 serves rollouts until rank 0 stops it. Either way a distributed evaluation
// must equal the single-process one bit for bit.
#define BOOST_TEST_MODULE mpi
#define BOOST_TEST_NO_MAIN
#include <boost/test/unit_test.hpp>

#include <cstdio>
#include <memory>
#include <stdexcept>

#include <Eigen/Core>

#include "moeps/rollouts/mpi_rollouts.h"
#include "moeps/rollouts/planar_reacher.h"
#include "moeps/rollouts/rollout_engine.h"
#include "moeps_config/config.h"
#include "test_util.h"

using moeps::DistributedEvaluator;
using moeps::PlanarReacher;
using moeps::RolloutEngine;
using moeps::TaskOutcome;
using moeps_test::MessageHas;

namespace {

// A one-dimensional task whose worker throws on rows with theta == 42.
class ThrowingTask : public moeps::Task {
 public:
  std::string name() const override { return "throwing"; }
  int context_dim() const override { return 1; }
  int parameter_dim() const override { return 1; }
  const Eigen::VectorXd& context_lower() const override { return lo_; }
  const Eigen::VectorXd& context_upper() const override { return hi_; }
  double success_distance() const override { return 0.1; }
  void Evaluate(const Eigen::Ref<const Eigen::MatrixXd>& c, const Eigen::Ref<const Eigen::MatrixXd>& th,
                TaskOutcome* out) const override {
    out->Resize(c.rows());
    for (Eigen::Index i = 0; i < c.rows(); ++i) {
      if (th(i, 0) == 42.0) throw std::runtime_error("worker failure at theta 42");
      out->reward(i) = th(i, 0);
      out->distance(i) = 0;
      out->collision(i) = 0;
      out->context_valid(i) = 1;
    }
  }

 private:
  Eigen::VectorXd lo_ = Eigen::VectorXd::Zero(1), hi_ = Eigen::VectorXd::Ones(1);
};

// Set up in main() on every rank. The servers serve g_eval until it is stopped, then g_eval_throwing.
const PlanarReacher* g_task = nullptr;
DistributedEvaluator* g_eval = nullptr;
DistributedEvaluator* g_eval_throwing = nullptr;

}  // namespace

BOOST_AUTO_TEST_CASE(ranks) {
  BOOST_TEST_MESSAGE("MPI built: " << moeps::mpi::Available() << ", ranks: " << moeps::mpi::Size());
  BOOST_TEST(moeps::mpi::Rank() == 0);
  BOOST_TEST(moeps::mpi::Available() == static_cast<bool>(MOEPS_HAVE_MPI));
}

BOOST_AUTO_TEST_CASE(blocks_cover_the_batch_in_order) {
  for (int ranks : {1, 2, 3, 7})
    for (Eigen::Index n : {0, 1, 5, 1000}) {
      Eigen::Index prev = 0;
      for (int r = 0; r < ranks; ++r) {
        Eigen::Index b, e;
        DistributedEvaluator::Block(n, ranks, r, &b, &e);
        BOOST_TEST(b == prev);
        BOOST_TEST(e >= b);
        BOOST_TEST(e - b <= n / ranks + 1);
        prev = e;
      }
      BOOST_TEST(prev == n);
    }
}

BOOST_AUTO_TEST_CASE(distributed_equals_single_process) {
  for (int n : {1000, 3, 1, 0}) {
    Eigen::MatrixXd c, th;
    moeps_test::ReacherBatch(n, 11 + n, &c, &th);
    TaskOutcome expect, got;
    g_task->Evaluate(c, th, &expect);
    g_eval->Evaluate(c, th, &got);
    BOOST_REQUIRE(got.reward.size() == n);
    BOOST_TEST((got.reward.array() == expect.reward.array()).all());
    BOOST_TEST((got.distance.array() == expect.distance.array()).all());
    BOOST_TEST((got.collision.array() == expect.collision.array()).all());
    BOOST_TEST((got.context_valid.array() == expect.context_valid.array()).all());
    BOOST_TEST((got.simulated.array() == expect.simulated.array()).all());
    BOOST_TEST((got.unstable.array() == expect.unstable.array()).all());
  }
  BOOST_TEST(g_eval->counters().samples == 1004);
  BOOST_TEST(g_eval->counters().simulated == 1004);
}

BOOST_AUTO_TEST_CASE(errors_reach_rank_0_and_the_protocol_stays_in_step) {
  Eigen::MatrixXd c, th;
  moeps_test::ReacherBatch(10, 3, &c, &th);
  th(9, 4) = std::nan("");  // the last row: on rank 1 when distributed; named by its global index
  TaskOutcome out;
  BOOST_CHECK_EXCEPTION(g_eval->Evaluate(c, th, &out), std::invalid_argument, MessageHas({"theta(9, 4)"}));
  BOOST_CHECK_EXCEPTION(g_eval->Evaluate(c, th.leftCols(3), &out), std::invalid_argument,
                        MessageHas({"theta = 10 x 3"}));
  th(9, 4) = 0.1;
  TaskOutcome expect;
  g_task->Evaluate(c, th, &expect);
  g_eval->Evaluate(c, th, &out);
  BOOST_TEST((out.reward.array() == expect.reward.array()).all());
}

// Last test case: it stops g_eval (so the servers move on to the throwing task's evaluator).
BOOST_AUTO_TEST_CASE(server_errors_are_rethrown_on_rank_0) {
  g_eval->Stop();
  Eigen::MatrixXd c = Eigen::MatrixXd::Constant(6, 1, 0.5), th = Eigen::MatrixXd::Zero(6, 1);
  th(5, 0) = 42.0;  // the last row: evaluated by rank 1 when there are 2 ranks
  TaskOutcome out;
  BOOST_CHECK_EXCEPTION(g_eval_throwing->Evaluate(c, th, &out), std::runtime_error,
                        MessageHas({moeps::mpi::Size() > 1 ? "rank 1: worker failure" : "worker failure"}));
  th(5, 0) = 5.0;
  g_eval_throwing->Evaluate(c, th, &out);
  BOOST_TEST(out.reward(5) == 5.0);
}

int main(int argc, char** argv) {
  moeps::mpi::Session session(&argc, &argv);
  const PlanarReacher task;
  const ThrowingTask throwing;
  RolloutEngine engine(task, 2), engine_throwing(throwing, 2);
  int rc = 0;
  {
    DistributedEvaluator eval(&engine), eval_throwing(&engine_throwing);
    g_task = &task;
    g_eval = &eval;
    g_eval_throwing = &eval_throwing;
    if (moeps::mpi::Rank() > 0) {
      const long served = static_cast<long>(eval.Serve());
      const long served_throwing = static_cast<long>(eval_throwing.Serve());
      std::printf("rank %d served %ld + %ld batches\n", moeps::mpi::Rank(), served, served_throwing);
      return 0;
    }
    rc = boost::unit_test::unit_test_main(&init_unit_test, argc, argv);
    eval.Stop();
    eval_throwing.Stop();
  }
  return rc;
}
