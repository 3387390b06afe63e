// The moeps command line. It only wires options to the library; no algorithm lives here.
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <sstream>
#include <string>
#include <vector>

#include "cli.h"
#include "train.h"
#include "moeps/objectives/more_optimizer.h"
#include "moeps/common/check.h"
#include "moeps/solvers/solver.h"
#include "moeps/validation/checks.h"
#include "moeps/validation/svsl_checks.h"
#include "moeps_config/config.h"
#if MOEPS_BUILD_BENCH
#include "moeps/bench/bench.h"
#endif

namespace moeps::cli {
namespace {

const char* kUsage =
    "moeps " MOEPS_VERSION " - mixture-of-experts policy search\n"
    "\n"
    "usage: moeps <command> [options]\n"
    "  train     --out DIR [--task planar-reacher] [--config FILE] [--set key=value]... [--seed N]\n"
    "            [--threads N] [--checkpoint-every N] [--resume] [--quiet] [--no-pictures]\n"
    "            train an SVSL skill library (paper Algorithm 1); progress, metrics.csv, model.txt, pictures\n"
    "  eval      --model FILE [--task NAME] [--grid 30] [--draws 100] [--json FILE] [--out DIR] [--threads N]\n"
    "            evaluate a skill library on a context grid (success rates, coverage, versatility)\n"
    "  optimize  [--function sphere|rosenbrock] [--dim N] [--seed N] [--budget EVALS] [--target F]\n"
    "            [--sigma0 S] [--kl EPS] [--solver exact|nlopt|ipopt] [--out DIR]\n"
    "            minimise a test function with the stand-alone MORE optimizer\n"
    "  demo      [--out DIR] [--seed N]   the numerical core on its own: MORE optimizer on 10-D sphere and\n"
    "            Rosenbrock, the dual-solver comparison and the core checks, with results and pictures in DIR\n"
    "  validate  [--model FILE] [--json FILE] [--seed N]   the numerical checks: the core's (dual = primal,\n"
    "            backends agree, ...) and the SVSL objective's (Eq. 3 = Eq. 4, Eq. 11, monotone improvement) on\n"
    "            the model FILE or a random mixture\n"
    "  bench duals [--json FILE] [--repeats N]   dual solvers: backend x problem\n"
    "  bench step  [--json FILE] [--repeats N]   cost of whole steps vs their linear-algebra floor\n"
    "  bench reacher-optimum [--first-joint-free] [--grid G] [--starts S] [--budget EVALS] [--json FILE]\n"
    "            [--model FILE [--polish EVALS]]   the planar reacher's reward optimum per context; --polish:\n"
    "            the library's postures moved to their nearest local optimum\n"
    "  bench rollouts [--task reacher5-sparse] [--threads N] [--episodes N] [--repeats N] [--json FILE]\n"
    "            the rollout engine against a bare mj_step loop, and its thread scaling\n"
    "  backends                           the dual-solver backends of this build\n"
    "  <command> ... --help               this text\n";

std::vector<std::string> Rest(int argc, char** argv, int from) {
  std::vector<std::string> v;
  for (int i = from; i < argc; ++i) v.emplace_back(argv[i]);
  return v;
}

double Sphere(const Eigen::VectorXd& x) { return x.squaredNorm(); }
double Rosenbrock(const Eigen::VectorXd& x) {
  double s = 0;
  for (Eigen::Index i = 0; i + 1 < x.size(); ++i)
    s += 100.0 * std::pow(x(i + 1) - x(i) * x(i), 2) + std::pow(1.0 - x(i), 2);
  return s;
}

struct OptimizeRun {
  MinimizeResult result;
  std::string csv;  // iteration,evaluations,best,mean,max_stddev,eta,dual_evaluations
  double seconds = 0;
};

OptimizeRun RunOptimize(const std::string& function, int dim, std::uint64_t seed, long budget, double target,
                        double sigma0, double kl, SolverBackend backend, bool show_progress) {
  MOEPS_REQUIRE(function == "sphere" || function == "rosenbrock", "--function", "'" + function + "'",
                "must be sphere or rosenbrock");
  MOEPS_REQUIRE(dim >= 1 && dim <= 200, "--dim", dim, "must be in [1, 200]");
  MoreOptimizerOptions o;
  o.seed = seed;
  o.max_evaluations = budget;
  o.target_value = target;
  o.kl_bound = kl;
  o.solver.backend = backend;
  const Eigen::VectorXd x0 = function == "sphere" ? Eigen::VectorXd::Ones(dim) : Eigen::VectorXd::Zero(dim);
  OptimizeRun run;
  std::ostringstream csv;
  csv << "iteration,evaluations,best_value,population_mean,max_stddev,eta,dual_evaluations\n";
  csv.precision(10);
  const bool tty = show_progress && isatty(fileno(stderr));
  const auto t0 = std::chrono::steady_clock::now();
  auto progress = [&](const MoreOptimizerProgress& p) {
    csv << p.iteration << "," << p.evaluations << "," << p.best_value << "," << p.mean_value << "," << p.max_stddev
        << "," << (p.step ? p.step->eta : 0.0) << "," << (p.step ? p.step->solver.evaluations : 0) << "\n";
    if (show_progress && (p.iteration % (tty ? 10 : 200) == 0)) {
      std::fprintf(stderr, "%s%-10s it %6d  evals %8ld  best %.3e  stddev %.2e", tty ? "\r" : "", function.c_str(),
                   p.iteration, p.evaluations, p.best_value, p.max_stddev);
      if (!tty) std::fprintf(stderr, "\n");
    }
    return true;
  };
  run.result = Minimize(function == "sphere" ? Sphere : Rosenbrock, x0, function == "sphere" ? sigma0 : 0.5 * sigma0,
                        o, progress);
  run.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (tty) std::fprintf(stderr, "\n");
  run.csv = csv.str();
  return run;
}

void PlotConvergence(const std::string& dir, const std::vector<std::string>& names) {
  std::ostringstream gp;
  gp << "set terminal pngcairo size 900,560 noenhanced\nset output '" << dir << "/convergence.png'\n"
     << "set datafile separator ','\nset logscale y\nset format y '1e%T'\nset grid\n"
     << "set xlabel 'function evaluations'\nset ylabel 'best f'\n"
     << "set title 'MORE optimizer (moeps), 10-D test functions'\nset key top right\nplot ";
  for (size_t i = 0; i < names.size(); ++i)
    gp << (i ? ", " : "") << "'" << dir << "/optimize_" << names[i] << ".csv' using 2:3 every ::1 with lines lw 2 title '"
       << names[i] << "'";
  gp << "\n";
  if (RunGnuplot(dir + "/convergence.gp", gp.str()))
    std::printf("picture: %s/convergence.png\n", dir.c_str());
}

int CmdOptimize(const std::vector<std::string>& args) {
  Args a(args, {"function", "dim", "seed", "budget", "target", "sigma0", "kl", "solver", "out"});
  const std::string fn = a.Get("function", "rosenbrock");
  const OptimizeRun run = RunOptimize(fn, static_cast<int>(a.GetInt("dim", 10)), a.GetInt("seed", 0),
                                      a.GetInt("budget", 100000), a.GetDouble("target", fn == "sphere" ? 1e-8 : 1e-6),
                                      a.GetDouble("sigma0", 1.0), a.GetDouble("kl", 0.2),
                                      ParseSolverBackend(a.Get("solver", "exact")), true);
  std::printf("%s: best f = %.6e after %ld evaluations, %d iterations, %d rejected steps, %.2f s (%s)\n", fn.c_str(),
              run.result.value, run.result.evaluations, run.result.iterations, run.result.rejected_steps, run.seconds,
              run.result.stop_reason.c_str());
  if (a.Has("out")) {
    const std::string dir = a.Get("out", ".");
    MakeDirectories(dir);
    WriteFileAtomically(dir + "/optimize_" + fn + ".csv", run.csv);
    PlotConvergence(dir, {fn});
  }
  return run.result.reached_target ? 0 : 1;
}

// JSON has no inf/nan: a non-finite number (a failed check's value) is written as null.
std::string JsonNum(double v) {
  if (!std::isfinite(v)) return "null";
  std::ostringstream os;
  os.precision(6);
  os << v;
  return os.str();
}

std::string ChecksJson(const std::vector<validation::CheckResult>& checks, bool* all_passed) {
  std::ostringstream js;
  js.precision(6);
  *all_passed = true;
  for (const auto& c : checks) *all_passed = *all_passed && c.passed;
  js << "{\"passed\": " << (*all_passed ? "true" : "false") << ", \"checks\": [";
  for (size_t i = 0; i < checks.size(); ++i) {
    const auto& c = checks[i];
    js << (i ? ", " : "") << "{\"name\": " << JsonString(c.name) << ", \"value\": " << JsonNum(c.value)
       << ", \"tolerance\": " << JsonNum(c.tolerance) << ", \"passed\": " << (c.passed ? "true" : "false")
       << ", \"detail\": " << JsonString(c.detail) << "}";
  }
  js << "]}\n";
  return js.str();
}

void PrintChecks(const std::vector<validation::CheckResult>& checks) {
  std::printf("%-42s %12s %12s  %s\n", "check", "value", "tolerance", "pass");
  for (const auto& c : checks)
    std::printf("%-42s %12.3e %12.3e  %s%s%s\n", c.name.c_str(), c.value, c.tolerance, c.passed ? "yes" : "NO",
                c.detail.empty() ? "" : "   ", c.detail.c_str());
}

int CmdValidate(const std::vector<std::string>& args) {
  Args a(args, {"json", "model", "seed"});
  Mixture model;
  if (a.Has("model")) model = Mixture::Load(a.Get("model", ""));
  auto checks = validation::RunCoreChecks();
  const auto svsl = validation::RunSvslChecks(a.Has("model") ? &model : nullptr,
                                              static_cast<std::uint64_t>(a.GetInt("seed", 0)));
  checks.insert(checks.end(), svsl.begin(), svsl.end());
  PrintChecks(checks);
  bool ok = false;
  const std::string js = ChecksJson(checks, &ok);
  if (a.Has("json")) WriteFileAtomically(a.Get("json", ""), js);
  std::printf("%s: %zu checks\n", ok ? "PASSED" : "FAILED", checks.size());
  return ok ? 0 : 1;
}

int CmdDemo(const std::vector<std::string>& args) {
  Args a(args, {"out", "seed"});
  const std::string dir = a.Get("out", "out/demo");
  const std::uint64_t seed = a.GetInt("seed", 0);
  MakeDirectories(dir);
  std::printf("== 1. MORE optimizer on 10-D sphere and Rosenbrock (exact dual solver)\n");
  bool ok = true;
  for (const std::string fn : {"sphere", "rosenbrock"}) {
    const OptimizeRun run = RunOptimize(fn, 10, seed, 100000, fn == "sphere" ? 1e-8 : 1e-6, 1.0, 0.2,
                                        SolverBackend::kExactNewton, true);
    WriteFileAtomically(dir + "/optimize_" + fn + ".csv", run.csv);
    std::printf("%-10s best f = %.3e after %ld evaluations (%d iterations, %d rejected steps, %.2f s): %s\n",
                fn.c_str(), run.result.value, run.result.evaluations, run.result.iterations,
                run.result.rejected_steps, run.seconds, run.result.stop_reason.c_str());
    ok = ok && run.result.reached_target;
  }
  PlotConvergence(dir, {"sphere", "rosenbrock"});
#if MOEPS_BUILD_BENCH
  std::printf("\n== 2. dual-solver comparison\n");
  ok = bench::RunDuals({"--json", dir + "/duals.json", "--repeats", "5"}) == 0 && ok;
#endif
  std::printf("\n== 3. numerical checks of the core\n");
  const auto checks = validation::RunCoreChecks();
  PrintChecks(checks);
  bool checks_ok = false;
  WriteFileAtomically(dir + "/validate.json", ChecksJson(checks, &checks_ok));
  ok = ok && checks_ok;
  std::printf("\nresults in %s/ (optimize_*.csv, duals.json, validate.json, convergence.png)\n", dir.c_str());
  return ok ? 0 : 1;
}

int CmdBackends() {
  for (SolverBackend b : {SolverBackend::kExactNewton, SolverBackend::kNlopt, SolverBackend::kIpopt})
    std::printf("%-6s %s\n", ToString(b).c_str(), IsBackendAvailable(b) ? "available" : "not built");
  std::printf("ceres  %s\nmujoco %s\n", MOEPS_HAVE_CERES ? "available" : "not built",
              MOEPS_HAVE_MUJOCO ? "available" : "not built");
  return 0;
}

int Main(int argc, char** argv) {
  if (argc < 2 || std::string(argv[1]) == "help" || std::string(argv[1]) == "--help") {
    std::printf("%s", kUsage);
    return argc < 2 ? 2 : 0;
  }
  const std::string cmd = argv[1];
  for (int i = 2; i < argc; ++i) {  // `moeps <command> ... --help`: the usage of every command, exit 0
    const std::string arg = argv[i];
    if (arg == "--help" || arg == "-h") {
      std::printf("%s", kUsage);
      return 0;
    }
  }
  if (cmd == "--version" || cmd == "version") {
    std::printf("moeps %s\n", MOEPS_VERSION);
    return 0;
  }
  if (cmd == "train") return CmdTrain(Rest(argc, argv, 2));
  if (cmd == "eval") return CmdEval(Rest(argc, argv, 2));
  if (cmd == "optimize") return CmdOptimize(Rest(argc, argv, 2));
  if (cmd == "demo") return CmdDemo(Rest(argc, argv, 2));
  if (cmd == "validate") return CmdValidate(Rest(argc, argv, 2));
  if (cmd == "backends") return CmdBackends();
#if MOEPS_BUILD_BENCH
  if (cmd == "bench") {
    const std::string what = argc > 2 ? argv[2] : "";
    if (what == "duals") return bench::RunDuals(Rest(argc, argv, 3));
    if (what == "step") return bench::RunStep(Rest(argc, argv, 3));
    if (what == "reacher-optimum") return bench::RunReacherOptimum(Rest(argc, argv, 3));
    if (what == "rollouts") return bench::RunRollouts(Rest(argc, argv, 3));
    ThrowInvalid("bench", "'" + what + "'", "must be duals, step, reacher-optimum or rollouts");
  }
#endif
  ThrowInvalid("command", "'" + cmd + "'", "unknown (see moeps help)");
}

}  // namespace
}  // namespace moeps::cli

int main(int argc, char** argv) {
  try {
    return moeps::cli::Main(argc, argv);
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "moeps: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "moeps: failed: %s\n", e.what());
    return 1;
  }
}
