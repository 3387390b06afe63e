// The moeps command line: every command and option (CLI11), their validation, the exit codes, dispatch.
// Nothing here reads a file or starts a thread before the whole command line has been checked.
#include "app.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <limits>
#include <map>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "cli.h"
#include "commands.h"
#include "curves.h"
#include "diskill.h"
#include "train.h"
#include "moeps/common/check.h"
#include "moeps/common/numbers.h"
#include "moeps/models/kernels.h"
#include "moeps/objectives/diskill/trainer.h"
#include "moeps/objectives/hireps_trainer.h"
#include "moeps/objectives/ladips_trainer.h"
#include "moeps/objectives/svsl/config.h"
#include "moeps/objectives/svsl/trainer.h"
#include "moeps/rollouts/task.h"
#include "moeps_config/config.h"
#if MOEPS_BUILD_BENCH
#include "moeps/bench/bench.h"
#endif

namespace moeps::app {
namespace {

using namespace moeps::cli;

const char* kFooter =
    "exit codes: 0 success; 1 the run failed (a write failed, a solver crashed, ...); 2 usage error (the command\n"
    "line: an unknown, repeated or out-of-range option, a backend not built into this moeps); 3 bad input data\n"
    "(a config, model or checkpoint file missing, unreadable or malformed, or a model for another task);\n"
    "130 interrupted (SIGINT/SIGTERM; train writes its checkpoint first).\n"
    "Results (tables, the JSON of --json FILE) go to stdout or FILE; progress and diagnostics to stderr.\n"
    "Options take --key value or --key=value; a single-valued option given twice is an error.";

constexpr std::int64_t kMaxSeed = std::numeric_limits<std::int64_t>::max();

struct BenchOptions {
  std::string json, model, task = "reacher5-sparse";
  int repeats = 0, grid = 0, starts = 0, threads = 0, episodes = 0;
  std::int64_t budget = 0, polish = 0;
  bool first_joint_free = false;
};

class CommandLine {
 public:
  CommandLine();
  // args: the arguments after the program name. Throws CLI::ParseError or ExitError(2).
  void Parse(const std::vector<std::string>& args);
  int Execute();
  CLI::App& app() { return app_; }

 private:
  void Validate();
  void ValidateTrain();
  std::vector<std::string> BenchArgs(CLI::App* which) const;

