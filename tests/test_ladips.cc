// LaDiPS as reconstructed (objectives/ladips_step.h, objectives/ladips_trainer.h): the gating dual's derivatives
// against finite differences, the option values against Monte Carlo, the gating bounds holding for the returned
// mixture (recomputed here from its own gating), one option = contextual MORE on the same samples, bad input, and
// short training runs (improvement, resume determinism with reused samples, checkpoint damage).
#define BOOST_TEST_MODULE ladips
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <stdlib.h>
#include <unistd.h>

#include <Eigen/Core>

#include "moeps/common/thread_pool.h"
#include "moeps/models/mixture.h"
#include "moeps/models/random.h"
#include "moeps/objectives/ladips_step.h"
#include "moeps/objectives/ladips_trainer.h"
#include "moeps/objectives/more_step.h"
#include "moeps/objectives/surrogate_ridge.h"
#include "moeps/rollouts/task.h"
#include "moeps/solvers/dual_problem.h"
#include "moeps/solvers/solver.h"
#include "ladips_gating_stall.h"
#include "test_util.h"

using moeps::LadipsConfig;
using moeps::LadipsGatingDual;
using moeps::LadipsOptions;
using moeps::LadipsStepSummary;
using moeps::LadipsTrainer;
using moeps::Mixture;
using moeps::Rng;
using moeps_test::MessageHas;

namespace {

// k options on 2-D contexts and 3-D parameters whose gatings overlap.
Mixture MakeMixture(int k, std::uint64_t seed) {
  Rng rng(seed);
  Mixture m(2, 3);
  for (int o = 0; o < k; ++o) {
    Eigen::VectorXd mu(2), off(3);
    for (int i = 0; i < 2; ++i) mu(i) = rng.Normal() * 0.5;
    for (int i = 0; i < 3; ++i) off(i) = rng.Normal();
    const Eigen::MatrixXd gain = 0.3 * rng.StandardNormal(3, 2);
    m.Add(moeps::LinearGaussian(gain, off, 0.5 * Eigen::MatrixXd::Identity(3, 3)),
          moeps::Gaussian(mu, 0.6 * Eigen::MatrixXd::Identity(2, 2)));
  }
  return m;
}

struct Batch {
  Eigen::MatrixXd c, th;
  Eigen::VectorXd r, lq;
};

// Contexts from N(0, I), parameters from the mixture; a reward that prefers theta_1..2 near the context.
Batch MakeBatch(const Mixture& m, int n, std::uint64_t seed) {
  Rng rng(seed);
  Batch b;
  b.c = rng.StandardNormal(n, 2);
  b.th = m.Act(b.c, rng, false);
  b.lq = m.LogDensity(b.c, b.th);
  b.r.resize(n);
  for (int i = 0; i < n; ++i)
    b.r(i) = -(b.th.row(i).head(2) - b.c.row(i)).squaredNorm() - 0.3 * b.th(i, 2) * b.th(i, 2);
  return b;
}

double MeanKl(const Eigen::MatrixXd& lp, const Eigen::MatrixXd& lq) {
  double kl = 0;
  for (Eigen::Index i = 0; i < lp.rows(); ++i)
    for (Eigen::Index o = 0; o < lp.cols(); ++o) kl += std::exp(lp(i, o)) * (lp(i, o) - lq(i, o));
  return kl / static_cast<double>(lp.rows());
}

double MeanEntropy(const Eigen::MatrixXd& lp) {
  double h = 0;
  for (Eigen::Index i = 0; i < lp.rows(); ++i)
    for (Eigen::Index o = 0; o < lp.cols(); ++o) h -= std::exp(lp(i, o)) * lp(i, o);
  return h / static_cast<double>(lp.rows());
}

}  // namespace

