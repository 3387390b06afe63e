// moeps bench step: what one whole step costs, split into fit / dual / update, against the bare
// linear-algebra floor of its surrogate fit, measured in the same run.
//
// Contextual MORE (ContextualMoreStep::Update(old, contexts, theta, rewards): ridge fit, exact dual solve,
// closed-form update) at the paper's three component sizes, and plain MORE (MoreStep, the 2-D context step
// of the planar reacher). Samples come from the old distribution, rewards from a noisy reacher-like
// (non-quadratic) function. The floor: with D = m + d inputs and F = D(D+1)/2 + D + 1 features, the N x F
// feature matrix X is built once; then only X^T W X (AddGramLower, the fits' own kernel), X^T W y and the LLT solve
// are timed. Floor and step are timed alternately in one loop (steady_clock, warm-up first) and their
// medians compared, so the ratio does not depend on how busy the shared machine was.
#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <malloc.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "moeps/bench/bench.h"
#include "moeps/bench/bench_util.h"
#include "moeps/bench/consumer/step_problem.h"
#include "moeps/models/gaussian.h"
#include "moeps/models/linear_gaussian.h"
#include "moeps/models/random.h"
#include "moeps/objectives/more_step.h"
#include "moeps/objectives/surrogate.h"
#include "moeps/objectives/surrogate_ridge.h"
#include "moeps/validation/known_problems.h"

namespace moeps::bench {
namespace {

using Clock = std::chrono::steady_clock;
using util::Median;

constexpr double kTargetRatio = 1.5;            // step / floor
constexpr double kTargetReacherSeconds = 1e-4;  // whole planar-reacher step
constexpr int kWarmup = 10;

double Seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

// The fit's irreducible work: weighted normal equations of a fixed N x F feature matrix and their Cholesky solve.
class NormalEquationsFloor {
 public:
  NormalEquationsFloor(const Eigen::MatrixXd& inputs, const Eigen::VectorXd& y) : y_(y) {
    const Eigen::Index n = inputs.rows(), dim = inputs.cols();
    const Eigen::Index f = dim * (dim + 1) / 2 + dim + 1;
    x_.resize(n, f);
    for (Eigen::Index s = 0; s < n; ++s) {
      Eigen::Index k = 0;
      for (Eigen::Index i = 0; i < dim; ++i)
        for (Eigen::Index j = i; j < dim; ++j) x_(s, k++) = inputs(s, i) * inputs(s, j);
      for (Eigen::Index i = 0; i < dim; ++i) x_(s, k++) = inputs(s, i);
      x_(s, k++) = 1.0;
    }
    w_ = Eigen::VectorXd::Ones(n);  // the steps below are unweighted; the floor still applies W
    sqrt_w_ = w_.cwiseSqrt();
    scaled_.resize(n, f);
    wy_.resize(n);
    gram_.resize(f, f);
    rhs_.resize(f);
    beta_.resize(f);
  }
  int features() const { return static_cast<int>(x_.cols()); }

  // Returns a coefficient so that the work cannot be optimised away.
  double Run() {
    scaled_.noalias() = sqrt_w_.asDiagonal() * x_;
    gram_.setZero();
    AddGramLower(scaled_, &gram_, &gram_ws_);  // X^T W X, lower triangle (the fits' kernel, no per-call allocation)
    wy_ = w_.cwiseProduct(y_);
    rhs_.noalias() = x_.transpose() * wy_;  // X^T W y
    gram_.diagonal().array() += 1e-10;
    llt_.compute(gram_);
    beta_ = llt_.solve(rhs_);
    return beta_(0);
  }

