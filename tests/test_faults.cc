// Fault injection into SVSL training (objectives/svsl/trainer.h) through test evaluators: NaN / +Inf / -Inf
// rewards, an evaluator that throws (one thread and in parallel fine-tuning), punished rows as an unstable
// simulation leaves them (through the rollout engine, which counts them), absurdly scaled rewards, and a wrong
// batch size. What must hold: nothing non-finite ever reaches a distribution (every component's mean, covariance
// and the gating are checked after every Step()); a non-finite reward or a failing evaluator stops Step() with
// an exception naming what went wrong; a trainer whose Step() failed refuses to go on or to checkpoint (its state
// may be partway through the iteration); a checkpoint written before the fault loads and continues to the
// uninterrupted run's result; a step that cannot be taken is rejected, counted in rejected_total and logged
// with its reason.
#define BOOST_TEST_MODULE faults
#include <boost/test/unit_test.hpp>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "moeps/models/mixture.h"
#include "moeps/models/text_io.h"
#include "moeps/objectives/svsl/config.h"
#include "moeps/objectives/svsl/trainer.h"
#include "moeps/rollouts/planar_reacher.h"
#include "moeps/rollouts/rollout_engine.h"
#include "moeps/rollouts/task.h"
#include "test_util.h"

using moeps::Mixture;
using moeps::PlanarReacher;
using moeps::SampleEvaluation;
using moeps::SampleEvaluator;
using moeps::SvslConfig;
using moeps::SvslTrainer;
using moeps_test::MessageHas;

namespace {

enum class Fault { kNone, kNaN, kPosInf, kNegInf, kThrow };

const char* FaultName(Fault f) {
  switch (f) {
    case Fault::kNaN: return "NaN";
    case Fault::kPosInf: return "+Inf";
    case Fault::kNegInf: return "-Inf";
    case Fault::kThrow: return "throw";
    default: return "none";
  }
}

// The planar reacher's evaluation, with `fault` injected into row `row` of evaluator call number `call` (calls
// counted from 0 over the trainer's life; with `from_call_on`, every call from that one on). Counts calls.
struct FaultyEvaluator {
  const PlanarReacher* task;
  Fault fault = Fault::kNone;
  long call = -1;
  int row = 0;
  bool from_call_on = false;
  std::shared_ptr<std::atomic<long>> calls = std::make_shared<std::atomic<long>>(0);

  void operator()(const Eigen::MatrixXd& c, const Eigen::MatrixXd& th, SampleEvaluation* ev) const {
    const long n = calls->fetch_add(1);
    moeps::TaskOutcome o;
    task->Evaluate(c, th, &o);
    ev->reward = o.reward;
    ev->success = ((o.distance.array() <= task->success_distance()) && (o.collision.array() == 0)).cast<int>();
    if (fault == Fault::kNone || !(n == call || (from_call_on && n >= call))) return;
    const int r = std::min<int>(row, static_cast<int>(ev->reward.size()) - 1);
    switch (fault) {
      case Fault::kNaN: ev->reward(r) = std::numeric_limits<double>::quiet_NaN(); break;
      case Fault::kPosInf: ev->reward(r) = std::numeric_limits<double>::infinity(); break;
      case Fault::kNegInf: ev->reward(r) = -std::numeric_limits<double>::infinity(); break;
      case Fault::kThrow: throw std::runtime_error("simulator crashed in call " + std::to_string(n));
      default: break;
    }
  }
};

using moeps_test::ShortConfig;

// The run settings of these tests: seed 4, no periodic checkpoints, threads as asked.
SvslTrainer MakeTrainer(const SvslConfig& cfg, const PlanarReacher& task, const SampleEvaluator& ev, int threads = 1) {
  moeps::SvslRunSettings run;
  run.seed = 4;
  run.checkpoint_every = 0;
  run.threads = threads;
  run.task = task.name();
  return SvslTrainer(cfg, task.context_lower(), task.context_upper(), task.parameter_dim(), ev, run);
}

// Every number of every distribution of the model finite, and the gating finite and normalised on a grid.
void RequireFiniteModel(const Mixture& m, const std::string& when) {
  BOOST_TEST_CONTEXT(when) {
    for (int o = 0; o < m.size(); ++o) {
      BOOST_TEST_REQUIRE(m.expert(o).gain().allFinite());
      BOOST_TEST_REQUIRE(m.expert(o).offset().allFinite());
      BOOST_TEST_REQUIRE(m.expert(o).covariance().allFinite());
      BOOST_TEST_REQUIRE(m.context(o).mean().allFinite());
      BOOST_TEST_REQUIRE(m.context(o).covariance().allFinite());
    }
    BOOST_TEST_REQUIRE(m.prior().probabilities().allFinite());
    if (m.size() == 0) return;
    Eigen::MatrixXd c(9, 2);
    for (int i = 0; i < 9; ++i) c.row(i) << 4.0 + 0.5 * (i % 3), -6.0 + 6.0 * (i / 3);
    const Eigen::MatrixXd g = m.LogGating(c);
    BOOST_TEST_REQUIRE(g.allFinite());
    for (int i = 0; i < 9; ++i) BOOST_TEST_REQUIRE(std::abs(g.row(i).array().exp().sum() - 1.0) < 1e-9);
  }
}

// Steps to the end, checking the model after every step.
void RunToEnd(SvslTrainer* t, const std::string& what) {
  while (!t->done()) {
    t->Step();
    RequireFiniteModel(t->model(), what + ", after iteration " + std::to_string(t->iteration()));
  }
}

// The number of evaluator calls made before each iteration of a healthy run (calls_before[i] = before Step i+1).
std::vector<long> CallsBeforeEachIteration(const SvslConfig& cfg, const PlanarReacher& task) {
  FaultyEvaluator ev{&task};
  SvslTrainer t = MakeTrainer(cfg, task, ev);
  std::vector<long> calls;
  while (!t.done()) {
    calls.push_back(ev.calls->load());
    t.Step();
  }
  return calls;
}

// After a failed Step(): the model is finite, and the trainer refuses to step or checkpoint again.
void RequireStopped(SvslTrainer* t, long iteration, const std::string& what) {
  RequireFiniteModel(t->model(), what + ", after the failed step");
  BOOST_TEST(t->iteration() == iteration);
  BOOST_CHECK_EXCEPTION(t->Step(), std::logic_error, (MessageHas{"failed", "checkpoint"}));
  BOOST_CHECK_EXCEPTION(t->SerializeCheckpoint(), std::logic_error, (MessageHas{"failed", "checkpoint"}));
}

}  // namespace