BOOST_AUTO_TEST_CASE(gating_dual_derivatives_match_central_differences) {
  const Mixture m = MakeMixture(5, 1);
  Rng rng(2);
  const Eigen::MatrixXd c = rng.StandardNormal(40, 2);
  const Eigen::MatrixXd v = rng.StandardNormal(40, 5);
  const LadipsGatingDual dual(m.LogGating(c), v, 0.05, 1.2);
  for (const std::vector<double>& x :
       {std::vector<double>{1.3, 0.4}, std::vector<double>{0.2, 2.0}, std::vector<double>{5.0, 1e-3}}) {
    const moeps::GradientCheckResult gc = moeps::CheckGradient(dual, x);
    BOOST_TEST_REQUIRE(gc.evaluated);
    BOOST_TEST(gc.max_relative_error < 1e-6);
    double h[4];
    BOOST_TEST_REQUIRE(dual.Hessian(x.data(), h));
    double worst = 0;
    for (int j = 0; j < 2; ++j) {
      const double step = 1e-6 * std::max(std::abs(x[j]), 1e-1);
      std::vector<double> xp = x, xm = x;
      xp[j] += step;
      xm[j] -= step;
      double gp[2], gm[2], vp = 0, vm = 0;
      BOOST_TEST_REQUIRE(dual.Evaluate(xp.data(), &vp, gp));
      BOOST_TEST_REQUIRE(dual.Evaluate(xm.data(), &vm, gm));
      for (int i = 0; i < 2; ++i) {
        const double fd = (gp[i] - gm[i]) / (2 * step), an = h[j * 2 + i];
        worst = std::max(worst, std::abs(fd - an) / std::max({std::abs(fd), std::abs(an), 1e-4}));
      }
    }
    BOOST_TEST(worst < 1e-5);
    for (int i = 0; i < 2; ++i) {
      double d2 = 0;
      BOOST_TEST_REQUIRE(dual.SecondDerivative(x.data(), i, &d2));
      BOOST_TEST(d2 == h[3 * i]);
    }
  }
  double value = 0, g[2];
  const double bad[2] = {0.0, 1.0};
  BOOST_TEST(!dual.Evaluate(bad, &value, g));
}

// A loose KL bound puts eta at its lower bound while the entropy multiplier is still zero; once omega is raised
// to meet the entropy bound, eta leaves it. The exact solver's message must describe the point it returns (it
// used to keep the first inner solve's "x[0] at its lower bound").
BOOST_AUTO_TEST_CASE(exact_solver_message_describes_the_returned_point) {
  // An old gating over 40 options, log-probabilities spread by 3 nats per row, normalised.
  Rng rng(4);
  Eigen::MatrixXd l = 3.0 * rng.StandardNormal(200, 40);
  for (Eigen::Index i = 0; i < l.rows(); ++i) {
    const double mx = l.row(i).maxCoeff();
    l.row(i).array() -= mx + std::log((l.row(i).array() - mx).exp().sum());
  }
  const Eigen::MatrixXd v = 0.1 * rng.StandardNormal(200, 40);
  const double h0 = LadipsGatingDual::MeanEntropy(l);
  int interior = 0;
  for (const double eps : {4.0, 5.0}) {
    for (const double alpha : {1.02 * h0, 1.2 * h0}) {
      BOOST_TEST_CONTEXT("epsilon_gating " << eps << ", alpha " << alpha) {
        const LadipsGatingDual dual(l, v, eps, alpha);
        std::vector<double> x(2);
        dual.InitialPoint(x.data());
        const moeps::SolverSummary s = moeps::SolveDual(dual, moeps::SolverOptions{}, &x);
        BOOST_TEST_REQUIRE(s.IsUsable(), s.FullReport());
        BOOST_TEST(x[1] > 0.0);
        const bool says_at_lower = s.message.find("x[0] at its lower bound") != std::string::npos;
        BOOST_TEST(says_at_lower == (x[0] <= 1e-12), s.message << " at eta = " << x[0]);
        interior += x[0] > 1e-12 ? 1 : 0;
      }
    }
  }
  BOOST_TEST(interior > 0);  // the case the test is about occurred
}

