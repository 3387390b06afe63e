// `moeps train` and `moeps eval`: wiring of a task, a config and the SVSL trainer; pictures through gnuplot.
#include "train.h"

#include <sys/resource.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "cli.h"
#include "moeps/models/kernels.h"
#include "moeps/models/text_io.h"
#include "moeps/objectives/svsl/checkpoint.h"
#include "moeps/objectives/svsl/trainer.h"
#include "moeps/rollouts/mpi_rollouts.h"
#include "moeps/render/offscreen.h"
#include "moeps/rollouts/beerpong.h"
#include "moeps/rollouts/planar_reacher.h"
#include "moeps/rollouts/rollout_engine.h"
#include "moeps/rollouts/skill_eval.h"
#include "moeps/rollouts/task.h"
#include "moeps/rollouts/test_set_eval.h"
#include "moeps/common/check.h"
#include "plots.h"

namespace moeps::cli {

namespace {

volatile std::sig_atomic_t g_interrupted = 0;
void OnSignal(int) { g_interrupted = 1; }

bool FileExists(const std::string& p) { return std::ifstream(p).good(); }

double PeakMemoryMb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss / 1024.0;  // Linux: KiB
}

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

SampleEvaluator MakeEvaluator(const Task& task, TrainRollouts* rollouts) {
  return [&task, rollouts](const Eigen::MatrixXd& c, const Eigen::MatrixXd& th, SampleEvaluation* out) {
    TaskOutcome o;
    rollouts->distributed.Evaluate(c, th, &o);
    out->reward = o.reward;
    out->simulated = o.simulated;
    out->success = task.Success(o);
    out->in_region = o.context_valid;  // the task's own region (a disk for the 5-link reacher), not just its box
  };
}

const char* kCsvHeader =
    "iteration,phase,components,trained,mean_reward,success_rate,mean_kl,mean_eta,expert_entropy,context_entropy,"
    "rejected_total,env_samples,test_reward,test_success,seconds";

// The test-set evaluation of the whole model (rollouts/test_set_eval.h): kTestContexts contexts from a stream
// of their own (kTestContextSeed + the run's seed), one gating draw each from kTestDrawSeed + the run's seed,
// restarted at every evaluation. No training stream is touched, so model.txt and steps.log do not depend on it.
constexpr int kTestContexts = 100;
constexpr std::uint64_t kTestContextSeed = 0x7e57c0a7e5ULL;
constexpr std::uint64_t kTestDrawSeed = 0x7e57d2a35ULL;

// test: the row's test-set evaluation, or null for a row without one (empty cells).
std::string CsvRow(const IterationMetrics& m, const TestSetResult* test) {
  char tests[64] = ",";
  if (test) std::snprintf(tests, sizeof tests, "%.10g,%.6g", test->mean_reward, test->success_rate);
  char buf[640];
  std::snprintf(buf, sizeof buf, "%ld,%s,%d,%d,%.10g,%.6g,%.6g,%.6g,%.8g,%.8g,%ld,%ld,%s,%.4f", m.iteration,
                m.phase.c_str(), m.components, m.trained, m.mean_reward, m.success_rate, m.mean_kl, m.mean_eta,
                m.expert_entropy, m.context_entropy, m.rejected_total, m.env_samples, tests, m.seconds);
  return buf;
}

// Keeps the header and the complete lines whose first field (an iteration number, ended by ',' or ' ') is
// <= last; rewrites atomically. A run killed while writing leaves a torn last line (no '\n', possibly cut inside
// its iteration number, so that its prefix reads as an earlier iteration): it is dropped, as is any line whose
// first field is not a whole number. A missing file is started again (with `header` unless that is null).
// Returns the last line kept after the header ("" if none).
std::string TruncateLog(const std::string& path, long last, const char* header) {
  const bool has_header = header != nullptr;
  if (!FileExists(path)) {
    WriteFileAtomically(path, has_header ? std::string(header) + "\n" : std::string());
    return "";
  }
  const std::string text = ReadTextFile(path);
  std::string out, kept;
  bool first = true;
  for (std::size_t pos = 0; pos < text.size();) {
    const std::size_t nl = text.find('\n', pos);
    if (nl == std::string::npos) break;  // torn last line
    const std::string line = text.substr(pos, nl - pos);
    pos = nl + 1;
    if (first && has_header) {
      out += line + "\n";
      first = false;
      continue;
    }
    first = false;
    char* end = nullptr;
    errno = 0;
    const long it = std::strtol(line.c_str(), &end, 10);
    const bool whole = end != line.c_str() && errno == 0 && (*end == ',' || *end == ' ');
    if (whole && it <= last) {
      out += line + "\n";
      kept = line;
    }
  }
  WriteFileAtomically(path, out);
  return kept;
}

// The cumulative training seconds of a metrics.csv row (its last column; 0 for no row or an unreadable one).
double RowSeconds(const std::string& row) {
  const std::size_t comma = row.rfind(',');
  if (comma == std::string::npos) return 0.0;
  char* end = nullptr;
  const double s = std::strtod(row.c_str() + comma + 1, &end);
  return std::isfinite(s) && s >= 0 ? s : 0.0;
}

// The solver and fitter of a config must be in this build (exit 2 like --solver on the command line).
void RequireBackendsBuilt(const SvslConfig& c) {
  RequireSolverBuilt("solver", c.Get("solver"));
  RequireFitterBuilt("fitter", c.Get("fitter"));
}

std::string FormatSeconds(double s) {
  char buf[64];
  if (s < 120) std::snprintf(buf, sizeof buf, "%.0f s", s);
  else if (s < 7200) std::snprintf(buf, sizeof buf, "%.1f min", s / 60);
  else std::snprintf(buf, sizeof buf, "%.1f h", s / 3600);
  return buf;
}

// metrics.csv and steps.log are appended line by line; a write that fails (a full disk) stops the run naming
// the file, before a checkpoint could claim lines that never reached the disk.
void AppendLine(std::FILE* f, const std::string& path, const std::string& line) {
  if (std::fputs(line.c_str(), f) == EOF || std::fputc('\n', f) == EOF)
    throw std::runtime_error(path + ": cannot be written: " + std::strerror(errno));
}
void FlushLog(std::FILE* f, const std::string& path) {
  if (std::fflush(f) != 0 || std::ferror(f))
    throw std::runtime_error(path + ": cannot be written: " + std::strerror(errno));
}
void CloseLog(std::FILE* f, const std::string& path) {
  const bool bad = std::ferror(f) != 0;
  if (std::fclose(f) != 0 || bad) throw std::runtime_error(path + ": cannot be written: " + std::strerror(errno));
}

}  // namespace

