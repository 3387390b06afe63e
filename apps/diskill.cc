// `moeps train --method diskill|bbrl`, `moeps eval` of Di-SkilL models, `moeps report` (diskill.h).
#include "diskill.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>
#include <tuple>

#include <unistd.h>

#include <nlohmann/json.hpp>

#include "curves.h"
#include "hireps.h"
#include "ladips.h"
#include "moeps/common/check.h"
#include "moeps/common/files.h"
#include "moeps/common/numbers.h"
#include "moeps/models/linalg.h"
#include "moeps/models/random.h"
#include "moeps/objectives/diskill/trainer.h"
#include "moeps/rollouts/mpi_rollouts.h"
#include "plots.h"
#include "run_util.h"

namespace moeps::cli {

namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

bool FirstLineStartsWith(const std::string& path, const std::string& prefix) {
  std::ifstream in(path);
  std::string first;
  return in && std::getline(in, first) && first.rfind(prefix, 0) == 0;
}

const char* kDiskillCsvHeader =
    "iteration,env_samples,mean_reward,success_rate,test_reward,test_success,expert_entropy,expert_kl_mean_max,"
    "expert_kl_cov,context_entropy,projection_fallbacks,rejected_steps,seconds_sampling,seconds_episodes,"
    "seconds_experts,seconds_critics,seconds_contexts,seconds_evaluation,seconds";

// The final evaluation's contexts and the usage statistics' contexts, and the stream of both (the run's seed
// plus this constant, apart from every training stream).
constexpr int kFinalContexts = 1000;
constexpr int kUsageContexts = 100000;
constexpr std::uint64_t kFinalEvalSeed = 0xd15c111e7a1ULL;

std::string Num(double v) {
  if (!std::isfinite(v)) return "";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

std::string CsvRow(const DiskillIterationSummary& s, long env_samples, double seconds) {
  double h = 0, klm = 0, klc = 0, hc = 0;
  long fallbacks = s.projection_fallbacks;
  for (const ExpertUpdateSummary& e : s.experts) {
    h += e.entropy_after;
    klm = std::max(klm, e.mean_kl_max);
    klc = std::max(klc, e.cov_kl_written);
  }
  if (!s.experts.empty()) h /= static_cast<double>(s.experts.size());
  for (const ContextUpdateSummary& c : s.contexts) hc += c.entropy_after;
  if (!s.contexts.empty()) hc /= static_cast<double>(s.contexts.size());
  std::ostringstream os;
  os << s.iteration << ',' << env_samples << ',' << Num(s.mean_reward) << ',' << Num(s.success) << ','
     << Num(s.test_reward) << ',' << Num(s.test_success) << ',' << Num(h) << ',' << Num(klm) << ',' << Num(klc) << ','
     << (s.contexts.empty() ? "" : Num(hc)) << ',' << fallbacks << ',' << s.rejected_steps << ','
     << Num(s.seconds_sampling) << ',' << Num(s.seconds_episodes) << ',' << Num(s.seconds_experts) << ','
     << Num(s.seconds_critics) << ',' << Num(s.seconds_contexts) << ',' << Num(s.seconds_evaluation) << ','
     << Num(seconds);
  return os.str();
}

// steps.log: one line per expert and iteration (no timings, so that the file is a function of the seed).
std::string StepLines(const DiskillIterationSummary& s) {
  std::ostringstream os;
  for (std::size_t o = 0; o < s.experts.size(); ++o) {
    const ExpertUpdateSummary& e = s.experts[o];
    char buf[512];
    std::snprintf(buf, sizeof buf,
                  "%ld expert %zu: %d epochs, loss %.6g -> %.6g, H %.6g -> %.6g, KL_mu max %.4g, KL_Sigma %.4g "
                  "(written %.4g), %ld of %ld covariance projections active, %ld fallbacks%s%s",
                  s.iteration, o, e.epochs, e.loss_first, e.loss_last, e.entropy_before, e.entropy_after, e.mean_kl_max,
                  e.cov_kl, e.cov_kl_written, e.projection.covariance_active, e.projection.covariance_calls,
                  e.projection.fallbacks, e.rejected_step ? ", REJECTED: " : "",
                  e.rejected_step ? e.message.c_str() : "");
    os << buf;
    if (o < s.critics.size())
      os << "; critic loss " << Num(s.critics[o].loss_first) << " -> " << Num(s.critics[o].loss_last)
         << (s.critics[o].rejected_step ? " REJECTED" : "");
    if (o < s.contexts.size()) {
      const ContextUpdateSummary& c = s.contexts[o];
      os << "; context loss " << Num(c.loss_first) << " -> " << Num(c.loss_last) << ", H_B " << Num(c.entropy_before)
         << " -> " << Num(c.entropy_after) << ", clipped " << Num(c.clipped_fraction_last)
         << (c.rejected_step ? ", REJECTED: " + c.message : "");
    }
    if (o + 1 < s.experts.size()) os << '\n';
  }
  return os.str();
}

EpisodeEvaluator MakeEpisodeEvaluator(const Task& task, TrainRollouts* rollouts) {
  return [&task, rollouts](const Eigen::MatrixXd& c, const Eigen::MatrixXd& th, EpisodeResults* out) {
    TaskOutcome o;
    rollouts->distributed.Evaluate(c, th, &o);
    out->reward = o.reward;
    out->success = task.Success(o);
    out->simulated = o.simulated;
  };
}

ContextSampler MakeSampler(const Task& task) {
  return [&task](int n, Rng& rng) { return SampleTaskContexts(task, n, rng); };
}

// The method a config trains: "bbrl" without a curriculum, else "diskill".
std::string MethodOf(const DiskillConfig& c) { return c.curriculum ? "diskill" : "bbrl"; }

void DrawExperts(const std::string& prefix, const DiskillEvaluation& ev, const Task& task, int experts) {
  if (task.context_dim() != 2) return;
  std::vector<std::pair<int, Eigen::Matrix2Xd>> groups;
  for (int o = 0; o < experts; ++o) {
    std::vector<int> rows;
    for (std::size_t i = 0; i < ev.drawn_expert.size(); ++i)
      if (ev.drawn_expert[i] == o) rows.push_back(static_cast<int>(i));
    if (rows.empty()) continue;
    Eigen::Matrix2Xd pts(2, static_cast<Eigen::Index>(rows.size()));
    for (std::size_t j = 0; j < rows.size(); ++j)
      pts.col(static_cast<Eigen::Index>(j)) = ev.test_contexts.row(rows[j]).transpose();
    groups.emplace_back(o, pts);
  }
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> boxes = {
      {task.context_lower().head<2>(), task.context_upper().head<2>()}};
  PlotScatter(prefix, groups, {}, boxes, "test contexts coloured by the expert drawn from pi(o|c)", "context 1",
              "context 2");
}

}  // namespace

bool IsDeepMixtureFile(const std::string& path) { return FirstLineStartsWith(path, "moeps-deep-mixture "); }
bool IsDiskillCheckpointFile(const std::string& path) { return DiskillTrainer::IsCheckpointFile(path); }

// ------------------------------------------------------------------------------------------- evaluation
DiskillEvaluation EvaluateDiskill(DeepMixture& model, const Task& task, int contexts, int usage_contexts,
                                  std::uint64_t seed, const DiskillBatchEvaluate& evaluate) {
  MOEPS_REQUIRE(contexts >= 1, "contexts", contexts, "must be >= 1");
  MOEPS_REQUIRE(usage_contexts >= 1, "usage_contexts", usage_contexts, "must be >= 1");
  MOEPS_REQUIRE(model.context_dim() == task.context_dim() && model.parameter_dim() == task.parameter_dim(), "model",
                std::to_string(model.context_dim()) + " x " + std::to_string(model.parameter_dim()),
                "does not fit the task '" + task.name() + "' (" + std::to_string(task.context_dim()) + " x " +
                    std::to_string(task.parameter_dim()) + ")");
  DiskillEvaluation ev;
  const int k = model.size();
  Rng rng(seed);
  ev.contexts = contexts;
  ev.usage_contexts = usage_contexts;
  ev.test_contexts = SampleTaskContexts(task, contexts, rng);
  const Eigen::MatrixXd theta = model.Act(ev.test_contexts, rng, /*use_mean=*/true, &ev.drawn_expert);
  TaskOutcome out;
  if (evaluate) evaluate(ev.test_contexts, theta, &out);
  else task.Evaluate(ev.test_contexts, theta, &out);
  const Eigen::VectorXi ok = task.Success(out);
  ev.returns = out.reward;
  ev.mean_return = out.reward.mean();
  ev.success_rate = ok.cast<double>().mean();
  for (Eigen::Index i = 0; i < out.unstable.size(); ++i) ev.unstable += out.unstable(i) != 0;
  for (Eigen::Index i = 0; i < out.simulated.size(); ++i) ev.not_simulated += out.simulated(i) == 0;
  ev.drawn = Eigen::VectorXi::Zero(k);
  for (int o : ev.drawn_expert) ++ev.drawn(o);
  // Usage on a large batch of its own, normalised over it (the paper's pi(o) ~ (1/N) sum_i pi(o|c_i)).
  const Eigen::MatrixXd cu = SampleTaskContexts(task, usage_contexts, rng);
  const Eigen::MatrixXd gating = model.LogGating(cu).array().exp().matrix();
  ev.usage = gating.colwise().mean().transpose();
  long two = 0, active = 0;
  for (Eigen::Index i = 0; i < gating.rows(); ++i) {
    const long a = (gating.row(i).array() > 0.05).count();
    active += a;
    two += a >= 2;
  }
  ev.two_experts_share = static_cast<double>(two) / static_cast<double>(usage_contexts);
  ev.mean_active_experts = static_cast<double>(active) / static_cast<double>(usage_contexts);
  return ev;
}

std::string DiskillEvaluation::Table() const {
  std::ostringstream os;
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "  test contexts %d: mean return %.4f, success rate %.4f (not simulated %ld, unstable %ld)\n", contexts,
                mean_return, success_rate, not_simulated, unstable);
  os << buf;
  std::snprintf(buf, sizeof buf,
                "  expert usage over %d contexts: %.4f of them with >= 2 experts above 5 %% gating, %.3f experts "
                "above 5 %% per context\n",
                usage_contexts, two_experts_share, mean_active_experts);
  os << buf << "  expert  pi(o)    drawn on the test contexts\n";
  for (Eigen::Index o = 0; o < usage.size(); ++o) {
    std::snprintf(buf, sizeof buf, "  %6ld  %.4f  %d\n", static_cast<long>(o), usage(o), drawn(o));
    os << buf;
  }
  return os.str();
}

