// `moeps train` and `moeps eval`: wiring of a task, a config and the SVSL trainer; pictures through gnuplot.
#include "train.h"

#include <sys/resource.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>

#include "cli.h"
#include "moeps/models/text_io.h"
#include "moeps/objectives/svsl/trainer.h"
#include "moeps/rollouts/mpi_rollouts.h"
#include "moeps/rollouts/planar_reacher.h"
#include "moeps/rollouts/rollout_engine.h"
#include "moeps/rollouts/skill_eval.h"
#include "moeps/rollouts/task.h"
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
    out->success.resize(o.reward.size());
    for (Eigen::Index i = 0; i < o.reward.size(); ++i)
      out->success(i) = !o.collision(i) && o.distance(i) <= task.success_distance();
  };
}

const char* kCsvHeader =
    "iteration,phase,components,trained,mean_reward,success_rate,mean_kl,mean_eta,expert_entropy,context_entropy,"
    "rejected_total,env_samples,seconds";

std::string CsvRow(const IterationMetrics& m) {
  char buf[512];
  std::snprintf(buf, sizeof buf, "%ld,%s,%d,%d,%.10g,%.6g,%.6g,%.6g,%.8g,%.8g,%ld,%ld,%.4f", m.iteration,
                m.phase.c_str(), m.components, m.trained, m.mean_reward, m.success_rate, m.mean_kl, m.mean_eta,
                m.expert_entropy, m.context_entropy, m.rejected_total, m.env_samples, m.seconds);
  return buf;
}

// Keeps the header and the lines whose first field (an iteration number) is <= last; rewrites atomically.
// Returns the last line kept after the header ("" if none).
std::string TruncateLog(const std::string& path, long last, bool has_header) {
  if (!FileExists(path)) return "";
  std::istringstream in(ReadTextFile(path));
  std::string line, out, kept;
  bool first = true;
  while (std::getline(in, line)) {
    if (first && has_header) {
      out += line + "\n";
      first = false;
      continue;
    }
    first = false;
    if (std::strtol(line.c_str(), nullptr, 10) <= last) {
      out += line + "\n";
      kept = line;
    }
  }
  WriteTextAtomically(path, out);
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

std::string FormatSeconds(double s) {
  char buf[64];
  if (s < 120)
    std::snprintf(buf, sizeof buf, "%.0f s", s);
  else if (s < 7200)
    std::snprintf(buf, sizeof buf, "%.1f min", s / 60);
  else
    std::snprintf(buf, sizeof buf, "%.1f h", s / 3600);
  return buf;
}

}  // namespace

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
                       "success rate within " + std::to_string(task.success_distance()).substr(0, 4) +
                           " (no collision), per context");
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