 private:
  Eigen::MatrixXd x_, scaled_, gram_;
  Eigen::VectorXd y_, w_, sqrt_w_, wy_, rhs_, beta_;
  Eigen::LLT<Eigen::MatrixXd, Eigen::Lower> llt_;
  GramWorkspace gram_ws_;
};

struct Row {
  std::string name, kind;
  int d = 0, m = 0, n = 0, inputs = 0, features = 0, repeats = 0;
  double epsilon = 0, entropy_bonus = 0;
  double floor = 0, step = 0, step_warm = 0, fit = 0, dual = 0, update = 0;
  int dual_evaluations = 0, dual_evaluations_warm = 0;
  double kl = 0, eta = 0;
  bool accepted = true;  // every timed step accepted with KL <= eps (1 + slack)
  std::string message;
  double ratio() const { return step / floor; }
};

// Times `floor.Run()` and `step(warm)` alternately; step returns its StepSummary.
template <typename StepFn>
void TimeRow(NormalEquationsFloor* floor, StepFn step, int repeats, Row* row) {
  std::vector<double> t_floor, t_step, t_warm, t_fit, t_dual, t_update;
  volatile double sink = 0;
  Multipliers warm;
  for (int r = -kWarmup; r < repeats; ++r) {
    const auto t0 = Clock::now();
    sink = sink + floor->Run();
    const auto t1 = Clock::now();
    const StepSummary cold = step(nullptr);
    const auto t2 = Clock::now();
    if (r == -kWarmup) warm = {1.3 * cold.eta, 0.0};  // a nearby previous step's multiplier
    const StepSummary hot = step(&warm);
    const auto t3 = Clock::now();
    for (const StepSummary* s : {&cold, &hot}) {
      if (!s->accepted || !(s->kl <= s->epsilon * (1 + 1e-3))) {
        row->accepted = false;
        row->message = s->message.empty() ? "KL above epsilon" : s->message;
      }
    }
    if (r < 0) continue;
    t_floor.push_back(Seconds(t0, t1));
    t_step.push_back(Seconds(t1, t2));
    t_warm.push_back(Seconds(t2, t3));
    t_fit.push_back(cold.seconds_fit);
    t_dual.push_back(cold.seconds_dual);
    t_update.push_back(cold.seconds_update);
    row->dual_evaluations = cold.solver.evaluations + cold.solver.polish_evaluations;
    row->dual_evaluations_warm = hot.solver.evaluations + hot.solver.polish_evaluations;
    row->kl = cold.kl;
    row->eta = cold.eta;
  }
  row->repeats = repeats;
  row->floor = Median(t_floor);
  row->step = Median(t_step);
  row->step_warm = Median(t_warm);
  row->fit = Median(t_fit);
  row->dual = Median(t_dual);
  row->update = Median(t_update);
}

Row ContextualRow(const char* name, int d, int m, int n, double alpha, double eps, std::uint64_t seed, int repeats) {
  const ContextualStepProblem p = MakeContextualStepProblem(d, m, n, seed);
  const Eigen::MatrixXd& contexts = p.contexts;
  const Eigen::MatrixXd& theta = p.theta;
  const Eigen::VectorXd& rewards = p.rewards;
  const LinearGaussian& old = p.old;
  StepOptions options;
  options.epsilon = eps;
  options.entropy_bonus = alpha;
  const ContextualMoreStep stepper(options);

  Eigen::MatrixXd joint(n, m + d);
  joint << contexts, theta;
  NormalEquationsFloor floor(joint, rewards);
  Row row;
  row.name = name;
  row.kind = "contextual_more";
  row.d = d;
  row.m = m;
  row.n = n;
  row.inputs = m + d;
  row.features = floor.features();
  row.epsilon = eps;
  row.entropy_bonus = alpha;
  MOEPS_CHECK(row.features == QuadraticFeatureCount(m + d), "floor feature count");
  TimeRow(
      &floor,
      [&](const Multipliers* warm) {
        return stepper.Update(old, contexts, theta, rewards, Eigen::VectorXd(), warm).summary;
      },
      repeats, &row);
  return row;
}

// The planar reacher's context step: pi(c|o) is a 2-D Gaussian, MORE with tau_H = beta = 1, epsilon 0.001.
Row PlainRow(const char* name, int n, std::uint64_t seed, int repeats) {
  Rng rng(seed);
  Eigen::MatrixXd cov(2, 2);
  cov << 0.16, 0.05, 0.05, 2.25;
  const Gaussian old(Eigen::Vector2d(5.75, 0.0), cov);
  const Eigen::MatrixXd samples = old.Sample(n, rng);
  Eigen::VectorXd rewards(n);
  for (int i = 0; i < n; ++i) {
    const double dx = samples(i, 0) - 6.0, dy = samples(i, 1) - 1.0;
    rewards(i) = -0.5 * (dx * dx + dy * dy) + 0.3 * std::sin(2.0 * samples(i, 0)) + 0.05 * rng.Normal();
  }
  StepOptions options;
  options.epsilon = 1e-3;
  options.entropy_bonus = 1.0;
  const MoreStep stepper(options);
  NormalEquationsFloor floor(samples, rewards);
  Row row;
  row.name = name;
  row.kind = "more";
  row.d = 2;
  row.m = 0;
  row.n = n;
  row.inputs = 2;
  row.features = floor.features();
  row.epsilon = options.epsilon;
  row.entropy_bonus = options.entropy_bonus;
  TimeRow(
      &floor,
      [&](const Multipliers* warm) { return stepper.Update(old, samples, rewards, Eigen::VectorXd(), warm).summary; },
      repeats, &row);
  return row;
}

Json ToJson(const std::vector<Row>& rows) {
  Json out = Json::array();
  for (const Row& r : rows) {
    Json j;
    j["size"] = r.name;
    j["kind"] = r.kind;
    j["d"] = r.d;
    j["m"] = r.m;
    j["N"] = r.n;
    j["D"] = r.inputs;
    j["F"] = r.features;
    j["epsilon"] = r.epsilon;
    j["entropy_bonus"] = r.entropy_bonus;
    j["repeats"] = r.repeats;
    j["floor_seconds"] = r.floor;
    j["step_seconds"] = r.step;
    j["ratio"] = r.ratio();
    j["fit_seconds"] = r.fit;
    j["dual_seconds"] = r.dual;
    j["update_seconds"] = r.update;
    j["step_warm_seconds"] = r.step_warm;
    j["dual_evaluations"] = r.dual_evaluations;
    j["dual_evaluations_warm"] = r.dual_evaluations_warm;
    j["eta"] = r.eta;
    j["kl"] = r.kl;
    j["accepted"] = r.accepted;
    out.push_back(std::move(j));
  }
  return out;
}

}  // namespace

int RunStep(const std::vector<std::string>& args) {
  const util::BenchArgs a = util::ParseBenchArgs(args, "step", 201);
  std::vector<Row> rows;
  rows.push_back(ContextualRow("planar reacher", 10, 2, 136, 1e-4, 0.01, 11, a.repeats));
  rows.push_back(ContextualRow("beer pong", 15, 2, 256, 1e-3, 0.01, 12, a.repeats));
  rows.push_back(ContextualRow("table tennis", 22, 4, 567, 1e-5, 0.01, 13, a.repeats));
  rows.push_back(PlainRow("reacher context N=136", 136, 14, a.repeats));
  rows.push_back(PlainRow("reacher context N=9", RecommendedSampleCount(2), 15, a.repeats));
  // The rows above run under glibc's default malloc settings, as in any program that links the library. The
  // last row repeats the table-tennis step with the thresholds raised process-wide (what `moeps` itself used
  // to set); it comes last because the setting cannot be undone. Its ratio to the plain row shows what such a
  // setting would still buy (the library reuses its large buffers, so ~1).
  mallopt(M_MMAP_THRESHOLD, 256 << 20);
  mallopt(M_TRIM_THRESHOLD, 512 << 20);
  rows.push_back(ContextualRow("table tennis +mallopt", 22, 4, 567, 1e-5, 0.01, 13, a.repeats));

  std::printf(
      "bench step: whole steps vs the normal-equations floor of their fit, medians of %d (after %d warm-up), "
      "floor and step timed alternately in one run\n",
      a.repeats, kWarmup);
  std::printf("%-22s %3s %2s %4s %4s %10s %10s %7s %9s %9s %9s %8s %5s %10s %5s\n", "size", "d", "m", "N", "F",
              "floor[us]", "step[us]", "st/fl", "fit[us]", "dual[us]", "upd[us]", "fit/fl", "ev", "warm[us]", "ev.w");
  bool all_accepted = true;
  for (const Row& r : rows) {
    std::printf("%-22s %3d %2d %4d %4d %10.1f %10.1f %7.2f %9.1f %9.1f %9.1f %8.2f %5d %10.1f %5d%s\n", r.name.c_str(),
                r.d, r.m, r.n, r.features, r.floor * 1e6, r.step * 1e6, r.ratio(), r.fit * 1e6, r.dual * 1e6,
                r.update * 1e6, r.fit / r.floor, r.dual_evaluations, r.step_warm * 1e6, r.dual_evaluations_warm,
                r.accepted ? "" : ("  REJECTED: " + r.message).c_str());
    all_accepted = all_accepted && r.accepted;
  }
  std::printf(
      "(F = D(D+1)/2 + D + 1 with D = m + d; floor = X^T W X by the fits' Gram kernel + X^T W y + LLT solve on a "
      "prebuilt N x F matrix; step = cold-start Update incl. fit, dual and update; fit/dual/upd = the "
      "step's own StepSummary timings; ev = dual evaluations; warm = the same step warm-started at 1.3 x eta)\n");

  std::printf("\ntargets:\n");
  for (const Row& r : rows) {
    if (r.kind != "contextual_more") continue;
    std::printf("  %-16s step/floor = %.2f (target <= %.1f): %s\n", r.name.c_str(), r.ratio(), kTargetRatio,
                r.ratio() <= kTargetRatio ? "met" : "MISSED");
  }
  const Row& plain = rows[2];
  const Row& tuned = rows.back();
  // The two rows run one after the other, so each step is taken relative to the floor timed alternately with
  // it (the floor allocates nothing, so it tracks only how busy the machine was).
  const double consumer_vs_tuned = plain.ratio() / tuned.ratio();
  std::printf(
      "  table tennis     default malloc vs raised thresholds: step/floor %.2f vs %.2f = %.2f "
      "(%.1f vs %.1f us; target <= 1.2): %s\n",
      plain.ratio(), tuned.ratio(), consumer_vs_tuned, plain.step * 1e6, tuned.step * 1e6,
      consumer_vs_tuned <= 1.2 ? "met" : "MISSED");
  const Row& reacher = rows.front();
  std::printf("  planar reacher   whole step = %.1f us (target < %.0f us on one core): %s\n", reacher.step * 1e6,
              kTargetReacherSeconds * 1e6, reacher.step < kTargetReacherSeconds ? "met" : "MISSED");

  if (!a.json.empty()) {
    WriteJsonAtomically(a.json, ToJson(rows));
    std::printf("wrote %s (%zu records)\n", a.json.c_str(), rows.size());
  }
  if (!all_accepted) {
    std::printf("FAILED: a timed step was rejected\n");
    return 1;
  }
  std::printf("PASSED: every timed step was accepted with KL <= epsilon\n");
  return 0;
}

}  // namespace moeps::bench