std::string DiskillEvaluation::Json() const {
  nlohmann::ordered_json j;
  j["protocol"] = "Di-SkilL: contexts from p(c), o ~ pi(o|c) normalised over them, the expert's mean executed";
  j["contexts"] = contexts;
  j["mean_return"] = mean_return;
  j["success_rate"] = success_rate;
  j["not_simulated"] = not_simulated;
  j["unstable"] = unstable;
  j["usage_contexts"] = usage_contexts;
  j["share_with_two_experts_above_5pct"] = two_experts_share;
  j["experts_above_5pct_per_context"] = mean_active_experts;
  j["usage"] = std::vector<double>(usage.data(), usage.data() + usage.size());
  j["drawn"] = std::vector<int>(drawn.data(), drawn.data() + drawn.size());
  return j.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
}

// ------------------------------------------------------------------------------------------- training
int CmdTrainDiskill(const TrainOptions& a) {
  const mpi::Session mpi_session;
  const std::string& dir = a.out;
  const std::string ckpt = dir + "/checkpoint.txt";
  const bool resume = a.resume;
  DiskillConfig config;
  if (resume) {
    config = WithExitCode(kExitBadInput, [&] { return DiskillTrainer::CheckpointConfig(ckpt); });
    if (a.has_task && a.task != config.task)
      ThrowUsage("--task", "'" + a.task + "'", "the run in '" + dir + "' trains '" + config.task + "'");
    if (a.has_method && a.method != MethodOf(config))
      ThrowUsage("--method", "'" + a.method + "'", "the run in '" + dir + "' trains with " + MethodOf(config));
    if (!a.sets.empty())
      ThrowUsage("--resume with --set", "'" + a.sets.front().first + "=" + a.sets.front().second + "'",
                 "a resumed " + MethodOf(config) + " run takes its whole config from the checkpoint");
  }
  // The task: the checkpoint's on a resume; else --task, or the config file's `task` when --task is not given
  // (a config.txt copied from a run names its task); two different ones are an error. (--set task is refused
  // while the options are parsed.)
  std::string config_text;  // the --config file, read once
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
  const bool bbrl = (resume ? MethodOf(config) : a.method) == "bbrl";
  if (!resume) {
    if (FileExists(ckpt))
      ThrowUsage("--out", "'" + dir + "'",
                 "already holds a run (checkpoint.txt); use --resume to continue it or choose another directory");
    config = WithExitCode(kExitUsage, [&] {
      return DiskillConfig::Preset(a.preset.empty() ? DiskillConfig::PresetFor(task_name, bbrl) : a.preset);
    });
    if (!a.config.empty()) {
      WithExitCode(kExitBadInput, [&] {
        config.ApplyText(config_text, a.config);
        return 0;
      });
    }
    WithExitCode(kExitUsage, [&] {
      for (const auto& kv : a.sets) config.Set(kv.first, kv.second);
      if (a.has_seed) config.seed = static_cast<std::uint64_t>(a.seed);
      if (a.has_eval_every) config.eval_every = a.eval_every;
      return 0;
    });
    config.task = task_name;
    if (config.curriculum == bbrl)
      ThrowUsage("--method", bbrl ? "'bbrl'" : "'diskill'",
                 std::string("the config has curriculum = ") + (config.curriculum ? "true" : "false") +
                     (bbrl ? " (BBRL has none)" : " (Di-SkilL needs one; curriculum = false is --method bbrl)"));
    std::string why;
    if (!config.IsValid(&why)) throw ExitError(kExitUsage, "config: " + why);
  }
  RequireSolverBuilt("solver", ToString(config.solver.backend));
  const ContextSampler sampler = MakeSampler(*task);
  const EpisodeEvaluator evaluator = MakeEpisodeEvaluator(*task, &rollouts);
  std::unique_ptr<DiskillTrainer> trainer = WithExitCode(kExitBadInput, [&] {
    return resume ? std::make_unique<DiskillTrainer>(DiskillTrainer::LoadCheckpoint(
                        ckpt, config, task->context_dim(), task->parameter_dim(), sampler, evaluator))
                  : std::make_unique<DiskillTrainer>(config, task->context_dim(), task->parameter_dim(), sampler,
                                                     evaluator);
  });
  const std::string method = MethodOf(config);
  trainer->set_threads(a.threads);  // the learning's threads; the results do not depend on them
  // The one config value a resume may change (the evaluation draws from its own stream, not the training's).
  if (resume && a.has_eval_every) trainer->set_eval_every(a.eval_every);
  MakeDirectories(dir);
  if (resume) {
    std::fprintf(stderr, "resuming %s (%s on %s) at iteration %ld of %ld\n", dir.c_str(), method.c_str(),
                 task_name.c_str(), trainer->iteration(), config.iterations);
  } else {
    WriteFileAtomically(dir + "/config.txt", config.ConfigText());
  }
  const RunLogs logs = OpenRunLogs(dir, resume, trainer->iteration(), kDiskillCsvHeader);
  const double earlier_seconds = logs.earlier_seconds;
  const std::string &csv_path = logs.csv_path, &steps_path = logs.steps_path;
  std::FILE* const csv = logs.csv;
  std::FILE* const steps = logs.steps;
  InstallStopSignals();
  const bool tty = isatty(fileno(stderr)) && !a.quiet;
  const long total = config.iterations, start_it = trainer->iteration();
  const int every = a.has_checkpoint_every ? a.checkpoint_every : 50;
  const auto t0 = Clock::now();
  double run_seconds = 0, last_print = -1, test_seconds = 0;
  double last_test_reward = std::nan(""), last_test_success = std::nan("");
  long fallbacks = 0, rejected = 0;
  std::printf("%s on %s: %d expert(s), %d samples each per iteration, %ld iterations, seed %llu\n",
              method == "bbrl" ? "BBRL" : "Di-SkilL", task_name.c_str(), config.components, config.samples_per_expert,
              total, static_cast<unsigned long long>(config.seed));
  std::fflush(stdout);
  while (!trainer->Done()) {
    const DiskillIterationSummary s = trainer->Step();
    test_seconds += s.seconds_evaluation;
    run_seconds = Since(t0) - test_seconds;
    fallbacks += s.projection_fallbacks;
    rejected += s.rejected_steps;
    if (std::isfinite(s.test_reward)) {
      last_test_reward = s.test_reward;
      last_test_success = s.test_success;
    }
    AppendLine(csv, csv_path, CsvRow(s, trainer->env_samples(), earlier_seconds + run_seconds));
    AppendLine(steps, steps_path, StepLines(s));
    const long done_now = trainer->iteration() - start_it;
    const double eta = done_now > 0 ? run_seconds / done_now * (total - trainer->iteration()) : 0;
    if (tty ? run_seconds - last_print > 0.25 || trainer->Done()
            : trainer->iteration() % std::max<long>(1, total / 20) == 0) {
      last_print = run_seconds;
      char line[256];
      std::snprintf(line, sizeof line,
                    "[%6ld/%ld] reward %10.3f  success %5.2f  test: reward %10.3f success %5.2f  fallbacks %ld  "
                    "rejected %ld  ETA %s",
                    trainer->iteration(), total, s.mean_reward, s.success, last_test_reward, last_test_success,
                    fallbacks, rejected, FormatSeconds(eta).c_str());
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
      "trained %ld iterations (%.1f s this session, %.1f s in all, periodic evaluations %.1f s beside it), %ld "
      "environment samples, %ld projection fallbacks and %ld rejected steps this session, peak memory %.0f MB\n",
      total, run_seconds, earlier_seconds + run_seconds, test_seconds, trainer->env_samples(), fallbacks, rejected,
      PeakMemoryMb());
  DeepMixture model = trainer->model();
  const DiskillBatchEvaluate evaluate = [&rollouts](const Eigen::MatrixXd& c, const Eigen::MatrixXd& th,
                                                    TaskOutcome* o) { rollouts.distributed.Evaluate(c, th, o); };
  const DiskillEvaluation ev =
      EvaluateDiskill(model, *task, kFinalContexts, kUsageContexts, kFinalEvalSeed + config.seed, evaluate);
  std::printf("evaluation (the paper's protocol):\n%s", ev.Table().c_str());
  WriteFileAtomically(dir + "/eval.json", ev.Json() + "\n");
  if (!a.no_pictures) {
    PlotTrainingCurve(dir + "/learning_curve", csv_path, "env_samples");
    DrawExperts(dir + "/experts", ev, *task, model.size());
  }
  nlohmann::ordered_json js = {{"method", method},
                               {"task", task_name},
                               {"iterations", total},
                               {"experts", config.components},
                               {"env_samples", trainer->env_samples()},
                               {"seconds", earlier_seconds + run_seconds},
                               {"seconds_this_session", run_seconds},
                               {"seconds_periodic_evaluation", test_seconds},
                               {"resumed_from", start_it},
                               {"projection_fallbacks_this_session", fallbacks},
                               {"rejected_steps_this_session", rejected},
                               {"peak_memory_mb", PeakMemoryMb()}};
  js["eval"] = nlohmann::ordered_json::parse(ev.Json(), nullptr, false);
  WriteFileAtomically(dir + "/summary.json",
                      js.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace) + "\n");
  std::printf(
      "results in %s/: model.txt, metrics.csv, steps.log, eval.json, summary.json, config.txt, checkpoint.txt, "
      "pictures (*.png, *.svg)\n",
      dir.c_str());
  return kExitOk;
}