void RequireModelFitsTask(const Mixture& model, const Task& task, const std::string& model_path,
                          const std::string& task_name) {
  if (model.context_dim() != task.context_dim() || model.parameter_dim() != task.parameter_dim())
    throw ExitError(kExitBadInput, "--model = '" + Shorten(model_path) + "': a model with " +
                                       std::to_string(model.context_dim()) + "-D contexts and " +
                                       std::to_string(model.parameter_dim()) + "-D parameters does not fit --task = '" +
                                       task_name + "' (" + std::to_string(task.context_dim()) + "-D contexts, " +
                                       std::to_string(task.parameter_dim()) +
                                       "-D parameters): a model for another task?");
  if (model.size() < 1) throw ExitError(kExitBadInput, "--model = '" + Shorten(model_path) + "': has no component");
}

SkillEvalReport EvaluateAndDraw(const Mixture& model, const Task& task, const SkillEvalOptions& eo,
                                const std::string& dir, bool pictures) {
  const SkillEvalReport rep = EvaluateSkillLibrary(model, task, eo);
  if (!pictures) return rep;
  if (task.context_dim() == 2) {
    std::vector<Eigen::Vector2d> means;
    std::vector<Eigen::Matrix2d> covs;
    std::vector<double> weights;
    const Eigen::VectorXd p = model.prior().probabilities();
    for (int o = 0; o < model.size(); ++o) {
      means.push_back(model.context(o).mean());
      covs.push_back(model.context(o).covariance());
      weights.push_back(p(o));
    }
    PlotContextCoverage(dir + "/context_coverage", task.context_lower(), task.context_upper(), means, covs, weights);
    PlotSuccessHeatmap(dir + "/success_heatmap", rep.xs, rep.ys, rep.success_grid,
                       "success rate (" + task.SuccessDescription() + "), per context");
  }
  if (const auto* bp = dynamic_cast<const Beerpong*>(&task)) {
    // The ball's height over time for 20 draws from the gating at one cup position (SVSL Fig. 2g), each the
    // drawn component's mean; different components may throw differently (straight in, one bounce, ...).
    const Eigen::Vector2d cup(0.0, -1.7);
    Eigen::MatrixXd c(20, 2);
    c.rowwise() = cup.transpose();
    std::vector<int> comp;
    Rng rng(eo.seed + 19);
    const Eigen::MatrixXd theta = model.Act(c, rng, true, &comp);
    std::vector<std::tuple<int, std::vector<double>, std::vector<double>>> series;
    int in_cup = 0;
    for (int i = 0; i < c.rows(); ++i) {
      const Beerpong::Trace tr = bp->Replay(cup, theta.row(i).transpose());
      if (tr.time.empty()) continue;  // a draw rejected before simulation
      in_cup += tr.success ? 1 : 0;
      std::vector<double> z;
      for (const Eigen::Vector3d& b : tr.ball) z.push_back(b.z());
      series.emplace_back(comp[i], tr.time, z);
    }
    if (!series.empty())
      PlotSeries(dir + "/ball_heights", series,
                 "ball height, 20 draws at the cup position (0, -1.7), one colour per component; " +
                     std::to_string(in_cup) + " in the cup",
                 "time [s]", "ball z [m]");
    // The distinct ball paths of the successful throws at twelve cup positions, 100 draws each (App. C.2.1).
    const std::vector<BallPathsAtContext> paths =
        BeerpongBallPaths(model, *bp, BallPathContexts(*bp), 100, eo.seed + 23);
    nlohmann::ordered_json pj = nlohmann::ordered_json::array();
    int several = 0;
    std::printf("ball paths of the successful draws (100 draws per cup position, component means):\n");
    for (const BallPathsAtContext& p : paths) {
      nlohmann::ordered_json e;
      e["context"] = {p.context[0], p.context[1]};
      e["draws"] = p.draws;
      e["successes"] = p.successes;
      e["components"] = p.components;
      nlohmann::ordered_json counts = nlohmann::ordered_json::object();
      std::string line;
      for (const auto& [name, n] : p.paths) {
        counts[name] = n;
        line += (line.empty() ? "" : ", ") + name + " " + std::to_string(n);
      }
      e["paths"] = counts;
      pj.push_back(e);
      several += p.paths.size() > 1 ? 1 : 0;
      std::printf("  (%6.3f, %6.3f): %3d successes from %2d components: %s\n", p.context[0], p.context[1], p.successes,
                  p.components, line.empty() ? "-" : line.c_str());
    }
    std::printf("  %d of %zu cup positions show more than one ball path\n", several, paths.size());
    nlohmann::ordered_json doc;
    doc["protocol"] =
        "per cup position 100 components drawn from pi(o|c), each executing its mean; successful draws "
        "grouped by the ball's contacts in flight (table, wall) before it reaches the cup floor";
    doc["positions_with_several_paths"] = several;
    doc["positions"] = pj;
    WriteFileAtomically(dir + "/ball_paths.json",
                        doc.dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace) + "\n");
  }
  if (const auto* reacher = dynamic_cast<const PlanarReacher*>(&task)) {
    // Six contexts over the box (as in the paper's Fig. 1a); per context the mean posture of every component
    // drawn in 100 draws from the gating.
    const std::vector<Eigen::Vector2d> targets = {{5.0, -4.5}, {6.5, -4.5}, {5.0, 0.0},
                                                  {6.5, 0.0},  {5.0, 4.5},  {6.5, 4.5}};
    std::vector<std::vector<std::pair<int, Eigen::Matrix2Xd>>> postures;
    Rng rng(eo.seed + 17);
    for (const Eigen::Vector2d& t : targets) {
      Eigen::MatrixXd c(100, 2);
      c.rowwise() = t.transpose();
      std::vector<int> comp;
      model.Act(c, rng, true, &comp);
      std::set<int> distinct(comp.begin(), comp.end());
      std::vector<std::pair<int, Eigen::Matrix2Xd>> ps;
      for (int o : distinct) {
        const Eigen::VectorXd theta = model.expert(o).gain() * t + model.expert(o).offset();
        ps.emplace_back(o, reacher->JointPositions(theta));
      }
      postures.push_back(std::move(ps));
    }
    PlotReacherPostures(dir + "/postures", PlanarReacher::Obstacles(), targets, postures);
  }
  return rep;
}

