#include "moeps/common/thread_pool.h"

#include <atomic>
#include <stdexcept>
#include <string>
#include <system_error>

#include "moeps/common/check.h"

namespace moeps {

namespace {
std::atomic<int> g_fail_worker_start{0};
// The pool whose body this thread is running, and in which slot (nested ParallelFor runs inline).
thread_local const ThreadPool* t_pool = nullptr;
thread_local int t_slot = 0;
}  // namespace

void ThreadPool::FailNextWorkerStartForTesting(int worker) { g_fail_worker_start = worker; }

ThreadPool::ThreadPool(int threads) : threads_(threads) {
  MOEPS_REQUIRE(threads >= 1 && threads <= kMaxThreads, "threads", threads,
                "must be in [1, " + std::to_string(kMaxThreads) + "]");
  const int fail_at = g_fail_worker_start.exchange(0);
  workers_.reserve(threads - 1);
  int t = 1;
  try {
    for (; t < threads; ++t) {
      if (t == fail_at)
        throw std::system_error(std::make_error_code(std::errc::resource_unavailable_try_again), "injected failure");
      workers_.emplace_back([this, t] { Loop(t); });
    }
  } catch (const std::exception& e) {
    StopWorkers();
    throw std::runtime_error(FieldMessage(
        "threads", threads,
        "could not start worker thread " + std::to_string(t) + " of " + std::to_string(threads - 1) + ": " + e.what()));
  }
}

ThreadPool::~ThreadPool() { StopWorkers(); }

void ThreadPool::StopWorkers() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    shutdown_ = true;
  }
  start_cv_.notify_all();
  for (std::thread& w : workers_) w.join();
  workers_.clear();
}

void ThreadPool::Loop(int worker) {
  std::uint64_t seen = 0;
  for (;;) {
    {
      std::unique_lock<std::mutex> lock(mutex_);
      start_cv_.wait(lock, [&] { return shutdown_ || generation_ != seen; });
      if (shutdown_) return;
      seen = generation_;
    }
    Run(worker);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (--running_ == 0) done_cv_.notify_all();
    }
  }
}

void ThreadPool::Run(int worker) {
  const ThreadPool* outer_pool = t_pool;
  const int outer_slot = t_slot;
  t_pool = this;
  t_slot = worker;
  for (;;) {
    std::int64_t i;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (failed_ || next_ >= n_) break;
      i = next_++;
    }
    try {
      (*body_)(i, worker);
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex_);
      failed_ = true;
      if (error_index_ < 0 || i < error_index_) {
        error_index_ = i;
        error_ = std::current_exception();
      }
      break;
    }
  }
  t_pool = outer_pool;
  t_slot = outer_slot;
}

void ThreadPool::ParallelFor(std::int64_t n, const Body& body) {
  if (n <= 0) return;
  if (t_pool == this) {  // nested: this thread already holds a slot of this pool
    for (std::int64_t i = 0; i < n; ++i) body(i, t_slot);
    return;
  }
  std::lock_guard<std::mutex> call(call_mutex_);
  const bool pooled = !workers_.empty() && n > 1;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    body_ = &body;
    n_ = n;
    next_ = 0;
    failed_ = false;
    error_index_ = -1;
    error_ = nullptr;
    if (pooled) {
      running_ = static_cast<int>(workers_.size());
      ++generation_;
    }
  }
  if (pooled) start_cv_.notify_all();
  Run(0);
  std::exception_ptr error;
  {
    std::unique_lock<std::mutex> lock(mutex_);
    if (pooled) done_cv_.wait(lock, [&] { return running_ == 0; });
    error = error_;
    error_ = nullptr;
    body_ = nullptr;
    n_ = next_ = 0;
  }
  if (error) std::rethrow_exception(error);
}

}  // namespace moeps
