// moeps bench rollouts: what a simulated episode costs through the task interface, against a bare MuJoCo loop
// on the same model in the same run, and how the rollout engine scales from 1 to N threads.
//
// Batch: E episodes (--episodes, default 256) with goals drawn uniformly from the task's context box and
// theta ~ N(0, 0.3^2) per entry (seeded; far inside the joint limits, so every row is simulated: the bench
// checks it). Four timings, alternated in one loop (--repeats R rounds, one warm-up round first) and compared by
// their medians, so that the ratios do not depend on how busy the shared machine was during one of them:
//   ours     one TaskWorker::Evaluate over the batch (trajectory generation, validity test, PD law through
//            MujocoEnv::StepPd, instability checks, rewards): the whole per-episode cost of the task;
//   bare     Reacher5::BareLoop over the same thetas: mj_resetData, then per control step the same PD law written
//            inline on mjData and frame_skip mj_step calls, trajectories computed before the timed loop;
//   engine1  RolloutEngine with 1 thread over the batch;
//   engineN  RolloutEngine with N threads (--threads, default 2);
//   bareN    N plain std::threads, each running the bare loop over its share of the batch (own mjData): what
//            N cores of this machine give to code with no engine at all. machine_efficiency = t(bare) /
//            (N t(bareN)) is about the most any thread pool can get here (on a guest whose vCPUs share a physical
//            core, or a host with neighbours, it is below 1), and engine_vs_machine = thread_efficiency /
//            machine_efficiency says how much of that ceiling the engine reaches.
// Reported: episodes/s and MuJoCo steps/s of ours (1 thread), bare steps/s, overhead = (ours seconds per step) /
// (bare seconds per step) - 1 within each repeat (the two back to back, taking turns at going first), the median
// over the repeats, thread_efficiency = t(engine1) / (N t(engineN)), and whether the N-thread outcome
// equals the 1-thread outcome bit for bit (the exit code is 1 if it does not, or if a row was not simulated).
// Also: the CPU time of the engine runs (1 thread / N threads: 1 if threading adds no work), the cores the N-thread
// run actually got (CPU seconds per wall second) and the load average, because on a shared machine the
// wall-clock efficiency measures the neighbours as much as the engine.
// Targets of the rollout layer: overhead <= 5 %, 2-thread efficiency >= 90 %; reported, not enforced (the machine is shared).
#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <cstdlib>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "moeps/bench/bench.h"
#include "moeps/bench/bench_util.h"
#include "moeps/models/random.h"
#include "moeps/rollouts/beerpong.h"
#include "moeps/rollouts/reacher5.h"
#include "moeps/rollouts/table_tennis.h"
#include "moeps/rollouts/rollout_engine.h"
#include "moeps/rollouts/task.h"
#include "moeps/common/check.h"

namespace moeps::bench {
namespace {

using Clock = std::chrono::steady_clock;
using util::Median;

double Seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

// CPU seconds of the whole process (all threads).
double CpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

// The 1-minute load average (-1 if unknown): the machine is shared, so this says how many cores we really had.
double LoadAverage() {
  double l[1] = {-1.0};
  return getloadavg(l, 1) == 1 ? l[0] : -1.0;
}

int ParseInt(const std::string& flag, const std::string& v, int lo, int hi) {
  char* end = nullptr;
  const long r = std::strtol(v.c_str(), &end, 10);
  if (v.empty() || *end != '\0' || r < lo || r > hi)
    ThrowInvalid(flag, "'" + v + "'", "must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return static_cast<int>(r);
}

bool SameOutcome(const TaskOutcome& a, const TaskOutcome& b) {
  return a.reward == b.reward && a.distance == b.distance && a.simulated == b.simulated && a.unstable == b.unstable &&
         a.context_valid == b.context_valid && a.collision == b.collision && a.success == b.success;
}

}  // namespace

int RunRollouts(const std::vector<std::string>& args) {
  std::string task_name = "reacher5-sparse", json;
  int threads = 2, episodes = 256, repeats = 15;
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (i + 1 >= args.size()) ThrowInvalid(a, "(missing)", "needs a value");
    const std::string& v = args[++i];
    if (a == "--task") {
      task_name = v;
    } else if (a == "--threads") {
      threads = ParseInt(a, v, 1, 256);
    } else if (a == "--episodes") {
      episodes = ParseInt(a, v, 1, 1000000);
    } else if (a == "--repeats") {
      repeats = ParseInt(a, v, 1, 1000);
    } else if (a == "--json") {
      json = v;
      if (json.empty()) ThrowInvalid("--json", "''", "needs a file name");
    } else {
      ThrowInvalid("bench rollouts argument", "'" + a + "'",
                   "unknown (allowed: --task NAME, --threads N, --episodes E, --repeats R, --json FILE)");
    }
  }
  const std::unique_ptr<Task> task = MakeTask(task_name);
  const auto* reacher = dynamic_cast<const Reacher5*>(task.get());
  const auto* beerpong = dynamic_cast<const Beerpong*>(task.get());
  const auto* tennis = dynamic_cast<const TableTennis*>(task.get());
  MOEPS_REQUIRE(reacher != nullptr || beerpong != nullptr || tennis != nullptr, "--task", "'" + task_name + "'",
                "must be a MuJoCo task with a bare loop (reacher5-*, beerpong*, table-tennis-4d)");
  const int d = task->parameter_dim(), m = task->context_dim();

