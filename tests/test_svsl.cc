// Tests of the SVSL objectives and trainer (objectives/svsl/: svsl.h, config.h, trainer.h) and of the skill
// evaluation (rollouts/skill_eval.h): prior-phase importance weights aligned with their samples, the value
// baseline, the augmented rewards, a small training run on the planar reacher, resume and thread determinism,
// malformed configs and checkpoints, an evaluation with a known answer, and the SVSL validation checks.
#define BOOST_TEST_MODULE svsl
#include <boost/test/unit_test.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Dense>

#include "moeps/models/categorical.h"
#include "moeps/models/gaussian.h"
#include "moeps/models/linear_gaussian.h"
#include "moeps/models/mixture.h"
#include "moeps/models/random.h"
#include "moeps/objectives/svsl/svsl.h"
#include "moeps/objectives/svsl/checkpoint.h"
#include "moeps/objectives/svsl/config.h"
#include "moeps/objectives/svsl/trainer.h"
#include "moeps/rollouts/planar_reacher.h"
#include "moeps/rollouts/skill_eval.h"
#include "moeps/validation/svsl_checks.h"
#include "test_util.h"

namespace tt = boost::test_tools;
using moeps::Categorical;
using moeps::Gaussian;
using moeps::LinearGaussian;
using moeps::Mixture;
using moeps::PlanarReacher;
using moeps::PriorObjective;
using moeps::PriorSamples;
using moeps::SvslCoefficients;
using moeps::SvslConfig;
using moeps::SvslTrainer;
using moeps_test::MessageHas;