int CmdTrain(const std::vector<std::string>& raw) {
  // Under mpirun every rank runs this; rank 0 trains, the others serve its rollouts (a no-op without mpirun).
  const mpi::Session mpi_session;
  std::vector<std::string> args, sets;
  for (std::size_t i = 0; i < raw.size(); ++i) {
    if (raw[i] == "--set") {
      if (i + 1 >= raw.size()) ThrowInvalid("--set", "(missing)", "needs key=value");
      sets.push_back(raw[++i]);
    } else {
      args.push_back(raw[i]);
    }
  }
  Args a(args, {"task", "out", "config", "seed", "threads", "checkpoint-every"}, {"resume", "quiet", "no-pictures"});
  // A resume without --task trains on the task its checkpoint names.
  const std::string resume_ckpt = a.Get("out", "") + "/checkpoint.txt";
  const std::string task_name = a.Has("task") || !a.Has("resume") || !a.Has("out") || !FileExists(resume_ckpt)
                                    ? a.Get("task", "planar-reacher")
                                    : SvslTrainer::CheckpointTask(resume_ckpt);
  const std::unique_ptr<Task> task = MakeTask(task_name);
  // Before any check only rank 0 makes: from here on an exception on rank 0 releases the servers (Stop()).
  TrainRollouts rollouts(*task, static_cast<int>(a.GetInt("threads", 1)));
  if (mpi::Rank() > 0) {
    std::signal(SIGINT, SIG_IGN);  // a server ends when rank 0 stops it (rank 0 checkpoints on SIGINT/SIGTERM)
    std::signal(SIGTERM, SIG_IGN);
    rollouts.distributed.Serve();
    return 0;
  }
  if (mpi::Size() > 1)
    std::printf("rollouts: %d MPI ranks x %d threads\n", mpi::Size(), rollouts.engine->threads());
  MOEPS_REQUIRE(a.Has("out"), "--out", "(missing)", "train needs an output directory");
  const std::string dir = a.Get("out", "");
  MakeDirectories(dir);
  const std::string ckpt = dir + "/checkpoint.txt";
  const bool resume = a.Has("resume");
  const SampleEvaluator evaluator = MakeEvaluator(*task, &rollouts);

  std::unique_ptr<SvslTrainer> trainer;
  if (resume) {
    MOEPS_REQUIRE(FileExists(ckpt), "--resume", dir, "no checkpoint.txt in this directory to resume from");
    trainer = std::make_unique<SvslTrainer>(SvslTrainer::LoadCheckpoint(
        ckpt, task_name, task->context_lower(), task->context_upper(), task->parameter_dim(), evaluator));
    // What a resume does with each setting (SvslRunSettings): a changed config key or seed is refused naming
    // the key; --threads and --checkpoint-every may change (results do not depend on them).
    if (a.Has("config") || !sets.empty() || a.Has("seed")) {
      SvslConfig want = trainer->config();  // the keys the user gives must match the checkpoint's
      SvslRunSettings want_run = trainer->run_settings();
      if (a.Has("config")) want.ApplyText(ReadTextFile(a.Get("config", "")), a.Get("config", ""), &want_run);
      for (const std::string& s : sets) {
        const auto eq = s.find('=');
        MOEPS_REQUIRE(eq != std::string::npos, "--set", s, "must be key=value");
        if (SvslRunSettings::IsKey(s.substr(0, eq)))
          want_run.Set(s.substr(0, eq), s.substr(eq + 1));
        else
          want.Set(s.substr(0, eq), s.substr(eq + 1));
      }
      if (a.Has("seed")) want_run.Set("seed", a.Get("seed", "0"));
      for (const std::string& k : want.DifferingKeys(trainer->config()))
        ThrowInvalid(k, want.Get(k), "differs from the checkpoint's " + trainer->config().Get(k) +
                                         ": a resumed run keeps its config");
      MOEPS_REQUIRE(want_run.seed == trainer->run_settings().seed, "seed", want_run.seed,
                    "differs from the checkpoint's " + std::to_string(trainer->run_settings().seed) +
                        ": a resumed run keeps its seed");
    }
    if (a.Has("threads")) trainer->set_threads(static_cast<int>(a.GetInt("threads", 1)));
    if (a.Has("checkpoint-every"))
      trainer->set_checkpoint_every(static_cast<int>(a.GetInt("checkpoint-every", 0)));
    std::printf("resuming %s at iteration %ld of %ld\n", dir.c_str(), trainer->iteration(),
                trainer->total_iterations());
  } else {
    MOEPS_REQUIRE(!FileExists(ckpt), "--out", dir,
                  "already holds a run (checkpoint.txt); use --resume to continue it or choose another directory");
    SvslConfig config = SvslConfig::Preset(task_name);
    SvslRunSettings run;
    run.task = task_name;
    if (a.Has("config")) config.ApplyText(ReadTextFile(a.Get("config", "")), a.Get("config", ""), &run);
    for (const std::string& s : sets) {
      const auto eq = s.find('=');
      MOEPS_REQUIRE(eq != std::string::npos, "--set", s, "must be key=value");
      if (SvslRunSettings::IsKey(s.substr(0, eq)))
        run.Set(s.substr(0, eq), s.substr(eq + 1));
      else
        config.Set(s.substr(0, eq), s.substr(eq + 1));
    }
    if (a.Has("seed")) run.Set("seed", a.Get("seed", "0"));
    if (a.Has("threads")) run.Set("threads", a.Get("threads", "1"));
    if (a.Has("checkpoint-every")) run.Set("checkpoint_every", a.Get("checkpoint-every", "0"));
    config.Validate();
    run.Validate();
    trainer = std::make_unique<SvslTrainer>(config, task->context_lower(), task->context_upper(),
                                            task->parameter_dim(), evaluator, run);
    WriteTextAtomically(dir + "/metrics.csv", std::string(kCsvHeader) + "\n");
    WriteTextAtomically(dir + "/steps.log", "");
  }
  rollouts.SetThreads(trainer->run_settings().threads);
  WriteTextAtomically(dir + "/config.txt", trainer->config().Serialize() + trainer->run_settings().Serialize());
  double earlier_seconds = 0;  // training time of the sessions before this one (the wall clock is not in the
                                // checkpoint, which stays a function of the seed alone)
  if (resume) {
    earlier_seconds = RowSeconds(TruncateLog(dir + "/metrics.csv", trainer->iteration(), true));
    TruncateLog(dir + "/steps.log", trainer->iteration(), false);
  }
  std::FILE* csv = std::fopen((dir + "/metrics.csv").c_str(), "a");
  std::FILE* steps = std::fopen((dir + "/steps.log").c_str(), "a");
  if (!csv || !steps) throw std::runtime_error("cannot open metrics.csv / steps.log in " + dir);
  trainer->set_step_log([steps](const std::string& line) {
    std::fputs(line.c_str(), steps);
    std::fputc('\n', steps);
  });

  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  std::signal(SIGPIPE, SIG_IGN);  // a closed stdout must not kill a training run
  const bool tty = isatty(fileno(stderr)) && !a.Has("quiet");
  const long total = trainer->total_iterations();
  const long start_it = trainer->iteration();
  const int every = trainer->run_settings().checkpoint_every;
  const auto t0 = std::chrono::steady_clock::now();
  double last_print = -1;
  double run_seconds = 0;
  IterationMetrics m;
  while (!trainer->done()) {
    m = trainer->Step();
    run_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    m.seconds = earlier_seconds + run_seconds;  // cumulative over sessions
    std::fputs((CsvRow(m) + "\n").c_str(), csv);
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
      if (tty)
        std::fprintf(stderr, "\r%s   ", line);
      else
        std::printf("%s\n", line);
      std::fflush(tty ? stderr : stdout);
    }
    if ((every > 0 && trainer->iteration() % every == 0) || g_interrupted) {
      std::fflush(csv);
      std::fflush(steps);
      trainer->SaveCheckpoint(ckpt);
    }
    if (g_interrupted) {
      std::fclose(csv);
      std::fclose(steps);
      std::fprintf(stderr, "\ninterrupted at iteration %ld; checkpoint written, continue with --resume\n",
                   trainer->iteration());
      return 130;
    }
  }
  if (tty) std::fprintf(stderr, "\n");
  std::fclose(csv);
  std::fclose(steps);
  trainer->SaveCheckpoint(ckpt);
  trainer->model().Save(dir + "/model.txt");

  const TrainerTimings& t = trainer->timings();
  std::printf("trained %d components in %ld iterations (%.1f s this session, %.1f s in all), %ld environment "
              "samples, %ld rejected steps, peak memory %.0f MB\n",
              trainer->model().size(), total, run_seconds, earlier_seconds + run_seconds, trainer->env_samples(),
              trainer->rejected_total(), PeakMemoryMb());
  std::printf("time this session: sampling %.2f s, evaluation %.2f s, responsibilities %.2f s, fits %.2f s, "
              "duals %.2f s, updates %.2f s, prior %.2f s\n",
              t.sampling, t.evaluation, t.responsibilities, t.fit, t.dual, t.update, t.prior);
  {
    // Deleted and pruned components: all into removed.txt, the first few on the screen.
    const std::vector<std::string> removed = trainer->deleted_log();
    std::string text;
    for (const std::string& d : removed) text += d + "\n";
    if (!removed.empty()) WriteTextAtomically(dir + "/removed.txt", text);
    for (std::size_t i = 0; i < removed.size() && i < 3; ++i) std::printf("  %s\n", removed[i].c_str());
    if (removed.size() > 3) std::printf("  ... %zu components removed in all (list in %s/removed.txt)\n", removed.size(), dir.c_str());
  }

  // Components whose context distribution lives outside the task's box: they cover no valid context (a new
  // component's context step can follow its random expert out of the box; bench/RESULTS.md, issue 3). Reported,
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
  eo.seed = trainer->run_settings().seed;
  eo.threads = trainer->run_settings().threads;
  const SkillEvalReport rep = EvaluateAndDraw(trainer->model(), *task, eo, dir, !a.Has("no-pictures"));
  std::printf("evaluation (grid %d x %d, %d draws per context, component means):\n%s", eo.grid, eo.grid, eo.draws,
              rep.Table().c_str());
  WriteTextAtomically(dir + "/eval.json", rep.Json() + "\n");
  if (!a.Has("no-pictures"))
    PlotLearningCurve(dir + "/learning_curve", dir + "/metrics.csv", "env_samples", {"mean_reward", "success_rate"});
  std::ostringstream js;
  js.precision(10);
  js << "{\"task\": " << JsonString(task_name) << ", \"iterations\": " << total
     << ", \"components\": " << trainer->model().size() << ", \"env_samples\": " << trainer->env_samples()
     << ", \"rejected_steps\": " << trainer->rejected_total() << ", \"components_outside_box\": " << outside
     << ", \"seconds\": " << earlier_seconds + run_seconds << ", \"seconds_this_session\": " << run_seconds
     << ", \"resumed_from\": " << start_it << ", \"peak_memory_mb\": " << PeakMemoryMb()
     << ", \"seconds_sampling\": " << t.sampling << ", \"seconds_evaluation\": " << t.evaluation
     << ", \"seconds_responsibilities\": " << t.responsibilities << ", \"seconds_fit\": " << t.fit
     << ", \"seconds_dual\": " << t.dual << ", \"seconds_update\": " << t.update << ", \"seconds_prior\": " << t.prior
     << ", \"eval\": " << rep.Json() << "}\n";
  WriteTextAtomically(dir + "/summary.json", js.str());
  std::printf("results in %s/: model.txt, metrics.csv, steps.log, eval.json, summary.json, config.txt, "
              "checkpoint.txt, pictures (*.png, *.svg)\n",
              dir.c_str());
  return 0;
}

int CmdEval(const std::vector<std::string>& args) {
  Args a(args, {"model", "task", "grid", "draws", "json", "seed", "out", "threads"});
  MOEPS_REQUIRE(a.Has("model"), "--model", "(missing)", "eval needs a model file");
  const Mixture model = Mixture::Load(a.Get("model", ""));
  const std::unique_ptr<Task> task = MakeTask(a.Get("task", "planar-reacher"));
  SkillEvalOptions eo;
  eo.grid = static_cast<int>(a.GetInt("grid", 30));
  eo.draws = static_cast<int>(a.GetInt("draws", 100));
  eo.seed = static_cast<std::uint64_t>(a.GetInt("seed", 0));
  eo.threads = static_cast<int>(a.GetInt("threads", 1));
  const bool pictures = a.Has("out");
  if (pictures) MakeDirectories(a.Get("out", ""));
  const SkillEvalReport rep = EvaluateAndDraw(model, *task, eo, a.Get("out", "."), pictures);
  std::printf("%s", rep.Table().c_str());
  if (a.Has("json")) WriteTextAtomically(a.Get("json", ""), rep.Json() + "\n");
  return 0;
}

}  // namespace moeps::cli