  Rng rng(20240601);
  Eigen::MatrixXd contexts(episodes, m), theta(episodes, d);
  for (int r = 0; r < episodes; ++r) {
    for (int j = 0; j < m; ++j)
      contexts(r, j) = task->context_lower()[j] + (task->context_upper()[j] - task->context_lower()[j]) * rng.Uniform();
    for (int j = 0; j < d; ++j) theta(r, j) = 0.3 * rng.Normal();
    // Beer pong: a valid duration (the last parameter), uniform over the middle of its range.
    if (beerpong) theta(r, d - 1) = 0.3 + 0.9 * rng.Uniform();
    // Table tennis: a duration in [0.5, 1.5] s (the strikes found take about 0.85 s).
    if (tennis) {
      theta.row(r) *= 0.5;  // N(0, 0.15^2) weights: inside the servo bounds, so every row is simulated
      theta(r, d - 1) = 0.5 + rng.Uniform();
    }
  }
  // MuJoCo steps of each row's episode (beer pong: two settling steps, the trajectory's N, the flight).
  Eigen::VectorXd row_steps(episodes);
  for (int r = 0; r < episodes; ++r) {
    const double T = theta(r, d - 1);
    if (reacher) row_steps[r] = static_cast<double>(reacher->options().steps) * reacher->options().frame_skip;
    if (beerpong) row_steps[r] = 2.0 + Beerpong::TrajectoryLength(T) + beerpong->options().flight_steps;
    if (tennis) row_steps[r] = TableTennis::HitSteps(T) + TableTennis::DecelerationSteps(T);
  }
  const double steps_per_episode = row_steps.mean();
  auto bare_loop = [&](Eigen::Index begin, Eigen::Index rows, double* cs) {
    if (reacher) return reacher->BareLoop(theta.middleRows(begin, rows), cs);
    if (beerpong) return beerpong->BareLoop(contexts.middleRows(begin, rows), theta.middleRows(begin, rows), cs);
    return tennis->BareLoop(contexts.middleRows(begin, rows), theta.middleRows(begin, rows), cs);
  };

  std::printf(
      "bench rollouts: task %s, %d episodes x %.1f MuJoCo steps (mean), %d threads, %d repeats "
      "(MuJoCo %s, %u hardware threads)\n",
      task_name.c_str(), episodes, steps_per_episode, threads, repeats, MujocoVersion().c_str(),
      std::thread::hardware_concurrency());

