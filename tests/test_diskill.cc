// Di-SkilL's expert update (objectives/diskill/expert_update.h): the loss's gradients against central finite
// differences with the projections re-solved (inside and outside the trust region, full and diagonal
// covariances), an update that raises the surrogate and ends inside the trust region, the covariance written
// back, a non-finite step refused, bad input named.
#define BOOST_TEST_MODULE diskill
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/LU>

#include "moeps/common/files.h"
#include "moeps/models/deep_mixture.h"
#include "moeps/models/linalg.h"
#include "moeps/models/random.h"
#include "moeps/models/statistics.h"
#include "moeps/objectives/diskill/context_update.h"
#include "moeps/objectives/diskill/expert_update.h"
#include "moeps/objectives/diskill/trainer.h"
#include "moeps/objectives/kl_projection.h"
#include "test_util.h"

using moeps::DeepExpert;
using moeps::ExpertBatch;
using moeps::ExpertCovariance;
using moeps::ExpertUpdateOptions;
using moeps::ExpertUpdater;
using moeps::Rng;
using moeps_test::MessageHas;

namespace {

DeepExpert MakeExpert(ExpertCovariance c, unsigned seed) {
  DeepExpert e(2, 3, {6}, c, 1.0, 1e-5);
  Rng rng(seed);
  e.mean_network().InitOrthogonal(rng, std::sqrt(2.0), 0.5);
  e.SetCholeskyParameters(0.2 * rng.StandardNormal(static_cast<int>(e.cholesky_parameters().size()), 1));
  return e;
}

// A batch from the expert itself, with advantages from a reward that prefers theta near (1, -1, 0.5).
ExpertBatch MakeBatch(DeepExpert* e, int n, unsigned seed) {
  Rng rng(seed);
  ExpertBatch b;
  b.contexts = rng.StandardNormal(n, 2);
  b.theta = e->Sample(b.contexts, rng);
  const Eigen::RowVector3d target(1.0, -1.0, 0.5);
  b.advantages = -(b.theta.rowwise() - target).rowwise().squaredNorm();
  moeps::FillOldPolicy(e, &b);
  return b;
}

// Moves the expert's parameters away from the old policy (by `step`), so that the projections are active.
void Perturb(DeepExpert* e, double step, unsigned seed) {
  Rng rng(seed);
  Eigen::VectorXd p = e->mean_network().parameters();
  p += step * rng.StandardNormal(static_cast<int>(p.size()), 1);
  e->mean_network().SetParameters(p);
  Eigen::VectorXd z = e->cholesky_parameters();
  z += step * rng.StandardNormal(static_cast<int>(z.size()), 1);
  e->SetCholeskyParameters(z);
}

// kappa = 0: the trust-region term's stop-gradients make a finite difference of the loss differ from its
// gradient by design; that term is checked on its own below.
double GradientError(ExpertCovariance c, double step, double eps_mean, double eps_cov, bool* mean_active,
                     bool* cov_active) {
  DeepExpert e = MakeExpert(c, 1);
  const ExpertBatch b = MakeBatch(&e, 12, 2);
  Perturb(&e, step, 3);
  ExpertUpdateOptions o;
  o.epsilon_mean = eps_mean;
  o.epsilon_cov = eps_cov;
  o.entropy_coefficient = 0.3;
  o.trust_region_coefficient = 0.0;
  const ExpertUpdater u(o);
  const Eigen::VectorXd adv = ExpertUpdater::Standardise(b.advantages);
  moeps::KlProjectionOptions po;
  po.epsilon_mean = eps_mean;
  po.epsilon_cov = eps_cov;
  moeps::KlProjection proj(po);
  Eigen::VectorXd gm, gz;
  u.Loss(&e, b, adv, &gm, &gz, &proj);
  *mean_active = proj.stats().mean_active > 0;
  *cov_active = proj.stats().covariance_active > 0;
  double worst = 0.0;
  const double scale = std::max({gm.cwiseAbs().maxCoeff(), gz.cwiseAbs().maxCoeff(), 1e-8});
  const double h = 1e-6;
  const Eigen::VectorXd p0 = e.mean_network().parameters(), z0 = e.cholesky_parameters();
  for (Eigen::Index k = 0; k < p0.size(); k += 3) {
    Eigen::VectorXd p = p0;
    p(k) += h;
    e.mean_network().SetParameters(p);
    const double lp = u.Loss(&e, b, adv, nullptr, nullptr, &proj);
    p(k) -= 2 * h;
    e.mean_network().SetParameters(p);
    const double lm = u.Loss(&e, b, adv, nullptr, nullptr, &proj);
    worst = std::max(worst, std::abs((lp - lm) / (2 * h) - gm(k)) / scale);
  }
  e.mean_network().SetParameters(p0);
  for (Eigen::Index k = 0; k < z0.size(); ++k) {
    Eigen::VectorXd z = z0;
    z(k) += h;
    e.SetCholeskyParameters(z);
    const double lp = u.Loss(&e, b, adv, nullptr, nullptr, &proj);
    z(k) -= 2 * h;
    e.SetCholeskyParameters(z);
    const double lm = u.Loss(&e, b, adv, nullptr, nullptr, &proj);
    worst = std::max(worst, std::abs((lp - lm) / (2 * h) - gz(k)) / scale);
  }
  return worst;
}

}  // namespace

