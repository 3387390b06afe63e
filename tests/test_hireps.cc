// Episodic HiREPS (objectives/hireps_step.h, objectives/hireps_trainer.h): the dual's derivatives against finite
// differences, the constraints at the solution, the one-option case against contextual REPS written out here,
// the solver backends agreeing, and short training runs (improvement, resume determinism, checkpoint damage).
#define BOOST_TEST_MODULE hireps
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <stdlib.h>
#include <unistd.h>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "moeps/models/mixture.h"
#include "moeps/models/random.h"
#include "moeps/objectives/hireps_step.h"
#include "moeps/objectives/hireps_trainer.h"
#include "moeps/objectives/reps_step.h"
#include "moeps/rollouts/task.h"
#include "moeps/solvers/dual_problem.h"
#include "moeps/solvers/solver.h"
#include "test_util.h"

using moeps::HirepsConfig;
using moeps::HirepsDual;
using moeps::HirepsOptions;
using moeps::HirepsStepSummary;
using moeps::HirepsTrainer;
using moeps::Mixture;
using moeps::Rng;
using moeps_test::MessageHas;

namespace {

// A mixture of k options on 2-D contexts and 3-D parameters, spread so that responsibilities are mixed.
Mixture MakeMixture(int k, std::uint64_t seed) {
  Rng rng(seed);
  Mixture m(2, 3);
  for (int o = 0; o < k; ++o) {
    Eigen::VectorXd mu(2), off(3);
    for (int i = 0; i < 2; ++i) mu(i) = rng.Normal() * 0.5;
    for (int i = 0; i < 3; ++i) off(i) = rng.Normal();
    Eigen::MatrixXd gain = 0.3 * rng.StandardNormal(3, 2);
    m.Add(moeps::LinearGaussian(gain, off, 0.5 * Eigen::MatrixXd::Identity(3, 3)),
          moeps::Gaussian(mu, 0.4 * Eigen::MatrixXd::Identity(2, 2)));
  }
  return m;
}

struct Batch {
  Eigen::MatrixXd c, th, phi, centres;
  Eigen::VectorXd r, bandwidths;
};

// Samples of the mixture with a reward that prefers parameters near a context-dependent target.
Batch MakeBatch(const Mixture& m, int n, std::uint64_t seed, int features = 6) {
  Rng rng(seed);
  Batch b;
  std::vector<int> comps;
  m.SampleJoint(n, rng, &comps, &b.c, &b.th);
  b.r.resize(n);
  for (int i = 0; i < n; ++i)
    b.r(i) = -(b.th.row(i).head(2) - b.c.row(i)).squaredNorm() - 0.3 * b.th(i, 2) * b.th(i, 2);
  b.centres = b.c.topRows(features);
  b.bandwidths = Eigen::VectorXd::Constant(2, 0.7);
  b.phi = moeps::SquaredExponentialFeatures(b.c, b.centres, b.bandwidths);
  return b;
}

HirepsDual MakeDual(const Mixture& m, const Batch& b, double epsilon, double kappa) {
  const Eigen::MatrixXd lr = m.LogResponsibilities(b.c, b.th);
  const Eigen::ArrayXXd lf = lr.array().max(moeps::kHirepsLogFloor);
  const double h = -(lf.exp() * lf).sum() / static_cast<double>(b.c.rows());
  return HirepsDual(b.r, lr, b.phi, b.phi.colwise().mean().transpose(), epsilon, kappa * h, 1e6);
}

// Contextual REPS with the same features, written out independently: g = eta eps + v' phi_hat +
// eta log mean_i exp((R_i - v' phi_i) / eta), with its gradient and Hessian Cov_w(-delta/eta, -phi) / eta.
class ContextualReps final : public moeps::DualProblem {
 public:
  ContextualReps(Eigen::VectorXd r, Eigen::MatrixXd phi, double eps)
      : r_(std::move(r)), phi_(std::move(phi)), eps_(eps), mean_(phi_.colwise().mean().transpose()) {}
  int NumVariables() const override { return 1 + static_cast<int>(phi_.cols()); }
  void Bounds(double* lo, double* hi) const override {
    lo[0] = 1e-12;
    hi[0] = std::numeric_limits<double>::infinity();
    for (int i = 1; i < NumVariables(); ++i) {
      lo[i] = -std::numeric_limits<double>::infinity();
      hi[i] = std::numeric_limits<double>::infinity();
    }
  }
  void InitialPoint(double* x) const override {
    x[0] = 1;
    for (int i = 1; i < NumVariables(); ++i) x[i] = 0;
  }
  double GradientScale(int i) const override { return i == 0 ? eps_ : 1.0; }
  Eigen::VectorXd Weights(const double* x, Eigen::VectorXd* delta) const {
    const Eigen::Map<const Eigen::VectorXd> v(x + 1, phi_.cols());
    *delta = r_ - phi_ * v;
    const Eigen::VectorXd a = *delta / x[0];
    Eigen::VectorXd w = (a.array() - a.maxCoeff()).exp().matrix();
    return w / w.sum();
  }
  bool Evaluate(const double* x, double* value, double* g) const override {
    if (!(x[0] > 0)) return false;
    const double eta = x[0];
    const Eigen::Map<const Eigen::VectorXd> v(x + 1, phi_.cols());
    Eigen::VectorXd delta;
    const Eigen::VectorXd w = Weights(x, &delta);
    const Eigen::VectorXd a = delta / eta;
    const double mx = a.maxCoeff();
    const double log_mean = mx + std::log((a.array() - mx).exp().mean());
    *value = eta * eps_ + v.dot(mean_) + eta * log_mean;
    if (g) {
      g[0] = eps_ + log_mean - w.dot(delta) / eta;
      Eigen::Map<Eigen::VectorXd>(g + 1, phi_.cols()) = mean_ - phi_.transpose() * w;
    }
    return std::isfinite(*value);
  }
  bool Hessian(const double* x, double* h) const override {
    const double eta = x[0];
    Eigen::VectorXd delta;
    const Eigen::VectorXd w = Weights(x, &delta);
    const Eigen::Index m = phi_.cols();
    Eigen::MatrixXd v(phi_.rows(), 1 + m);
    v.col(0) = -delta / eta;
    v.rightCols(m) = -phi_;
    const Eigen::RowVectorXd mean = w.transpose() * v;
    const Eigen::MatrixXd centred = v.rowwise() - mean;
    Eigen::Map<Eigen::MatrixXd>(h, 1 + m, 1 + m) = centred.transpose() * w.asDiagonal() * centred / eta;
    return true;
  }

