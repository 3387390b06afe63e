// What `moeps train` shares between its methods (train.cc for SVSL, diskill.cc for Di-SkilL and BBRL): the
// rollouts of a run, the stop signals, and the append-only run logs (metrics.csv, steps.log) with their
// truncation on resume.
#pragma once

#include <csignal>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <memory>
#include <string>

#include "cli.h"
#include "moeps/rollouts/mpi_rollouts.h"
#include "moeps/rollouts/rollout_engine.h"
#include "moeps/rollouts/task.h"

namespace moeps::cli {

// The rollouts of a train run: this process's RolloutEngine (--threads threads, one task worker each) behind a
// DistributedEvaluator (under mpirun, rank 0 splits every batch over the ranks; otherwise this process alone).
struct TrainRollouts {
  TrainRollouts(const Task& task, int threads)
      : engine(std::make_unique<RolloutEngine>(task, threads)), distributed(engine.get()) {}
  // Rank 0, before the first evaluation: the config's thread count (a config file or --set threads=N).
  void SetThreads(int threads) {
    if (threads == engine->threads()) return;
    auto e = std::make_unique<RolloutEngine>(engine->task(), threads);
    distributed.SetEngine(e.get());
    engine = std::move(e);
  }
  std::unique_ptr<RolloutEngine> engine;
  DistributedEvaluator distributed;
};

// The test-set evaluation of a mixture model during training (--eval-every; rollouts/test_set_eval.h), the same
// for SVSL and HiREPS: kTestContexts contexts from a stream of their own (kTestContextSeed + the run's seed), one
// gating draw each from kTestDrawSeed + the run's seed, restarted at every evaluation. No training stream is
// touched, so model.txt and steps.log do not depend on it.
constexpr int kTestContexts = 100;
constexpr std::uint64_t kTestContextSeed = 0x7e57c0a7e5ULL;
constexpr std::uint64_t kTestDrawSeed = 0x7e57d2a35ULL;

// A new run's task when it is given by --task or a --config file's `task` (a config.txt copied from a run names
// its task): the file's when --task is not given, --task otherwise; both given and different is a usage error
// (exit 2) naming both. Reads the --config file once (into *config_text; empty without --config).
std::string TaskOfNewRun(const TrainOptions& options, std::string* config_text);

// Set by SIGINT / SIGTERM once InstallStopSignals() ran; a run checkpoints and exits 130 when it sees it.
extern volatile std::sig_atomic_t g_interrupted;
void InstallStopSignals();  // also ignores SIGPIPE (a closed stdout must not kill a run)

bool FileExists(const std::string& path);
double PeakMemoryMb();
std::string FormatSeconds(double s);  // "42 s", "3.5 min", "2.1 h"

// Keeps the header and the complete lines whose first field (an iteration number, ended by ',' or ' ') is
// <= last; rewrites atomically. A run killed while writing leaves a torn last line (no '\n', possibly cut inside
// its iteration number, so that its prefix reads as an earlier iteration): it is dropped, as is any line whose
// first field is not a whole number. A missing file is started again (with `header` unless that is null).
// Returns the last line kept after the header ("" if none).
std::string TruncateLog(const std::string& path, long last, const char* header);
// The cumulative training seconds of a metrics.csv row (its last column; 0 for no row or an unreadable one).
double RowSeconds(const std::string& row);

// metrics.csv and steps.log are appended line by line; a write that fails (a full disk) stops the run naming
// the file, before a checkpoint could claim lines that never reached the disk.
// A run's metrics.csv and steps.log in dir, open for appending: a new run starts both (the CSV with
// csv_header); a resumed one cuts both back to its checkpoint's iteration (TruncateLog). earlier_seconds: the
// training seconds of the kept rows (the sessions before this one; 0 for a new run). std::runtime_error naming
// the file if one cannot be opened.
struct RunLogs {
  std::string csv_path, steps_path;
  std::FILE* csv = nullptr;
  std::FILE* steps = nullptr;
  double earlier_seconds = 0;
};
RunLogs OpenRunLogs(const std::string& dir, bool resume, long iteration, const char* csv_header);
void AppendLine(std::FILE* f, const std::string& path, const std::string& line);
void FlushLog(std::FILE* f, const std::string& path);
void CloseLog(std::FILE* f, const std::string& path);

// The end of a training iteration: flushes both logs when a second has passed since the last flush, and
// flushes them and calls save() (the checkpoint) every `every` iterations (0: never here) and on a stop signal;
// on a stop signal also closes the logs and says so on stderr.
// Returns true if the run must stop now (exit kExitInterrupted).
bool CheckpointOrStop(long iteration, int every, std::FILE* csv, const std::string& csv_path, std::FILE* steps,
                      const std::string& steps_path, const std::function<void()>& save);
// The end of a finished run's loop: ends the progress line on a terminal and closes both logs.
void CloseRunLogs(bool tty, std::FILE* csv, const std::string& csv_path, std::FILE* steps,
                  const std::string& steps_path);
// A progress line: on a terminal rewritten in place, else one line each.
void PrintProgress(bool tty, const char* line);

}  // namespace moeps::cli