BOOST_AUTO_TEST_CASE(loss_gradients_match_finite_differences_through_the_projections) {
  for (ExpertCovariance c : {ExpertCovariance::kFull, ExpertCovariance::kDiagonal}) {
    bool mean_active = false, cov_active = false;
    // Outside both bounds: the gradient goes through both backward passes.
    const double outside = GradientError(c, 0.3, 1e-3, 1e-3, &mean_active, &cov_active);
    BOOST_TEST_CONTEXT(moeps::ToString(c) << " outside") {
      BOOST_TEST(mean_active);
      BOOST_TEST(cov_active);
      BOOST_TEST(outside < 1e-6);
      BOOST_TEST_MESSAGE(moeps::ToString(c) << ": gradient vs differences, both projections active: " << outside);
    }
    // Inside both bounds: the projections are the identity.
    const double inside = GradientError(c, 1e-4, 10.0, 10.0, &mean_active, &cov_active);
    BOOST_TEST_CONTEXT(moeps::ToString(c) << " inside") {
      BOOST_TEST(!mean_active);
      BOOST_TEST(!cov_active);
      BOOST_TEST(inside < 1e-6);
    }
  }
}

// The trust-region term kappa mean_i 1/2 (mu_i - sg mu~_i)^T sg P (mu_i - sg mu~_i) adds (kappa / n) P (mu_i - mu~_i)
// to dl/dmu_i and nothing to the Cholesky parameters.
BOOST_AUTO_TEST_CASE(the_trust_region_term_has_the_stop_gradient_gradient) {
  DeepExpert e = MakeExpert(ExpertCovariance::kFull, 1);
  const ExpertBatch b = MakeBatch(&e, 12, 2);
  Perturb(&e, 0.3, 3);
  const Eigen::VectorXd adv = ExpertUpdater::Standardise(b.advantages);
  moeps::KlProjectionOptions po;
  po.epsilon_mean = 1e-3;
  po.epsilon_cov = 1e-3;
  ExpertUpdateOptions o;
  o.epsilon_mean = o.epsilon_cov = 1e-3;
  o.trust_region_coefficient = 0.0;
  Eigen::VectorXd g0, z0, g5, z5, gt;
  moeps::KlProjection proj(po);
  ExpertUpdater(o).Loss(&e, b, adv, &g0, &z0, &proj);
  o.trust_region_coefficient = 5.0;
  ExpertUpdater(o).Loss(&e, b, adv, &g5, &z5, &proj);
  // The expected term, through the mean network's own backward pass.
  const Eigen::MatrixXd mu = e.Means(b.contexts);
  const moeps::MeanProjection mp = proj.ProjectMeans(mu, b.old_means, b.old_cholesky);
  const Eigen::MatrixXd l = e.Cholesky();
  const moeps::CovarianceProjection cp =
      proj.ProjectCovariance(l * l.transpose(), b.old_cholesky * b.old_cholesky.transpose());
  BOOST_REQUIRE(mp.active > 0);
  const Eigen::MatrixXd dmu = (5.0 / 12.0) * ((mu - mp.means) * cp.covariance.inverse());
  e.mean_network().Forward(b.contexts);
  e.mean_network().Backward(dmu, &gt);
  BOOST_TEST((g5 - g0 - gt).cwiseAbs().maxCoeff() <= 1e-10 * std::max(1.0, gt.cwiseAbs().maxCoeff()));
  BOOST_TEST((z5 - z0).cwiseAbs().maxCoeff() <= 1e-14);
  BOOST_TEST(gt.cwiseAbs().maxCoeff() > 1e-6);
}