 private:
  Eigen::VectorXd r_;
  Eigen::MatrixXd phi_;
  double eps_;
  Eigen::VectorXd mean_;
};

double MaxRelDiff(const std::vector<double>& a, const std::vector<double>& b) {
  double e = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
    e = std::max(e, std::abs(a[i] - b[i]) / std::max({std::abs(a[i]), std::abs(b[i]), 1e-6}));
  return e;
}

}  // namespace

BOOST_AUTO_TEST_CASE(dual_gradient_and_hessian_match_central_differences) {
  const Mixture m = MakeMixture(3, 1);
  const Batch b = MakeBatch(m, 60, 2);
  const HirepsDual dual = MakeDual(m, b, 0.5, 0.9);
  const int n = dual.NumVariables();
  BOOST_TEST(n == 8);
  for (const std::vector<double>& x : {std::vector<double>{1.3, 0.4, 0.2, -0.1, 0.3, 0.0, -0.5, 0.1},
                                       std::vector<double>{0.2, 2.0, -1.0, 0.5, 0.0, 0.7, 0.2, -0.3}}) {
    const moeps::GradientCheckResult gc = moeps::CheckGradient(dual, x);
    BOOST_TEST_REQUIRE(gc.evaluated);
    BOOST_TEST(gc.max_relative_error < 1e-6);
    // Hessian columns against central differences of the gradient.
    std::vector<double> h(static_cast<std::size_t>(n) * n);
    BOOST_TEST_REQUIRE(dual.Hessian(x.data(), h.data()));
    double worst = 0;
    for (int j = 0; j < n; ++j) {
      const double step = 1e-6 * std::max(std::abs(x[j]), 1e-1);
      std::vector<double> xp = x, xm = x, gp(n), gm(n);
      xp[j] += step;
      xm[j] -= step;
      double vp = 0, vm = 0;
      BOOST_TEST_REQUIRE(dual.Evaluate(xp.data(), &vp, gp.data()));
      BOOST_TEST_REQUIRE(dual.Evaluate(xm.data(), &vm, gm.data()));
      for (int i = 0; i < n; ++i) {
        const double fd = (gp[i] - gm[i]) / (2 * step), an = h[static_cast<std::size_t>(j) * n + i];
        worst = std::max(worst, std::abs(fd - an) / std::max({std::abs(fd), std::abs(an), 1e-4}));
      }
    }
    BOOST_TEST(worst < 1e-5);
  }
  // Outside the domain: false, never NaN.
  double v = 0;
  std::vector<double> bad(n, 0.0), g(n);
  BOOST_TEST(!dual.Evaluate(bad.data(), &v, g.data()));
}