// The recorded dual where the exact solver used to stop at its iteration limit (tests/ladips_gating_stall.h):
// both of its inner paths (Newton with the second derivative; the safeguarded secant without it) and NLopt
// reach the same minimum from the recorded warm start.
class WithoutSecondDerivative final : public moeps::DualProblem {
 public:
  explicit WithoutSecondDerivative(const moeps::DualProblem& p) : p_(p) {}
  int NumVariables() const override { return p_.NumVariables(); }
  bool Evaluate(const double* x, double* v, double* g) const override { return p_.Evaluate(x, v, g); }
  void Bounds(double* l, double* u) const override { p_.Bounds(l, u); }
  void InitialPoint(double* x) const override { p_.InitialPoint(x); }
  bool Hessian(const double* x, double* h) const override { return p_.Hessian(x, h); }
  double GradientScale(int i) const override { return p_.GradientScale(i); }
  bool DivergenceBound(int i, double* b) const override { return p_.DivergenceBound(i, b); }

 private:
  const moeps::DualProblem& p_;
};

BOOST_AUTO_TEST_CASE(recorded_steep_gating_dual_is_solved_by_every_path) {
  namespace f = ladips_stall;
  const Eigen::Map<const Eigen::Matrix<double, f::kRows, f::kCols, Eigen::RowMajor>> l(f::kLogGating), v(f::kValues);
  const LadipsGatingDual dual(l, v, f::kEpsilonGating, f::kAlpha);
  const WithoutSecondDerivative secant(dual);
  std::vector<double> minima;
  for (const moeps::SolverBackend backend : moeps::AvailableBackends()) {
    for (const bool with_d2 : {true, false}) {
      if (!with_d2 && backend != moeps::SolverBackend::kExactNewton) continue;
      BOOST_TEST_CONTEXT(moeps::ToString(backend) << (with_d2 ? "" : " without SecondDerivative")) {
        moeps::SolverOptions o;
        o.backend = backend;
        std::vector<double> x = {f::kStartEta, f::kStartOmega};
        const moeps::SolverSummary s =
            moeps::SolveDual(with_d2 ? static_cast<const moeps::DualProblem&>(dual) : secant, o, &x);
        // Ipopt's stall rule stops it early on this dual (as on HiREPS's): it must then say so, never return
        // an unconverged point as a solution.
        if (backend == moeps::SolverBackend::kIpopt && !s.IsUsable()) continue;
        BOOST_TEST(s.IsUsable(), s.FullReport());
        BOOST_TEST(s.iterations < 200, s.BriefReport());
        BOOST_TEST(x[0] < 1e-3);  // the KL bound's multiplier sits just above the cliff
        BOOST_TEST(x[1] > 0.5);   // and the entropy bound is active
        minima.push_back(s.value);
      }
    }
  }
  for (double m : minima) BOOST_TEST(m == minima.front(), boost::test_tools::tolerance(1e-12));
}

BOOST_AUTO_TEST_CASE(option_value_is_the_surrogate_expectation) {
  Rng rng(7);
  moeps::ContextualQuadraticModel r;
  const Eigen::MatrixXd a = rng.StandardNormal(3, 3);
  r.A = a * a.transpose() + Eigen::MatrixXd::Identity(3, 3);
  r.B = rng.StandardNormal(3, 2);
  r.a = rng.StandardNormal(3, 1);
  const Eigen::MatrixXd f = rng.StandardNormal(2, 2);
  r.F = f + f.transpose();
  r.f = rng.StandardNormal(2, 1);
  r.f0 = 0.7;
  const moeps::LinearGaussian expert(rng.StandardNormal(3, 2), rng.StandardNormal(3, 1),
                                     0.4 * Eigen::MatrixXd::Identity(3, 3));
  const moeps::ContextQuadratic v = moeps::ExpectedSurrogateValue(r, expert);
  const Eigen::MatrixXd c = rng.StandardNormal(3, 2);
  const Eigen::VectorXd exact = v.Evaluate(c);
  const int n = 400000;
  for (Eigen::Index i = 0; i < c.rows(); ++i) {
    const Eigen::MatrixXd ci = c.row(i).replicate(n, 1);
    const Eigen::VectorXd samples = r.Evaluate(ci, expert.Sample(ci, rng));
    const double mean = samples.mean();
    const double se = std::sqrt((samples.array() - mean).square().mean() / n);
    BOOST_TEST_MESSAGE("context " << i << ": exact " << exact(i) << ", Monte Carlo " << mean << " +- " << se);
    BOOST_TEST(std::abs(mean - exact(i)) < 5 * se);
  }
}