// ------------------------------------------------------------------------------------------- moeps eval
int CmdEvalDiskill(const EvalOptions& a) {
  RequireInputFile("--model", a.model);
  const std::unique_ptr<Task> task = WithExitCode(kExitUsage, [&] { return MakeTask(a.task); });
  DeepMixture model;
  if (IsDiskillCheckpointFile(a.model)) {
    const DiskillConfig config = WithExitCode(kExitBadInput, [&] { return DiskillTrainer::CheckpointConfig(a.model); });
    if (config.task != a.task)
      throw ExitError(kExitBadInput, "--model = '" + a.model + "': a checkpoint of a run on '" + config.task +
                                         "', not --task = '" + a.task + "'");
    const EpisodeEvaluator none = [](const Eigen::MatrixXd&, const Eigen::MatrixXd&, EpisodeResults*) {};
    model = WithExitCode(kExitBadInput, [&] {
      return DiskillTrainer::LoadCheckpoint(a.model, config, task->context_dim(), task->parameter_dim(),
                                            MakeSampler(*task), none)
          .model();
    });
  } else {
    model = WithExitCode(kExitBadInput, [&] { return DeepMixture::Load(a.model); });
  }
  if (model.context_dim() != task->context_dim() || model.parameter_dim() != task->parameter_dim())
    throw ExitError(kExitBadInput, "--model = '" + a.model + "': " + std::to_string(model.context_dim()) + " x " +
                                       std::to_string(model.parameter_dim()) +
                                       " (contexts x parameters) does not fit --task = '" + a.task + "' (" +
                                       std::to_string(task->context_dim()) + " x " +
                                       std::to_string(task->parameter_dim()) + ")");
  RolloutEngine engine(*task, a.threads);
  const DiskillBatchEvaluate evaluate = [&engine](const Eigen::MatrixXd& c, const Eigen::MatrixXd& th, TaskOutcome* o) {
    engine.Evaluate(c, th, o);
  };
  const DiskillEvaluation ev =
      EvaluateDiskill(model, *task, a.contexts, kUsageContexts, static_cast<std::uint64_t>(a.seed), evaluate);
  std::printf("Di-SkilL model %s on %s, %d experts (the paper's protocol):\n%s", a.model.c_str(), a.task.c_str(),
              model.size(), ev.Table().c_str());
  if (!a.json.empty()) WriteFileAtomically(a.json, ev.Json() + "\n");
  if (!a.out.empty()) {
    MakeDirectories(a.out);
    WriteFileAtomically(a.out + "/eval.json", ev.Json() + "\n");
    DrawExperts(a.out + "/experts", ev, *task, model.size());
  }
  return kExitOk;
}

