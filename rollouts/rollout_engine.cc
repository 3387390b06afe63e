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

RolloutEngine::RolloutEngine(const Task& task, int threads) : task_(task), threads_(threads) {
  MOEPS_REQUIRE(threads >= 1, "threads", threads, "must be >= 1");
  workers_.reserve(threads);
  for (int t = 0; t < threads; ++t) workers_.push_back(task_.MakeWorker());
  scratch_.resize(threads);
  pool_.reserve(threads - 1);
  for (int t = 1; t < threads; ++t) pool_.emplace_back([this, t] { PoolLoop(t); });
}

RolloutEngine::~RolloutEngine() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    shutdown_ = true;
  }
  start_cv_.notify_all();
  for (std::thread& t : pool_) t.join();
}

Eigen::Index RolloutEngine::ChunkRows(Eigen::Index n) const {
  if (threads_ == 1) return std::max<Eigen::Index>(n, 1);
  const Eigen::Index chunks = 4 * static_cast<Eigen::Index>(threads_);
  return std::max<Eigen::Index>(1, (n + chunks - 1) / chunks);
}

void RolloutEngine::PoolLoop(int worker) {
  std::uint64_t seen = 0;
  for (;;) {
    {
      std::unique_lock<std::mutex> lock(mutex_);
      start_cv_.wait(lock, [&] { return shutdown_ || generation_ != seen; });
      if (shutdown_) return;
      seen = generation_;
    }
    RunChunks(worker);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (--running_ == 0) done_cv_.notify_all();
    }
  }
}

void RolloutEngine::RunChunks(int worker) {
  TaskWorker& w = *workers_[worker];
  TaskOutcome& local = scratch_[worker];
  for (;;) {
    std::int64_t chunk;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (job_failed_ || next_chunk_ >= job_chunks_) return;
      chunk = next_chunk_++;
    }
    const Eigen::Index begin = static_cast<Eigen::Index>(chunk) * job_chunk_;
    const Eigen::Index rows = std::min(job_chunk_, job_rows_ - begin);
    try {
      w.Evaluate(job_contexts_->middleRows(begin, rows), job_theta_->middleRows(begin, rows), &local);
      RequireLength(local.reward, rows, "reward");
      RequireLength(local.distance, rows, "distance");
      RequireLength(local.collision, rows, "collision");
      RequireLength(local.context_valid, rows, "context_valid");
      RequireLength(local.simulated, rows, "simulated");
      RequireLength(local.unstable, rows, "unstable");
      TaskOutcome& out = *job_out_;  // distinct rows per chunk: no lock needed
      out.reward.segment(begin, rows) = local.reward;
      out.distance.segment(begin, rows) = local.distance;
      out.collision.segment(begin, rows) = local.collision;
      out.context_valid.segment(begin, rows) = local.context_valid;
      out.simulated.segment(begin, rows) = local.simulated;
      out.unstable.segment(begin, rows) = local.unstable;
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex_);
      job_failed_ = true;
      if (error_chunk_ < 0 || chunk < error_chunk_) {
        error_chunk_ = chunk;
        error_ = std::current_exception();
      }
      return;
    }
  }
}

void RolloutEngine::Evaluate(const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                             const Eigen::Ref<const Eigen::MatrixXd>& theta, TaskOutcome* out) {
  MOEPS_REQUIRE(out != nullptr, "out", "null", "must point to a TaskOutcome");
  task_.RequireBatch(contexts, theta);

  std::lock_guard<std::mutex> call(call_mutex_);
  const Eigen::Index n = contexts.rows();
  out->Resize(n);
  if (n > 0) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      job_contexts_ = &contexts;
      job_theta_ = &theta;
      job_out_ = out;
      job_rows_ = n;
      job_chunk_ = ChunkRows(n);
      job_chunks_ = (n + job_chunk_ - 1) / job_chunk_;
      next_chunk_ = 0;
      job_failed_ = false;
      error_chunk_ = -1;
      error_ = nullptr;
      if (!pool_.empty() && job_chunks_ > 1) {
        running_ = static_cast<int>(pool_.size());
        ++generation_;
      }
    }
    const bool pooled = !pool_.empty() && job_chunks_ > 1;
    if (pooled) start_cv_.notify_all();
    RunChunks(0);
    std::exception_ptr error;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      if (pooled) done_cv_.wait(lock, [&] { return running_ == 0; });
      error = error_;
      error_ = nullptr;
      job_contexts_ = job_theta_ = nullptr;
      job_out_ = nullptr;
    }
    if (error) std::rethrow_exception(error);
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