int CmdTrain(const TrainOptions& a) {
  // Under mpirun every rank runs this; rank 0 trains, the others serve its rollouts (a no-op without mpirun).
  // The command line was validated before (the same on every rank), --threads among it: no thread starts for
  // an absurd value.
  const mpi::Session mpi_session;
  // A resume without --task trains on the task its checkpoint names.
  const std::string task_name =
      a.resume && !a.has_task && FileExists(a.out + "/checkpoint.txt")
          ? WithExitCode(kExitBadInput, [&] { return SvslTrainer::CheckpointTask(a.out + "/checkpoint.txt"); })
          : a.task;
  const std::unique_ptr<Task> task = WithExitCode(kExitUsage, [&] { return MakeTask(task_name); });
  // Before any check only rank 0 makes: from here on an exception on rank 0 releases the servers (Stop()).
  TrainRollouts rollouts(*task, a.threads);
  if (mpi::Rank() > 0) {
    std::signal(SIGINT, SIG_IGN);  // a server ends when rank 0 stops it (rank 0 checkpoints on SIGINT/SIGTERM)
    std::signal(SIGTERM, SIG_IGN);
    rollouts.distributed.Serve();
    return 0;
  }
  if (mpi::Size() > 1) std::printf("rollouts: %d MPI ranks x %d threads\n", mpi::Size(), rollouts.engine->threads());
  const std::string& dir = a.out;
  const std::string ckpt = dir + "/checkpoint.txt";
  const bool resume = a.resume;
  const SampleEvaluator evaluator = MakeEvaluator(*task, &rollouts);

  // Bad input data (exit 3) first, before anything is written.
  std::unique_ptr<SvslTrainer> trainer;
  if (resume) {
    RequireInputFile("--resume: " + dir + "/checkpoint.txt", ckpt);
    trainer = WithExitCode(kExitBadInput, [&] {
      return std::make_unique<SvslTrainer>(SvslTrainer::LoadCheckpoint(
          ckpt, task_name, task->context_lower(), task->context_upper(), task->parameter_dim(), evaluator));
    });
    RequireBackendsBuilt(trainer->config());
    // The settings a resume may change (results do not depend on them; SvslRunSettings).
    WithExitCode(kExitUsage, [&] {
      if (a.has_threads) trainer->set_threads(a.threads);
      if (a.has_checkpoint_every) trainer->set_checkpoint_every(a.checkpoint_every);
    });
  } else {
    if (FileExists(ckpt))
      ThrowUsage("--out", "'" + dir + "'",
                 "already holds a run (checkpoint.txt); use --resume to continue it or choose another directory");
    SvslConfig config = SvslConfig::Preset(a.preset.empty() ? task_name : a.preset);
    SvslRunSettings run;
    run.task = task_name;
    if (!a.config.empty()) {
      RequireInputFile("--config", a.config);
      WithExitCode(kExitBadInput, [&] {
        config.ApplyText(ReadTextFile(a.config), a.config, &run);
        config.Validate();
        run.Validate();
      });
    }
    WithExitCode(kExitUsage, [&] {
      for (const auto& kv : a.sets) {
        if (SvslRunSettings::IsKey(kv.first)) run.Set(kv.first, kv.second);
        else config.Set(kv.first, kv.second);
      }
      if (a.has_seed) run.Set("seed", std::to_string(a.seed));
      if (a.has_threads) run.Set("threads", std::to_string(a.threads));
      if (a.has_checkpoint_every) run.Set("checkpoint_every", std::to_string(a.checkpoint_every));
      config.Validate();
      run.Validate();
    });
    RequireBackendsBuilt(config);
    trainer = std::make_unique<SvslTrainer>(config, task->context_lower(), task->context_upper(), task->parameter_dim(),
                                            evaluator, run);
  }
  MakeDirectories(dir);
  if (resume) {
    std::fprintf(stderr, "resuming %s at iteration %ld of %ld\n", dir.c_str(), trainer->iteration(),
                 trainer->total_iterations());
  } else {
    WriteFileAtomically(dir + "/metrics.csv", std::string(kCsvHeader) + "\n");
    WriteFileAtomically(dir + "/steps.log", "");
  }
  rollouts.SetThreads(trainer->run_settings().threads);
  WriteFileAtomically(dir + "/config.txt", trainer->config().Serialize() + trainer->run_settings().Serialize());
  double earlier_seconds = 0;  // training time of the sessions before this one (the wall clock is not in the
                               // checkpoint, which stays a function of the seed alone)
  if (resume) {
    earlier_seconds = RowSeconds(TruncateLog(dir + "/metrics.csv", trainer->iteration(), kCsvHeader));
    TruncateLog(dir + "/steps.log", trainer->iteration(), nullptr);
  }
  const std::string csv_path = dir + "/metrics.csv", steps_path = dir + "/steps.log";
  std::FILE* csv = std::fopen(csv_path.c_str(), "a");
  std::FILE* steps = std::fopen(steps_path.c_str(), "a");
  if (!csv || !steps)
    throw std::runtime_error("cannot open '" + (csv ? steps_path : csv_path) +
                             "' for appending: " + std::strerror(errno));
  trainer->set_step_log([steps, &steps_path](const std::string& line) { AppendLine(steps, steps_path, line); });

  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  std::signal(SIGPIPE, SIG_IGN);  // a closed stdout must not kill a training run
  const bool tty = isatty(fileno(stderr)) && !a.quiet;
  const long total = trainer->total_iterations();
  const long start_it = trainer->iteration();
  const int every = trainer->run_settings().checkpoint_every;
  const auto t0 = std::chrono::steady_clock::now();
  double last_print = -1;
  double run_seconds = 0;  // training time this session (wall clock without the test-set evaluations)
  // The test-set evaluation (--eval-every): its cost is kept out of the training time (summary.json
  // seconds_test_eval). Its episodes run on the training's rollout engine; their unstable count is kept apart.
  const int eval_every = a.eval_every;
  const Eigen::MatrixXd test_contexts =
      DrawTestContexts(*task, kTestContexts, kTestContextSeed + trainer->run_settings().seed);
  const BatchEvaluate test_evaluate = [&rollouts](const Eigen::MatrixXd& c, const Eigen::MatrixXd& th, TaskOutcome* o) {
    rollouts.distributed.Evaluate(c, th, o);
  };
  double test_seconds = 0;
  long test_unstable = 0, test_evaluations = 0;
  TestSetResult last_test;
  IterationMetrics m;
  while (!trainer->done()) {
    m = trainer->Step();
    TestSetResult test;
    const bool evaluate_now = eval_every > 0 && (trainer->iteration() % eval_every == 0 || trainer->done());
    if (evaluate_now) {
      const auto e0 = std::chrono::steady_clock::now();
      test = EvaluateOnTestSet(trainer->model(), *task, test_contexts, kTestDrawSeed + trainer->run_settings().seed,
                               test_evaluate);
      test_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - e0).count();
      test_unstable += test.unstable;
      ++test_evaluations;
      last_test = test;
    }
    run_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() - test_seconds;
    m.seconds = earlier_seconds + run_seconds;  // cumulative over sessions
    AppendLine(csv, csv_path, CsvRow(m, evaluate_now ? &test : nullptr));
    const long done_now = trainer->iteration() - start_it;
    const double eta = done_now > 0 ? run_seconds / done_now * (total - trainer->iteration()) : 0;
    if (tty ? run_seconds - last_print > 0.25 || trainer->done()
            : (trainer->iteration() % std::max<long>(1, total / 20) == 0)) {
      last_print = run_seconds;
      char line[256];
      std::snprintf(line, sizeof line,
                    "[%6ld/%ld] %-8s components %3d  reward %9.3f  success %5.2f  rejected %ld  ETA %s", m.iteration,
                    total, m.phase.c_str(), m.components, m.mean_reward, m.success_rate, m.rejected_total,
                    FormatSeconds(eta).c_str());
      if (tty) std::fprintf(stderr, "\r%s   ", line);
      else std::fprintf(stderr, "%s\n", line);
      std::fflush(stderr);
    }
    if ((every > 0 && trainer->iteration() % every == 0) || g_interrupted) {
      FlushLog(csv, csv_path);
      FlushLog(steps, steps_path);
      trainer->SaveCheckpoint(ckpt);
    }
    if (g_interrupted) {
      CloseLog(csv, csv_path);
      CloseLog(steps, steps_path);
      std::fprintf(stderr, "\ninterrupted at iteration %ld; checkpoint written, continue with --resume\n",
                   trainer->iteration());
      return 130;
    }
  }
  if (tty) std::fprintf(stderr, "\n");
  CloseLog(csv, csv_path);
  CloseLog(steps, steps_path);
  trainer->SaveCheckpoint(ckpt);
  trainer->model().Save(dir + "/model.txt");

  const TrainerTimings& t = trainer->timings();
  std::printf(
      "trained %d components in %ld iterations (%.1f s this session, %.1f s in all), %ld environment "
      "samples, %ld rejected steps, peak memory %.0f MB\n",
      trainer->model().size(), total, run_seconds, earlier_seconds + run_seconds, trainer->env_samples(),
      trainer->rejected_total(), PeakMemoryMb());
  if (test_evaluations > 0)
    std::printf(
        "test-set evaluation: %ld times on %d fixed contexts, %.2f s this session (beside the training "
        "time above); last: reward %.4f, success %.3f\n",
        test_evaluations, kTestContexts, test_seconds, last_test.mean_reward, last_test.success_rate);
  // Episodes a simulated task ended for an unstable simulation (punished, never a non-finite reward).
  const long unstable = static_cast<long>(rollouts.distributed.counters().unstable) - test_unstable;
  if (unstable > 0)
    std::printf("%ld episodes this session ended by an unstable simulation (punished by the task)\n", unstable);
  std::printf(
      "time this session: sampling %.2f s, evaluation %.2f s, responsibilities %.2f s, fits %.2f s, "
      "duals %.2f s, updates %.2f s, prior %.2f s\n",
      t.sampling, t.evaluation, t.responsibilities, t.fit, t.dual, t.update, t.prior);
  {
    // Deleted and pruned components: all into removed.txt, the first few on the screen.
    const std::vector<std::string> removed = trainer->deleted_log();
    std::string text;
    for (const std::string& d : removed) text += d + "\n";
    if (!removed.empty()) WriteFileAtomically(dir + "/removed.txt", text);
    for (std::size_t i = 0; i < removed.size() && i < 3; ++i) std::printf("  %s\n", removed[i].c_str());
    if (removed.size() > 3)
      std::printf("  ... %zu components removed in all (list in %s/removed.txt)\n", removed.size(), dir.c_str());
  }

  // Components whose context distribution lives outside the task's box: they cover no valid context (a new
  // component's context step can follow its random expert out of the box; bench/RESULTS.md, the SVSL planar-reacher section). Reported,
  // not removed: the prior phase already gives them almost no weight.
  int outside = 0;
  for (int o = 0; o < trainer->model().size(); ++o) {
    const Eigen::VectorXd& mu = trainer->model().context(o).mean();
    if (task->InContextBox(mu)) continue;
    ++outside;
    std::ostringstream os;
    os << "  component " << o << ": context mean (";
    for (Eigen::Index i = 0; i < mu.size(); ++i) os << (i ? ", " : "") << mu(i);
    os << ") lies outside the task's context box, pi(o) = " << trainer->model().prior().probabilities()(o);
    std::printf("%s\n", os.str().c_str());
  }

  SkillEvalOptions eo;
  eo.grid = a.eval_grid;
  eo.draws = a.eval_draws;
  eo.seed = trainer->run_settings().seed;
  eo.threads = trainer->run_settings().threads;
  const SkillEvalReport rep = EvaluateAndDraw(trainer->model(), *task, eo, dir, !a.no_pictures);
  std::printf("evaluation (grid %d x %d, %d draws per context, component means):\n%s", eo.grid, eo.grid, eo.draws,
              rep.Table().c_str());
  WriteFileAtomically(dir + "/eval.json", rep.Json() + "\n");
  if (!a.no_pictures) PlotTrainingCurve(dir + "/learning_curve", dir + "/metrics.csv", "env_samples");
  nlohmann::ordered_json eval_js = nlohmann::ordered_json::parse(rep.Json(), nullptr, false);
  if (eval_js.is_discarded()) {
    std::fprintf(stderr, "moeps: the evaluation's JSON is not valid JSON; summary.json has \"eval\": null\n");
    eval_js = nullptr;
  }
  const nlohmann::ordered_json js = {{"task", task_name},
                                     {"iterations", total},
                                     {"components", trainer->model().size()},
                                     {"env_samples", trainer->env_samples()},
                                     {"rejected_steps", trainer->rejected_total()},
                                     {"unstable_episodes_this_session", unstable},
                                     {"components_outside_box", outside},
                                     {"seconds", earlier_seconds + run_seconds},
                                     {"seconds_this_session", run_seconds},
                                     {"resumed_from", start_it},
                                     {"peak_memory_mb", PeakMemoryMb()},
                                     {"kernels", kernels::IsaName(kernels::ActiveIsa())},
                                     {"seconds_sampling", t.sampling},
                                     {"seconds_evaluation", t.evaluation},
                                     {"seconds_responsibilities", t.responsibilities},
                                     {"responsibility_densities_computed", t.densities_computed},
                                     {"responsibility_densities_requested", t.densities_requested},
                                     {"seconds_fit", t.fit},
                                     {"seconds_dual", t.dual},
                                     {"seconds_update", t.update},
                                     {"seconds_prior", t.prior},
                                     {"seconds_test_eval", test_seconds},
                                     {"test_evaluations_this_session", test_evaluations},
                                     {"eval_every", eval_every},
                                     {"eval", eval_js}};
  WriteFileAtomically(dir + "/summary.json",
                      js.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace) + "\n");
  std::printf(
      "results in %s/: model.txt, metrics.csv, steps.log, eval.json, summary.json, config.txt, "
      "checkpoint.txt, pictures (*.png, *.svg)\n",
      dir.c_str());
  return 0;
}