  CLI::App app_{"moeps " MOEPS_VERSION " - mixture-of-experts policy search", "moeps"};
  CLI::App *train_, *eval_, *replay_, *curves_, *report_, *optimize_, *demo_, *validate_, *bench_, *backends_;
  CLI::App *bench_duals_, *bench_step_, *bench_optimum_, *bench_rollouts_, *bench_kernels_, *bench_nets_,
      *bench_projection_;
  TrainOptions train_opt_;
  std::vector<std::string> train_sets_;
  EvalOptions eval_opt_;
  ReplayOptions replay_opt_;
  CurvesOptions curves_opt_;
  ReportOptions report_opt_;
  OptimizeOptions optimize_opt_;
  DemoOptions demo_opt_;
  ValidateOptions validate_opt_;
  BenchOptions bench_opt_;
};

// A file or directory name for output: not empty, no control characters (a line break would split the
// picture scripts and the logs that name it).
void RequireOutputName(const std::string& option, const std::string& path, const std::string& what) {
  if (path.empty()) ThrowUsage(option, "''", "must name " + what + " (an empty name would write into the root)");
  for (char c : path)
    if (static_cast<unsigned char>(c) < 0x20)
      ThrowUsage(option, "'" + path + "'", "must not contain control characters (line breaks, tabs, ...)");
}

// A task name (--task) must be known and built into this moeps; the task itself is not made here.
void RequireKnownTask(const std::string& name) {
  const std::vector<std::string> names = TaskNames();
  if (std::find(names.begin(), names.end(), name) == names.end()) {
    ThrowUsage("--task", "'" + name + "'",
               "unknown task" + DidYouMean(name, names) + " (known tasks: " + JoinNames(names) + ")");
  }
  RequireTaskBuilt("--task", name);
}

CLI::Option* AddSeed(CLI::App* app, std::int64_t* seed) {
  return app->add_option("--seed", *seed, "random seed, in [0, 2^63 - 1]")
      ->check(CLI::Range(std::int64_t{0}, kMaxSeed))
      ->capture_default_str();
}

CLI::Option* AddThreads(CLI::App* app, int* threads, const std::string& what) {
  return app->add_option("--threads", *threads, what + ", in [1, 256]")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
}

CommandLine::CommandLine() {
  app_.footer(kFooter);
  app_.set_version_flag("--version", "moeps " MOEPS_VERSION);
  app_.require_subcommand(1);
  app_.fallthrough(false);

  // ---- train
  train_ = app_.add_subcommand(
      "train",
      "train a skill library (SVSL, Di-SkilL, BBRL, or the baselines HiREPS and LaDiPS: --method); progress, "
      "metrics.csv, model.txt, pictures in --out DIR");
  TrainOptions& t = train_opt_;
  train_->add_option("--out", t.out, "output directory (created; must not hold a run unless --resume)")->required();
  train_
      ->add_option("--task", t.task,
                   "the task (planar-reacher, planar-reacher-reference, reacher5-sparse, reacher5-svsl, "
                   "reacher5-svsl-eq15, reacher5-svsl-eq16, beerpong, beerpong-corrected, table-tennis-4d; "
                   "Di-SkilL: reacher5-diskill, table-tennis-4d-fg, table-tennis-5d); its name selects the preset "
                   "(--set preset=planar-reacher-small: the planar reacher with a small budget for quick runs)")
      ->capture_default_str();
  train_
      ->add_option("--method", t.method,
                   "svsl (linear experts, Gaussian context distributions), diskill (neural experts with "
                   "energy-based curricula), bbrl (one neural expert, no curriculum: Di-SkilL's baseline), hireps "
                   "(episodic HiREPS, SVSL's baseline: all options from the start) or ladips (LaDiPS as reconstructed "
                   "from the SVSL paper's description, not the authors' algorithm); a "
                   "resume takes the checkpoint's")
      ->check(CLI::IsMember({"svsl", "diskill", "bbrl", "hireps", "ladips"}))
      ->capture_default_str();
  train_->add_option("--config", t.config, "config file: 'key = value' lines, '#' comments");
  train_
      ->add_option("--set", train_sets_,
                   "config key=value, repeatable, applied after --config; a key may be set once; "
                   "preset=NAME must be the first --set (it replaces the whole config and is applied before "
                   "--config)")
      ->allow_extra_args(false)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  AddSeed(train_, &t.seed);
  AddThreads(train_, &t.threads,
             "worker threads of the rollouts and of the per-component updates (SVSL's components, LaDiPS's "
             "options); results do not depend on it");
  train_
      ->add_option("--checkpoint-every", t.checkpoint_every,
                   "write a checkpoint every N iterations (0: only at the end and on a signal), in [0, 1000000000]")
      ->check(CLI::Range(0, 1000000000));
  train_
      ->add_option("--eval-every", t.eval_every,
                   "evaluate the whole model on 100 fixed test contexts every N iterations and at the last "
                   "(metrics.csv test_reward, test_success; 0: off), in [0, 1000000000]; default 50, and 5 for "
                   "diskill and bbrl (their papers' protocol); a resume needs the same N for the same rows")
      ->check(CLI::Range(0, 1000000000));
  train_
      ->add_option("--eval-grid", t.eval_grid,
                   "the final evaluation's contexts per axis (as moeps eval --grid), in [1, 1000]")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  train_
      ->add_option("--eval-draws", t.eval_draws,
                   "the final evaluation's component draws per context (as moeps eval --draws), in [1, 10000000]; "
                   "--eval-grid^2 * --eval-draws <= 10,000,000")
      ->capture_default_str()
      ->check(CLI::Range(1, 10000000));
  train_->add_flag("--resume", t.resume,
                   "continue the run in --out from its checkpoint (only --threads, --checkpoint-every, "
                   "--eval-every and the final evaluation's options may change, and through --set the prior "
                   "phase's keys of an SVSL run that has not reached that phase)");
  train_->add_flag("--quiet", t.quiet, "no progress line");
  train_->add_flag("--no-pictures", t.no_pictures, "no gnuplot pictures");
  train_->footer(kFooter);

  // ---- eval
  eval_ = app_.add_subcommand("eval",
                              "evaluate a skill library on a context grid (success rates, coverage, "
                              "versatility)");
  EvalOptions& e = eval_opt_;
  eval_
      ->add_option("--model", e.model,
                   "the model file (moeps train's model.txt), or a run's checkpoint.txt to evaluate the model as "
                   "it stands in an unfinished run")
      ->required();
  eval_->add_option("--task", e.task, "the task the model was trained for")->capture_default_str();
  eval_->add_option("--grid", e.grid, "contexts per axis, in [1, 1000]; --grid^2 * --draws <= 10,000,000")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  eval_->add_option("--draws", e.draws, "component draws per context, in [1, 10000000]")
      ->check(CLI::Range(1, 10000000))
      ->capture_default_str();
  eval_
      ->add_option("--contexts", e.contexts,
                   "Di-SkilL/BBRL models: test contexts drawn from the task's context distribution, in [1, "
                   "10000000] (their protocol replaces --grid and --draws)")
      ->check(CLI::Range(1, 10000000))
      ->capture_default_str();
  eval_->add_flag("--exclude-last", e.exclude_last,
                  "leave out the newest component (the last one added, still in training when a run ends; SVSL's "
                  "test protocol; refused for a HiREPS or LaDiPS run, whose options all train from the start)");
  eval_->add_option("--json", e.json, "write the numbers as JSON to FILE");
  eval_->add_option("--out", e.out, "draw the pictures into DIR");
  AddSeed(eval_, &e.seed);
  AddThreads(eval_, &e.threads, "rollout worker threads");
  eval_->footer(kFooter);

  // ---- replay
  replay_ = app_.add_subcommand("replay",
                                "run one episode of a skill library at one context and write its joint and ball "
                                "trajectories (trajectory.csv, replay.json) and pictures");
  ReplayOptions& rp = replay_opt_;
  replay_
      ->add_option(
          "--model", rp.model,
          "the model file (moeps train's model.txt), or a run's checkpoint.txt to replay the model as it stands in an unfinished run")
      ->required();
  replay_
      ->add_option("--task", rp.task,
                   "the task the model was trained for (beerpong, beerpong-corrected, table-tennis-4d)")
      ->capture_default_str();
  replay_
      ->add_option("--context", rp.context,
                   "the context, comma-separated (beer pong: the cup's x,y; table tennis: target x,y and serve x,y)")
      ->required();
  replay_
      ->add_option("--component", rp.component,
                   "run this component's mean (default: a component drawn from the gating at the context)")
      ->check(CLI::Range(0, 1000000));
  replay_->add_option("--out", rp.out, "output directory (created)")->required();
  AddSeed(replay_, &rp.seed);
  replay_->footer(kFooter);

  // ---- curves
  curves_ = app_.add_subcommand("curves",
                                "learning curves of several runs (seeds) on one axis: the mean of a metrics.csv "
                                "column against environment samples, +- 2 standard errors (curves.csv, .json, "
                                ".png in --out DIR)");
  CurvesOptions& cu = curves_opt_;
  curves_->add_option("--run", cu.runs, "a run directory (moeps train's --out); repeat for each run")->required();
  curves_->add_option("--column", cu.column, "the metrics.csv column on the y axis (test_reward, test_success, ...)")
      ->capture_default_str();
  curves_
      ->add_option("--x-max", cu.x_max,
                   "end of the x axis in environment samples, e.g. a paper figure's (0: the largest run's)")
      ->check(CLI::Range(0.0, 1e15))
      ->capture_default_str();
  curves_->add_option("--points", cu.points, "points of the mean curve, in [2, 100000]")
      ->check(CLI::Range(2, 100000))
      ->capture_default_str();
  curves_->add_option("--out", cu.out, "output directory (created)")->required();
  curves_->footer(kFooter);

  // ---- report
  report_ = app_.add_subcommand("report",
                                "aggregate runs (seeds) as the Di-SkilL paper does: per method the interquartile "
                                "mean of a metrics.csv column with a 95 % stratified-bootstrap interval, as a table "
                                "(the runs' last values) and as curves against environment samples (report.csv, "
                                ".json, .png in --out DIR)");
  ReportOptions& rpo = report_opt_;
  report_->add_option("runs", rpo.runs, "run directories (moeps train's --out)")->required();
  report_->add_option("--column", rpo.column, "the metrics.csv column (test_reward, test_success, ...)")
      ->capture_default_str();
  report_->add_option("--points", rpo.points, "points of each curve, in [2, 10000]")
      ->check(CLI::Range(2, 10000))
      ->capture_default_str();
  report_->add_option("--reps", rpo.reps, "bootstrap replicates of the final table, in [100, 1000000]")
      ->check(CLI::Range(100, 1000000))
      ->capture_default_str();
  AddSeed(report_, &rpo.seed);
  report_->add_option("--out", rpo.out, "output directory (created)")->required();
  report_->footer(kFooter);

  // ---- optimize
  optimize_ = app_.add_subcommand("optimize", "minimise a test function with the stand-alone MORE optimizer");
  OptimizeOptions& o = optimize_opt_;
  optimize_->add_option("--function", o.function, "sphere | rosenbrock")
      ->check(CLI::IsMember({"sphere", "rosenbrock"}))
      ->capture_default_str();
  optimize_->add_option("--dim", o.dim, "dimension, in [1, 200]")->check(CLI::Range(1, 200))->capture_default_str();
  AddSeed(optimize_, &o.seed);
  optimize_->add_option("--budget", o.budget, "function evaluations, in [1, 1000000000]")
      ->check(CLI::Range(std::int64_t{1}, std::int64_t{1000000000}))
      ->capture_default_str();
  optimize_->add_option("--target", o.target, "stop at this value (default 1e-8 sphere, 1e-6 rosenbrock)");
  optimize_->add_option("--sigma0", o.sigma0, "initial standard deviation, > 0")->capture_default_str();
  optimize_->add_option("--kl", o.kl, "KL bound of a step, > 0")->capture_default_str();
  optimize_->add_option("--solver", o.solver, "dual solver: exact | nlopt | ipopt")
      ->check(CLI::IsMember({"exact", "nlopt", "ipopt"}))
      ->capture_default_str();
  optimize_->add_option("--out", o.out, "write the progress CSV and a picture into DIR");
  optimize_->footer(kFooter);

  // ---- demo
  demo_ = app_.add_subcommand("demo",
                              "the numerical core on its own: MORE optimizer on 10-D sphere and Rosenbrock, "
                              "the dual-solver comparison and the core checks, results and pictures in DIR");
  demo_->add_option("--out", demo_opt_.out, "output directory")->capture_default_str();
  AddSeed(demo_, &demo_opt_.seed);
  demo_->footer(kFooter);

  // ---- validate
  validate_ = app_.add_subcommand("validate",
                                  "the numerical checks: the core's (dual = primal, backends agree, "
                                  "...) and the SVSL objective's (Eq. 3 = Eq. 4, Eq. 11, monotone "
                                  "improvement) on --model FILE or a random mixture");
  validate_->add_option("--model", validate_opt_.model, "the model file to check");
  validate_->add_option("--json", validate_opt_.json, "write the checks as JSON to FILE");
  AddSeed(validate_, &validate_opt_.seed);
  validate_->footer(kFooter);

  // ---- bench
  bench_ =
      app_.add_subcommand("bench", "benchmarks: duals, step, kernels, nets, projection, reacher-optimum, rollouts");
  bench_->require_subcommand(1);
  BenchOptions& b = bench_opt_;
  bench_duals_ = bench_->add_subcommand("duals", "dual solvers: backend x problem");
  bench_step_ = bench_->add_subcommand("step", "cost of whole steps vs their linear-algebra floor");
  bench_kernels_ = bench_->add_subcommand("kernels",
                                          "the density, exp, Gram and Cholesky kernels per instruction-set copy "
                                          "vs Eigen, and the copies compared bit for bit");
  bench_nets_ = bench_->add_subcommand("nets",
                                       "training steps of the small tanh networks (models/mlp.h) at the Di-SkilL "
                                       "sizes vs plain Eigen products");
  bench_projection_ = bench_->add_subcommand("projection",
                                             "the KL trust-region projection (forward + backward) at the Di-SkilL "
                                             "sizes, per dual solver");
  for (CLI::App* sub : {bench_duals_, bench_step_, bench_kernels_, bench_nets_, bench_projection_}) {
    sub->add_option("--json", b.json, "write the results as JSON to FILE");
    sub->add_option("--repeats", b.repeats, "repeats (the median is reported), in [1, 1000000]")
        ->check(CLI::Range(1, 1000000));
  }
  bench_optimum_ = bench_->add_subcommand("reacher-optimum",
                                          "the planar reacher's reward optimum per context; "
                                          "--polish: the library's postures moved to their "
                                          "nearest local optimum");
  bench_optimum_->add_flag("--first-joint-free", b.first_joint_free,
                           "the public reference code's reward (no penalty on the first joint)");
  bench_optimum_->add_option("--grid", b.grid, "contexts per axis, in [2, 100] (default 10)")
      ->check(CLI::Range(2, 100));
  bench_optimum_->add_option("--starts", b.starts, "local searches per context, in [1, 1000] (default 6)")
      ->check(CLI::Range(1, 1000));
  bench_optimum_->add_option("--budget", b.budget, "evaluations per search, in [100, 1000000000] (default 20000)")
      ->check(CLI::Range(std::int64_t{100}, std::int64_t{1000000000}));
  bench_optimum_->add_option("--model", b.model, "a model whose postures are compared");
  bench_optimum_->add_option("--polish", b.polish, "evaluations to polish each posture, in [100, 1000000000]")
      ->check(CLI::Range(std::int64_t{100}, std::int64_t{1000000000}));
  bench_optimum_->add_option("--json", b.json, "write the results as JSON to FILE");
  bench_rollouts_ = bench_->add_subcommand("rollouts",
                                           "the rollout engine against a bare mj_step loop, and its "
                                           "thread scaling");
  bench_rollouts_->add_option("--task", b.task, "a MuJoCo reacher task")->capture_default_str();
  bench_rollouts_->add_option("--threads", b.threads, "threads, in [1, 256] (default 2)")->check(CLI::Range(1, 256));
  bench_rollouts_->add_option("--episodes", b.episodes, "episodes per measurement, in [1, 1000000] (default 256)")
      ->check(CLI::Range(1, 1000000));
  bench_rollouts_->add_option("--repeats", b.repeats, "repeats, in [1, 1000] (default 15)")->check(CLI::Range(1, 1000));
  bench_rollouts_->add_option("--json", b.json, "write the results as JSON to FILE");
  for (CLI::App* sub : {bench_, bench_duals_, bench_step_, bench_kernels_, bench_nets_, bench_projection_,
                        bench_optimum_, bench_rollouts_})
    sub->footer(kFooter);

  // ---- backends
  backends_ = app_.add_subcommand("backends", "the dual-solver, fitter and simulator backends of this build");
  backends_->footer(kFooter);
}

void CommandLine::Parse(const std::vector<std::string>& args) {
  std::vector<std::string> reversed(args.rbegin(), args.rend());                   // CLI11 takes them last first
  if (!reversed.empty() && reversed.back() == "help") reversed.back() = "--help";  // `moeps help`
  if (!reversed.empty() && !reversed.back().empty() && reversed.back()[0] != '-') {
    std::vector<std::string> names;
    for (const CLI::App* sub : app_.get_subcommands({})) names.push_back(sub->get_name());
    if (std::find(names.begin(), names.end(), reversed.back()) == names.end()) {
      ThrowUsage("command", "'" + reversed.back() + "'", "unknown; commands: " + JoinNames(names));
    }
  }
  app_.parse(reversed);
  Validate();
}

void CommandLine::ValidateTrain() {
  TrainOptions& t = train_opt_;
  RequireOutputName("--out", t.out, "a directory");
  t.has_seed = train_->count("--seed") > 0;
  t.has_threads = train_->count("--threads") > 0;
  t.has_checkpoint_every = train_->count("--checkpoint-every") > 0;
  t.has_task = train_->count("--task") > 0;
  t.has_method = train_->count("--method") > 0;
  t.has_eval_every = train_->count("--eval-every") > 0;
  RequireKnownTask(t.task);
  if (train_->count("--config") > 0 && t.config.empty()) ThrowUsage("--config", "''", "needs a file name");
  const std::int64_t final_rollouts = std::int64_t{t.eval_grid} * t.eval_grid * t.eval_draws;
  if (final_rollouts > kMaxEvalRollouts)
    throw ExitError(kExitUsage, "--eval-grid = " + std::to_string(t.eval_grid) +
                                    ", --eval-draws = " + std::to_string(t.eval_draws) +
                                    ": --eval-grid^2 * --eval-draws = " + std::to_string(final_rollouts) +
                                    " rollouts, must be <= " + std::to_string(kMaxEvalRollouts));
  if (t.resume) {
    // Named one by one: the option (and for --set its key) that a resume cannot change.
    const std::string prior_keys = JoinNames(SvslTrainer::PriorPhaseKeys());
    const std::string rule =
        "a resumed run takes its config and seed from the checkpoint (only --threads and --checkpoint-every may "
        "change, and with --set the prior phase's keys of an SVSL run that has not reached it: " +
        prior_keys + ")";
    if (!t.config.empty()) ThrowUsage("--resume with --config", "'" + t.config + "'", rule);
    const std::vector<std::string>& allowed = SvslTrainer::PriorPhaseKeys();
    for (const std::string& s : train_sets_) {
      const std::string key = s.substr(0, s.find('='));
      if ((t.has_method && t.method != "svsl") || std::find(allowed.begin(), allowed.end(), key) == allowed.end())
        ThrowUsage("--resume with --set", "'" + s + "'", rule);
    }
    if (t.has_seed) ThrowUsage("--resume with --seed", std::to_string(t.seed), rule);
  }
  std::map<std::string, std::string> seen;
  for (std::size_t i = 0; i < train_sets_.size(); ++i) {
    const std::string& s = train_sets_[i];
    const std::size_t eq = s.find('=');
    if (eq == std::string::npos || eq == 0) ThrowUsage("--set", "'" + s + "'", "must be key=value");
    const std::string key = s.substr(0, eq), value = s.substr(eq + 1);
    if (seen.count(key))
      ThrowUsage("--set " + Shorten(key), "'" + value + "'",
                 "the key is set twice (first --set " + Shorten(key) + "=" + Shorten(seen[key]) + ")");
    seen[key] = value;
    if (key == "preset") {
      if (value.empty()) ThrowUsage("--set preset", "''", "needs a preset name");
      if (i != 0)
        ThrowUsage("--set preset", "'" + value + "'",
                   "must be the first --set: a preset replaces the whole config (order: preset, --config, the "
                   "other --set)");
      t.preset = value;
      continue;
    }
    t.sets.emplace_back(key, value);
  }
  for (const auto& [key, option] : std::vector<std::pair<std::string, std::string>>{
           {"seed", "--seed"}, {"threads", "--threads"}, {"checkpoint_every", "--checkpoint-every"}})
    if (seen.count(key) && train_->count(option) > 0)
      ThrowUsage("--set " + key, "'" + seen[key] + "'", "given together with " + option + " (give one)");
  // The baselines (HiREPS, LaDiPS): the --set values on their task's preset (no file is read).
  const auto check_baseline_sets = [&](auto preset, const char* name) {
    WithExitCode(kExitUsage, [&] {
      auto c = preset;
      if (!t.preset.empty())
        ThrowUsage("--set preset", "'" + t.preset + "'", std::string(name) + "'s preset is its task's");
      for (const auto& kv : t.sets) {
        if (kv.first == "task") ThrowUsage("--set task", "'" + kv.second + "'", "give the task with --task");
        c.Set(kv.first, kv.second);
      }
      return 0;
    });
    for (const auto& kv : t.sets)
      if (kv.first == "solver") RequireSolverBuilt("--set solver", kv.second);
  };
  if (t.method == "hireps") return check_baseline_sets(HirepsConfig::Preset(t.task), "HiREPS");
  if (t.method == "ladips") return check_baseline_sets(LadipsConfig::Preset(t.task), "LaDiPS");
  if (t.method != "svsl") {
    // Di-SkilL / BBRL: the --set values on their preset (no file is read).
    WithExitCode(kExitUsage, [&] {
      DiskillConfig c =
          DiskillConfig::Preset(t.preset.empty() ? DiskillConfig::PresetFor(t.task, t.method == "bbrl") : t.preset);
      for (const auto& kv : t.sets) {
        if (kv.first == "task") ThrowUsage("--set task", "'" + kv.second + "'", "give the task with --task");
        c.Set(kv.first, kv.second);
      }
      return 0;
    });
    for (const auto& kv : t.sets)
      if (kv.first == "solver") RequireSolverBuilt("--set solver", kv.second);
    return;
  }
  // The --set values on the preset (no file is read): unknown keys and malformed values are usage errors.
  WithExitCode(kExitUsage, [&] {
    SvslConfig c = SvslConfig::Preset(t.preset.empty() ? t.task : t.preset);
    SvslRunSettings run;
    for (const auto& kv : t.sets) {
      if (SvslRunSettings::IsKey(kv.first)) run.Set(kv.first, kv.second);
      else c.Set(kv.first, kv.second);
    }
    if (t.config.empty() && !t.resume) c.Validate();  // else the file may still change other keys
  });
  for (const auto& kv : t.sets) {
    if (kv.first == "solver") RequireSolverBuilt("--set solver", kv.second);
    if (kv.first == "fitter") RequireFitterBuilt("--set fitter", kv.second);
  }
}

void CommandLine::Validate() {
  // The environment's choice of kernel copy (models/kernels.h), checked before anything runs.
  try {
    kernels::ActiveIsa();
  } catch (const std::invalid_argument& e) {
    throw ExitError(kExitUsage, e.what());
  }
  if (app_.got_subcommand(train_)) {
    ValidateTrain();
  } else if (app_.got_subcommand(eval_)) {
    EvalOptions& e = eval_opt_;
    if (e.model.empty()) ThrowUsage("--model", "''", "needs a file name");
    if (eval_->count("--json")) RequireOutputName("--json", e.json, "a file");
    if (eval_->count("--out")) RequireOutputName("--out", e.out, "a directory");
    const std::int64_t rollouts = std::int64_t{e.grid} * e.grid * e.draws;
    if (rollouts > kMaxEvalRollouts)
      throw ExitError(kExitUsage, "--grid = " + std::to_string(e.grid) + ", --draws = " + std::to_string(e.draws) +
                                      ": --grid^2 * --draws = " + std::to_string(rollouts) +
                                      " rollouts, must be <= " + std::to_string(kMaxEvalRollouts));
    RequireKnownTask(e.task);
    e.has_contexts = eval_->count("--contexts") > 0;
    e.has_grid_or_draws = eval_->count("--grid") > 0 || eval_->count("--draws") > 0;
  } else if (app_.got_subcommand(report_)) {
    RequireOutputName("--out", report_opt_.out, "a directory");
    for (const std::string& r : report_opt_.runs)
      if (r.empty()) ThrowUsage("run", "''", "needs a directory name");
  } else if (app_.got_subcommand(replay_)) {
    ReplayOptions& r = replay_opt_;
    if (r.model.empty()) ThrowUsage("--model", "''", "needs a file name");
    RequireOutputName("--out", r.out, "a directory");
    RequireKnownTask(r.task);
  } else if (app_.got_subcommand(curves_)) {
    RequireOutputName("--out", curves_opt_.out, "a directory");
    for (const std::string& r : curves_opt_.runs)
      if (r.empty()) ThrowUsage("--run", "''", "needs a directory name");
  } else if (app_.got_subcommand(optimize_)) {
    OptimizeOptions& o = optimize_opt_;
    o.has_target = optimize_->count("--target") > 0;
    if (!std::isfinite(o.target)) ThrowUsage("--target", FormatDouble(o.target), "must be finite");
    if (!(o.sigma0 > 0) || !std::isfinite(o.sigma0))
      ThrowUsage("--sigma0", FormatDouble(o.sigma0), "must be finite and > 0");
    if (!(o.kl > 0) || !std::isfinite(o.kl)) ThrowUsage("--kl", FormatDouble(o.kl), "must be finite and > 0");
    RequireSolverBuilt("--solver", o.solver);
    if (optimize_->count("--out")) RequireOutputName("--out", o.out, "a directory");
  } else if (app_.got_subcommand(demo_)) {
    RequireOutputName("--out", demo_opt_.out, "a directory");
  } else if (app_.got_subcommand(validate_)) {
    if (validate_->count("--model") && validate_opt_.model.empty()) ThrowUsage("--model", "''", "needs a file name");
    if (validate_->count("--json")) RequireOutputName("--json", validate_opt_.json, "a file");
  } else if (app_.got_subcommand(bench_)) {
#if !MOEPS_BUILD_BENCH
    throw ExitError(kExitUsage, "bench: not built into this moeps (MOEPS_BUILD_BENCH is off in this build)");
#endif
    for (CLI::App* sub :
         {bench_duals_, bench_step_, bench_kernels_, bench_nets_, bench_projection_, bench_optimum_, bench_rollouts_})
      if (bench_->got_subcommand(sub) && sub->count("--json")) RequireOutputName("--json", bench_opt_.json, "a file");
    if (bench_->got_subcommand(bench_optimum_) && bench_optimum_->count("--model") && bench_opt_.model.empty())
      ThrowUsage("--model", "''", "needs a file name");
    if (bench_->got_subcommand(bench_rollouts_)) RequireTaskBuilt("--task", bench_opt_.task);
  }
}

// The validated bench options, handed on as the benchmark's own argument list.
std::vector<std::string> CommandLine::BenchArgs(CLI::App* which) const {
  std::vector<std::string> out;
  for (const CLI::Option* opt : which->get_options()) {
    const std::string name = opt->get_name(false, true);
    if (opt->count() == 0 || name == "--help") continue;
    const std::string long_name = opt->get_lnames().empty() ? name : "--" + opt->get_lnames().front();
    out.push_back(long_name);
    if (opt->get_type_size() != 0) out.push_back(opt->as<std::string>());
  }
  return out;
}

int CommandLine::Execute() {
  if (app_.got_subcommand(train_)) return CmdTrain(train_opt_);
  if (app_.got_subcommand(eval_)) return CmdEval(eval_opt_);
  if (app_.got_subcommand(replay_)) return CmdReplay(replay_opt_);
  if (app_.got_subcommand(curves_)) return WithExitCode(kExitBadInput, [&] { return CmdCurves(curves_opt_); });
  if (app_.got_subcommand(report_)) return WithExitCode(kExitBadInput, [&] { return CmdReport(report_opt_); });
  if (app_.got_subcommand(optimize_)) return CmdOptimize(optimize_opt_);
  if (app_.got_subcommand(demo_)) return CmdDemo(demo_opt_);
  if (app_.got_subcommand(validate_)) return CmdValidate(validate_opt_);
  if (app_.got_subcommand(backends_)) return CmdBackends();
#if MOEPS_BUILD_BENCH
  if (bench_->got_subcommand(bench_duals_)) return bench::RunDuals(BenchArgs(bench_duals_));
  if (bench_->got_subcommand(bench_step_)) return bench::RunStep(BenchArgs(bench_step_));
  if (bench_->got_subcommand(bench_kernels_)) return bench::RunKernels(BenchArgs(bench_kernels_));
  if (bench_->got_subcommand(bench_nets_)) return bench::RunNets(BenchArgs(bench_nets_));
  if (bench_->got_subcommand(bench_projection_)) return bench::RunProjection(BenchArgs(bench_projection_));
  if (bench_->got_subcommand(bench_optimum_)) {
    if (!bench_opt_.model.empty()) RequireInputFile("--model", bench_opt_.model);
    return WithExitCode(kExitBadInput, [&] { return bench::RunReacherOptimum(BenchArgs(bench_optimum_)); });
  }
  if (bench_->got_subcommand(bench_rollouts_)) return bench::RunRollouts(BenchArgs(bench_rollouts_));
#endif
  throw ExitError(kExitUsage, "command: none given (see moeps --help)");
}

// Command-line words that are too long to echo in a message (and, for --key=value, their value).
std::vector<std::string> LongWords(const std::vector<std::string>& args) {
  std::vector<std::string> out;
  for (const std::string& a : args) {
    if (a.size() <= 60) continue;
    out.push_back(a);
    const std::size_t eq = a.find('=');
    if (eq != std::string::npos && a.size() - eq - 1 > 60) out.push_back(a.substr(eq + 1));
  }
  return out;
}

}  // namespace

int Run(int argc, char** argv) {
  const std::vector<std::string> args(argv + 1, argv + argc);
  const std::vector<std::string> long_words = LongWords(args);
  auto report = [&](const char* prefix, const std::string& what) {
    std::fprintf(stderr, "moeps: %s: %s\n", prefix, ShortenMessage(what, long_words).c_str());
  };
  CommandLine cl;
  try {
    cl.Parse(args);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return cl.app().exit(e);  // --help, --version: to stdout, exit 0
    std::string what = e.what();
    const std::string many = ": At Most 1 required but received ";  // CLI11's words for a repeated option
    const std::size_t at = what.find(many);
    if (at != std::string::npos)
      what = what.substr(0, at) + " = given " + what.substr(at + many.size()) +
             " times: a single-valued option may be given once";
    report("error", what);
    std::fprintf(stderr, "run with --help for the commands and options\n");
    return kExitUsage;
  } catch (const ExitError& e) {
    report("error", e.what());
    return e.code();
  } catch (const std::exception& e) {  // a library check of an option value
    report("error", e.what());
    return kExitUsage;
  }
  try {
    return cl.Execute();
  } catch (const ExitError& e) {
    report(e.code() == kExitFailed ? "failed" : "error", e.what());
    return e.code();
  } catch (const std::exception& e) {
    report("failed", e.what());
    return kExitFailed;
  }
}

int ParseOnly(const std::vector<std::string>& args) {
  try {
    CommandLine cl;
    cl.Parse(args);
    return kExitOk;
  } catch (const CLI::ParseError& e) {
    return e.get_exit_code() == 0 ? kExitOk : kExitUsage;
  } catch (...) {
    return kExitUsage;
  }
}

}  // namespace moeps::app