BOOST_AUTO_TEST_CASE(an_update_raises_the_surrogate_and_stays_in_the_trust_region) {
  for (ExpertCovariance c : {ExpertCovariance::kFull, ExpertCovariance::kDiagonal}) {
    DeepExpert e = MakeExpert(c, 4);
    const ExpertBatch b = MakeBatch(&e, 50, 5);
    ExpertUpdateOptions o;
    o.epsilon_mean = 0.05;
    o.epsilon_cov = 0.005;
    o.epochs = 100;
    const ExpertUpdater u(o);
    moeps::AdamOptions ao;
    ao.learning_rate = 3e-4;
    moeps::Adam am(e.mean_network().num_parameters(), ao), az(e.cholesky_parameters().size(), ao);
    const auto s = u.Update(&e, &am, &az, b);
    BOOST_TEST_CONTEXT(moeps::ToString(c) << ": " << s.message) {
      BOOST_TEST(s.epochs == 100);
      BOOST_TEST(!s.rejected_step);
      BOOST_TEST(s.loss_last < s.loss_first);
      BOOST_TEST(s.projection.fallbacks == 0);
      BOOST_TEST(s.projection.covariance_calls == 101);
      // The written-back covariance is the projection of the final network: on or inside the bound.
      BOOST_TEST(s.cov_kl_written <= 0.005 * (1 + 1e-6));
      BOOST_TEST(am.step() == 100);
      // The new policy puts more weight on the better samples than the old one did.
      const Eigen::VectorXd lp = e.LogDensity(b.contexts, b.theta) - b.old_log_density;
      const Eigen::VectorXd adv = ExpertUpdater::Standardise(b.advantages);
      BOOST_TEST((lp.array().exp() * adv.array()).mean() > 0.0);
    }
  }
}

BOOST_AUTO_TEST_CASE(a_non_finite_step_is_refused_and_the_expert_kept) {
  DeepExpert e = MakeExpert(ExpertCovariance::kFull, 6);
  ExpertBatch b = MakeBatch(&e, 10, 7);
  b.old_log_density(3) = -1e6;  // exp(log N - old) overflows: the loss is inf
  const Eigen::VectorXd before = e.mean_network().parameters();
  const ExpertUpdater u{ExpertUpdateOptions()};
  moeps::Adam am(e.mean_network().num_parameters(), moeps::AdamOptions()),
      az(e.cholesky_parameters().size(), moeps::AdamOptions());
  const auto s = u.Update(&e, &am, &az, b);
  BOOST_TEST(s.rejected_step);
  BOOST_TEST(s.epochs == 0);
  BOOST_TEST(s.message.find("non-finite") != std::string::npos);
  BOOST_TEST((e.mean_network().parameters().array() == before.array()).all());
  BOOST_TEST(e.Cholesky().allFinite());
}

BOOST_AUTO_TEST_CASE(bad_input_is_named) {
  ExpertUpdateOptions o;
  o.epsilon_cov = 0.0;
  BOOST_CHECK_EXCEPTION(ExpertUpdater{o}, std::invalid_argument, MessageHas({"epsilon_cov", "0"}));
  o = ExpertUpdateOptions();
  o.epochs = -1;
  BOOST_CHECK_EXCEPTION(ExpertUpdater{o}, std::invalid_argument, MessageHas({"epochs", "-1"}));
  DeepExpert e = MakeExpert(ExpertCovariance::kFull, 8);
  ExpertBatch b = MakeBatch(&e, 10, 9);
  const ExpertUpdater u{ExpertUpdateOptions()};
  moeps::Adam am(e.mean_network().num_parameters(), moeps::AdamOptions()), az(2, moeps::AdamOptions());
  BOOST_CHECK_EXCEPTION(u.Update(&e, &am, &az, b), std::invalid_argument, MessageHas({"cholesky_adam.size()", "2"}));
  moeps::Adam az6(e.cholesky_parameters().size(), moeps::AdamOptions());
  b.advantages.resize(4);
  BOOST_CHECK_EXCEPTION(u.Update(&e, &am, &az6, b), std::invalid_argument, MessageHas({"batch.advantages"}));
}