BOOST_AUTO_TEST_SUITE(faults)

// A NaN or infinite reward in any phase (a new component's buffer fill, its own step, fine-tuning, the prior
// phase's refill) is refused naming the row before it reaches a buffer or a distribution; the checkpoint taken
// just before continues, with a healthy evaluator, to the healthy run's exact result.
BOOST_AUTO_TEST_CASE(non_finite_rewards_are_refused_and_the_last_checkpoint_continues) {
  const PlanarReacher task;
  const SvslConfig cfg = ShortConfig();
  const std::vector<long> calls = CallsBeforeEachIteration(cfg, task);
  BOOST_REQUIRE(calls.size() == 50u);
  FaultyEvaluator healthy{&task};
  SvslTrainer reference = MakeTrainer(cfg, task, healthy);
  RunToEnd(&reference, "healthy run");
  const std::string reference_checkpoint = reference.SerializeCheckpoint();
  // Iteration (0-based) and the call offset within it: 0 = first fill of component 0, 5 = its own step,
  // 20 = the second component's fill, 29 = fine-tuning (both components), 40 = the prior phase's refill,
  // 22 +1 = the context samples of an addition step.
  const std::vector<std::pair<long, long>> points = {{0, 0}, {5, 0}, {20, 1}, {29, 2}, {40, 0}, {22, 1}};
  int case_no = 0;
  for (const Fault f : {Fault::kNaN, Fault::kPosInf, Fault::kNegInf}) {
    for (const auto& [k, offset] : points) {
      const std::string what =
          std::string(FaultName(f)) + " in iteration " + std::to_string(k + 1) + ", call +" + std::to_string(offset);
      BOOST_TEST_CONTEXT(what) {
        FaultyEvaluator ev{&task, f, calls[k] + offset, 3};
        SvslTrainer t = MakeTrainer(cfg, task, ev);
        for (long i = 0; i < k; ++i) {
          t.Step();
          RequireFiniteModel(t.model(), what + ", iteration " + std::to_string(i + 1));
        }
        const std::string path = "test_faults_" + std::to_string(case_no++) + ".ckpt";
        t.SaveCheckpoint(path);
        BOOST_CHECK_EXCEPTION(
            t.Step(), std::invalid_argument,
            (MessageHas{"evaluator reward(3, 0)", f == Fault::kNaN ? "nan" : "inf", "must be finite"}));
        RequireStopped(&t, k, what);
        SvslTrainer resumed = SvslTrainer::LoadCheckpoint(path, task.name(), task.context_lower(), task.context_upper(),
                                                          task.parameter_dim(), healthy);
        RunToEnd(&resumed, what + ", resumed");
        BOOST_TEST((resumed.model() == reference.model()));
        BOOST_TEST((resumed.SerializeCheckpoint() == reference_checkpoint));
        std::remove(path.c_str());
      }
    }
  }
}