  std::unique_ptr<TaskWorker> worker = task->MakeWorker();
  TaskOutcome ours_out, e1_out, eN_out;
  std::vector<double> t_ours, t_bare, t_e1, t_eN, t_bareN, cpu_e1, cpu_eN;
  // The bare loop split over `threads` plain threads (contiguous shares, like the engine's chunks).
  // Its time is the slowest thread's simulation loop (BareLoop's own timer, like `bare`: trajectory set-up and
  // thread start are left out on both sides).
  auto bare_parallel = [&]() {
    std::vector<std::thread> pool;
    std::vector<double> loop_seconds(threads, 0.0);
    const Eigen::Index share = (episodes + threads - 1) / threads;
    for (int t = 0; t < threads; ++t) {
      const Eigen::Index begin = std::min<Eigen::Index>(t * share, episodes);
      const Eigen::Index rows = std::min<Eigen::Index>(share, episodes - begin);
      if (rows > 0) pool.emplace_back([&, t, begin, rows] { loop_seconds[t] = bare_loop(begin, rows, nullptr); });
    }
    for (std::thread& th : pool) th.join();
    return *std::max_element(loop_seconds.begin(), loop_seconds.end());
  };
  const double load_before = LoadAverage();
  double checksum = 0.0;
  bool identical = true;
  for (int rep = -1; rep < repeats; ++rep) {  // rep -1: warm-up, not recorded
    // Memory placement: within one process the allocator hands every mjData the same addresses, and how those
    // addresses fall in the caches moved the bare loop's time by +-7 % from one process to the next (while the
    // task worker's stayed within 2 %), i.e. the overhead of one run measured the placement. So every repeat
    // gets a fresh worker and fresh engines behind a heap spacer of a different size, and the medians are over
    // placements as well as over time.
    const std::size_t spacer_bytes =
        4096 * static_cast<std::size_t>((rep + 1) % 8) + 64 * static_cast<std::size_t>(rep + 1) + 64;
    std::unique_ptr<char[]> spacer(new char[spacer_bytes]);
    spacer[spacer_bytes - 1] = 1;
    worker = task->MakeWorker();
    RolloutEngine engine1(*task, 1), engineN(*task, threads);
    // The worker and the bare loop take turns at going first: whichever runs first after the fresh worker and
    // engines meets colder caches and pages (measured: +3 to +10 % for the first of the pair).
    double cs = 0.0, bare = 0.0;
    const bool bare_first = rep % 2 != 0;
    if (bare_first) bare = bare_loop(0, episodes, &cs);
    auto a = Clock::now();
    worker->Evaluate(contexts, theta, &ours_out);
    auto b = Clock::now();
    if (!bare_first) bare = bare_loop(0, episodes, &cs);
    checksum += cs;
    const double cpu0 = CpuSeconds();
    auto c = Clock::now();
    engine1.Evaluate(contexts, theta, &e1_out);
    auto e = Clock::now();
    const double cpu1 = CpuSeconds();
    engineN.Evaluate(contexts, theta, &eN_out);
    auto f = Clock::now();
    const double cpu2 = CpuSeconds();
    const double bareN = bare_parallel();
    identical = identical && SameOutcome(e1_out, eN_out) && SameOutcome(ours_out, e1_out);
    if (rep < 0) continue;
    t_ours.push_back(Seconds(a, b));
    t_bare.push_back(bare);
    t_e1.push_back(Seconds(c, e));
    t_eN.push_back(Seconds(e, f));
    t_bareN.push_back(bareN);
    cpu_e1.push_back(cpu1 - cpu0);
    cpu_eN.push_back(cpu2 - cpu1);
  }
  const double load_after = LoadAverage();
  const long simulated_rows = ours_out.simulated.sum();
  const long unstable_rows = ours_out.unstable.sum();
  double ours_steps_sum = 0.0;  // no row was cut short (checked below)
  for (int r = 0; r < episodes; ++r)
    if (ours_out.simulated[r]) ours_steps_sum += row_steps[r];
  const long ours_steps = static_cast<long>(ours_steps_sum);
  const long bare_steps = static_cast<long>(row_steps.sum());
  const double ours = Median(t_ours), bare = Median(t_bare), e1 = Median(t_e1), eN = Median(t_eN);
  const double episodes_per_second = episodes / ours;
  const double steps_per_second = ours_steps / ours;
  const double bare_steps_per_second = bare_steps / bare;
  // The overhead from each repeat's own pair (the worker and the bare loop back to back), the median over the
  // repeats: this machine's speed drifts by up to 2x between repeats, which a ratio of the two medians would
  // turn into a spurious overhead of either sign. The ratio of the medians is reported beside it.
  std::vector<double> paired;
  for (std::size_t i = 0; i < t_ours.size(); ++i)
    paired.push_back((t_ours[i] / static_cast<double>(ours_steps)) / (t_bare[i] / static_cast<double>(bare_steps)));
  const double overhead = Median(paired) - 1.0;
  const double overhead_of_medians = (ours / ours_steps) / (bare / bare_steps) - 1.0;
  std::vector<double> sorted = paired;
  std::sort(sorted.begin(), sorted.end());
  const double paired_q1 = sorted[sorted.size() / 4] - 1.0, paired_q3 = sorted[(3 * sorted.size()) / 4] - 1.0;
  const double efficiency = e1 / (threads * eN);
  const double bareN = Median(t_bareN);
  const double machine_efficiency = bare / (threads * bareN);
  const double engine_vs_machine = efficiency / machine_efficiency;
  // CPU time per batch, 1 thread over N threads: 1 if threading adds no work. With fewer free cores than
  // threads (a busy shared machine) the wall-clock efficiency drops while this one stays near 1.
  const double cpu_efficiency = Median(cpu_e1) / Median(cpu_eN);
  const double cores_used = Median(cpu_eN) / eN;  // CPU seconds per wall second of the N-thread run
  const double success = static_cast<double>(task->Success(ours_out).sum()) / episodes;
  const bool all_simulated = simulated_rows == episodes && unstable_rows == 0;

