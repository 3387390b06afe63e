// moeps built without MPI (MOEPS_WITH_MPI=OFF): one process; the wrappers are no-ops and the distributed evaluator
// forwards to this process's rollout engine.
#include <stdexcept>

#include "moeps/rollouts/mpi_rollouts.h"
#include "moeps/common/check.h"

namespace moeps {
namespace mpi {

bool Available() { return false; }
void Init(int*, char***) {}
void Finalize() {}
bool Initialized() { return false; }
int Rank() { return 0; }
int Size() { return 1; }
void Abort(int) {}

}  // namespace mpi

DistributedEvaluator::DistributedEvaluator(RolloutEngine* engine) : engine_(engine) {
  MOEPS_REQUIRE(engine != nullptr, "engine", "null", "must point to a RolloutEngine");
}

DistributedEvaluator::~DistributedEvaluator() = default;

void DistributedEvaluator::Evaluate(const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                                    const Eigen::Ref<const Eigen::MatrixXd>& theta, TaskOutcome* out) {
  std::lock_guard<std::mutex> lock(mutex_);
  engine_->Evaluate(contexts, theta, out);
  counters_.samples += out->reward.size();
  counters_.simulated += out->simulated.cast<std::int64_t>().sum();
  counters_.unstable += out->unstable.cast<std::int64_t>().sum();
  counters_.batches += 1;
}

std::int64_t DistributedEvaluator::Serve() { return 0; }

void DistributedEvaluator::Stop() { stopped_ = true; }

}  // namespace moeps