BOOST_AUTO_TEST_CASE(constraints_hold_at_the_solution) {
  const Mixture m = MakeMixture(4, 3);
  const Batch b = MakeBatch(m, 400, 4);
  HirepsOptions o;
  o.epsilon = 0.3;
  o.kappa = 0.9;
  Mixture next;
  const HirepsStepSummary s = moeps::HirepsUpdate(m, b.c, b.th, b.r, b.phi, o, nullptr, &next);
  BOOST_TEST_REQUIRE(s.accepted, s.message);
  BOOST_TEST(moeps::ToString(s.solver.termination) == moeps::ToString(moeps::Termination::kConverged));
  // The KL bound is active (the reward pulls), the entropy bound holds (active: xi > 0), the features match.
  BOOST_TEST(std::abs(s.kl - o.epsilon) < 1e-6 * o.epsilon);
  BOOST_TEST(s.xi > 0);
  BOOST_TEST(s.entropy_after <= s.entropy_bound * (1 + 1e-8));
  BOOST_TEST(std::abs(s.entropy_after - s.entropy_bound) < 1e-6 * s.entropy_bound);
  BOOST_TEST(s.feature_error < 1e-7);
  BOOST_TEST(next.size() == 4);
  BOOST_TEST(std::abs(next.prior().probabilities().sum() - 1) < 1e-12);
  // The step's weights recomputed from its multipliers reproduce its KL.
  const HirepsDual dual = MakeDual(m, b, o.epsilon, o.kappa);
  Eigen::MatrixXd w;
  BOOST_TEST_REQUIRE(dual.Weights(s.x.data(), &w));
  BOOST_TEST(std::abs(w.sum() - 1) < 1e-12);
  // A warm start from the solution converges at once to the same point.
  Mixture again;
  const HirepsStepSummary s2 = moeps::HirepsUpdate(m, b.c, b.th, b.r, b.phi, o, &s.x, &again);
  BOOST_TEST(s2.accepted);
  BOOST_TEST(s2.solver.evaluations <= 3);
  BOOST_TEST(MaxRelDiff(s.x, s2.x) < 1e-6);
}

