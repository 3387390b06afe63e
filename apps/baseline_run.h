// The run loop both baselines share (`moeps train --method hireps|ladips`): a new run or --resume, the rollouts
// (threads, MPI ranks), metrics.csv and steps.log, the test-set evaluation every eval_every iterations,
// checkpoints and the stop signals, and at the end model.txt, SVSL's evaluation and pictures, summary.json.
// R describes the method:
//   using Config, Trainer, Samples;     the method's config, trainer and per-rollout record
//   static constexpr const char* kName, kMethod, kCsvHeader;   "HiREPS", "hireps", metrics.csv's header
//   static std::string CsvRow(const IterationSummary&, long env_samples, long rejected, const TestSetResult*,
//                             double seconds);
// Config has Preset/ApplyText/Set/IsValid/ConfigText and task, seed, options, samples, iterations, eval_every,
// solver; Trainer has the constructor, LoadCheckpoint/CheckpointConfig/SaveCheckpoint, Step, Done, iteration,
// env_samples, rejected, deleted and model, as HirepsTrainer and LadipsTrainer do.
#pragma once

#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <string>

#include <unistd.h>

#include <nlohmann/json.hpp>

#include "cli.h"
#include "moeps/common/files.h"
#include "moeps/models/mixture.h"
#include "moeps/rollouts/test_set_eval.h"
#include "plots.h"
#include "run_util.h"
#include "train.h"

namespace moeps::cli {

namespace baseline_detail {
using Clock = std::chrono::steady_clock;
inline double Since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }
}  // namespace baseline_detail

template <class Samples,
          class Evaluator = std::function<void(const Eigen::MatrixXd&, const Eigen::MatrixXd&, Samples*)>>
Evaluator MakeBaselineEvaluator(const Task& task, TrainRollouts* rollouts) {
  return [&task, rollouts](const Eigen::MatrixXd& c, const Eigen::MatrixXd& th, Samples* out) {
    TaskOutcome o;
    rollouts->distributed.Evaluate(c, th, &o);
    out->reward = o.reward;
    out->simulated = o.simulated;
    out->success = task.Success(o);
  };
}