// ---------------------------------------------------------------- context distributions and critics

namespace {

moeps::Mlp MakeEnergy(unsigned seed) {
  moeps::Mlp e({2, 7, 5, 1});
  Rng rng(seed);
  e.InitOrthogonal(rng, std::sqrt(2.0), 1.0);
  return e;
}

// A context batch whose old log-softmax is the network's own plus `shift` noise (ratios near exp(shift)).
moeps::ContextBatch MakeContextBatch(moeps::Mlp* e, double shift, unsigned seed) {
  Rng rng(seed);
  moeps::ContextBatch b;
  b.contexts = rng.StandardNormal(20, 2);
  const Eigen::VectorXd phi = e->Forward(b.contexts).col(0);
  b.old_log_softmax = phi.array() - moeps::LogSumExp(phi);
  b.old_log_softmax += shift * rng.StandardNormal(20, 1);
  b.advantages = rng.StandardNormal(20, 1);
  b.big_contexts = rng.StandardNormal(300, 2);
  b.big_log_gating = -std::log(3.0) + 0.5 * rng.StandardNormal(300, 1).array();
  return b;
}

}  // namespace

BOOST_AUTO_TEST_CASE(context_loss_gradient_matches_finite_differences) {
  for (double shift : {0.01, 0.4}) {  // ratios inside the clip range, and many outside it
    moeps::Mlp e = MakeEnergy(21);
    const moeps::ContextBatch b = MakeContextBatch(&e, shift, 22);
    moeps::ContextUpdateOptions o;
    o.beta = 0.7;
    o.alpha = 0.1;
    const moeps::ContextUpdater u(o);
    Eigen::VectorXd g;
    double clipped = 0;
    u.Loss(&e, b, &g, &clipped);
    const Eigen::VectorXd p0 = e.parameters();
    double worst = 0;
    for (Eigen::Index k = 0; k < p0.size(); ++k) {
      Eigen::VectorXd p = p0;
      p(k) += 1e-6;
      e.SetParameters(p);
      const double lp = u.Loss(&e, b, nullptr);
      p(k) -= 2e-6;
      e.SetParameters(p);
      const double lm = u.Loss(&e, b, nullptr);
      worst = std::max(worst, std::abs((lp - lm) / 2e-6 - g(k)) / std::max(1.0, g.cwiseAbs().maxCoeff()));
    }
    e.SetParameters(p0);
    BOOST_TEST_CONTEXT("shift " << shift << ", clipped " << clipped) {
      BOOST_TEST(worst < 1e-7);
      if (shift > 0.1) BOOST_TEST(clipped > 0.2);
      if (shift < 0.1) BOOST_TEST(clipped == 0.0);
    }
  }
}

BOOST_AUTO_TEST_CASE(a_context_update_lowers_its_loss_with_clipped_gradients) {
  moeps::Mlp e = MakeEnergy(23);
  const moeps::ContextBatch b = MakeContextBatch(&e, 0.0, 24);
  moeps::ContextUpdateOptions o;
  o.epochs = 100;
  const moeps::ContextUpdater u(o);
  moeps::AdamOptions ao;
  ao.learning_rate = 1e-3;
  moeps::Adam adam(e.num_parameters(), ao);
  const auto s = u.Update(&e, &adam, b);
  BOOST_TEST(s.epochs == 100);
  BOOST_TEST(!s.rejected_step);
  BOOST_TEST(u.Loss(&e, b, nullptr) < s.loss_first);
  BOOST_TEST(s.entropy_before > 0.0);
  BOOST_TEST(s.entropy_after <= std::log(300.0) + 1e-12);
  moeps::ContextUpdateOptions bad;
  bad.clip = 1.5;
  BOOST_CHECK_EXCEPTION(moeps::ContextUpdater{bad}, std::invalid_argument, MessageHas({"clip", "1.5"}));
  moeps::ContextBatch wrong = b;
  wrong.big_log_gating.resize(3);
  BOOST_CHECK_EXCEPTION(u.Update(&e, &adam, wrong), std::invalid_argument, MessageHas({"batch.big_log_gating"}));
}