// An evaluator that throws: the exception leaves Step() unchanged, with one thread and when the fine-tuning
// components are evaluated in parallel; the checkpoint before it still loads and continues exactly.
BOOST_AUTO_TEST_CASE(a_throwing_evaluator_propagates_out_of_step) {
  const PlanarReacher task;
  for (const int threads : {1, 2}) {
    SvslConfig cfg = ShortConfig();
    const std::vector<long> calls = CallsBeforeEachIteration(cfg, task);
    FaultyEvaluator healthy{&task};
    SvslTrainer reference = MakeTrainer(cfg, task, healthy, threads);
    RunToEnd(&reference, "healthy run");
    // 7: an addition step; 29: fine-tuning (two components at once when threads = 2): every call of the
    // iteration from its second on throws.
    for (const long k : {7L, 29L}) {
      const std::string what = "threads " + std::to_string(threads) + ", iteration " + std::to_string(k + 1);
      BOOST_TEST_CONTEXT(what) {
        FaultyEvaluator ev{&task, Fault::kThrow, calls[k] + 1, 0, true};
        SvslTrainer t = MakeTrainer(cfg, task, ev, threads);
        for (long i = 0; i < k; ++i) t.Step();
        const std::string path = "test_faults_throw.ckpt";
        t.SaveCheckpoint(path);
        BOOST_CHECK_EXCEPTION(t.Step(), std::runtime_error, (MessageHas{"simulator crashed in call"}));
        RequireStopped(&t, k, what);
        SvslTrainer resumed = SvslTrainer::LoadCheckpoint(path, task.name(), task.context_lower(), task.context_upper(),
                                                          task.parameter_dim(), healthy);
        RunToEnd(&resumed, what + ", resumed");
        BOOST_TEST((resumed.model() == reference.model()));
        std::remove(path.c_str());
      }
    }
  }
}

// A batch answered with the wrong number of rewards is refused naming the sizes.
BOOST_AUTO_TEST_CASE(a_wrong_batch_size_is_refused) {
  const PlanarReacher task;
  const SampleEvaluator short_by_one = [&task](const Eigen::MatrixXd& c, const Eigen::MatrixXd& th,
                                               SampleEvaluation* ev) {
    moeps::TaskOutcome o;
    task.Evaluate(c, th, &o);
    ev->reward = o.reward.head(o.reward.size() - 1);
  };
  SvslTrainer t = MakeTrainer(ShortConfig(), task, short_by_one);
  BOOST_CHECK_EXCEPTION(t.Step(), std::invalid_argument, (MessageHas{"evaluator reward size", "must equal"}));
  RequireStopped(&t, 0, "wrong batch size");
}

// A task whose simulation becomes unstable for some rows ends those episodes with its punishment and flags them
// (TaskOutcome::unstable); through the rollout engine (which counts them) the trainer sees finite, punished
// rewards: training goes on, every distribution stays finite, and the engine's count matches the rows flagged.
class UnstableReacher : public moeps::Task {
 public:
  std::string name() const override { return "unstable-reacher"; }
  int context_dim() const override { return 2; }
  int parameter_dim() const override { return base_.parameter_dim(); }
  const Eigen::VectorXd& context_lower() const override { return base_.context_lower(); }
  const Eigen::VectorXd& context_upper() const override { return base_.context_upper(); }
  double success_distance() const override { return base_.success_distance(); }
  void Evaluate(const Eigen::Ref<const Eigen::MatrixXd>& c, const Eigen::Ref<const Eigen::MatrixXd>& th,
                moeps::TaskOutcome* out) const override {
    base_.Evaluate(c, th, out);
    out->unstable = Eigen::VectorXi::Zero(c.rows());
    for (Eigen::Index i = 0; i < c.rows(); ++i)
      if (th(i, 0) > 0.35) {  // "diverges": a large first joint angle
        out->reward(i) = -2000.0;
        out->unstable(i) = 1;
        out->distance(i) = 1e3;
      }
  }

 private:
  PlanarReacher base_;
};

BOOST_AUTO_TEST_CASE(unstable_rows_are_punished_counted_and_never_reach_a_distribution) {
  const UnstableReacher task;
  moeps::RolloutEngine engine(task, 2);
  std::atomic<long> flagged{0};
  const SampleEvaluator ev = [&](const Eigen::MatrixXd& c, const Eigen::MatrixXd& th, SampleEvaluation* out) {
    moeps::TaskOutcome o;
    engine.Evaluate(c, th, &o);
    flagged += o.unstable.sum();
    out->reward = o.reward;
    out->success = ((o.distance.array() <= task.success_distance()) && (o.collision.array() == 0)).cast<int>();
  };
  SvslConfig cfg = ShortConfig();
  SvslTrainer t(cfg, task.context_lower(), task.context_upper(), task.parameter_dim(), ev);
  long rejected_lines = 0;
  t.set_step_log([&](const std::string& line) { rejected_lines += line.find("REJECTED") != std::string::npos; });
  RunToEnd(&t, "unstable rows");
  BOOST_TEST_MESSAGE("unstable rows " << flagged.load() << " of " << engine.counters().samples << ", rejected steps "
                                      << t.rejected_total());
  BOOST_TEST(flagged.load() > 0);
  BOOST_TEST(engine.counters().unstable == flagged.load());
  BOOST_TEST(t.rejected_total() == rejected_lines);
}

