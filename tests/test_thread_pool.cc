// Tests of the library's thread pool (common/thread_pool.h): every index once, slots used by one thread at a
// time, exceptions carried to the caller (the lowest failing index), nested calls, concurrent callers, and a
// failed worker start that unwinds (injected, and a real one under an address-space limit).
#define BOOST_TEST_MODULE thread_pool
#include <boost/test/unit_test.hpp>

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "moeps/common/thread_pool.h"
#include "moeps/rollouts/planar_reacher.h"
#include "moeps/rollouts/rollout_engine.h"
#include "test_util.h"

using moeps::ThreadPool;
using moeps_test::MessageHas;

BOOST_AUTO_TEST_CASE(every_index_once_and_one_thread_per_slot) {
  for (int threads : {1, 2, 3, 4}) {
    ThreadPool pool(threads);
    BOOST_TEST(pool.threads() == threads);
    for (std::int64_t n : {0, 1, 2, 7, 100, 1000}) {
      std::vector<std::atomic<int>> hits(static_cast<std::size_t>(n));
      std::vector<std::atomic<int>> busy(static_cast<std::size_t>(threads));
      std::atomic<int> bad_slot{0}, overlap{0};
      pool.ParallelFor(n, [&](std::int64_t i, int worker) {
        if (worker < 0 || worker >= threads) {
          ++bad_slot;
          return;
        }
        if (busy[worker].fetch_add(1) != 0) ++overlap;
        ++hits[static_cast<std::size_t>(i)];
        busy[worker].fetch_sub(1);
      });
      BOOST_TEST(bad_slot.load() == 0);
      BOOST_TEST(overlap.load() == 0);
      for (std::int64_t i = 0; i < n; ++i) BOOST_TEST(hits[static_cast<std::size_t>(i)].load() == 1);
    }
  }
  BOOST_CHECK_EXCEPTION(ThreadPool(0), std::invalid_argument, MessageHas({"threads = 0", "[1, 256]"}));
  BOOST_CHECK_EXCEPTION(ThreadPool(1000), std::invalid_argument, MessageHas({"threads = 1000", "[1, 256]"}));
}

BOOST_AUTO_TEST_CASE(the_lowest_failing_index_is_rethrown_and_the_pool_stays_usable) {
  for (int threads : {1, 2, 4}) {
    ThreadPool pool(threads);
    // Every index >= 10 throws; index 10 is always handed out (indices go out in increasing order and no
    // index below 10 fails), so its exception is the one rethrown whatever the timing.
    BOOST_CHECK_EXCEPTION(pool.ParallelFor(200,
                                           [](std::int64_t i, int) {
                                             if (i >= 10) throw std::runtime_error("index " + std::to_string(i));
                                           }),
                          std::runtime_error, MessageHas({"index 10"}));
    std::atomic<std::int64_t> sum{0};
    pool.ParallelFor(100, [&](std::int64_t i, int) { sum += i; });
    BOOST_TEST(sum.load() == 4950);
  }
}

BOOST_AUTO_TEST_CASE(nested_and_concurrent_calls) {
  ThreadPool pool(3);
  std::atomic<std::int64_t> inner{0};
  std::atomic<int> wrong_slot{0};  // Boost.Test's assertions are not thread-safe: count here, check after
  pool.ParallelFor(6, [&](std::int64_t, int worker) {
    pool.ParallelFor(5, [&](std::int64_t j, int w2) {
      wrong_slot += w2 != worker;  // nested indices run on the caller's slot
      inner += j;
    });
  });
  BOOST_TEST(wrong_slot.load() == 0);
  BOOST_TEST(inner.load() == 6 * 10);
  std::vector<std::int64_t> sums(4, 0);
  std::vector<std::thread> callers;
  for (int c = 0; c < 4; ++c)
    callers.emplace_back([&, c] {
      std::atomic<std::int64_t> s{0};
      for (int rep = 0; rep < 20; ++rep) pool.ParallelFor(50, [&](std::int64_t i, int) { s += i * (c + 1); });
      sums[c] = s.load();
    });
  for (std::thread& t : callers) t.join();
  for (int c = 0; c < 4; ++c) BOOST_TEST(sums[c] == 20 * 1225 * (c + 1));
}

BOOST_AUTO_TEST_CASE(a_failed_worker_start_unwinds_cleanly) {
  // Without the unwinding the constructor would leave started threads behind (std::terminate on their
  // destruction, or a hang joining them).
  ThreadPool::FailNextWorkerStartForTesting(3);
  BOOST_CHECK_EXCEPTION(ThreadPool(6), std::runtime_error,
                        MessageHas({"threads = 6", "could not start worker thread 3 of 5", "injected"}));
  // One-shot: the next pool starts.
  ThreadPool ok(6);
  std::atomic<int> n{0};
  ok.ParallelFor(60, [&](std::int64_t, int) { ++n; });
  BOOST_TEST(n.load() == 60);
  // The rollout engine passes the failure on after its task workers were made, and frees them.
  moeps::PlanarReacher task;
  ThreadPool::FailNextWorkerStartForTesting(1);
  BOOST_CHECK_EXCEPTION(moeps::RolloutEngine(task, 4), std::runtime_error,
                        MessageHas({"threads = 4", "could not start worker thread 1"}));
  BOOST_CHECK_EXCEPTION(moeps::RolloutEngine(task, 1000), std::invalid_argument, MessageHas({"threads = 1000"}));
}

// Sanitizer runtimes reserve terabytes of shadow address space and die under an address-space limit
// (TSan: "internal allocator is out of memory", exit 66). GCC says so by __SANITIZE_*__, clang by __has_feature.
#if defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || __has_feature(memory_sanitizer)
#define MOEPS_TEST_UNDER_SANITIZER 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define MOEPS_TEST_UNDER_SANITIZER 1
#endif
#if !defined(MOEPS_TEST_UNDER_SANITIZER)
BOOST_AUTO_TEST_CASE(a_real_thread_start_failure_under_an_address_space_limit) {
  // In a child process: limit the address space to what is mapped now + 48 MB, then ask for 256 threads
  // (8 MB stack each): std::thread fails part-way, and the engine must throw, not hang or abort.
  std::fflush(nullptr);
  const pid_t pid = fork();
  BOOST_REQUIRE(pid >= 0);
  if (pid == 0) {
    alarm(60);  // a hang ends the child by SIGALRM
    long pages = 0;
    std::ifstream("/proc/self/statm") >> pages;
    const rlim_t limit = static_cast<rlim_t>(pages) * sysconf(_SC_PAGESIZE) + (48u << 20);
    struct rlimit rl = {limit, limit};
    if (setrlimit(RLIMIT_AS, &rl) != 0) _exit(3);
    int code = 1;
    try {
      moeps::PlanarReacher task;
      moeps::RolloutEngine engine(task, 256);
      code = 2;  // every thread started: the limit did not bite
    } catch (const std::runtime_error& e) {
      code = std::string(e.what()).find("could not start worker thread") != std::string::npos ? 0 : 4;
    } catch (...) {
      code = 5;
    }
    _exit(code);
  }
  int status = 0;
  BOOST_REQUIRE(waitpid(pid, &status, 0) == pid);
  BOOST_REQUIRE_MESSAGE(WIFEXITED(status), "the child died by signal " << (WIFSIGNALED(status) ? WTERMSIG(status) : 0));
  BOOST_TEST(WEXITSTATUS(status) == 0);
}
#endif