BOOST_AUTO_TEST_CASE(a_critic_fits_the_returns) {
  moeps::Mlp v({2, 16, 16, 1});
  Rng rng(25);
  v.InitOrthogonal(rng, std::sqrt(2.0), 1.0);
  const Eigen::MatrixXd c = rng.StandardNormal(50, 2);
  const Eigen::VectorXd ret = (c.col(0).array().sin() + 0.5 * c.col(1).array()).matrix();
  moeps::AdamOptions ao;
  ao.learning_rate = 3e-3;
  moeps::Adam adam(v.num_parameters(), ao);
  const auto s = moeps::UpdateCritic(&v, &adam, c, ret, 1000);
  BOOST_TEST(s.epochs == 1000);
  BOOST_TEST(s.loss_last < 0.05 * s.loss_first);
  BOOST_CHECK_EXCEPTION(moeps::UpdateCritic(&v, &adam, c, ret.head(3), 1), std::invalid_argument,
                        MessageHas({"returns"}));
}

// ---------------------------------------------------------------- the trainer

namespace {

// A bimodal toy task: c uniform in [-1, 1]^2, theta in R^2, the reward the negative squared distance to the
// nearer of c + (1, 0) and c - (1, 0); success within 0.3.
moeps::DiskillConfig ToyConfig(std::uint64_t seed) {
  moeps::DiskillConfig c;
  c.components = 2;
  c.samples_per_expert = 24;
  c.env_contexts = 300;
  c.iterations = 150;
  c.expert_epochs = c.critic_epochs = c.context_epochs = 30;
  c.expert_learning_rate = 1e-3;
  c.critic_learning_rate = 1e-3;
  c.expert_hidden = {16};
  c.critic_hidden = {16};
  c.context_hidden = {8};
  c.alpha = 1e-3;
  c.beta = 0.5;
  c.epsilon_cov = 0.005;
  c.eval_every = 0;
  c.seed = seed;
  return c;
}

moeps::ContextSampler ToySampler() {
  return [](int n, Rng& rng) {
    Eigen::MatrixXd c(n, 2);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < 2; ++j) c(i, j) = 2.0 * rng.Uniform() - 1.0;
    return c;
  };
}

moeps::EpisodeEvaluator ToyEvaluator() {
  return [](const Eigen::MatrixXd& c, const Eigen::MatrixXd& th, moeps::EpisodeResults* out) {
    out->reward.resize(c.rows());
    out->success.resize(c.rows());
    for (Eigen::Index i = 0; i < c.rows(); ++i) {
      const Eigen::RowVector2d a = c.row(i) + Eigen::RowVector2d(1, 0), b = c.row(i) - Eigen::RowVector2d(1, 0);
      const double dist = std::min((th.row(i) - a).squaredNorm(), (th.row(i) - b).squaredNorm());
      out->reward(i) = -dist;
      out->success(i) = dist < 0.09 ? 1 : 0;
    }
  };
}

moeps::DiskillTrainer ToyTrainer(std::uint64_t seed) {
  return moeps::DiskillTrainer(ToyConfig(seed), 2, 2, ToySampler(), ToyEvaluator());
}

}  // namespace