// ------------------------------------------------------------------------------------------- moeps report
namespace {

// A run's method and task from its config.txt: Di-SkilL's (with "curriculum") or SVSL's ("svsl").
std::pair<std::string, std::string> RunMethodAndTask(const std::string& dir) {
  const std::string path = dir + "/config.txt";
  std::string task = "?";
  if (!FileExists(path)) return {"?", task};
  const std::string text = ReadTextFile(path);
  if (IsHirepsConfigText(text)) return {"hireps", HirepsConfigTask(text, path)};
  if (IsLadipsConfigText(text)) return {"ladips", LadipsConfigTask(text, path)};
  if (text.rfind(DiskillConfig::kHeader, 0) == 0) {
    DiskillConfig c;
    c.ApplyText(text, path);
    return {c.curriculum ? "diskill" : "bbrl", c.task};
  }
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);)
    if (line.rfind("task = ", 0) == 0) task = line.substr(7);
  return {"svsl", task};
}

// A run's value at x: linear interpolation between its rows; NaN outside its span.
double ValueAt(const CurveRun& r, double x) {
  const std::vector<double>& xs = r.samples;
  if (xs.empty() || x < xs.front() || x > xs.back()) return std::nan("");
  const std::size_t j = static_cast<std::size_t>(std::upper_bound(xs.begin(), xs.end(), x) - xs.begin());
  if (j == xs.size()) return r.values.back();
  if (j == 0) return r.values.front();
  const double x0 = xs[j - 1], x1 = xs[j];
  const double t = x1 > x0 ? (x - x0) / (x1 - x0) : 1.0;
  return r.values[j - 1] + t * (r.values[j] - r.values[j - 1]);
}

}  // namespace