BOOST_AUTO_TEST_CASE(gating_bounds_hold_for_the_returned_mixture) {
  const Mixture m = MakeMixture(6, 3);
  const Batch b = MakeBatch(m, 600, 4);
  const Eigen::MatrixXd gc = b.c.topRows(300);
  const double h_old = MeanEntropy(m.LogGating(gc));
  for (const double alpha : {0.2, h_old - 0.02}) {
    LadipsOptions o;
    o.epsilon = 0.2;
    o.epsilon_gating = 0.1;
    o.gating_entropy_min = alpha;
    Mixture next;
    const LadipsStepSummary s = moeps::LadipsUpdate(m, b.c, b.th, b.r, b.lq, gc, o, nullptr, &next);
    BOOST_TEST_MESSAGE("alpha " << alpha << ": " << s.BriefReport());
    BOOST_TEST_REQUIRE(s.accepted);
    BOOST_TEST(s.experts_updated == 6);
    const Eigen::MatrixXd lp = next.LogGating(gc), lq = m.LogGating(gc);
    const double kl = MeanKl(lp, lq), h = MeanEntropy(lp);
    BOOST_TEST(kl <= o.epsilon_gating * (1 + 1e-6));
    BOOST_TEST(h >= alpha - 1e-6);
    BOOST_TEST(std::abs(kl - s.gating_kl) < 1e-9);
    BOOST_TEST(s.gating_error < 1e-8);
    if (alpha > 0.5) {
      // The entropy bound binds: omega > 0 and the entropy sits on it.
      BOOST_TEST(s.omega > 0);
      BOOST_TEST(std::abs(h - alpha) < 1e-5);
    } else {
      // A loose bound: the KL bound binds.
      BOOST_TEST(std::abs(kl / o.epsilon_gating - 1) < 1e-5);
    }
    // The options' MORE steps respect their own bound on their contexts.
    BOOST_TEST(s.mean_expert_kl <= o.epsilon * (1 + 1e-3));
  }
}