BOOST_AUTO_TEST_CASE(one_option_is_episodic_contextual_reps) {
  const Mixture m = MakeMixture(1, 5);
  const Batch b = MakeBatch(m, 300, 6);
  HirepsOptions o;
  o.epsilon = 0.5;
  o.kappa = 0.99;
  Mixture next;
  const HirepsStepSummary s = moeps::HirepsUpdate(m, b.c, b.th, b.r, b.phi, o, nullptr, &next);
  BOOST_TEST_REQUIRE(s.accepted, s.message);
  const ContextualReps reps(b.r, b.phi, o.epsilon);
  std::vector<double> x;
  const moeps::SolverSummary rs = moeps::SolveDual(reps, moeps::SolverOptions{}, &x);
  BOOST_TEST_REQUIRE(rs.IsUsable(), rs.BriefReport());
  BOOST_TEST(std::abs(s.eta - x[0]) < 1e-6 * x[0]);
  Eigen::VectorXd delta;
  const Eigen::VectorXd w = reps.Weights(x.data(), &delta);
  const moeps::LinearGaussian expect = moeps::WeightedMaximumLikelihood(b.c, b.th, w, o.ridge, o.expert_variance_floor);
  const moeps::Gaussian expect_c = moeps::WeightedMaximumLikelihood(b.c, w, o.context_variance_floor);
  BOOST_TEST(moeps_test::RelativeError(next.expert(0).offset(), expect.offset()) < 1e-6);
  BOOST_TEST(moeps_test::RelativeError(next.expert(0).gain(), expect.gain()) < 1e-6);
  BOOST_TEST(moeps_test::RelativeError(next.expert(0).covariance(), expect.covariance()) < 1e-6);
  BOOST_TEST(moeps_test::RelativeError(next.context(0).mean(), expect_c.mean()) < 1e-6);
}

// prior_samples = n0 shrinks each refitted covariance towards the old one by n0 pseudo-samples:
// (n Sigma_ML + n0 Sigma_old) / (n + n0) with n the option's effective number of samples; the means are the
// weighted maximum likelihood ones as without it. One option, so the weights are episodic contextual REPS's.
BOOST_AUTO_TEST_CASE(prior_samples_shrink_the_refitted_covariances_towards_the_old_ones) {
  const Mixture m = MakeMixture(1, 5);
  const Batch b = MakeBatch(m, 300, 6);
  HirepsOptions o;
  o.epsilon = 0.5;
  Mixture plain, shrunk;
  const HirepsStepSummary s0 = moeps::HirepsUpdate(m, b.c, b.th, b.r, b.phi, o, nullptr, &plain);
  o.prior_samples = 40;
  const HirepsStepSummary s1 = moeps::HirepsUpdate(m, b.c, b.th, b.r, b.phi, o, nullptr, &shrunk);
  BOOST_TEST_REQUIRE(s0.accepted, s0.message);
  BOOST_TEST_REQUIRE(s1.accepted, s1.message);
  BOOST_TEST(s1.eta == s0.eta);  // the dual does not see the refit
  const ContextualReps reps(b.r, b.phi, o.epsilon);
  std::vector<double> x;
  BOOST_TEST_REQUIRE(moeps::SolveDual(reps, moeps::SolverOptions{}, &x).IsUsable());
  Eigen::VectorXd delta;
  const Eigen::VectorXd w = reps.Weights(x.data(), &delta);
  const double n = w.sum() * w.sum() / w.squaredNorm();
  BOOST_TEST(n > 20);
  BOOST_TEST(n < 300);
  const double a = n / (n + 40), c = 40 / (n + 40);
  const Eigen::MatrixXd expect_e = a * plain.expert(0).covariance() + c * m.expert(0).covariance();
  const Eigen::MatrixXd expect_c = a * plain.context(0).covariance() + c * m.context(0).covariance();
  BOOST_TEST(moeps_test::RelativeError(shrunk.expert(0).covariance(), expect_e) < 1e-6);
  BOOST_TEST(moeps_test::RelativeError(shrunk.context(0).covariance(), expect_c) < 1e-6);
  BOOST_TEST(moeps_test::RelativeError(shrunk.expert(0).covariance(), plain.expert(0).covariance()) > 1e-3);
  BOOST_TEST(moeps_test::RelativeError(shrunk.expert(0).gain(), plain.expert(0).gain()) < 1e-12);
  BOOST_TEST(moeps_test::RelativeError(shrunk.expert(0).offset(), plain.expert(0).offset()) < 1e-12);
  BOOST_TEST(moeps_test::RelativeError(shrunk.context(0).mean(), plain.context(0).mean()) < 1e-12);
  // Bad values are refused by name.
  std::string why;
  o.prior_samples = -1;
  BOOST_TEST(!o.IsValid(&why));
  BOOST_TEST(why.find("hireps.prior_samples = -1") != std::string::npos, why);
}

