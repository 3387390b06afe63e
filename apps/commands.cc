// moeps optimize, demo, validate and backends: they only wire options to the library.
#include "commands.h"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli.h"
#include "plots.h"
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
  run.result = Minimize(function == "sphere" ? Sphere : Rosenbrock, x0, function == "sphere" ? sigma0 : 0.5 * sigma0, o,
                        progress);
  run.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (tty) std::fprintf(stderr, "\n");
  run.csv = csv.str();
  return run;
}

void PlotConvergence(const std::string& dir, const std::vector<std::string>& names) {
  std::ostringstream gp;
  gp << "set terminal pngcairo size 900,560 noenhanced\nset output " << GnuplotString(dir + "/convergence.png") << "\n"
     << "set datafile separator ','\nset logscale y\nset format y '1e%T'\nset grid\n"
     << "set xlabel 'function evaluations'\nset ylabel 'best f'\n"
     << "set title 'MORE optimizer (moeps), 10-D test functions'\nset key top right\nplot ";
  for (size_t i = 0; i < names.size(); ++i)
    gp << (i ? ", " : "") << GnuplotString(dir + "/optimize_" + names[i] + ".csv")
       << " using 2:3 every ::1 with lines lw 2 title " << GnuplotString(names[i]);
  gp << "\n";
  if (RunGnuplot(dir + "/convergence.gp", gp.str())) std::printf("picture: %s/convergence.png\n", dir.c_str());
}

}  // namespace

int CmdOptimize(const OptimizeOptions& a) {
  const std::string& fn = a.function;
  const OptimizeRun run = RunOptimize(fn, a.dim, static_cast<std::uint64_t>(a.seed), a.budget,
                                      a.has_target ? a.target : (fn == "sphere" ? 1e-8 : 1e-6), a.sigma0, a.kl,
                                      ParseSolverBackend(a.solver), true);
  std::printf("%s: best f = %.6e after %ld evaluations, %d iterations, %d rejected steps, %.2f s (%s)\n", fn.c_str(),
              run.result.value, run.result.evaluations, run.result.iterations, run.result.rejected_steps, run.seconds,
              run.result.stop_reason.c_str());
  if (!a.out.empty()) {
    MakeDirectories(a.out);
    WriteFileAtomically(a.out + "/optimize_" + fn + ".csv", run.csv);
    PlotConvergence(a.out, {fn});
  }
  return run.result.reached_target ? 0 : 1;
}

namespace {

// The checks as JSON (a failed check's non-finite value is written as null).
std::string ChecksJson(const std::vector<validation::CheckResult>& checks, bool* all_passed) {
  *all_passed = true;
  for (const auto& c : checks) *all_passed = *all_passed && c.passed;
  nlohmann::ordered_json list = nlohmann::ordered_json::array();
  for (const auto& c : checks)
    list.push_back(
        {{"name", c.name}, {"value", c.value}, {"tolerance", c.tolerance}, {"passed", c.passed}, {"detail", c.detail}});
  const nlohmann::ordered_json js = {{"passed", *all_passed}, {"checks", list}};
  return js.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace) + "\n";
}

void PrintChecks(const std::vector<validation::CheckResult>& checks) {
  std::printf("%-42s %12s %12s  %s\n", "check", "value", "tolerance", "pass");
  for (const auto& c : checks)
    std::printf("%-42s %12.3e %12.3e  %s%s%s\n", c.name.c_str(), c.value, c.tolerance, c.passed ? "yes" : "NO",
                c.detail.empty() ? "" : "   ", c.detail.c_str());
}

}  // namespace

int CmdValidate(const ValidateOptions& a) {
  Mixture model;
  if (!a.model.empty()) {
    RequireInputFile("--model", a.model);
    model = WithExitCode(kExitBadInput, [&] { return Mixture::Load(a.model); });
  }
  auto checks = validation::RunCoreChecks();
  const auto svsl = validation::RunSvslChecks(a.model.empty() ? nullptr : &model, static_cast<std::uint64_t>(a.seed));
  checks.insert(checks.end(), svsl.begin(), svsl.end());
  PrintChecks(checks);
  bool ok = false;
  const std::string js = ChecksJson(checks, &ok);
  if (!a.json.empty()) WriteFileAtomically(a.json, js);
  std::printf("%s: %zu checks\n", ok ? "PASSED" : "FAILED", checks.size());
  return ok ? 0 : 1;
}

int CmdDemo(const DemoOptions& a) {
  const std::string& dir = a.out;
  const std::uint64_t seed = static_cast<std::uint64_t>(a.seed);
  MakeDirectories(dir);
  std::printf("== 1. MORE optimizer on 10-D sphere and Rosenbrock (exact dual solver)\n");
  bool ok = true;
  for (const std::string fn : {"sphere", "rosenbrock"}) {
    const OptimizeRun run =
        RunOptimize(fn, 10, seed, 100000, fn == "sphere" ? 1e-8 : 1e-6, 1.0, 0.2, SolverBackend::kExactNewton, true);
    WriteFileAtomically(dir + "/optimize_" + fn + ".csv", run.csv);
    std::printf("%-10s best f = %.3e after %ld evaluations (%d iterations, %d rejected steps, %.2f s): %s\n",
                fn.c_str(), run.result.value, run.result.evaluations, run.result.iterations, run.result.rejected_steps,
                run.seconds, run.result.stop_reason.c_str());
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

}  // namespace moeps::cli