BOOST_AUTO_TEST_CASE(a_short_diskill_run_improves_the_toy_task_and_a_seed_fixes_it) {
  moeps::DiskillTrainer t = ToyTrainer(1);
  double before = 0, after = 0, s_before = 0, s_after = 0;
  t.Evaluate(200, &before, &s_before);
  double first = 0, last = 0;
  long fallbacks = 0, rejected = 0;
  while (!t.Done()) {
    const auto s = t.Step();
    if (s.iteration <= 5) first += s.mean_reward / 5;
    if (s.iteration > 145) last += s.mean_reward / 5;
    fallbacks += s.projection_fallbacks;
    rejected += s.rejected_steps;
  }
  t.Evaluate(200, &after, &s_after);
  BOOST_TEST_MESSAGE("toy: training reward " << first << " -> " << last << ", test reward " << before << " -> " << after
                                             << ", success " << s_before << " -> " << s_after);
  // How far apart the two experts' means end (2 in x if they sit at the two optima of every context; reported,
  // not asserted: at this toy budget the context distributions may also split the contexts between them).
  {
    moeps::DeepMixture model = t.model();
    Rng r(3);
    Eigen::MatrixXd grid(50, 2);
    for (int i = 0; i < 50; ++i) grid.row(i) << 2 * r.Uniform() - 1, 2 * r.Uniform() - 1;
    const double gap = (model.expert(0).Means(grid) - model.expert(1).Means(grid)).col(0).cwiseAbs().mean();
    BOOST_TEST_MESSAGE("toy: mean |mu_0 - mu_1| in x = " << gap);
  }
  BOOST_TEST(last > first + 0.3);
  BOOST_TEST(after > before + 0.3);
  BOOST_TEST(fallbacks == 0);
  BOOST_TEST(rejected == 0);
  BOOST_TEST(t.env_samples() == 150 * 2 * 24);
  // The same seed gives the same model; another seed another one.
  moeps::DiskillTrainer a = ToyTrainer(7), b = ToyTrainer(7), c = ToyTrainer(8);
  for (int i = 0; i < 3; ++i) {
    a.Step();
    b.Step();
    c.Step();
  }
  BOOST_TEST((a.model() == b.model()));
  BOOST_TEST(!(a.model() == c.model()));
  // The learning's thread count does not change a double.
  moeps::DiskillConfig cc = ToyConfig(7);
  cc.env_contexts = 2500;  // three chunks of B
  moeps::DiskillTrainer one(cc, 2, 2, ToySampler(), ToyEvaluator()), two(cc, 2, 2, ToySampler(), ToyEvaluator());
  two.set_threads(2);
  BOOST_TEST(two.threads() == 2);
  for (int i = 0; i < 3; ++i) {
    one.Step();
    two.Step();
  }
  BOOST_TEST(one.SerializeCheckpoint() == two.SerializeCheckpoint());
  BOOST_CHECK_THROW(two.set_threads(0), std::invalid_argument);
}

BOOST_AUTO_TEST_CASE(diskill_config_errors_are_named) {
  moeps::DiskillConfig c = ToyConfig(0);
  c.samples_per_expert = 1;
  std::string why;
  BOOST_TEST(!c.IsValid(&why));
  BOOST_TEST(why.find("samples_per_expert") != std::string::npos);
  c = ToyConfig(0);
  c.context_hidden = {8, 0};
  BOOST_TEST(!c.IsValid(&why));
  BOOST_TEST(why.find("context_hidden[1]") != std::string::npos);
  auto sampler = [](int n, Rng&) { return Eigen::MatrixXd::Zero(n, 3); };  // wrong width
  auto evaluator = [](const Eigen::MatrixXd& c2, const Eigen::MatrixXd&, moeps::EpisodeResults* out) {
    out->reward = Eigen::VectorXd::Zero(c2.rows());
  };
  moeps::DiskillTrainer t(ToyConfig(0), 2, 2, sampler, evaluator);
  BOOST_CHECK_EXCEPTION(t.Step(), std::invalid_argument, MessageHas({"sampled contexts"}));
}

BOOST_AUTO_TEST_CASE(a_resumed_diskill_run_equals_an_uninterrupted_one) {
  char tmpl[] = "/tmp/moeps_test_diskill_XXXXXX";
  const char* made = ::mkdtemp(tmpl);
  BOOST_REQUIRE(made != nullptr);
  const std::string dir = made;
  const std::string path = dir + "/checkpoint.txt";
  moeps::DiskillTrainer whole = ToyTrainer(5);
  for (int i = 0; i < 6; ++i) whole.Step();
  moeps::DiskillTrainer first = ToyTrainer(5);
  for (int i = 0; i < 3; ++i) first.Step();
  first.SaveCheckpoint(path);
  const moeps::ContextSampler sampler = ToySampler();
  const moeps::EpisodeEvaluator evaluator = ToyEvaluator();
  moeps::DiskillTrainer resumed = moeps::DiskillTrainer::LoadCheckpoint(path, ToyConfig(5), 2, 2, sampler, evaluator);
  BOOST_TEST(resumed.iteration() == 3);
  BOOST_TEST(resumed.SerializeCheckpoint() == first.SerializeCheckpoint());
  for (int i = 0; i < 3; ++i) resumed.Step();
  BOOST_TEST((resumed.model() == whole.model()));
  BOOST_TEST(resumed.SerializeCheckpoint() == whole.SerializeCheckpoint());
  // Another config is refused by key; a damaged file before anything is parsed.
  moeps::DiskillConfig other = ToyConfig(5);
  other.beta = 0.75;
  BOOST_CHECK_EXCEPTION(moeps::DiskillTrainer::LoadCheckpoint(path, other, 2, 2, sampler, evaluator),
                        std::invalid_argument, MessageHas({"config beta = 0.5", "0.75"}));
  BOOST_CHECK_EXCEPTION(moeps::DiskillTrainer::LoadCheckpoint(path, ToyConfig(5), 3, 2, sampler, evaluator),
                        std::invalid_argument, MessageHas({"dimensions"}));
  std::string text = moeps::ReadTextFile(path);
  const std::size_t at = text.find("iteration 3");
  text[at + 10] = '4';
  moeps::WriteTextAtomically(path, text);
  BOOST_CHECK_EXCEPTION(moeps::DiskillTrainer::LoadCheckpoint(path, ToyConfig(5), 2, 2, sampler, evaluator),
                        std::invalid_argument, MessageHas({"checksum mismatch"}));
  std::filesystem::remove_all(dir);
}