template <class R>
int CmdTrainBaseline(const TrainOptions& a) {
  using Config = typename R::Config;
  using Trainer = typename R::Trainer;
  const mpi::Session mpi_session;
  const std::string& dir = a.out;
  const std::string ckpt = dir + "/checkpoint.txt";
  const bool resume = a.resume;
  Config config;
  std::string config_text;
  if (resume) {
    config = WithExitCode(kExitBadInput, [&] { return Trainer::CheckpointConfig(ckpt); });
    if (a.has_task && a.task != config.task)
      ThrowUsage("--task", "'" + a.task + "'", "the run in '" + dir + "' trains '" + config.task + "'");
    if (!a.sets.empty())
      ThrowUsage("--resume with --set", "'" + a.sets.front().first + "=" + a.sets.front().second + "'",
                 std::string("a resumed ") + R::kName + " run takes its whole config from the checkpoint");
  }
  // The task: the checkpoint's on a resume; else --task, or the config file's `task` when --task is not given.
  const std::string task_name = resume ? config.task : TaskOfNewRun(a, &config_text);
  const std::unique_ptr<Task> task = WithExitCode(kExitUsage, [&] { return MakeTask(task_name); });
  TrainRollouts rollouts(*task, a.threads);
  if (mpi::Rank() > 0) {
    std::signal(SIGINT, SIG_IGN);
    std::signal(SIGTERM, SIG_IGN);
    rollouts.distributed.Serve();
    return 0;
  }
  if (mpi::Size() > 1) std::printf("rollouts: %d MPI ranks x %d threads\n", mpi::Size(), rollouts.engine->threads());
  if (!resume) {
    if (FileExists(ckpt))
      ThrowUsage("--out", "'" + dir + "'",
                 "already holds a run (checkpoint.txt); use --resume to continue it or choose another directory");
    config = Config::Preset(task_name);
    if (!config_text.empty())
      WithExitCode(kExitBadInput, [&] {
        config.ApplyText(config_text, a.config);
        return 0;
      });
    WithExitCode(kExitUsage, [&] {
      for (const auto& kv : a.sets) config.Set(kv.first, kv.second);
      if (a.has_seed) config.seed = static_cast<std::uint64_t>(a.seed);
      if (a.has_eval_every) config.eval_every = a.eval_every;
      return 0;
    });
    config.task = task_name;
    std::string why;
    if (!config.IsValid(&why)) throw ExitError(kExitUsage, "config: " + why);
  }
  RequireSolverBuilt("solver", ToString(config.solver));
  const typename Trainer::ContextSampler sampler = [&task](int n, Rng& rng) {
    return SampleTaskContexts(*task, n, rng);
  };
  const typename Trainer::Evaluator evaluator = MakeBaselineEvaluator<typename R::Samples>(*task, &rollouts);
  std::unique_ptr<Trainer> trainer = WithExitCode(kExitBadInput, [&] {
    return resume ? std::make_unique<Trainer>(Trainer::LoadCheckpoint(
                        ckpt, task->context_lower(), task->context_upper(), task->parameter_dim(), sampler, evaluator))
                  : std::make_unique<Trainer>(config, task->context_lower(), task->context_upper(),
                                              task->parameter_dim(), sampler, evaluator);
  });
  if constexpr (R::kParallelStep) trainer->SetThreads(rollouts.engine->threads());
  if (resume && a.has_eval_every) {
    // The one config value a resume may change (the evaluation does not touch the training's draws).
    trainer->SetEvalEvery(a.eval_every);
    config.eval_every = a.eval_every;
  }
  MakeDirectories(dir);
  if (resume) {
    std::fprintf(stderr, "resuming %s (%s on %s) at iteration %ld of %ld\n", dir.c_str(), R::kName, task_name.c_str(),
                 trainer->iteration(), config.iterations);
  } else {
    WriteFileAtomically(dir + "/config.txt", config.ConfigText());
  }
  const RunLogs logs = OpenRunLogs(dir, resume, trainer->iteration(), R::kCsvHeader);
  const double earlier_seconds = logs.earlier_seconds;
  const std::string &csv_path = logs.csv_path, &steps_path = logs.steps_path;
  std::FILE* const csv = logs.csv;
  std::FILE* const steps = logs.steps;
  InstallStopSignals();
  const bool tty = isatty(fileno(stderr)) && !a.quiet;
  const long total = config.iterations, start_it = trainer->iteration();
  const int every = a.has_checkpoint_every ? a.checkpoint_every : 100;
  const int eval_every = config.eval_every;
  const Eigen::MatrixXd test_contexts = DrawTestContexts(*task, kTestContexts, kTestContextSeed + config.seed);
  const BatchEvaluate test_evaluate = [&rollouts](const Eigen::MatrixXd& c, const Eigen::MatrixXd& th, TaskOutcome* o) {
    rollouts.distributed.Evaluate(c, th, o);
  };
  const auto t0 = baseline_detail::Clock::now();
  double run_seconds = 0, last_print = -1, test_seconds = 0;
  TestSetResult last_test;
  last_test.mean_reward = last_test.success_rate = std::nan("");
  std::printf("%s on %s: %d options, %d samples per iteration, %ld iterations, seed %llu\n", R::kName,
              task_name.c_str(), config.options, config.samples, total, static_cast<unsigned long long>(config.seed));
  std::fflush(stdout);
  while (!trainer->Done()) {
    const auto s = trainer->Step();
    TestSetResult test;
    const bool evaluate_now = eval_every > 0 && (trainer->iteration() % eval_every == 0 || trainer->Done());
    if (evaluate_now) {
      const auto e0 = baseline_detail::Clock::now();
      test = EvaluateOnTestSet(trainer->model(), *task, test_contexts, kTestDrawSeed + config.seed, test_evaluate);
      test_seconds += baseline_detail::Since(e0);
      last_test = test;
    }
    run_seconds = baseline_detail::Since(t0) - test_seconds;
    AppendLine(csv, csv_path,
               R::CsvRow(s, trainer->env_samples(), trainer->rejected(), evaluate_now ? &test : nullptr,
                         earlier_seconds + run_seconds));
    AppendLine(steps, steps_path, std::to_string(s.iteration) + " " + R::kMethod + " " + s.step.BriefReport());
    const long done_now = trainer->iteration() - start_it;
    const double eta = done_now > 0 ? run_seconds / done_now * (total - trainer->iteration()) : 0;
    if (tty ? run_seconds - last_print > 0.25 || trainer->Done()
            : trainer->iteration() % std::max<long>(1, total / 20) == 0) {
      last_print = run_seconds;
      char line[256];
      std::snprintf(line, sizeof line,
                    "[%6ld/%ld] reward %10.3f  success %5.2f  test: reward %10.3f success %5.2f  options %d  "
                    "rejected %ld  ETA %s",
                    trainer->iteration(), total, s.mean_reward, s.success, last_test.mean_reward,
                    last_test.success_rate, trainer->model().size(), trainer->rejected(), FormatSeconds(eta).c_str());
      PrintProgress(tty, line);
    }
    if (CheckpointOrStop(trainer->iteration(), every, csv, csv_path, steps, steps_path,
                         [&] { trainer->SaveCheckpoint(ckpt); }))
      return kExitInterrupted;
  }
  CloseRunLogs(tty, csv, csv_path, steps, steps_path);
  trainer->SaveCheckpoint(ckpt);
  trainer->model().Save(dir + "/model.txt");
  std::printf(
      "trained %ld iterations (%.1f s this session, %.1f s in all), %ld environment samples, %d options left "
      "(%ld deleted), %ld rejected steps, peak memory %.0f MB\n",
      total, run_seconds, earlier_seconds + run_seconds, trainer->env_samples(), trainer->model().size(),
      trainer->deleted(), trainer->rejected(), PeakMemoryMb());
  SkillEvalOptions eo;
  eo.grid = a.eval_grid;
  eo.draws = a.eval_draws;
  eo.seed = config.seed;
  eo.threads = a.threads;
  const EvalResult ev = EvaluateAndDraw(trainer->model(), *task, eo, dir, !a.no_pictures);
  std::printf("evaluation (grid %d x %d, %d draws per context, component means):\n%s", eo.grid, eo.grid, eo.draws,
              ev.table.c_str());
  WriteFileAtomically(dir + "/eval.json", ev.json + "\n");
  if (!a.no_pictures) PlotTrainingCurve(dir + "/learning_curve", csv_path, "env_samples");
  nlohmann::ordered_json js = {{"method", R::kMethod},
                               {"task", task_name},
                               {"iterations", total},
                               {"options_left", trainer->model().size()},
                               {"options_deleted", trainer->deleted()},
                               {"env_samples", trainer->env_samples()},
                               {"rejected_steps", trainer->rejected()},
                               {"seconds", earlier_seconds + run_seconds},
                               {"seconds_this_session", run_seconds},
                               {"seconds_test_eval", test_seconds},
                               {"resumed_from", start_it},
                               {"peak_memory_mb", PeakMemoryMb()}};
  js["eval"] = nlohmann::ordered_json::parse(ev.json, nullptr, false);
  WriteFileAtomically(dir + "/summary.json",
                      js.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace) + "\n");
  std::printf(
      "results in %s/: model.txt, metrics.csv, steps.log, eval.json, summary.json, config.txt, checkpoint.txt, "
      "pictures (*.png, *.svg)\n",
      dir.c_str());
  return kExitOk;
}

template <class R>
Mixture LoadBaselineCheckpointModel(const std::string& path, const Task& task) {
  using Trainer = typename R::Trainer;
  const typename Trainer::ContextSampler sampler = [&task](int n, Rng& rng) {
    return SampleTaskContexts(task, n, rng);
  };
  const typename Trainer::Evaluator unused = [](const Eigen::MatrixXd&, const Eigen::MatrixXd&, typename R::Samples*) {
    throw std::logic_error("eval: a checkpoint's trainer must not sample");
  };
  const Trainer t =
      Trainer::LoadCheckpoint(path, task.context_lower(), task.context_upper(), task.parameter_dim(), sampler, unused);
  if (t.config().task != task.name())
    throw std::invalid_argument(path + ": a checkpoint of a " + R::kName + " run on '" + t.config().task + "', not '" +
                                task.name() + "'");
  std::printf("%s model of the checkpoint at iteration %ld of %ld (%d options)\n", R::kName, t.iteration(),
              t.config().iterations, t.model().size());
  return t.model();
}

}  // namespace moeps::cli
