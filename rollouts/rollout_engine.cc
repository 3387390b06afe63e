#include "moeps/rollouts/rollout_engine.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

#include "moeps/models/linalg.h"
#include "moeps/common/check.h"

namespace moeps {

namespace {

template <typename V>
void RequireLength(const V& v, Eigen::Index n, const char* field) {
  if (v.size() != n)
    throw std::logic_error(std::string("RolloutEngine: a task worker returned ") + field + " of length " +
                           std::to_string(v.size()) + " for a chunk of " + std::to_string(n) + " rows");
}

}  // namespace

namespace {
// A valid thread count, checked before any task worker is made.
int CheckedThreads(int threads) {
  MOEPS_REQUIRE(threads >= 1 && threads <= ThreadPool::kMaxThreads, "threads", threads,
                "must be in [1, " + std::to_string(ThreadPool::kMaxThreads) + "]");
  return threads;
}

std::vector<std::unique_ptr<TaskWorker>> MakeWorkers(const Task& task, int threads) {
  std::vector<std::unique_ptr<TaskWorker>> w;
  w.reserve(threads);
  for (int t = 0; t < threads; ++t) w.push_back(task.MakeWorker());
  return w;
}
}  // namespace

RolloutEngine::RolloutEngine(const Task& task, int threads)
    : task_(task),
      threads_(CheckedThreads(threads)),
      workers_(MakeWorkers(task, threads_)),
      scratch_(threads_),
      pool_(threads_) {}

RolloutEngine::~RolloutEngine() = default;

Eigen::Index RolloutEngine::ChunkRows(Eigen::Index n) const {
  if (threads_ == 1) return std::max<Eigen::Index>(n, 1);
  const Eigen::Index chunks = 4 * static_cast<Eigen::Index>(threads_);
  return std::max<Eigen::Index>(1, (n + chunks - 1) / chunks);
}

void RolloutEngine::Evaluate(const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                             const Eigen::Ref<const Eigen::MatrixXd>& theta, TaskOutcome* out) {
  MOEPS_REQUIRE(out != nullptr, "out", "null", "must point to a TaskOutcome");
  task_.RequireBatch(contexts, theta);

  std::lock_guard<std::mutex> call(call_mutex_);
  const Eigen::Index n = contexts.rows();
  out->Resize(n);
  if (n > 0) {
    const Eigen::Index chunk_rows = ChunkRows(n);
    const std::int64_t chunks = (n + chunk_rows - 1) / chunk_rows;
    pool_.ParallelFor(chunks, [&](std::int64_t chunk, int worker) {
      TaskWorker& w = *workers_[worker];
      TaskOutcome& local = scratch_[worker];
      const Eigen::Index begin = static_cast<Eigen::Index>(chunk) * chunk_rows;
      const Eigen::Index rows = std::min(chunk_rows, n - begin);
      w.Evaluate(contexts.middleRows(begin, rows), theta.middleRows(begin, rows), &local);
      RequireLength(local.reward, rows, "reward");
      RequireLength(local.distance, rows, "distance");
      RequireLength(local.collision, rows, "collision");
      RequireLength(local.context_valid, rows, "context_valid");
      RequireLength(local.simulated, rows, "simulated");
      RequireLength(local.unstable, rows, "unstable");
      RequireLength(local.success, rows, "success");
      // Distinct rows per chunk: no lock needed.
      out->reward.segment(begin, rows) = local.reward;
      out->distance.segment(begin, rows) = local.distance;
      out->collision.segment(begin, rows) = local.collision;
      out->context_valid.segment(begin, rows) = local.context_valid;
      out->simulated.segment(begin, rows) = local.simulated;
      out->unstable.segment(begin, rows) = local.unstable;
      out->success.segment(begin, rows) = local.success;
    });
  }
  std::lock_guard<std::mutex> lock(counter_mutex_);
  counters_.samples += n;
  counters_.simulated += out->simulated.cast<std::int64_t>().sum();
  counters_.unstable += out->unstable.cast<std::int64_t>().sum();
  counters_.batches += 1;
}

RolloutCounters RolloutEngine::counters() const {
  std::lock_guard<std::mutex> lock(counter_mutex_);
  return counters_;
}

void RolloutEngine::ResetCounters() {
  std::lock_guard<std::mutex> lock(counter_mutex_);
  counters_ = RolloutCounters{};
}

}  // namespace moeps