// Rewards scaled to absurd finite sizes: up to 1e150 training goes on (the steps see the scale through their
// surrogates) with every distribution finite; beyond, the batch is refused naming the row (the surrogate's
// least squares would overflow and fail under an internal name), and the trainer stops.
BOOST_AUTO_TEST_CASE(absurd_reward_scales_train_or_are_refused_naming_the_row) {
  const PlanarReacher task;
  for (const double scale : {1e-300, 1e100, 1e150, 1e160, 1e300}) {
    BOOST_TEST_CONTEXT("rewards x " << scale) {
      const SampleEvaluator ev = [&task, scale](const Eigen::MatrixXd& c, const Eigen::MatrixXd& th,
                                                SampleEvaluation* out) {
        moeps::TaskOutcome o;
        task.Evaluate(c, th, &o);
        out->reward = o.reward.cwiseMax(-100.0) * (scale / 100.0);  // |reward| <= scale
      };
      SvslTrainer t = MakeTrainer(ShortConfig(), task, ev);
      if (scale <= 1e150) {
        RunToEnd(&t, "scaled rewards");
        BOOST_TEST(t.done());
      } else {
        BOOST_CHECK_EXCEPTION(t.Step(), std::invalid_argument,
                              (MessageHas{"evaluator reward(", "must lie within +-1e150"}));
        RequireStopped(&t, 0, "scaled rewards");
      }
    }
  }
}

// Steps that cannot be taken (KL bounds of 1e-9: the dual's solution misses them) are rejected: each one keeps
// its old distribution, is counted in rejected_total and in the iteration's metrics, and is logged as REJECTED
// with its reason; nothing non-finite results.
BOOST_AUTO_TEST_CASE(rejected_steps_are_counted_and_logged_with_their_reason) {
  const PlanarReacher task;
  FaultyEvaluator ev{&task};
  SvslConfig cfg = ShortConfig();
  cfg.epsilon_component = cfg.epsilon_context = cfg.epsilon_prior = 1e-9;
  SvslTrainer t = MakeTrainer(cfg, task, ev);
  long lines = 0, rejected_lines = 0, iteration_lines = 0, iteration_rejected = 0, unchanged_checked = 0;
  bool reasons = true;
  t.set_step_log([&](const std::string& line) {
    ++lines;
    ++iteration_lines;
    if (line.find("REJECTED") == std::string::npos) return;
    ++rejected_lines;
    ++iteration_rejected;
    reasons = reasons && line.find(" (") != std::string::npos && line.back() == ')';
  });
  while (!t.done()) {
    const Mixture before = t.model();
    iteration_lines = iteration_rejected = 0;
    const moeps::IterationMetrics m = t.Step();
    RequireFiniteModel(t.model(), "epsilon 1e-9, after iteration " + std::to_string(t.iteration()));
    BOOST_TEST_REQUIRE(m.rejected_total == rejected_lines);
    // An addition iteration whose every step was rejected leaves the trained component as it was.
    const int o = m.trained;
    if (m.phase == "add" && o >= 0 && iteration_lines > 0 && iteration_rejected == iteration_lines &&
        before.size() == t.model().size()) {
      ++unchanged_checked;
      BOOST_TEST((t.model().expert(o).gain() == before.expert(o).gain()));
      BOOST_TEST((t.model().expert(o).offset() == before.expert(o).offset()));
      BOOST_TEST((t.model().expert(o).cholesky() == before.expert(o).cholesky()));
      BOOST_TEST((t.model().context(o).mean() == before.context(o).mean()));
      BOOST_TEST((t.model().context(o).covariance() == before.context(o).covariance()));
    }
  }
  BOOST_TEST_MESSAGE(lines << " steps, " << t.rejected_total() << " rejected; " << unchanged_checked
                           << " iterations with every step rejected left their component unchanged");
  BOOST_TEST(unchanged_checked > 0);
  BOOST_TEST(rejected_lines > 0);
  BOOST_TEST(t.rejected_total() == rejected_lines);
  BOOST_TEST(reasons);
}

BOOST_AUTO_TEST_SUITE_END()