// The value spread: with every option kept (too few effective samples for a fit) each option's value is its
// weighted mean reward, a constant; the spread is their standard deviation under the old gating at each context,
// averaged over the contexts, recomputed here from the weights' definition. Two copies of one option have one
// value: spread 0.
BOOST_AUTO_TEST_CASE(value_spread_is_the_options_standard_deviation) {
  const Mixture m = MakeMixture(5, 21);
  const Batch b = MakeBatch(m, 400, 22);
  LadipsOptions o;
  o.gating_entropy_min = 0.5;
  o.min_effective_samples = 1e9;  // every option kept
  Mixture next;
  const LadipsStepSummary s = moeps::LadipsUpdate(m, b.c, b.th, b.r, b.lq, b.c.topRows(100), o, nullptr, &next);
  BOOST_TEST_MESSAGE(s.BriefReport());
  BOOST_TEST_REQUIRE(s.experts_kept == 5);
  const Eigen::MatrixXd lw = (m.LogGating(b.c) + m.LogExpertDensities(b.c, b.th)).colwise() - b.lq;
  Eigen::VectorXd v(5);
  for (int k = 0; k < 5; ++k) {
    const Eigen::VectorXd w = (lw.col(k).array() - lw.col(k).maxCoeff()).exp().matrix();
    v(k) = w.dot(b.r) / w.sum();
  }
  const Eigen::MatrixXd g = m.LogGating(b.c.topRows(100)).array().exp().matrix();
  double sd = 0;
  for (Eigen::Index i = 0; i < g.rows(); ++i) {
    const double mean = g.row(i).dot(v);
    sd += std::sqrt(g.row(i).dot((v.array() - mean).square().matrix())) / static_cast<double>(g.rows());
  }
  BOOST_TEST(sd > 0.01);
  BOOST_TEST(std::abs(s.value_spread - sd) <= 1e-12 * (1 + sd));
  BOOST_TEST(s.BriefReport().find("value spread") != std::string::npos);

  Mixture twins(2, 3);
  twins.Add(m.expert(0), m.context(0));
  twins.Add(m.expert(0), m.context(0));
  const Batch bt = MakeBatch(twins, 400, 23);
  o.min_effective_samples = 10;
  const LadipsStepSummary st = moeps::LadipsUpdate(twins, bt.c, bt.th, bt.r, bt.lq, bt.c, o, nullptr, &next);
  BOOST_TEST_MESSAGE(st.BriefReport());
  BOOST_TEST_REQUIRE(st.experts_updated == 2);
  BOOST_TEST(st.value_spread < 1e-12);  // equal values: only the rounding of the weighted mean
  // Equal values leave nothing to tilt: eta falls to its floor with omega 0, and the closed form (the values'
  // gradients divided by eta + omega) moves both gatings' means without end. The step refuses that gating.
  BOOST_TEST(!st.accepted);
  BOOST_TEST(st.message.find("gating_error_max") != std::string::npos);
  BOOST_TEST(next.context(0).mean() == twins.context(0).mean());
}

// The options' updates run on a thread pool when one is given: the same doubles for every thread count (the
// mixture's text holds every parameter in round-trip precision), the same summary and warm starts.
BOOST_AUTO_TEST_CASE(the_step_does_not_depend_on_the_thread_count) {
  const Mixture m = MakeMixture(9, 11);
  Batch b = MakeBatch(m, 500, 12);
  // Options kept for too few effective samples beside updated ones: the reduction sees both outcomes.
  LadipsOptions o;
  o.epsilon = 0.2;
  o.gating_entropy_min = 0.5;
  o.min_effective_samples = 85;
  Mixture serial;
  const LadipsStepSummary s1 = moeps::LadipsUpdate(m, b.c, b.th, b.r, b.lq, b.c.topRows(200), o, nullptr, &serial);
  BOOST_TEST_MESSAGE(s1.BriefReport());
  BOOST_TEST_REQUIRE(s1.experts_updated > 1);
  BOOST_TEST_REQUIRE(s1.experts_kept > 0);
  for (const int threads : {2, 3, 8}) {
    BOOST_TEST_CONTEXT(threads << " threads") {
      moeps::ThreadPool pool(threads);
      Mixture par;
      const LadipsStepSummary sp =
          moeps::LadipsUpdate(m, b.c, b.th, b.r, b.lq, b.c.topRows(200), o, nullptr, &par, &pool);
      BOOST_TEST(par.Serialize() == serial.Serialize());
      BOOST_TEST(sp.BriefReport() == s1.BriefReport());
      BOOST_TEST(sp.warm == s1.warm);
      BOOST_TEST(sp.expert_messages == s1.expert_messages);
      BOOST_TEST(sp.mean_effective_samples == s1.mean_effective_samples);
      BOOST_TEST(sp.mean_r_squared == s1.mean_r_squared);
    }
  }
}