BOOST_AUTO_TEST_CASE(bbrl_is_one_expert_without_curriculum_and_improves_the_toy_task) {
  moeps::DiskillConfig c = ToyConfig(2);
  c.curriculum = false;
  std::string why;
  BOOST_TEST(!c.IsValid(&why));  // two experts without a curriculum
  BOOST_TEST(why.find("components") != std::string::npos);
  c.components = 1;
  c.samples_per_expert = 48;
  c.alpha = 0.0;
  c.iterations = 60;
  BOOST_TEST(c.IsValid(&why));
  // The sampler is asked for exactly the expert's contexts: no batch B is drawn.
  long asked = 0;
  const moeps::ContextSampler base = ToySampler();
  const moeps::ContextSampler counting = [&asked, base](int n, Rng& rng) {
    asked += n;
    return base(n, rng);
  };
  moeps::DiskillTrainer t(c, 2, 2, counting, ToyEvaluator());
  double first = 0, last = 0;
  while (!t.Done()) {
    const auto s = t.Step();
    BOOST_TEST(s.contexts.empty());  // no context update
    if (s.iteration <= 5) first += s.mean_reward / 5;
    if (s.iteration > 55) last += s.mean_reward / 5;
  }
  BOOST_TEST(asked == 60 * 48);
  BOOST_TEST_MESSAGE("toy BBRL: training reward " << first << " -> " << last);
  BOOST_TEST(last > first + 0.3);
}

BOOST_AUTO_TEST_CASE(config_text_presets_and_the_checkpoints_config) {
  // Serialize -> ApplyText is the identity, every key included.
  moeps::DiskillConfig c = ToyConfig(9);
  c.task = "toy";
  c.expert_hidden = {7, 5};
  c.covariance = moeps::ExpertCovariance::kDiagonal;
  c.normaliser = moeps::ContextNormaliser::kGiven;
  moeps::DiskillConfig back;
  back.ApplyText(c.ConfigText(), "config.txt");
  BOOST_TEST(back.Serialize() == c.Serialize());
  // Errors name the source, the line, the key and the value.
  moeps::DiskillConfig d;
  BOOST_CHECK_EXCEPTION(d.ApplyText("alpha = 1\nalpha = 2\n", "f.txt"), std::invalid_argument,
                        MessageHas({"f.txt: line 2", "set twice"}));
  BOOST_CHECK_EXCEPTION(d.ApplyText("components = 4294967297\n", "f.txt"), std::invalid_argument,
                        MessageHas({"f.txt: line 1", "components", "4294967297"}));
  BOOST_CHECK_EXCEPTION(d.ApplyText("expert_hidden = 32,,32\n", "f.txt"), std::invalid_argument,
                        MessageHas({"expert_hidden"}));
  BOOST_CHECK_EXCEPTION(d.ApplyText("alpha = 1\npreset = bbrl\n", "f.txt"), std::invalid_argument,
                        MessageHas({"preset must come before"}));
  BOOST_CHECK_EXCEPTION(d.Set("alpah", "1"), std::invalid_argument, MessageHas({"alpah", "known:", "alpha"}));
  BOOST_CHECK_EXCEPTION(d.Set("curriculum", "yes"), std::invalid_argument, MessageHas({"true or false"}));
  // The presets: the paper's reacher settings.
  const moeps::DiskillConfig r = moeps::DiskillConfig::Preset("reacher5-diskill");
  BOOST_TEST(r.components == 10);
  BOOST_TEST(r.beta == 16.0);
  BOOST_TEST(r.epsilon_cov == 0.001);
  BOOST_TEST(r.iterations == 4500);
  const moeps::DiskillConfig b = moeps::DiskillConfig::Preset("reacher5-diskill-bbrl");
  BOOST_TEST(!b.curriculum);
  BOOST_TEST(b.components == 1);
  BOOST_TEST(b.samples_per_expert == 240);
  BOOST_TEST(b.epsilon_cov == 0.005);
  BOOST_TEST(b.trust_region_coefficient == 25.0);
  BOOST_TEST((b.expert_hidden == std::vector<int>{64, 64}));
  BOOST_TEST(moeps::DiskillConfig::PresetFor("reacher5-diskill", true) == "reacher5-diskill-bbrl");
  BOOST_TEST(moeps::DiskillConfig::PresetFor("planar-reacher", false) == "diskill");
  BOOST_CHECK_EXCEPTION(moeps::DiskillConfig::Preset("nope"), std::invalid_argument, MessageHas({"nope", "bbrl"}));
  // A checkpoint's config is read back (after its checksum).
  char tmpl[] = "/tmp/moeps_test_diskill_XXXXXX";
  const char* made = ::mkdtemp(tmpl);
  BOOST_REQUIRE(made != nullptr);
  const std::string path = std::string(made) + "/checkpoint.txt";
  moeps::DiskillConfig tc = ToyConfig(4);
  tc.task = "toy";
  moeps::DiskillTrainer t(tc, 2, 2, ToySampler(), ToyEvaluator());
  t.SaveCheckpoint(path);
  BOOST_TEST(moeps::DiskillTrainer::IsCheckpointFile(path));
  BOOST_TEST(moeps::DiskillTrainer::CheckpointConfig(path).Serialize() == tc.Serialize());
  std::filesystem::remove_all(made);
}

