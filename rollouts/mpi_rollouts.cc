// The parts of the distributed evaluator that do not depend on MPI (the MPI calls are in mpi_rollouts_mpi.cc, the
// single-process fallbacks in no_mpi.cc).
#include "moeps/rollouts/mpi_rollouts.h"

#include "moeps/common/check.h"

namespace moeps {

void DistributedEvaluator::Block(Eigen::Index n, int ranks, int r, Eigen::Index* begin, Eigen::Index* end) {
  MOEPS_REQUIRE(ranks >= 1, "ranks", ranks, "must be >= 1");
  MOEPS_REQUIRE(r >= 0 && r < ranks, "rank", r, "must be in [0, ranks)");
  *begin = n * r / ranks;
  *end = n * (r + 1) / ranks;
}

void DistributedEvaluator::SetEngine(RolloutEngine* engine) {
  MOEPS_REQUIRE(engine != nullptr, "engine", "null", "must point to a RolloutEngine");
  std::lock_guard<std::mutex> lock(mutex_);
  engine_ = engine;
}

RolloutCounters DistributedEvaluator::counters() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return counters_;
}

}  // namespace moeps