BOOST_AUTO_TEST_CASE(one_option_is_contextual_more_on_all_samples) {
  const Mixture m = MakeMixture(1, 5);
  const Batch b = MakeBatch(m, 300, 6);
  LadipsOptions o;
  o.epsilon = 0.3;
  Mixture next;
  const LadipsStepSummary s = moeps::LadipsUpdate(m, b.c, b.th, b.r, b.lq, b.c, o, nullptr, &next);
  BOOST_TEST_REQUIRE(s.experts_updated == 1);
  moeps::StepOptions so;
  so.epsilon = o.epsilon;
  moeps::QuadraticRidgeOptions ro;
  ro.ridge = o.ridge;
  const moeps::ContextualMoreStep more(so, std::make_shared<moeps::QuadraticRidge>(ro));
  const moeps::StepResult<moeps::LinearGaussian> ref = more.Update(m.expert(0), b.c, b.th, b.r);
  BOOST_TEST_REQUIRE(ref.summary.accepted);
  const moeps::LinearGaussian& got = next.expert(0);
  const double scale = 1 + ref.distribution.offset().norm();
  BOOST_TEST((got.offset() - ref.distribution.offset()).norm() / scale < 1e-8);
  BOOST_TEST((got.gain() - ref.distribution.gain()).norm() / (1 + ref.distribution.gain().norm()) < 1e-8);
  BOOST_TEST((got.covariance() - ref.distribution.covariance()).norm() / ref.distribution.covariance().norm() < 1e-8);
  // One option: the gating cannot move.
  BOOST_TEST(!s.accepted);
  BOOST_TEST(s.message.find("one option") != std::string::npos);
}

BOOST_AUTO_TEST_CASE(bad_options_input_and_config_name_the_field) {
  LadipsOptions o;
  o.epsilon_gating = -1;
  std::string why;
  BOOST_TEST(!o.IsValid(&why));
  BOOST_TEST(why.find("ladips.epsilon_gating") != std::string::npos);
  o = LadipsOptions{};
  o.gating_error_max = 0;
  BOOST_TEST(!o.IsValid(&why));
  BOOST_TEST(why.find("ladips.gating_error_max = 0") != std::string::npos);
  const Mixture m = MakeMixture(3, 1);
  Batch b = MakeBatch(m, 50, 2);
  Mixture next;
  b.lq(3) = std::nan("");
  BOOST_CHECK_EXCEPTION(moeps::LadipsUpdate(m, b.c, b.th, b.r, b.lq, b.c, LadipsOptions{}, nullptr, &next),
                        std::invalid_argument, MessageHas({"log_behaviour"}));
  LadipsConfig c;
  BOOST_CHECK_EXCEPTION(c.Set("epsilom", "0.1"), std::invalid_argument, MessageHas({"epsilom"}));
  BOOST_CHECK_EXCEPTION(c.Set("reuse", "two"), std::invalid_argument, MessageHas({"reuse"}));
  c.Set("reuse", "0");
  BOOST_TEST(!c.IsValid(&why));
  BOOST_TEST(why.find("reuse = 0") != std::string::npos);
  c.Set("reuse", "1");
  c.Set("options", "20");
  c.Set("gating_entropy_min", "3.5");
  BOOST_TEST(!c.IsValid(&why));
  BOOST_TEST(why.find("gating_entropy_min = 3.5") != std::string::npos);
  // The config text round-trips; the presets carry SVSL Table 3's settings.
  const LadipsConfig p = LadipsConfig::Preset("beerpong");
  LadipsConfig q;
  q.ApplyText(p.ConfigText(), "test");
  BOOST_TEST(q.ConfigText() == p.ConfigText());
  BOOST_TEST(p.options == 70);
  BOOST_TEST(p.epsilon == 0.1);
  BOOST_TEST(p.epsilon_gating == 0.05);
  BOOST_TEST(std::abs(p.gating_entropy_min - std::log(30.0)) < 1e-15);
  const LadipsConfig t = LadipsConfig::Preset("table-tennis-4d");
  BOOST_TEST(t.options == 50);
  BOOST_TEST(t.epsilon == 0.01);
  BOOST_TEST(t.epsilon_gating == 0.02);
}