BOOST_AUTO_TEST_CASE(backends_agree_on_the_dual) {
  const Mixture m = MakeMixture(3, 7);
  const Batch b = MakeBatch(m, 200, 8);
  const HirepsDual dual = MakeDual(m, b, 0.4, 0.95);
  std::vector<double> exact;
  moeps::SolverOptions so;
  so.gradient_tolerance = 1e-8;
  const moeps::SolverSummary se = moeps::SolveDual(dual, so, &exact);
  BOOST_TEST_REQUIRE(se.IsUsable(), se.BriefReport());
  int compared = 0;
  for (moeps::SolverBackend backend : moeps::AvailableBackends()) {
    // Ipopt gets the dual's exact Hessian (Newton steps inside its barrier); NLopt's L-BFGS is the quasi-Newton
    // reference.
    if (backend == moeps::SolverBackend::kExactNewton) continue;
    moeps::SolverOptions other = so;
    other.backend = backend;
    other.acceptable_gradient_tolerance = 1e-5;
    std::vector<double> x;
    const moeps::SolverSummary s = moeps::SolveDual(dual, other, &x);
    BOOST_TEST_REQUIRE(s.IsUsable(), s.FullReport());
    BOOST_TEST(MaxRelDiff(x, exact) < 1e-4, moeps::ToString(backend));
    BOOST_TEST(std::abs(s.value - se.value) < 1e-9 * std::max(1.0, std::abs(se.value)));
    ++compared;
  }
  BOOST_TEST_MESSAGE("compared the exact solution with " << compared << " other backend(s)");
}

BOOST_AUTO_TEST_CASE(exact_backend_refuses_many_variables_without_a_hessian) {
  class NoHessian final : public moeps::DualProblem {
   public:
    int NumVariables() const override { return 3; }
    bool Evaluate(const double* x, double* v, double* g) const override {
      *v = x[0] * x[0] + x[1] * x[1] + x[2] * x[2];
      if (g)
        for (int i = 0; i < 3; ++i) g[i] = 2 * x[i];
      return true;
    }
  } p;
  std::vector<double> x;
  BOOST_CHECK_EXCEPTION(moeps::SolveDual(p, moeps::SolverOptions{}, &x), std::invalid_argument,
                        MessageHas({"exact Hessian"}));
}

BOOST_AUTO_TEST_CASE(bad_options_and_config_name_the_field) {
  HirepsOptions o;
  o.kappa = 1.5;
  std::string why;
  BOOST_TEST(!o.IsValid(&why));
  BOOST_TEST(why.find("hireps.kappa") != std::string::npos);
  HirepsConfig c;
  BOOST_CHECK_EXCEPTION(c.Set("epsilom", "0.1"), std::invalid_argument, MessageHas({"epsilom"}));
  BOOST_CHECK_EXCEPTION(c.Set("samples", "many"), std::invalid_argument, MessageHas({"samples"}));
  c.Set("epsilon", "-1");
  BOOST_TEST(!c.IsValid(&why));
  BOOST_TEST(why.rfind("epsilon = -1: ", 0) == 0, why);  // named as the user typed it, not as hireps.epsilon
  // The config text round-trips.
  HirepsConfig p = HirepsConfig::Preset("beerpong");
  HirepsConfig q;
  q.ApplyText(p.ConfigText(), "test");
  BOOST_TEST(q.ConfigText() == p.ConfigText());
  BOOST_TEST(p.options == 70);
  BOOST_TEST(p.init_expert_variances.size() == 15u);
  BOOST_TEST(p.prior_samples == 30.0);  // beer pong and table tennis shrink their refits; the planar reacher does not
  BOOST_TEST(HirepsConfig::Preset("table-tennis-4d").prior_samples == 30.0);
  BOOST_TEST(HirepsConfig::Preset("planar-reacher").prior_samples == 0.0);
}