namespace {

// K = 3 components in m = 2, d = 2 whose context distributions overlap.
Mixture ThreeComponents() {
  Mixture mix(2, 2);
  for (int o = 0; o < 3; ++o) {
    Eigen::Vector2d mu(0.8 * o, 0.3 * (o % 2));
    Eigen::Matrix2d gc;
    gc << 0.5 + 0.2 * o, 0.1, 0.1, 0.4;
    Eigen::Matrix2d gain;
    gain << 0.3 * o, -0.1, 0.2, 0.1 * o;
    Eigen::Vector2d off(o - 1.0, 0.5 * o);
    mix.Add(LinearGaussian(gain, off, Eigen::Matrix2d::Identity() * (0.3 + 0.1 * o)), Gaussian(mu, gc));
  }
  return mix;
}

// Samples ordered by component: 4 of component 0, 3 of 1, 5 of 2.
PriorSamples OrderedSamples(const Mixture& mix) {
  PriorSamples s;
  const int counts[3] = {4, 3, 5};
  int n = 0;
  for (int c : counts) n += c;
  s.contexts.resize(n, 2);
  s.theta.resize(n, 2);
  s.rewards.resize(n);
  int row = 0;
  for (int o = 0; o < 3; ++o)
    for (int j = 0; j < counts[o]; ++j, ++row) {
      s.component.push_back(o);
      s.contexts.row(row) = mix.context(o).mean().transpose() + Eigen::RowVector2d(0.3 * j - 0.4, 0.2 * (j % 2));
      s.theta.row(row) << 0.1 * row, -0.05 * row;
      s.rewards(row) = -1.0 - 0.3 * row;
    }
  return s;
}

moeps::SampleEvaluator ReacherEvaluator(const PlanarReacher& task) {
  return [&task](const Eigen::MatrixXd& c, const Eigen::MatrixXd& th, moeps::SampleEvaluation* ev) {
    moeps::TaskOutcome o;
    task.Evaluate(c, th, &o);
    ev->reward = o.reward;
    ev->success = task.Success(o);
  };
}

SvslTrainer MakeTrainer(const SvslConfig& cfg, const PlanarReacher& task, moeps::SvslRunSettings run = {}) {
  if (run.task.empty()) run.task = task.name();
  return SvslTrainer(cfg, task.context_lower(), task.context_upper(), task.parameter_dim(), ReacherEvaluator(task),
                     run);
}

SvslTrainer Load(const std::string& path, const PlanarReacher& task) {
  return SvslTrainer::LoadCheckpoint(path, task.name(), task.context_lower(), task.context_upper(),
                                     task.parameter_dim(), ReacherEvaluator(task));
}

using moeps_test::ShortConfig;

moeps::SvslRunSettings ShortRun() {
  moeps::SvslRunSettings r;
  r.seed = 3;
  r.checkpoint_every = 0;
  return r;
}

double Seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

BOOST_AUTO_TEST_SUITE(prior_objective)

BOOST_AUTO_TEST_CASE(importance_weights_are_aligned_with_their_samples) {
  const Mixture model = ThreeComponents();
  const Categorical frozen = Categorical::Uniform(3);
  // The current model differs from the frozen one in one component's prior logit only.
  Mixture current = model;
  Eigen::Vector3d logits(0.0, std::log(4.0), 0.0);
  current.SetPrior(Categorical::FromLogits(logits));
  const PriorSamples s = OrderedSamples(model);
  const PriorObjective obj(model, frozen, s, 0.5, SvslCoefficients{0.1, 1.0, true});
  const Eigen::VectorXd w = obj.ImportanceWeights(current);
  BOOST_REQUIRE(w.size() == s.contexts.rows());

  // By hand: w_j = pi(o_j|c_j) / pi_hat(o_j|c_j) with the gating from Bayes' rule.
  const Eigen::Index n = s.contexts.rows();
  Eigen::MatrixXd ratio(n, 3);  // pi(o|c_j) / pi_hat(o|c_j) for every o
  const Eigen::VectorXd p_cur = current.prior().probabilities();
  for (Eigen::Index j = 0; j < n; ++j) {
    Eigen::Vector3d dens;
    for (int o = 0; o < 3; ++o) dens(o) = std::exp(model.context(o).LogDensity(s.contexts.row(j))(0));
    const Eigen::Vector3d hat = dens / dens.sum();  // uniform frozen prior
    const Eigen::Vector3d cur = dens.cwiseProduct(p_cur) / dens.dot(p_cur);
    ratio.row(j) = cur.cwiseQuotient(hat).transpose();
  }
  Eigen::VectorXd expected(n);
  for (Eigen::Index j = 0; j < n; ++j) expected(j) = ratio(j, s.component[j]);
  for (Eigen::Index j = 0; j < n; ++j) BOOST_TEST(w(j) == expected(j), tt::tolerance(1e-12));

  // The test discriminates: misaligned weights would differ from the right ones by a wide margin.
  Eigen::VectorXd column_j(n), reversed(n), first_component(n);
  for (Eigen::Index j = 0; j < n; ++j) {
    column_j(j) = ratio(j, j % 3);                   // column j instead of o_j
    reversed(j) = ratio(n - 1 - j, s.component[j]);  // another sample order
    first_component(j) = ratio(j, 0);                // one component's column for all
  }
  BOOST_TEST((column_j - expected).cwiseAbs().maxCoeff() > 0.1);
  BOOST_TEST((reversed - expected).cwiseAbs().maxCoeff() > 0.1);
  BOOST_TEST((first_component - expected).cwiseAbs().maxCoeff() > 0.1);
  BOOST_TEST((w - column_j).cwiseAbs().maxCoeff() > 0.1);
  BOOST_TEST((w - reversed).cwiseAbs().maxCoeff() > 0.1);
  // Component 1's samples gain weight, the others lose it.
  for (Eigen::Index j = 0; j < n; ++j) BOOST_TEST((s.component[j] == 1 ? w(j) > 1.0 : w(j) < 1.0));
  // With the frozen model itself every weight is 1.
  Mixture same = model;
  same.SetPrior(frozen);
  BOOST_TEST((obj.ImportanceWeights(same).array() - 1.0).abs().maxCoeff() <= 1e-14);
}

BOOST_AUTO_TEST_CASE(value_is_a_hand_computed_nadaraya_watson_regression) {
  Mixture model(2, 2);
  model.Add(LinearGaussian(Eigen::Matrix2d::Zero(), Eigen::Vector2d::Zero(), Eigen::Matrix2d::Identity()),
            Gaussian(Eigen::Vector2d(0.0, 0.0), Eigen::Matrix2d::Identity()));
  model.Add(LinearGaussian(Eigen::Matrix2d::Zero(), Eigen::Vector2d::Ones(), Eigen::Matrix2d::Identity()),
            Gaussian(Eigen::Vector2d(1.0, 0.5), Eigen::Matrix2d::Identity() * 0.5));
  PriorSamples s;
  s.component = {0, 1, 1};
  s.contexts.resize(3, 2);
  s.contexts << 0.0, 0.0, 0.5, 0.0, 1.0, 1.0;
  s.theta = Eigen::MatrixXd::Zero(3, 2);
  s.rewards = Eigen::Vector3d(-1.0, -2.0, -4.0);
  const double bw = 0.5;
  const Categorical frozen = Categorical::Uniform(2);
  const PriorObjective obj(model, frozen, s, bw, SvslCoefficients{0.0, 1.0, true});
  Mixture current = model;
  current.SetPrior(Categorical::FromProbabilities(Eigen::Vector2d(0.3, 0.7)));
  // Weights from the gating by hand.
  Eigen::Vector3d w;
  for (int j = 0; j < 3; ++j) {
    const double d0 = std::exp(model.context(0).LogDensity(s.contexts.row(j))(0));
    const double d1 = std::exp(model.context(1).LogDensity(s.contexts.row(j))(0));
    const double own = s.component[j] == 0 ? d0 : d1;
    w(j) = (own * (s.component[j] == 0 ? 0.3 : 0.7) / (0.3 * d0 + 0.7 * d1)) / (own * 0.5 / (0.5 * d0 + 0.5 * d1));
  }
  // Squared distances: |c0-c1|^2 = 0.25, |c0-c2|^2 = 2, |c1-c2|^2 = 1.25.
  const double k01 = std::exp(-0.25 / bw), k02 = std::exp(-2.0 / bw), k12 = std::exp(-1.25 / bw);
  const Eigen::Matrix3d k = (Eigen::Matrix3d() << 1, k01, k02, k01, 1, k12, k02, k12, 1).finished();
  const Eigen::Vector3d r = s.rewards;
  Eigen::Vector3d v;
  for (int j = 0; j < 3; ++j) {
    double num = 0, den = 0;
    for (int i = 0; i < 3; ++i) {
      num += k(j, i) * w(i) * r(i);
      den += k(j, i) * w(i);
    }
    v(j) = num / den;
  }
  const Eigen::VectorXd got = obj.Values(current);
  for (int j = 0; j < 3; ++j) BOOST_TEST(got(j) == v(j), tt::tolerance(1e-12));
  BOOST_TEST_MESSAGE("V = " << got.transpose());

  // The prior rewards (Eq. 14; alpha = 0 leaves R - V + beta log pi(o|c) per sample):
  // r_o = mean over o's samples + alpha H[pi(theta|c,o)] + beta H[pi(c|o)].
  const Eigen::MatrixXd lg = current.LogGating(s.contexts);
  const double r0 = (r(0) - v(0) + lg(0, 0)) + model.context(0).Entropy();
  const double r1 = 0.5 * ((r(1) - v(1) + lg(1, 1)) + (r(2) - v(2) + lg(2, 1))) + model.context(1).Entropy();
  const Eigen::VectorXd rewards = obj.Rewards(current);
  BOOST_TEST(rewards(0) == r0, tt::tolerance(1e-12));
  BOOST_TEST(rewards(1) == r1, tt::tolerance(1e-12));
}

// Two equal, well separated components: one in the task's region (reward -1), one far outside it (reward -11,
// the task's -10 punishment included). Regressed on all samples, V(c) equals each component's own reward and
// both look alike; regressed on the in-region samples only, the outside component keeps its punishment.
BOOST_AUTO_TEST_CASE(value_baseline_keeps_the_out_of_region_punishment) {
  Mixture model(2, 1);
  const Eigen::MatrixXd gain = Eigen::MatrixXd::Zero(1, 2);
  model.Add(LinearGaussian(gain, Eigen::VectorXd::Zero(1), Eigen::MatrixXd::Identity(1, 1)),
            Gaussian(Eigen::Vector2d(5.0, 0.0), Eigen::Matrix2d::Identity() * 0.1));
  model.Add(LinearGaussian(gain, Eigen::VectorXd::Zero(1), Eigen::MatrixXd::Identity(1, 1)),
            Gaussian(Eigen::Vector2d(-30.0, 0.0), Eigen::Matrix2d::Identity() * 0.1));
  PriorSamples s;
  s.component = {0, 0, 0, 1, 1, 1};
  s.contexts.resize(6, 2);
  s.contexts << 5.0, 0.0, 5.2, 0.1, 4.9, -0.2, -30.0, 0.0, -30.1, 0.2, -29.8, 0.1;
  s.theta = Eigen::MatrixXd::Zero(6, 1);
  s.rewards.resize(6);
  s.rewards << -1.0, -1.0, -1.0, -11.0, -11.0, -11.0;
  const Categorical frozen = Categorical::Uniform(2);
  const SvslCoefficients k{0.0, 1.0, true};
  const PriorObjective all(model, frozen, s, 0.5, k);
  Eigen::VectorXd r = all.Rewards(model);
  BOOST_TEST(r(0) == r(1), tt::tolerance(1e-9));  // the punishment is baselined away

  s.in_region = {true, true, true, false, false, false};
  const PriorObjective in_region(model, frozen, s, 0.5, k);
  // V at the outside contexts (35 away from every in-region sample: an unscaled kernel row would underflow) is
  // the in-region value -1, so the outside component's r_o is 10 lower.
  const Eigen::VectorXd v = in_region.Values(model);
  for (int j = 0; j < 6; ++j) BOOST_TEST(v(j) == -1.0, tt::tolerance(1e-12));
  r = in_region.Rewards(model);
  BOOST_TEST(r(0) - r(1) == 10.0, tt::tolerance(1e-9));

  s.in_region = {true, false};
  BOOST_CHECK_EXCEPTION(PriorObjective(model, frozen, s, 0.5, k), std::invalid_argument,
                        MessageHas({"prior_samples.in_region.size()", "2"}));
}

BOOST_AUTO_TEST_SUITE_END()

BOOST_AUTO_TEST_SUITE(augmented_rewards)

BOOST_AUTO_TEST_CASE(without_responsibilities_they_are_the_task_reward) {
  const Mixture mix = ThreeComponents();
  const PriorSamples s = OrderedSamples(mix);
  const SvslCoefficients off{0.3, 1.5, false};
  for (int o = 0; o < 3; ++o) {
    const Eigen::VectorXd rc = moeps::ComponentRewards(mix, o, s.contexts, s.theta, s.rewards, off);
    const Eigen::VectorXd rx = moeps::ContextRewards(mix, o, s.contexts, s.theta, s.rewards, off);
    BOOST_TEST((rc - s.rewards).cwiseAbs().maxCoeff() == 0.0);
    BOOST_TEST((rx.array() - s.rewards.array() - 0.3 * mix.expert(o).Entropy()).abs().maxCoeff() <= 1e-14);
  }
  // With them: + alpha log pi(o|c,theta) and + (beta - alpha) log pi(o|c).
  const SvslCoefficients on{0.3, 1.5, true};
  const Eigen::MatrixXd lr = mix.LogResponsibilities(s.contexts, s.theta), lg = mix.LogGating(s.contexts);
  for (int o = 0; o < 3; ++o) {
    const Eigen::VectorXd rc = moeps::ComponentRewards(mix, o, s.contexts, s.theta, s.rewards, on);
    const Eigen::VectorXd rx = moeps::ContextRewards(mix, o, s.contexts, s.theta, s.rewards, on);
    const Eigen::VectorXd ec = s.rewards + 0.3 * lr.col(o);
    const Eigen::VectorXd ex = (ec + 1.2 * lg.col(o)).array() + 0.3 * mix.expert(o).Entropy();
    BOOST_TEST((rc - ec).cwiseAbs().maxCoeff() <= 1e-13);
    BOOST_TEST((rx - ex).cwiseAbs().maxCoeff() <= 1e-13);
  }
}

BOOST_AUTO_TEST_SUITE_END()

BOOST_AUTO_TEST_SUITE(trainer)

BOOST_AUTO_TEST_CASE(small_training_on_the_planar_reacher_improves) {
  const auto t0 = std::chrono::steady_clock::now();
  const PlanarReacher task;
  SvslConfig cfg = SvslConfig::Preset("planar-reacher-small");  // 4 components x 150 + 50 prior iterations
  moeps::SvslRunSettings run;
  run.seed = 1;
  SvslTrainer trainer = MakeTrainer(cfg, task, run);
  trainer.Step();
  const Mixture untrained = trainer.model();
  while (!trainer.done()) trainer.Step();
  moeps::SkillEvalOptions eo;
  eo.grid = 20;
  eo.draws = 20;
  eo.entropy_draws = 2;
  const moeps::SkillEvalReport before = moeps::EvaluateSkillLibrary(untrained, task, eo);
  const moeps::SkillEvalReport after = moeps::EvaluateSkillLibrary(trainer.model(), task, eo);
  BOOST_TEST_MESSAGE("training " << Seconds(t0) << " s; untrained mean reward " << before.mean_reward << ", trained "
                                 << after.mean_reward << " (success " << after.success_rate << ", within 0.25 "
                                 << after.success_rate_025 << ", components " << after.components << ")");
  // Measured with this seed (grid 20 x 20, 20 draws): untrained -55.1, trained -3.15 (three of the four components
  // kept; with the wider initialisation of the first version, Sigma = I: -97.2 -> -9.85). Asserted with margin:
  // > -8 and an improvement of more than 30.
  BOOST_TEST(after.mean_reward > before.mean_reward + 30.0);
  BOOST_TEST(after.mean_reward > -8.0);
  BOOST_TEST(trainer.model().size() >= 1);
}

BOOST_AUTO_TEST_CASE(resumed_training_is_bit_identical) {
  const PlanarReacher task;
  const SvslConfig cfg = ShortConfig();
  SvslTrainer full = MakeTrainer(cfg, task, ShortRun());
  while (!full.done()) full.Step();
  const std::string reference = full.SerializeCheckpoint();
  // Split inside the first component, at the addition, in fine-tuning territory, and in the prior phase.
  for (long k : {7L, 20L, 30L, 40L, 45L}) {
    SvslTrainer a = MakeTrainer(cfg, task, ShortRun());
    for (long i = 0; i < k; ++i) a.Step();
    const std::string path = "test_svsl_resume_" + std::to_string(k) + ".ckpt";
    a.SaveCheckpoint(path);
    SvslTrainer b = Load(path, task);
    BOOST_TEST(b.iteration() == k);
    BOOST_TEST(b.run_settings().seed == 3u);  // the seed comes from the checkpoint
    BOOST_TEST(b.SerializeCheckpoint() == a.SerializeCheckpoint());
    // A resume may change the thread count (results identical; the checkpoint records the setting only).
    if (k == 20L || k == 40L) b.set_threads(3);
    while (!b.done()) b.Step();
    b.set_threads(1);
    BOOST_TEST_CONTEXT("resumed after " << k) {
      BOOST_TEST((b.model() == full.model()));
      BOOST_TEST((b.SerializeCheckpoint() == reference));
      BOOST_TEST(b.env_samples() == full.env_samples());
    }
    std::remove(path.c_str());
  }
}

BOOST_AUTO_TEST_CASE(threads_do_not_change_the_result) {
  const PlanarReacher task;
  SvslConfig cfg = ShortConfig();
  cfg.components = 3;
  cfg.iterations_per_component = 10;
  cfg.finetune_every = 5;  // every other iteration steps all components in parallel
  cfg.prior_iterations = 5;
  SvslTrainer one = MakeTrainer(cfg, task, ShortRun());
  moeps::SvslRunSettings run2 = ShortRun();
  run2.threads = 2;
  SvslTrainer two = MakeTrainer(cfg, task, run2);
  while (!one.done()) one.Step();
  while (!two.done()) two.Step();
  BOOST_TEST((one.model() == two.model()));
  BOOST_TEST(two.SerializeCheckpoint().find("\nthreads 2\n") != std::string::npos);
  two.set_threads(1);  // the only difference: the recorded setting
  BOOST_TEST((two.SerializeCheckpoint() == one.SerializeCheckpoint()));
  BOOST_CHECK_EXCEPTION(two.set_threads(0), std::invalid_argument, (MessageHas{"threads = 0"}));
  BOOST_TEST(two.run_settings().threads == 1);
}

BOOST_AUTO_TEST_CASE(prior_steps_keep_their_entropy_bound) {
  // A prior phase that concentrates pi(o) quickly (KL bound 0.5 per step, small beta_w): without the bound a
  // step loses more than 1 % of the entropy; with prior_entropy_gamma = 0.99 none does and some step sits on it.
  const PlanarReacher task;
  SvslConfig cfg = ShortConfig();
  cfg.components = 4;
  cfg.iterations_per_component = 15;
  cfg.finetune_every = 5;
  cfg.prior_iterations = 12;
  cfg.epsilon_prior = 0.5;
  cfg.beta_w = 0.05;
  auto entropies = [&](double gamma) {
    cfg.prior_entropy_gamma = gamma;
    SvslTrainer t = MakeTrainer(cfg, task, ShortRun());
    std::vector<double> h;
    while (!t.done()) {
      if (t.iteration() >= cfg.components * cfg.iterations_per_component) h.push_back(t.model().prior().Entropy());
      t.Step();
    }
    h.push_back(t.model().prior().Entropy());
    return h;
  };
  const std::vector<double> free = entropies(0.0), bounded = entropies(0.99);
  BOOST_TEST_REQUIRE(free.size() == 13u);
  BOOST_TEST_REQUIRE(bounded.size() == 13u);
  BOOST_TEST(free.front() == bounded.front());  // the same components and samples up to the prior phase
  double worst_free = 1, worst_bounded = 1;
  for (std::size_t i = 1; i < free.size(); ++i) {
    worst_free = std::min(worst_free, free[i] / free[i - 1]);
    worst_bounded = std::min(worst_bounded, bounded[i] / bounded[i - 1]);
  }
  BOOST_TEST_MESSAGE("entropy " << free.front() << " -> " << free.back() << " without the bound (worst step ratio "
                                << worst_free << "), " << bounded.back() << " with it (" << worst_bounded << ")");
  BOOST_TEST(worst_free < 0.98);
  BOOST_TEST(worst_bounded >= 0.99 - 1e-9);
  BOOST_TEST(worst_bounded <= 0.99 + 1e-6);  // the bound is active on some step
  BOOST_TEST(bounded.back() > free.back());
}

BOOST_AUTO_TEST_CASE(prior_phase_keys_may_change_until_the_phase_starts) {
  const PlanarReacher task;
  SvslConfig cfg = ShortConfig();  // 2 components x 20 iterations, then 10 prior iterations
  SvslConfig changed = cfg;
  changed.prior_component_samples = 7;
  changed.prior_entropy_gamma = 0.5;
  changed.epsilon_prior = 0.2;
  changed.prior_iterations = 4;
  SvslTrainer fresh = MakeTrainer(changed, task, ShortRun());
  while (!fresh.done()) fresh.Step();
  // The same run, its prior-phase keys changed at iteration 25 and again (a checkpoint resumed) at 40, the last
  // iteration before the phase: the same result as the fresh start with the changed config.
  SvslTrainer a = MakeTrainer(cfg, task, ShortRun());
  for (int i = 0; i < 25; ++i) a.Step();
  a.SetPriorPhaseKey("prior_component_samples", "7");
  a.SetPriorPhaseKey("prior_entropy_gamma", "0.5");
  for (int i = 25; i < 40; ++i) a.Step();
  const std::string path = "test_svsl_prior_keys.ckpt";
  a.SaveCheckpoint(path);
  SvslTrainer b = Load(path, task);
  std::remove(path.c_str());
  b.SetPriorPhaseKey("epsilon_prior", "0.2");
  b.SetPriorPhaseKey("prior_iterations", "4");
  BOOST_TEST(b.total_iterations() == 44);
  // Keys the earlier iterations read, and values the config refuses, are refused naming the key and the value.
  BOOST_CHECK_EXCEPTION(b.SetPriorPhaseKey("alpha", "0.5"), std::invalid_argument,
                        (MessageHas{"alpha", "'0.5'", "prior phase's keys", "prior_entropy_gamma"}));
  BOOST_CHECK_EXCEPTION(b.SetPriorPhaseKey("prior_entropy_gamma", "1"), std::invalid_argument,
                        (MessageHas{"prior_entropy_gamma", "[0, 1)"}));
  BOOST_TEST(b.config().prior_entropy_gamma == 0.5);  // a refused value changes nothing
  while (!b.done()) b.Step();
  BOOST_TEST((b.model() == fresh.model()));
  BOOST_TEST(b.SerializeCheckpoint() == fresh.SerializeCheckpoint());
  // Once the phase has drawn its samples, its keys are fixed; a complete run too.
  SvslTrainer c = MakeTrainer(cfg, task, ShortRun());
  for (int i = 0; i < 41; ++i) c.Step();
  BOOST_CHECK_EXCEPTION(c.SetPriorPhaseKey("beta_w", "2"), std::invalid_argument,
                        (MessageHas{"beta_w", "'2'", "prior phase has started", "iteration 41 of 50"}));
  BOOST_CHECK_EXCEPTION(b.SetPriorPhaseKey("prune_threshold", "0.1"), std::invalid_argument,
                        (MessageHas{"prune_threshold", "run is complete"}));
  // A checkpoint written before prior_entropy_gamma existed (no such line): inside the prior phase its steps
  // ran unbounded and go on so (0); before the phase the run takes the default like a fresh one.
  auto without_gamma = [&](const SvslTrainer& t) {
    std::string body = t.SerializeCheckpoint();
    body = body.substr(0, body.rfind("checksum fnv1a64"));
    const std::string line = "prior_entropy_gamma = 0.99\n";
    const std::size_t at = body.find(line);
    BOOST_TEST_REQUIRE(at != std::string::npos);
    body.erase(at, line.size());
    const std::size_t n = body.find("\nconfig ") + 8, end = body.find('\n', n);
    body.replace(n, end - n, std::to_string(std::stol(body.substr(n, end - n)) - 1));
    const std::string p = "test_svsl_old.ckpt";
    std::ofstream(p, std::ios::binary) << body + moeps::CheckpointChecksumLine(body);
    SvslTrainer loaded = Load(p, task);
    std::remove(p.c_str());
    return loaded.config().prior_entropy_gamma;
  };
  BOOST_TEST(without_gamma(c) == 0.0);
  SvslTrainer d = MakeTrainer(cfg, task, ShortRun());
  for (int i = 0; i < 30; ++i) d.Step();
  BOOST_TEST(without_gamma(d) == 0.99);
}

BOOST_AUTO_TEST_CASE(malformed_config_is_rejected_clearly) {
  SvslConfig c;
  BOOST_CHECK_EXCEPTION(c.ApplyText("alpha = 0.1\nbogus_key = 3\n", "run.cfg"), std::invalid_argument,
                        (MessageHas{"run.cfg", "line 2", "bogus_key", "unknown"}));
  BOOST_CHECK_EXCEPTION(c.ApplyText("alpha = abc\n", "run.cfg"), std::invalid_argument,
                        (MessageHas{"run.cfg", "line 1", "alpha", "'abc'", "must be a number"}));
  BOOST_CHECK_EXCEPTION(c.ApplyText("# comment\n\ncomponents = 2.5\n", "run.cfg"), std::invalid_argument,
                        (MessageHas{"line 3", "components", "'2.5'", "integer"}));
  BOOST_CHECK_EXCEPTION(c.ApplyText("use_responsibilities = maybe\n", "run.cfg"), std::invalid_argument,
                        (MessageHas{"use_responsibilities", "'maybe'", "true or false"}));
  BOOST_CHECK_EXCEPTION(c.ApplyText("alpha = 1e-400\n", "run.cfg"), std::invalid_argument,  // underflows to 0
                        (MessageHas{"alpha", "'1e-400'", "outside the range of a double"}));
  BOOST_CHECK_EXCEPTION(c.ApplyText("alpha = 1e400\n", "run.cfg"), std::invalid_argument,
                        (MessageHas{"alpha", "'1e400'", "outside the range of a double"}));
  BOOST_CHECK_EXCEPTION(c.ApplyText("alpha 0.1\n", "run.cfg"), std::invalid_argument,
                        (MessageHas{"line 1", "key = value"}));
  BOOST_CHECK_EXCEPTION(c.Set("preset", "nope"), std::invalid_argument,
                        (MessageHas{"preset", "nope", "planar-reacher"}));
  // Run settings are not config keys; ApplyText hands them to the run settings when given some.
  BOOST_CHECK_EXCEPTION(c.Set("seed", "3"), std::invalid_argument, (MessageHas{"seed", "run setting"}));
  BOOST_CHECK_EXCEPTION(c.ApplyText("threads = 2\n", "run.cfg"), std::invalid_argument,
                        (MessageHas{"run.cfg", "line 1", "threads", "run setting"}));
  moeps::SvslRunSettings run;
  c.ApplyText("seed = 18446744073709551615\nthreads = 4\ncheckpoint_every = 7\nalpha = 0.5\n", "run.cfg", &run);
  BOOST_TEST(run.seed == 18446744073709551615ull);
  BOOST_TEST(run.threads == 4);
  BOOST_TEST(run.checkpoint_every == 7);
  BOOST_TEST(c.alpha == 0.5);
  BOOST_CHECK_EXCEPTION(c.ApplyText("threads = 1000\n", "run.cfg", &run), std::invalid_argument,
                        (MessageHas{"line 1", "threads", "1000"}));
  BOOST_CHECK_EXCEPTION(c.ApplyText("seed = -1\n", "run.cfg", &run), std::invalid_argument,
                        (MessageHas{"line 1", "seed", "-1"}));
  BOOST_TEST(SvslConfig().DifferingKeys(c) == std::vector<std::string>{"alpha"});
  SvslConfig bad;
  BOOST_CHECK_EXCEPTION(bad.Set("components", "0"), std::invalid_argument,
                        (MessageHas{"components = '0'", "[1, 100000]"}));
  bad.components = 0;
  BOOST_CHECK_EXCEPTION(bad.Validate(), std::invalid_argument, (MessageHas{"components", "0", ">= 1"}));
  SvslConfig gamma;
  gamma.prior_entropy_gamma = 1.0;  // H >= H_old would forbid every step
  BOOST_CHECK_EXCEPTION(gamma.Validate(), std::invalid_argument, (MessageHas{"prior_entropy_gamma", "1", "[0, 1)"}));
  // Options naming a choice are parsed once, into enums: a value outside the list names the key and the value.
  SvslConfig choices;
  BOOST_CHECK_EXCEPTION(choices.Set("solver", "magic"), std::invalid_argument,
                        (MessageHas{"solver = 'magic'", "exact, nlopt, ipopt"}));
  BOOST_CHECK_EXCEPTION(choices.Set("fitter", "Ridge"), std::invalid_argument,
                        (MessageHas{"fitter = 'Ridge'", "ridge, ceres"}));
  BOOST_CHECK_EXCEPTION(choices.ApplyText("context_step_samples = both\n", "run.cfg"), std::invalid_argument,
                        (MessageHas{"run.cfg", "line 1", "context_step_samples = 'both'", "shared, own"}));
  BOOST_CHECK_EXCEPTION(choices.Set("component_kl_contexts", ""), std::invalid_argument,
                        (MessageHas{"component_kl_contexts = ''", "buffer, fresh"}));
  choices.Set("solver", "nlopt");
  choices.Set("component_kl_contexts", "fresh");
  BOOST_TEST((choices.solver == moeps::SolverBackend::kNlopt));
  BOOST_TEST((choices.component_kl_contexts == moeps::KlContexts::kFresh));
  BOOST_TEST(choices.Get("solver") == "nlopt");
  BOOST_TEST(SvslConfig().Get("context_step_samples") == "shared");
  // A serialized config reproduces itself.
  SvslConfig d = SvslConfig::Preset("planar-reacher-small");
  d.alpha = 1.0 / 3.0;
  d.beta = 0.1 + 0.2;            // 0.30000000000000004: needs all 17 digits
  d.epsilon_prior = 4.9e-324;    // the smallest subnormal
  d.init_expert_mean_std = 0.3;  // written as the shortest decimal that reads back exactly
  SvslConfig e;
  e.ApplyText(d.Serialize(), "d");
  BOOST_TEST(e.Serialize() == d.Serialize());
  BOOST_TEST(e.alpha == d.alpha);
  BOOST_TEST(e.beta == d.beta);
  BOOST_TEST(e.epsilon_prior == d.epsilon_prior);
  BOOST_TEST(d.Get("init_expert_mean_std") == "0.3");
  BOOST_TEST(d.Get("beta") == "0.30000000000000004");
}

BOOST_AUTO_TEST_CASE(malformed_checkpoint_is_rejected_clearly) {
  const PlanarReacher task;
  SvslConfig cfg = ShortConfig();
  cfg.iterations_per_component = 5;
  cfg.finetune_every = 5;
  cfg.prior_iterations = 2;
  SvslTrainer t = MakeTrainer(cfg, task, ShortRun());
  for (int i = 0; i < 8; ++i) t.Step();
  const std::string text = t.SerializeCheckpoint();
  std::vector<std::size_t> line_starts = {0};
  for (std::size_t i = 0; i + 1 < text.size(); ++i)
    if (text[i] == '\n') line_starts.push_back(i + 1);
  const std::string path = "test_svsl_bad.ckpt";
  auto load = [&](const std::string& content) {
    std::ofstream(path, std::ios::binary) << content;
    return Load(path, task);
  };
  // The intact text loads.
  BOOST_TEST(load(text).SerializeCheckpoint() == text);
  BOOST_TEST(SvslTrainer::CheckpointTask(path) == "planar-reacher");
  // One altered digit anywhere is refused by the checksum: the iteration counter, a buffered reward, the
  // embedded config.
  auto alter_digit_after = [&](const std::string& marker) {
    std::string altered = text;
    std::size_t pos = altered.find(marker);
    BOOST_REQUIRE(pos != std::string::npos);
    pos = altered.find_first_of("0123456789", pos + marker.size());
    BOOST_REQUIRE(pos != std::string::npos);
    altered[pos] = altered[pos] == '9' ? '8' : static_cast<char>(altered[pos] + 1);
    return altered;
  };
  for (const char* marker : {"\niteration ", "\nrewards ", "\nalpha = ", "\nseed "}) {
    BOOST_TEST_CONTEXT("altered after '" << marker + 1 << "'") {
      BOOST_CHECK_EXCEPTION(load(alter_digit_after(marker)), std::invalid_argument,
                            (MessageHas{path, "checksum mismatch: the file was altered or damaged"}));
    }
  }
  // A checkpoint of another task is refused, naming both.
  {
    std::ofstream(path, std::ios::binary) << text;
    BOOST_CHECK_EXCEPTION(
        SvslTrainer::LoadCheckpoint(path, "planar-reacher-reference", task.context_lower(), task.context_upper(),
                                    task.parameter_dim(), ReacherEvaluator(task)),
        std::invalid_argument,
        (MessageHas{path,
                    "checkpoint was written for task planar-reacher, not "
                    "planar-reacher-reference"}));
  }
  // Truncated at line boundaries: inside the config, after it, inside the model, inside the states, before 'end'.
  const std::size_t nl = line_starts.size();
  for (std::size_t cut : {std::size_t{5}, std::size_t{40}, std::size_t{55}, nl / 2, nl - 3, nl - 1}) {
    BOOST_TEST_CONTEXT("truncated to " << cut << " of " << nl << " lines") {
      BOOST_CHECK_EXCEPTION(load(text.substr(0, line_starts[cut])), std::invalid_argument,
                            (MessageHas{path, "line " + std::to_string(cut) + ": truncated"}));
    }
  }
  // Cut inside the checksum line itself.
  BOOST_CHECK_EXCEPTION(load(text.substr(0, text.size() - 5)), std::invalid_argument,
                        (MessageHas{path, "line " + std::to_string(nl) + ": truncated"}));
  // Cut in the middle of a line: a count error naming the line.
  BOOST_CHECK_EXCEPTION(load(text.substr(0, line_starts[nl - 3] + 20)), std::invalid_argument,
                        (MessageHas{path, "line"}));
  BOOST_CHECK_EXCEPTION(load("not a checkpoint\n"), std::invalid_argument, (MessageHas{path, "line 1"}));
  BOOST_CHECK_EXCEPTION(load(""), std::invalid_argument, (MessageHas{path}));
  std::remove(path.c_str());
  BOOST_CHECK_EXCEPTION(SvslTrainer::LoadCheckpoint("/nonexistent/x.ckpt", "", task.context_lower(),
                                                    task.context_upper(), task.parameter_dim(), ReacherEvaluator(task)),
                        std::invalid_argument, (MessageHas{"/nonexistent/x.ckpt"}));
}

// The task, not the trainer's box, says which contexts are in its valid region: here a region that is not the
// box (c_x < 0). The flags reach the replay buffers (and the checkpoint); invalid flags are refused, naming them.
BOOST_AUTO_TEST_CASE(the_task_says_which_contexts_are_in_its_region) {
  const PlanarReacher task;
  SvslConfig cfg = ShortConfig();
  cfg.iterations_per_component = 3;
  cfg.prior_iterations = 1;
  auto evaluator = [&task](int bad) {
    return [&task, bad](const Eigen::MatrixXd& c, const Eigen::MatrixXd& th, moeps::SampleEvaluation* ev) {
      moeps::TaskOutcome o;
      task.Evaluate(c, th, &o);
      ev->reward = o.reward;
      ev->in_region = (c.col(0).array() < 0.0).cast<int>();
      if (bad == 1) ev->in_region(0) = 2;
      if (bad == 2) ev->in_region.resize(c.rows() - 1);
    };
  };
  moeps::SvslRunSettings run = ShortRun();
  run.task = task.name();
  SvslTrainer t(cfg, task.context_lower(), task.context_upper(), task.parameter_dim(), evaluator(0), run);
  for (int i = 0; i < 2; ++i) t.Step();
  // Every buffered row's flag is the task's (c_x < 0), read back from the checkpoint's buffer lines.
  std::istringstream lines(t.SerializeCheckpoint());
  std::string line;
  std::vector<double> contexts;
  int checked = 0, outside = 0;
  while (std::getline(lines, line)) {
    std::istringstream words(line);
    std::string key;
    words >> key;
    if (key == "contexts") {
      contexts.clear();
      for (double v; words >> v;) contexts.push_back(v);
    } else if (key == "in_region") {
      std::vector<int> flags;
      for (int v; words >> v;) flags.push_back(v);
      BOOST_REQUIRE(contexts.size() == 2 * flags.size());
      for (std::size_t j = 0; j < flags.size(); ++j) {
        BOOST_TEST(flags[j] == (contexts[2 * j] < 0.0 ? 1 : 0));
        outside += flags[j] == 0;
        ++checked;
      }
    }
  }
  BOOST_TEST(checked > 100);
  BOOST_TEST(outside > 0);
  SvslTrainer bad_value(cfg, task.context_lower(), task.context_upper(), task.parameter_dim(), evaluator(1), run);
  BOOST_CHECK_EXCEPTION(bad_value.Step(), std::invalid_argument, (MessageHas{"evaluator in_region(0) = 2"}));
  SvslTrainer bad_size(cfg, task.context_lower(), task.context_upper(), task.parameter_dim(), evaluator(2), run);
  BOOST_CHECK_EXCEPTION(bad_size.Step(), std::invalid_argument, (MessageHas{"evaluator in_region size"}));
  // A flag other than 0 or 1 in a checkpoint (with a valid checksum) is refused, naming the buffer and row.
  const std::string text = t.SerializeCheckpoint();
  std::string body = text.substr(0, text.rfind("checksum fnv1a64"));
  const std::size_t at = body.find("\nin_region ") + 11;
  body[at] = '7';
  const std::string path = "test_svsl_region.ckpt";
  std::ofstream(path, std::ios::binary) << body + moeps::CheckpointChecksumLine(body);
  BOOST_CHECK_EXCEPTION(Load(path, task), std::invalid_argument, (MessageHas{path, "in_region(0) = 7"}));
  std::remove(path.c_str());
}

BOOST_AUTO_TEST_SUITE_END()

BOOST_AUTO_TEST_SUITE(skill_eval)

BOOST_AUTO_TEST_CASE(the_task_says_what_counts_as_a_success) {
  const PlanarReacher task;  // within 0.1 of the target and no collision
  moeps::TaskOutcome o;
  o.Resize(4);
  o.distance << 0.05, 0.1, 0.1000001, 0.01;
  o.collision << 0, 0, 0, 1;
  const Eigen::VectorXi s = task.Success(o);
  BOOST_TEST(s(0) == 1);
  BOOST_TEST(s(1) == 1);
  BOOST_TEST(s(2) == 0);
  BOOST_TEST(s(3) == 0);
  o.collision.resize(3);
  BOOST_CHECK_EXCEPTION(task.Success(o), std::invalid_argument, (MessageHas{"outcome.collision size = 3"}));
}

BOOST_AUTO_TEST_CASE(fixed_posture_has_a_hand_computed_success_rate) {
  const PlanarReacher task;
  Eigen::VectorXd theta0(10);
  theta0 << -0.37, -0.37, -0.19, 0.43, 0.65, 0.35, 0.46, 0.04, 0.4, -0.04;
  Mixture mix(2, 10);
  mix.Add(LinearGaussian(Eigen::MatrixXd::Zero(10, 2), theta0, Eigen::MatrixXd::Identity(10, 10) * 0.01),
          Gaussian(Eigen::Vector2d(5.75, 0.0), Eigen::Matrix2d::Identity()));
  moeps::SkillEvalOptions eo;
  eo.grid = 30;
  eo.draws = 3;
  eo.entropy_draws = 1;
  const moeps::SkillEvalReport rep = moeps::EvaluateSkillLibrary(mix, task, eo);
  // By hand: the tip f(theta0) and the collision of the posture.
  const Eigen::Matrix2Xd joints = task.JointPositions(theta0);
  const Eigen::Vector2d tip = joints.col(10);
  bool collides = false;
  for (int i = 0; i < 10; ++i)
    for (const auto& box : PlanarReacher::Obstacles())
      collides = collides || PlanarReacher::SegmentIntersectsBox(joints.col(i), joints.col(i + 1), box);
  BOOST_REQUIRE(!collides);
  int within = 0;
  double dist = 0;
  for (int j = 0; j < 30; ++j)
    for (int i = 0; i < 30; ++i) {
      const Eigen::Vector2d c(4.5 + 2.5 * i / 29.0, -6.0 + 12.0 * j / 29.0);
      within += (tip - c).norm() <= 0.1;
      dist += (tip - c).norm();
    }
  BOOST_TEST_MESSAGE("tip " << tip.transpose() << ": " << within << " of 900 grid contexts within 0.1");
  BOOST_REQUIRE(within >= 1);
  BOOST_TEST(rep.success_rate == within / 900.0, tt::tolerance(1e-12));
  BOOST_TEST(rep.covered_fraction == within / 900.0, tt::tolerance(1e-12));
  BOOST_TEST(rep.mean_distance == dist / 900.0, tt::tolerance(1e-12));
  BOOST_TEST(rep.collision_rate == 0.0);
  BOOST_TEST(rep.punished_rate == 0.0);  // the analytic reacher simulates every row
  BOOST_TEST(rep.unstable_rate == 0.0);
  BOOST_TEST(rep.components_per_context == 1.0);
  BOOST_TEST(rep.contexts == 900);
}

namespace {
// The planar reacher under another name, declaring determinism as told, with its outcome edited after the
// evaluation (e.g. rows marked as punished or unstable, as a simulated task would).
class WrappedReacher final : public moeps::Task {
 public:
  using Edit = std::function<void(const Eigen::Ref<const Eigen::MatrixXd>& contexts, moeps::TaskOutcome* out)>;
  WrappedReacher(std::string name, bool deterministic, Edit edit = nullptr)
      : name_(std::move(name)), deterministic_(deterministic), edit_(std::move(edit)) {}
  std::string name() const override { return name_; }
  int context_dim() const override { return 2; }
  int parameter_dim() const override { return 10; }
  const Eigen::VectorXd& context_lower() const override { return inner_.context_lower(); }
  const Eigen::VectorXd& context_upper() const override { return inner_.context_upper(); }
  double success_distance() const override { return inner_.success_distance(); }
  bool deterministic() const override { return deterministic_; }
  void Evaluate(const Eigen::Ref<const Eigen::MatrixXd>& c, const Eigen::Ref<const Eigen::MatrixXd>& t,
                moeps::TaskOutcome* out) const override {
    inner_.Evaluate(c, t, out);
    if (edit_) edit_(c, out);
  }