BOOST_AUTO_TEST_CASE(interquartile_mean_and_its_stratified_bootstrap) {
  BOOST_TEST(moeps::InterquartileMean({3.0}) == 3.0);
  BOOST_TEST(moeps::InterquartileMean({1, 2, 3}) == 2.0);                    // n < 4: nothing cut
  BOOST_TEST(moeps::InterquartileMean({100, 1, 2, -50}) == 1.5);             // one cut from each end
  BOOST_TEST(moeps::InterquartileMean({0, 1, 2, 3, 4, 5, 6, 1000}) == 3.5);  // two from each end
  // Identical runs: a zero-width interval at their value.
  const moeps::IqmInterval z = moeps::StratifiedBootstrapIqm({{2, 2, 2, 2}}, 500, 1);
  BOOST_TEST(z.iqm == 2.0);
  BOOST_TEST(z.lo == 2.0);
  BOOST_TEST(z.hi == 2.0);
  // Normal scores: the interval holds the IQM, is deterministic for a seed, and shrinks with more runs.
  Rng rng(3);
  std::vector<double> few, many;
  for (int i = 0; i < 8; ++i) few.push_back(rng.Normal());
  for (int i = 0; i < 128; ++i) many.push_back(rng.Normal());
  const moeps::IqmInterval a = moeps::StratifiedBootstrapIqm({few}, 4000, 7),
                           a2 = moeps::StratifiedBootstrapIqm({few}, 4000, 7);
  const moeps::IqmInterval m = moeps::StratifiedBootstrapIqm({many}, 4000, 7);
  BOOST_TEST(a.lo <= a.iqm);
  BOOST_TEST(a.iqm <= a.hi);
  BOOST_TEST(a.lo == a2.lo);
  BOOST_TEST(a.hi == a2.hi);
  BOOST_TEST(m.hi - m.lo < 0.6 * (a.hi - a.lo));
  BOOST_TEST(std::abs(m.iqm) < 0.3);
  // Stratified: a task whose runs all agree adds no spread; the other task's runs are resampled among themselves.
  const moeps::IqmInterval s = moeps::StratifiedBootstrapIqm({{5, 5, 5, 5}, few}, 4000, 7);
  BOOST_TEST(s.hi - s.lo > 0.0);
  BOOST_CHECK_THROW(moeps::StratifiedBootstrapIqm({{}}, 10, 1), std::invalid_argument);
}