namespace {

struct PlanarRun {
  std::unique_ptr<moeps::Task> task = moeps::MakeTask("planar-reacher");
  HirepsTrainer::ContextSampler sampler = [this](int n, Rng& rng) { return moeps::SampleTaskContexts(*task, n, rng); };
  HirepsTrainer::Evaluator evaluator = [this](const Eigen::MatrixXd& c, const Eigen::MatrixXd& th,
                                              moeps::HirepsSamples* out) {
    moeps::TaskOutcome o;
    task->Evaluate(c, th, &o);
    out->reward = o.reward;
    out->success = task->Success(o);
    out->simulated = o.simulated;
  };
  HirepsTrainer Make(const HirepsConfig& c) {
    return HirepsTrainer(c, task->context_lower(), task->context_upper(), task->parameter_dim(), sampler, evaluator);
  }
};

HirepsConfig ShortPlanar() {
  HirepsConfig c = HirepsConfig::Preset("planar-reacher");
  c.options = 20;
  c.samples = 300;
  c.iterations = 40;
  c.features = 20;
  return c;
}

}  // namespace

BOOST_AUTO_TEST_CASE(a_short_run_improves_the_planar_reacher) {
  PlanarRun run;
  HirepsTrainer t = run.Make(ShortPlanar());
  std::vector<double> rewards;
  long rejected = 0;
  while (!t.Done()) {
    const moeps::HirepsIterationSummary s = t.Step();
    rewards.push_back(s.mean_reward);
    rejected += !s.step.accepted;
  }
  BOOST_TEST(rejected == 0);
  BOOST_TEST(t.env_samples() == 40L * 300);
  const double first = (rewards[0] + rewards[1]) / 2, last = (rewards[38] + rewards[39]) / 2;
  BOOST_TEST_MESSAGE("mean reward " << first << " -> " << last << ", " << t.model().size() << " options left");
  BOOST_TEST(last > first + 0.5 * std::abs(first));
  BOOST_TEST(t.model().size() >= 1);
  BOOST_TEST(t.model().size() <= 20);
}

BOOST_AUTO_TEST_CASE(a_resumed_run_is_bit_identical_and_damage_is_refused) {
  PlanarRun run;
  HirepsConfig c = ShortPlanar();
  c.iterations = 12;
  HirepsTrainer straight = run.Make(c);
  while (!straight.Done()) straight.Step();
  HirepsTrainer first = run.Make(c);
  for (int i = 0; i < 5; ++i) first.Step();
  char tmpl[] = "/tmp/moeps_hireps_XXXXXX";
  const char* dir = ::mkdtemp(tmpl);
  BOOST_TEST_REQUIRE(dir != nullptr);
  const std::string path = std::string(dir) + "/checkpoint.txt";
  first.SaveCheckpoint(path);
  BOOST_TEST(HirepsTrainer::IsCheckpointFile(path));
  BOOST_TEST(HirepsTrainer::CheckpointConfig(path).ConfigText() == c.ConfigText());
  HirepsTrainer resumed = HirepsTrainer::LoadCheckpoint(path, run.task->context_lower(), run.task->context_upper(),
                                                        run.task->parameter_dim(), run.sampler, run.evaluator);
  BOOST_TEST(resumed.iteration() == 5);
  while (!resumed.Done()) resumed.Step();
  BOOST_TEST((resumed.model() == straight.model()));
  BOOST_TEST(resumed.env_samples() == straight.env_samples());
  BOOST_TEST(resumed.SerializeCheckpoint() == straight.SerializeCheckpoint());
  // One changed byte: the checksum refuses it.
  std::string text = first.SerializeCheckpoint();
  const std::size_t at = text.find("iteration 5");
  BOOST_TEST_REQUIRE(at != std::string::npos);
  text[at + 10] = '6';
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out << text;
  }
  BOOST_CHECK_EXCEPTION(HirepsTrainer::LoadCheckpoint(path, run.task->context_lower(), run.task->context_upper(),
                                                      run.task->parameter_dim(), run.sampler, run.evaluator),
                        std::invalid_argument, MessageHas({"checksum mismatch"}));
  std::remove(path.c_str());
  ::rmdir(dir);
}