 private:
  PlanarReacher inner_;
  std::string name_;
  bool deterministic_;
  Edit edit_;
};
}  // namespace

BOOST_AUTO_TEST_CASE(punished_and_unstable_draws_are_counted) {
  Mixture mix(2, 10);
  for (int o = 0; o < 3; ++o)
    mix.Add(LinearGaussian(Eigen::MatrixXd::Zero(10, 2), Eigen::VectorXd::Constant(10, 0.1 * o),
                           Eigen::MatrixXd::Identity(10, 10) * 0.01),
            Gaussian(Eigen::Vector2d(4.5 + o, 0.0), Eigen::Matrix2d::Identity()));
  moeps::SkillEvalOptions eo;
  eo.grid = 30;
  eo.draws = 4;
  eo.entropy_draws = 1;
  // Rows with c_x >= 5.75 punished without simulation, rows with c_y > 3 reported unstable.
  const WrappedReacher task("punishing", true, [](const Eigen::Ref<const Eigen::MatrixXd>& c, moeps::TaskOutcome* out) {
    for (Eigen::Index r = 0; r < c.rows(); ++r) {
      out->simulated(r) = c(r, 0) >= 5.75 ? 0 : 1;
      out->unstable(r) = c(r, 1) > 3.0 ? 1 : 0;
    }
  });
  const moeps::SkillEvalReport rep = moeps::EvaluateSkillLibrary(mix, task, eo);
  // Grid x_i = 4.5 + 2.5 i / 29 >= 5.75 for i = 15..29; y_j = -6 + 12 j / 29 > 3 for j = 22..29.
  BOOST_TEST(rep.punished_rate == 15.0 / 30.0, tt::tolerance(1e-12));
  BOOST_TEST(rep.unstable_rate == 8.0 / 30.0, tt::tolerance(1e-12));
  BOOST_TEST(rep.episodes < 900L * 4L);  // the counts survive the reuse of repeated draws
  eo.reuse_repeats = false;
  const moeps::SkillEvalReport all = moeps::EvaluateSkillLibrary(mix, task, eo);
  BOOST_TEST(all.punished_rate == rep.punished_rate);
  BOOST_TEST(all.unstable_rate == rep.unstable_rate);
}

BOOST_AUTO_TEST_CASE(reusing_repeated_draws_gives_the_same_report) {
  // Six components spread over the context box, so that contexts draw several of them.
  Mixture mix(2, 10);
  moeps::Rng rng(7);
  for (int o = 0; o < 6; ++o) {
    Eigen::MatrixXd K(10, 2);
    Eigen::VectorXd k(10);
    for (int i = 0; i < 10; ++i) {
      K(i, 0) = 0.05 * rng.Normal();
      K(i, 1) = 0.05 * rng.Normal();
      k(i) = 0.4 * rng.Normal();
    }
    mix.Add(LinearGaussian(K, k, Eigen::MatrixXd::Identity(10, 10) * 0.01),
            Gaussian(Eigen::Vector2d(4.5 + 0.5 * o, -6.0 + 2.4 * o), Eigen::Matrix2d::Identity() * 4.0));
  }
  const PlanarReacher task;
  BOOST_REQUIRE(task.deterministic());
  moeps::SkillEvalOptions eo;
  eo.grid = 12;
  eo.draws = 40;
  eo.entropy_draws = 2;
  const moeps::SkillEvalReport reused = moeps::EvaluateSkillLibrary(mix, task, eo);
  eo.reuse_repeats = false;
  const moeps::SkillEvalReport all = moeps::EvaluateSkillLibrary(mix, task, eo);
  BOOST_TEST_MESSAGE("episodes: " << reused.episodes << " reused vs " << all.episodes << "; components per context "
                                  << all.components_per_context);
  BOOST_TEST(all.episodes == 144L * 40L);
  BOOST_TEST(reused.episodes < all.episodes);
  BOOST_TEST(reused.components_per_context > 1.5);  // the reuse is exercised with several components per context
  // Bit for bit: the same doubles, not merely close ones.
  BOOST_TEST(reused.mean_reward == all.mean_reward);
  BOOST_TEST(reused.mean_distance == all.mean_distance);
  BOOST_TEST(reused.success_rate == all.success_rate);
  BOOST_TEST(reused.success_rate_025 == all.success_rate_025);
  BOOST_TEST(reused.collision_rate == all.collision_rate);
  BOOST_TEST(reused.punished_rate == all.punished_rate);
  BOOST_TEST(reused.covered_fraction == all.covered_fraction);
  BOOST_TEST(reused.components_per_context == all.components_per_context);
  BOOST_TEST(reused.mixture_entropy == all.mixture_entropy);
  BOOST_TEST((reused.success_grid.array() == all.success_grid.array()).all());
  BOOST_TEST((reused.components_grid.array() == all.components_grid.array()).all());
  // A task that does not declare itself deterministic gets every draw evaluated.
  eo.reuse_repeats = true;
  const WrappedReacher undeclared("undeclared", false);
  const moeps::SkillEvalReport plain = moeps::EvaluateSkillLibrary(mix, undeclared, eo);
  BOOST_TEST(plain.episodes == all.episodes);
  BOOST_TEST(plain.mean_reward == all.mean_reward);
}

BOOST_AUTO_TEST_SUITE_END()

BOOST_AUTO_TEST_SUITE(validation_checks)

BOOST_AUTO_TEST_CASE(svsl_checks_pass_on_the_random_mixture) {
  const auto t0 = std::chrono::steady_clock::now();
  const auto checks = moeps::validation::RunSvslChecks(nullptr, 0);
  BOOST_TEST(checks.size() >= 8u);
  for (const auto& c : checks) {
    BOOST_TEST_MESSAGE(c.name << " = " << c.value << " (tolerance " << c.tolerance << "): " << c.detail);
    BOOST_TEST_CONTEXT(c.name << ": " << c.detail) { BOOST_TEST(c.passed); }
  }
  BOOST_TEST_MESSAGE("RunSvslChecks: " << Seconds(t0) << " s");
}

BOOST_AUTO_TEST_SUITE_END()
