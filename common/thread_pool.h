// The library's one thread pool: a fixed set of worker threads started once, and ParallelFor over an index
// range [0, n) on them (the calling thread takes part). Used by the rollout engine (row chunks of a batch) and
// by the SVSL trainer (the components of a fine-tuning iteration).
//
// Determinism is the caller's: indices are handed out in increasing order to whichever thread is free, so a
// body must not let its result depend on which thread or worker slot runs which index.
//
// Errors: a body that throws stops the hand-out of further indices; ParallelFor waits for the running ones
// and rethrows the exception of the lowest failing index among those run. The pool stays usable.
// Construction: threads in [1, kMaxThreads] (std::invalid_argument naming `threads` otherwise). If a worker
// thread cannot be started (std::thread throws, e.g. under a memory or process limit), the workers already
// running are stopped and joined before the constructor throws std::runtime_error naming the thread count and
// the reason: a failed start never leaves a thread waiting.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace moeps {

class ThreadPool {
 public:
  static constexpr int kMaxThreads = 256;
  // body(index, worker): worker in [0, threads()) names the slot running the call; one thread at a time uses a
  // slot, so per-slot scratch state needs no lock.
  using Body = std::function<void(std::int64_t index, int worker)>;

  // threads - 1 worker threads are started; the caller of ParallelFor is slot 0.
  explicit ThreadPool(int threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int threads() const { return threads_; }

  // Calls body(i, worker) once for every i in [0, n) (n <= 0: nothing). Concurrent calls from different
  // threads are serialised; a call from inside a body of the same pool runs its indices on the calling thread,
  // in order, in the caller's slot.
  void ParallelFor(std::int64_t n, const Body& body);

  // For tests: the next pool constructed fails to start its worker thread number `worker` (1-based among the
  // threads - 1 workers) as if std::thread had thrown; 0 = no injected failure. One-shot.
  static void FailNextWorkerStartForTesting(int worker);

 private:
  void Loop(int worker);
  void Run(int worker);
  void StopWorkers();

  const int threads_;
  std::vector<std::thread> workers_;
  std::mutex call_mutex_;  // serialises ParallelFor

  std::mutex mutex_;
  std::condition_variable start_cv_, done_cv_;
  std::uint64_t generation_ = 0;
  int running_ = 0;  // worker threads still inside the current job
  bool shutdown_ = false;
  const Body* body_ = nullptr;
  std::int64_t n_ = 0, next_ = 0;
  bool failed_ = false;
  std::int64_t error_index_ = -1;
  std::exception_ptr error_;
};

}  // namespace moeps