int CmdEval(const EvalOptions& a) {
  RequireInputFile("--model", a.model);
  const std::unique_ptr<Task> task = WithExitCode(kExitUsage, [&] { return MakeTask(a.task); });
  Mixture model;
  std::string first_line;
  {
    std::ifstream f(a.model);
    std::getline(f, first_line);
  }
  if (first_line.rfind(kSvslCheckpointMagic, 0) == 0) {
    // A run's checkpoint (after its integrity check): the model as it stands at the checkpoint's iteration. The
    // evaluator is never called: the trainer is only read.
    const SampleEvaluator unused = [](const Eigen::MatrixXd&, const Eigen::MatrixXd&, SampleEvaluation*) {
      throw std::logic_error("eval: a checkpoint's trainer must not sample");
    };
    const SvslTrainer trainer = WithExitCode(kExitBadInput, [&] {
      return SvslTrainer::LoadCheckpoint(a.model, a.task, task->context_lower(), task->context_upper(),
                                         task->parameter_dim(), unused);
    });
    model = trainer.model();
    std::printf("model of the checkpoint at iteration %ld of %ld (%d components%s)\n", trainer.iteration(),
                trainer.total_iterations(), model.size(),
                trainer.done() ? "" : "; an unfinished run: the prior pi(o) is still the uniform one of training");
  } else {
    model = WithExitCode(kExitBadInput, [&] { return Mixture::Load(a.model); });
  }
  RequireModelFitsTask(model, *task, a.model, a.task);
  if (a.exclude_last) {
    if (model.size() < 2)
      throw ExitError(kExitBadInput, "--exclude-last: the model '" + Shorten(a.model) + "' has " +
                                         std::to_string(model.size()) + " component; nothing would be left");
    model.Remove(model.size() - 1);  // the prior is renormalised over the rest
    std::printf("the newest component (%d) left out: %d components evaluated\n", model.size(), model.size());
  }
  SkillEvalOptions eo;
  eo.grid = a.grid;
  eo.draws = a.draws;
  eo.seed = static_cast<std::uint64_t>(a.seed);
  eo.threads = a.threads;
  const bool pictures = !a.out.empty();
  if (pictures) MakeDirectories(a.out);
  const SkillEvalReport rep = EvaluateAndDraw(model, *task, eo, pictures ? a.out : ".", pictures);
  std::printf("%s", rep.Table().c_str());
  if (!a.json.empty()) WriteFileAtomically(a.json, rep.Json() + "\n");
  return 0;
}

