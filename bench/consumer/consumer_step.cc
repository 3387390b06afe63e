// A plain consumer of the library: one contextual-MORE step at the table-tennis size (d = 22, m = 4,
// N = 567), timed the way `moeps bench step` times it, in a program that sets no process-wide malloc
// options and links only the library. It also counts the step's heap allocations of 64 KiB or more (those
// glibc serves by mmap or that make it trim the heap), through a malloc wrapper over glibc's own allocator.
//
//   moeps_consumer_step [--repeats N] [--check]
// prints the median step time over N steps (default 201) and the allocations >= 64 KiB per step; with --check
// it exits 1 if a step made any such allocation (ctest consumer_step_allocations).
#include <malloc.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "moeps/bench/bench_util.h"
#include "moeps/bench/consumer/step_problem.h"
#include "moeps/objectives/more_step.h"

extern "C" void* __libc_malloc(size_t size);  // glibc's allocator behind malloc
namespace {
std::atomic<long> g_large_allocations{0};
constexpr size_t kLarge = 64 << 10;
}  // namespace
extern "C" void* malloc(size_t size) {
  if (size >= kLarge) g_large_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(size);
}

int main(int argc, char** argv) {
  int repeats = 201;
  bool check = false;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--repeats") == 0 && i + 1 < argc) {
      repeats = std::atoi(argv[++i]);
    } else if (std::strcmp(argv[i], "--check") == 0) {
      check = true;
    } else {
      std::fprintf(stderr, "usage: %s [--repeats N] [--check]\n", argv[0]);
      return 2;
    }
  }
  if (repeats < 1) {
    std::fprintf(stderr, "--repeats = %d: must be >= 1\n", repeats);
    return 2;
  }
  using Clock = std::chrono::steady_clock;
  const moeps::bench::ContextualStepProblem p = moeps::bench::MakeContextualStepProblem(22, 4, 567, 13);
  moeps::StepOptions options;
  options.epsilon = 0.01;
  options.entropy_bonus = 1e-5;
  const moeps::ContextualMoreStep stepper(options);
  std::vector<double> seconds;
  long large = 0;
  double kl = 0;
  double checksum = 0;  // of the last new distribution, to compare builds bit for bit
  for (int r = -10; r < repeats; ++r) {
    const long before = g_large_allocations.load();
    const auto t0 = Clock::now();
    const moeps::StepResult<moeps::LinearGaussian> result = stepper.Update(p.old, p.contexts, p.theta, p.rewards);
    const auto t1 = Clock::now();
    if (!result.summary.accepted) {
      std::fprintf(stderr, "step rejected: %s\n", result.summary.message.c_str());
      return 1;
    }
    kl = result.summary.kl;
    const moeps::LinearGaussian& q = result.distribution;
    checksum = q.gain().sum() + 3.0 * q.offset().sum() + 7.0 * q.cholesky().sum();
    if (r < 0) continue;
    seconds.push_back(std::chrono::duration<double>(t1 - t0).count());
    large += g_large_allocations.load() - before;
  }
  std::printf(
      "consumer step (table tennis, d = 22, m = 4, N = 567): median %.1f us over %d steps, "
      "%.2f allocations >= 64 KiB per step, KL %.17g, checksum %a\n",
      moeps::bench::util::Median(seconds) * 1e6, repeats, static_cast<double>(large) / repeats, kl, checksum);
  if (check && large > 0) {
    std::fprintf(stderr, "FAILED: the step made %ld allocations >= 64 KiB over %d steps (expected none)\n", large,
                 repeats);
    return 1;
  }
  return 0;
}