  std::printf("  %-34s %12s %14s %12s\n", "", "median s", "episodes/s", "MuJoCo steps/s");
  std::printf("  %-34s %12.5f %14.1f %12.0f\n", "ours (TaskWorker, 1 thread)", ours, episodes / ours, steps_per_second);
  std::printf("  %-34s %12.5f %14.1f %12.0f\n", "bare mj_step loop (same PD law)", bare, episodes / bare,
              bare_steps_per_second);
  std::printf("  %-34s %12.5f %14.1f %12.0f\n", "RolloutEngine, 1 thread", e1, episodes / e1, bare_steps / e1);
  std::printf("  RolloutEngine, %-2d threads%9s %12.5f %14.1f %12.0f\n", threads, "", eN, episodes / eN,
              bare_steps / eN);
  std::printf(
      "  overhead (ours/bare - 1)          %+8.2f %%   (target <= 5 %%: %s; median of the %zu repeats' own pairs, "
      "middle half %+.2f .. %+.2f %%; ratio of the medians %+.2f %%)\n",
      100 * overhead, overhead <= 0.05 ? "met" : "NOT met", paired.size(), 100 * paired_q1, 100 * paired_q3,
      100 * overhead_of_medians);
  std::printf("  thread efficiency 1 -> %d          %8.1f %%   (target >= 90 %%: %s)\n", threads, 100 * efficiency,
              efficiency >= 0.9 ? "met" : "NOT met");
  std::printf(
      "  bare loop on %d plain threads      %8.1f %%   (the machine's own 1 -> %d scaling; the engine reaches "
      "%.1f %% of it)\n",
      threads, 100 * machine_efficiency, threads, 100 * engine_vs_machine);
  std::printf(
      "  CPU work 1 -> %d threads          %8.1f %%   (CPU time of 1 thread / of %d; %.2f cores busy in "
      "the %d-thread run; load average %.2f before, %.2f after)\n",
      threads, 100 * cpu_efficiency, threads, cores_used, threads, load_before, load_after);
  std::printf(
      "  rows simulated %ld / %d, unstable %ld, success rate of the random batch %.3f, outcome identical "
      "for 1 and %d threads: %s (checksum %.6g)\n",
      simulated_rows, episodes, unstable_rows, success, threads, identical ? "yes" : "NO", checksum);

  if (!json.empty()) {
    Json js;
    js["task"] = task_name;
    js["mujoco"] = MujocoVersion();
    js["episodes"] = episodes;
    if (reacher) js["control_steps_per_episode"] = reacher->options().steps;
    js["mujoco_steps_per_episode"] = steps_per_episode;
    js["threads"] = threads;
    js["hardware_threads"] = std::thread::hardware_concurrency();
    js["repeats"] = repeats;
    js["seconds_ours"] = ours;
    js["seconds_bare"] = bare;
    js["seconds_engine_1"] = e1;
    js["seconds_engine_threads"] = eN;
    js["episodes_per_second"] = episodes_per_second;
    js["steps_per_second"] = steps_per_second;
    js["bare_steps_per_second"] = bare_steps_per_second;
    js["overhead"] = overhead;
    js["overhead_q1"] = paired_q1;
    js["overhead_q3"] = paired_q3;
    js["overhead_ratio_of_medians"] = overhead_of_medians;
    js["episodes_per_second_threads"] = episodes / eN;
    js["thread_efficiency"] = efficiency;
    js["overhead_target_met"] = overhead <= 0.05;
    js["cpu_efficiency"] = cpu_efficiency;
    js["cores_used_threads"] = cores_used;
    js["load_average_before"] = load_before;
    js["load_average_after"] = load_after;
    js["seconds_bare_threads"] = bareN;
    js["machine_efficiency"] = machine_efficiency;
    js["engine_vs_machine"] = engine_vs_machine;
    js["efficiency_target_met"] = efficiency >= 0.9;
    js["identical_across_threads"] = identical;
    js["simulated_rows"] = simulated_rows;
    js["unstable_rows"] = unstable_rows;
    js["bare_controls"] = "same PD law, bias of the last mj_step";
    WriteJsonAtomically(json, js);
  }
  return identical && all_simulated ? 0 : 1;
}

}  // namespace moeps::bench