namespace {

struct PlanarRun {
  std::unique_ptr<moeps::Task> task = moeps::MakeTask("planar-reacher");
  LadipsTrainer::ContextSampler sampler = [this](int n, Rng& rng) { return moeps::SampleTaskContexts(*task, n, rng); };
  LadipsTrainer::Evaluator evaluator = [this](const Eigen::MatrixXd& c, const Eigen::MatrixXd& th,
                                              moeps::LadipsSamples* out) {
    moeps::TaskOutcome o;
    task->Evaluate(c, th, &o);
    out->reward = o.reward;
    out->success = task->Success(o);
    out->simulated = o.simulated;
  };
  LadipsTrainer Make(const LadipsConfig& c) {
    return LadipsTrainer(c, task->context_lower(), task->context_upper(), task->parameter_dim(), sampler, evaluator);
  }
};

LadipsConfig ShortPlanar() {
  LadipsConfig c = LadipsConfig::Preset("planar-reacher");
  c.options = 20;
  c.gating_entropy_min = std::log(10.0);
  c.samples = 400;
  c.iterations = 30;
  return c;
}

}  // namespace

BOOST_AUTO_TEST_CASE(a_short_run_improves_the_planar_reacher) {
  PlanarRun run;
  LadipsTrainer t = run.Make(ShortPlanar());
  std::vector<double> rewards;
  while (!t.Done()) {
    const moeps::LadipsIterationSummary s = t.Step();
    rewards.push_back(s.mean_reward);
    BOOST_TEST(s.step.gating_entropy_after >= std::log(10.0) - 1e-6);
  }
  BOOST_TEST(t.rejected() == 0);
  BOOST_TEST(t.env_samples() == 30L * 400);
  const double first = (rewards[0] + rewards[1]) / 2, last = (rewards[28] + rewards[29]) / 2;
  BOOST_TEST_MESSAGE("mean reward " << first << " -> " << last);
  BOOST_TEST(last > first + 0.5 * std::abs(first));
}

BOOST_AUTO_TEST_CASE(a_resumed_run_is_bit_identical_and_damage_is_refused) {
  PlanarRun run;
  LadipsConfig c = ShortPlanar();
  c.iterations = 9;
  c.reuse = 2;  // the checkpoint carries the kept batch
  LadipsTrainer straight = run.Make(c);
  while (!straight.Done()) straight.Step();
  LadipsTrainer first = run.Make(c);
  for (int i = 0; i < 4; ++i) first.Step();
  char tmpl[] = "/tmp/moeps_ladips_XXXXXX";
  const char* dir = ::mkdtemp(tmpl);
  BOOST_TEST_REQUIRE(dir != nullptr);
  const std::string path = std::string(dir) + "/checkpoint.txt";
  first.SaveCheckpoint(path);
  BOOST_TEST(LadipsTrainer::IsCheckpointFile(path));
  BOOST_TEST(LadipsTrainer::CheckpointConfig(path).ConfigText() == c.ConfigText());
  LadipsTrainer resumed = LadipsTrainer::LoadCheckpoint(path, run.task->context_lower(), run.task->context_upper(),
                                                        run.task->parameter_dim(), run.sampler, run.evaluator);
  BOOST_TEST(resumed.iteration() == 4);
  BOOST_TEST(resumed.SerializeCheckpoint() == first.SerializeCheckpoint());
  while (!resumed.Done()) resumed.Step();
  BOOST_TEST((resumed.model() == straight.model()));
  BOOST_TEST(resumed.SerializeCheckpoint() == straight.SerializeCheckpoint());
  std::string text = first.SerializeCheckpoint();
  const std::size_t at = text.find("iteration 4");
  BOOST_TEST_REQUIRE(at != std::string::npos);
  text[at + 10] = '5';
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out << text;
  }
  BOOST_CHECK_EXCEPTION(LadipsTrainer::LoadCheckpoint(path, run.task->context_lower(), run.task->context_upper(),
                                                      run.task->parameter_dim(), run.sampler, run.evaluator),
                        std::invalid_argument, MessageHas({"checksum mismatch"}));
  std::remove(path.c_str());
  ::rmdir(dir);
}
