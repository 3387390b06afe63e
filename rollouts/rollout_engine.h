// Batched evaluation of (c, theta) rows over a persistent thread pool (common/thread_pool.h).
//
// One TaskWorker per thread (Task::MakeWorker(): e.g. one MuJoCo mjData each). A batch is cut into contiguous
// row chunks that the threads take in turn; rows are independent and workers deterministic, so the outcome is
// IDENTICAL for any thread count and any chunking. The calling thread takes part (threads - 1 pool threads are
// started once, in the constructor; none per call). If a pool thread cannot be started, the constructor throws
// std::runtime_error after stopping the threads already started.
//
// Evaluate() may be called from several threads at once (the SVSL trainer evaluates components concurrently):
// calls are serialised, each one uses the whole pool. An exception thrown by a worker is carried to the caller
// (the one of the lowest-numbered failing chunk among those run); the pool stays usable.
#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
#include <vector>

#include <Eigen/Core>

#include "moeps/common/thread_pool.h"
#include "moeps/rollouts/task.h"

namespace moeps {

// What an engine has evaluated since construction (or ResetCounters()).
struct RolloutCounters {
  std::int64_t samples = 0;    // rows evaluated
  std::int64_t simulated = 0;  // rows that counted as environment samples (TaskOutcome::simulated)
  std::int64_t unstable = 0;   // episodes ended by a simulation instability (TaskOutcome::unstable)
  std::int64_t batches = 0;    // Evaluate() calls
};

class RolloutEngine {
 public:
  // threads in [1, ThreadPool::kMaxThreads] (std::invalid_argument otherwise). The task must outlive the engine.
  RolloutEngine(const Task& task, int threads);
  ~RolloutEngine();
  RolloutEngine(const RolloutEngine&) = delete;
  RolloutEngine& operator=(const RolloutEngine&) = delete;

  const Task& task() const { return task_; }
  int threads() const { return threads_; }

  // contexts N x m and theta N x d (the task's dimensions), finite; std::invalid_argument naming the field and the
  // (batch-global) row otherwise, checked before any worker runs. out is resized to N and filled row by row.
  void Evaluate(const Eigen::Ref<const Eigen::MatrixXd>& contexts, const Eigen::Ref<const Eigen::MatrixXd>& theta,
                TaskOutcome* out);

  RolloutCounters counters() const;
  void ResetCounters();

  // Rows per chunk for a batch of n rows: about four chunks per thread (load balance for episodes of uneven
  // length), at least one row.
  Eigen::Index ChunkRows(Eigen::Index n) const;

 private:
  const Task& task_;
  const int threads_;
  std::vector<std::unique_ptr<TaskWorker>> workers_;
  std::vector<TaskOutcome> scratch_;  // one per worker
  std::mutex call_mutex_;             // serialises Evaluate()
  ThreadPool pool_;                   // last: started after the workers exist, stopped before they go

  mutable std::mutex counter_mutex_;
  RolloutCounters counters_;
};

}  // namespace moeps