int CmdReplay(const ReplayOptions& a) {
  RequireInputFile("--model", a.model);
  const std::unique_ptr<Task> task = WithExitCode(kExitUsage, [&] { return MakeTask(a.task); });
  const auto* bp = dynamic_cast<const Beerpong*>(task.get());
  if (!bp)
    throw ExitError(kExitUsage, "--task = '" + a.task +
                                    "': replay is written for the beer-pong tasks (beerpong, "
                                    "beerpong-corrected)");
  const Mixture model = WithExitCode(kExitBadInput, [&] { return Mixture::Load(a.model); });
  RequireModelFitsTask(model, *task, a.model, a.task);
  // The context: m comma-separated numbers.
  std::vector<double> values;
  WithExitCode(kExitUsage, [&] {
    std::size_t start = 0;
    for (;;) {
      const std::size_t comma = a.context.find(',', start);
      const std::string item = a.context.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
      values.push_back(ParseDouble("--context[" + std::to_string(values.size()) + "]", item));
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
    MOEPS_REQUIRE(static_cast<int>(values.size()) == task->context_dim(), "--context", "'" + a.context + "'",
                  "must hold " + std::to_string(task->context_dim()) + " comma-separated numbers");
    return 0;
  });
  const Eigen::Vector2d c(values[0], values[1]);
  if (a.component >= model.size())
    throw ExitError(kExitUsage, "--component = " + std::to_string(a.component) + ": the model has " +
                                    std::to_string(model.size()) + " components (0.." +
                                    std::to_string(model.size() - 1) + ")");
  int o = a.component;
  Eigen::VectorXd theta;
  if (o >= 0) {
    theta = model.expert(o).gain() * c + model.expert(o).offset();
  } else {
    Rng rng(static_cast<std::uint64_t>(a.seed));
    std::vector<int> comp;
    theta = model.Act(c.transpose(), rng, true, &comp).row(0).transpose();
    o = comp[0];
  }
  MakeDirectories(a.out);
  const Beerpong::Trace tr = bp->Replay(c, theta);
  std::ostringstream csv;
  csv << "t,q1,q2,q3,q4,q5,q6,q7,ball_x,ball_y,ball_z,torque_sq\n";
  for (std::size_t k = 0; k < tr.time.size(); ++k) {
    csv << FormatDouble(tr.time[k]);
    for (int j = 0; j < 7; ++j) csv << ',' << FormatDouble(tr.q[k][j]);
    for (int j = 0; j < 3; ++j) csv << ',' << FormatDouble(tr.ball[k][j]);
    csv << ',' << FormatDouble(tr.torque_sq[k]) << '\n';
  }
  WriteFileAtomically(a.out + "/trajectory.csv", csv.str());
  nlohmann::ordered_json js;
  js["task"] = a.task;
  js["model"] = a.model;
  js["context"] = values;
  js["component"] = o;
  js["component_drawn"] = a.component < 0;
  js["theta"] = std::vector<double>(theta.data(), theta.data() + theta.size());
  js["simulated"] = !tr.time.empty();
  js["steps"] = tr.time.size();
  js["reward"] = tr.reward;
  js["success"] = tr.success;
  js["in_cup"] = tr.in_cup;
  js["touched"] = tr.touched;
  js["table_contact"] = tr.table_contact;
  js["unstable"] = tr.unstable;
  WriteFileAtomically(a.out + "/replay.json",
                      js.dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace) + "\n");
  if (!tr.time.empty()) {
    std::vector<double> z;
    for (const Eigen::Vector3d& b : tr.ball) z.push_back(b.z());
    const std::string what = "component " + std::to_string(o) + " at (" + FormatDouble(c[0]) + ", " +
                             FormatDouble(c[1]) + "): reward " + FormatDouble(tr.reward) +
                             (tr.success ? ", in the cup" : ", missed");
    PlotSeries(a.out + "/ball_height", {{o, tr.time, z}}, "ball height, " + what, "time [s]", "ball z [m]");
    std::vector<std::tuple<int, std::vector<double>, std::vector<double>>> joints;
    for (int j = 0; j < 7; ++j) {
      std::vector<double> q;
      for (const auto& qk : tr.q) q.push_back(qk[j]);
      joints.emplace_back(j, tr.time, q);
    }
    PlotSeries(a.out + "/joints", joints, "joint positions q1..q7 (one colour each), " + what, "time [s]", "q [rad]");
  }
  std::string rendered;
  if (!tr.time.empty() && render::Available()) {
    // Frames from the "side" camera: every 0.1 s for the animation (half size), six evenly spaced for the strip.
    render::Offscreen view(bp->model());
    const std::vector<Eigen::Vector3d> cup = {Beerpong::CupPosition(c)};
    std::vector<render::Image> frames, strip;
    const std::size_t n = tr.time.size(), every = 20;  // 20 steps of 5 ms
    for (std::size_t k = 0; k < n; k += every)
      frames.push_back(render::Downscale2(view.Render(bp->StateQpos(tr.q[k], tr.ball[k]), cup, "side")));
    for (int i = 0; i < 6; ++i) {
      const std::size_t k = (n - 1) * static_cast<std::size_t>(i) / 5;
      strip.push_back(render::Downscale2(view.Render(bp->StateQpos(tr.q[k], tr.ball[k]), cup, "side")));
    }
    WriteFileAtomically(a.out + "/throw.gif", render::EncodeGif(frames, 10));
    WriteFileAtomically(a.out + "/throw_strip.png", render::EncodePng(render::Strip(strip)));
    rendered = ", throw.gif, throw_strip.png";
  }
  std::printf("component %d at context (%s, %s): %s, reward %s, %s\n", o, FormatDouble(c[0]).c_str(),
              FormatDouble(c[1]).c_str(), tr.time.empty() ? "not simulated (rejected before simulation)" : "simulated",
              FormatDouble(tr.reward).c_str(), tr.success ? "ball in the cup" : "no success");
  std::printf("results in %s/: trajectory.csv, replay.json%s%s\n", a.out.c_str(),
              tr.time.empty() ? "" : ", ball_height.png, joints.png (and .svg)", rendered.c_str());
  return 0;
}

}  // namespace moeps::cli