int CmdReport(const ReportOptions& o) {
  struct Run {
    CurveRun curve;
    std::string method, task;
  };
  std::vector<Run> runs;
  std::map<std::string, std::vector<std::size_t>> by_method;  // method -> runs
  for (const std::string& dir : o.runs) {
    Run r;
    r.curve = ReadCurveRun(dir, o.column);
    std::tie(r.method, r.task) = RunMethodAndTask(dir);
    by_method[r.method].push_back(runs.size());
    runs.push_back(std::move(r));
  }
  MakeDirectories(o.out);
  nlohmann::ordered_json j;
  j["column"] = o.column;
  j["aggregate"] =
      "interquartile mean over runs, 95 % percentile interval of a stratified bootstrap (runs resampled "
      "within each task)";
  j["bootstrap_replicates"] = o.reps;
  j["methods"] = nlohmann::ordered_json::array();
  std::printf("report: %s, %zu run(s); interquartile mean and 95 %% stratified-bootstrap interval (%d replicates)\n",
              o.column.c_str(), runs.size(), o.reps);
  std::printf("  %-10s %5s %14s %24s %16s\n", "method", "runs", "IQM (final)", "95 % interval", "env_samples");
  std::ostringstream csv;
  csv << "method,env_samples,iqm,lo,hi,runs\n";
  std::vector<
      std::tuple<std::string, std::vector<double>, std::vector<double>, std::vector<double>, std::vector<double>>>
      series;
  double x_max = 0;
  for (const Run& r : runs) x_max = std::max(x_max, r.curve.samples.back());
  const int curve_reps = std::max(200, o.reps / 25);
  for (const auto& [method, idx] : by_method) {
    std::map<std::string, std::vector<double>> finals;  // task -> final values
    double samples = 0;
    nlohmann::ordered_json mj;
    mj["method"] = method;
    mj["runs"] = nlohmann::ordered_json::array();
    for (std::size_t i : idx) {
      const Run& r = runs[i];
      finals[r.task].push_back(r.curve.values.back());
      samples = std::max(samples, r.curve.last_samples);
      nlohmann::ordered_json rj = {{"dir", r.curve.dir},
                                   {"task", r.task},
                                   {"final", r.curve.values.back()},
                                   {"final_samples", r.curve.samples.back()},
                                   {"iteration", r.curve.last_iteration}};
      if (r.curve.total_iterations > 0) {
        rj["total_iterations"] = r.curve.total_iterations;
        rj["share_of_iterations"] = static_cast<double>(r.curve.last_iteration) / r.curve.total_iterations;
      }
      mj["runs"].push_back(rj);
    }
    std::vector<std::vector<double>> groups;
    for (auto& [task, v] : finals) groups.push_back(v);
    const IqmInterval f = StratifiedBootstrapIqm(groups, o.reps, static_cast<std::uint64_t>(o.seed));
    mj["final_iqm"] = f.iqm;
    mj["final_lo"] = f.lo;
    mj["final_hi"] = f.hi;
    char interval[64];
    std::snprintf(interval, sizeof interval, "[%.4f, %.4f]", f.lo, f.hi);
    std::printf("  %-10s %5zu %14.4f %24s %16.0f\n", method.c_str(), idx.size(), f.iqm, interval, samples);
    // The curve: at every grid point the runs that span it.
    std::vector<double> xs, cs, ls, hs;
    for (int k = 0; k < o.points; ++k) {
      const double x = x_max * k / (o.points - 1);
      std::map<std::string, std::vector<double>> at;
      int n = 0;
      for (std::size_t i : idx) {
        const double v = ValueAt(runs[i].curve, x);
        if (std::isfinite(v)) {
          at[runs[i].task].push_back(v);
          ++n;
        }
      }
      if (n == 0) continue;
      std::vector<std::vector<double>> g;
      for (auto& [task, v] : at) g.push_back(v);
      const IqmInterval c = StratifiedBootstrapIqm(g, curve_reps, static_cast<std::uint64_t>(o.seed) + 1 + k);
      xs.push_back(x);
      cs.push_back(c.iqm);
      ls.push_back(c.lo);
      hs.push_back(c.hi);
      csv << method << ',' << FormatDouble(x) << ',' << FormatDouble(c.iqm) << ',' << FormatDouble(c.lo) << ','
          << FormatDouble(c.hi) << ',' << n << '\n';
    }
    series.emplace_back(method + " (" + std::to_string(idx.size()) + (idx.size() == 1 ? " run)" : " runs)"), xs, cs, ls,
                        hs);
    j["methods"].push_back(mj);
  }
  WriteFileAtomically(o.out + "/report.csv", csv.str());
  WriteFileAtomically(o.out + "/report.json", j.dump(2) + "\n");
  if (x_max > 0)
    PlotIntervalCurves(o.out + "/report", series, x_max,
                       o.column + ": interquartile mean over runs, 95 % stratified-bootstrap interval",
                       "environment samples", o.column);
  std::printf("results in %s/: report.csv, report.json, report.png, report.svg\n", o.out.c_str());
  return kExitOk;
}

}  // namespace moeps::cli
