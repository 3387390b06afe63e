// Di-SkilL's mixture of deep experts (models/deep_mixture.h): the Cholesky parameterisation and its gradient,
// densities, sampling, gating and responsibilities that sum to one, the batch and the given normaliser (equal
// on the whole support, different on a part of it), inference, and the file format (round trip, malformed
// blocks rejected by name).
#define BOOST_TEST_MODULE deep_mixture
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "moeps/models/deep_mixture.h"
#include "moeps/models/linalg.h"
#include "moeps/models/random.h"
#include "test_util.h"

using moeps::ContextNormaliser;
using moeps::DeepExpert;
using moeps::DeepMixture;
using moeps::DeepMixtureOptions;
using moeps::ExpertCovariance;
using moeps::Rng;
using moeps_test::MessageHas;

namespace {

DeepMixtureOptions SmallOptions(ExpertCovariance c = ExpertCovariance::kFull) {
  DeepMixtureOptions o;
  o.components = 3;
  o.context_dim = 2;
  o.parameter_dim = 4;
  o.expert_hidden = {8};
  o.context_hidden = {6, 5};
  o.covariance = c;
  return o;
}

// A model with visible structure: larger output gains so that means and energies differ between components.
DeepMixture RandomModel(ExpertCovariance c, unsigned seed) {
  DeepMixtureOptions o = SmallOptions(c);
  o.expert_output_gain = 1.0;
  o.context_output_gain = 2.0;
  o.cholesky_noise = 0.3;
  DeepMixture m(o);
  Rng rng(seed);
  m.Initialize(rng);
  return m;
}

std::string ReplaceLine(const std::string& text, int line, const std::string& with) {
  std::vector<std::string> lines;
  std::string cur;
  for (char ch : text) {
    if (ch == '\n') {
      lines.push_back(cur);
      cur.clear();
    } else {
      cur += ch;
    }
  }
  lines.at(static_cast<std::size_t>(line) - 1) = with;
  std::string out;
  for (const auto& l : lines) out += l + "\n";
  return out;
}

int LineOf(const std::string& text, const std::string& starts, int nth = 1) {
  int line = 0, seen = 0;
  std::size_t pos = 0;
  while (pos < text.size()) {
    ++line;
    const std::size_t end = text.find('\n', pos);
    if (text.compare(pos, starts.size(), starts) == 0 && ++seen == nth) return line;
    pos = end == std::string::npos ? text.size() : end + 1;
  }
  return -1;
}

}  // namespace

BOOST_AUTO_TEST_CASE(softplus_and_its_inverse) {
  for (double y : {1e-12, 1e-5, 0.3, 1.0, 7.0, 40.0, 700.0})
    BOOST_TEST(std::abs(moeps::Softplus(moeps::InverseSoftplus(y)) - y) <= 1e-14 * y);  // exp's conditioning at -log y
  BOOST_TEST(moeps::Softplus(1000.0) == 1000.0);
  BOOST_TEST(moeps::Softplus(-1000.0) >= 0.0);
  BOOST_CHECK_THROW(moeps::InverseSoftplus(0.0), std::invalid_argument);
}

BOOST_AUTO_TEST_CASE(cholesky_parameters_start_at_init_std_and_their_gradient_matches_differences) {
  for (ExpertCovariance c : {ExpertCovariance::kFull, ExpertCovariance::kDiagonal}) {
    DeepExpert e(2, 4, {5}, c, 0.7, 1e-5);
    BOOST_TEST(moeps_test::RelativeError(e.Cholesky(), 0.7 * Eigen::MatrixXd::Identity(4, 4)) <= 1e-15);
    Rng rng(3);
    e.SetCholeskyParameters(0.5 * rng.StandardNormal(static_cast<int>(DeepExpert::NumCholeskyParameters(4, c)), 1));
    const Eigen::MatrixXd w = rng.StandardNormal(4, 4);
    const Eigen::VectorXd g = e.CholeskyParameterGradient(w);
    const Eigen::VectorXd z = e.cholesky_parameters();
    for (Eigen::Index k = 0; k < z.size(); ++k) {
      Eigen::VectorXd zp = z, zm = z;
      zp(k) += 1e-6;
      zm(k) -= 1e-6;
      e.SetCholeskyParameters(zp);
      const double lp = (w.array() * e.Cholesky().array()).sum();
      e.SetCholeskyParameters(zm);
      const double lm = (w.array() * e.Cholesky().array()).sum();
      BOOST_TEST(std::abs((lp - lm) / 2e-6 - g(k)) <= 1e-8);
    }
    // SetCholesky writes a factor back: Cholesky() returns it.
    e.SetCholeskyParameters(z);
    const Eigen::MatrixXd l = e.Cholesky();
    DeepExpert f(2, 4, {5}, c, 0.7, 1e-5);
    f.SetCholesky(l);
    BOOST_TEST(moeps_test::RelativeError(f.Cholesky(), l) <= 1e-14);
    Eigen::MatrixXd upper = l;
    upper(0, 3) = 0.1;
    BOOST_CHECK_EXCEPTION(f.SetCholesky(upper), std::invalid_argument,
                          MessageHas({"cholesky(0,3)", "lower triangular"}));
    Eigen::MatrixXd neg = l;
    neg(2, 2) = -0.1;
    BOOST_CHECK_EXCEPTION(f.SetCholesky(neg), std::invalid_argument, MessageHas({"cholesky(2,2)", "> 0"}));
  }
  DeepExpert diag(2, 3, {4}, ExpertCovariance::kDiagonal, 1.0, 1e-5);
  Eigen::MatrixXd full = Eigen::MatrixXd::Identity(3, 3);
  full(2, 0) = 0.2;
  BOOST_CHECK_EXCEPTION(diag.SetCholesky(full), std::invalid_argument, MessageHas({"cholesky(2,0)", "diagonal"}));
}

BOOST_AUTO_TEST_CASE(densities_sampling_and_entropy_are_the_gaussian_ones) {
  DeepMixture m = RandomModel(ExpertCovariance::kFull, 5);
  DeepExpert& e = m.expert(1);
  Rng rng(6);
  const Eigen::MatrixXd c = rng.StandardNormal(7, 2), th = rng.StandardNormal(7, 4);
  const Eigen::MatrixXd mu = e.Means(c);
  const Eigen::MatrixXd l = e.Cholesky(), s = l * l.transpose();
  const Eigen::VectorXd ld = e.LogDensity(c, th);
  for (int n = 0; n < 7; ++n) {
    const Eigen::VectorXd d = (th.row(n) - mu.row(n)).transpose();
    const double direct = -0.5 * d.dot(s.inverse() * d) - 0.5 * std::log((2 * M_PI * s).determinant());
    BOOST_TEST(std::abs(ld(n) - direct) <= 1e-12 * std::abs(direct));
  }
  BOOST_TEST(std::abs(e.Entropy() - 0.5 * std::log((2 * M_PI * std::exp(1.0) * s).determinant())) <= 1e-12);
  // 40,000 draws at one context: mean and covariance within a few standard errors.
  const Eigen::MatrixXd one = Eigen::MatrixXd::Constant(40000, 2, 0.3);
  const Eigen::MatrixXd draws = e.Sample(one, rng);
  const Eigen::RowVectorXd mean = draws.colwise().mean();
  const Eigen::MatrixXd centred = draws.rowwise() - mean;
  const Eigen::MatrixXd cov = centred.transpose() * centred / 39999.0;
  const Eigen::RowVectorXd mu0 = e.Means(one.topRows(1)).row(0);
  for (int i = 0; i < 4; ++i) BOOST_TEST(std::abs(mean(i) - mu0(i)) <= 5.0 * std::sqrt(s(i, i) / 40000.0));
  BOOST_TEST((cov - s).cwiseAbs().maxCoeff() <= 0.05 * s.diagonal().maxCoeff());
}

BOOST_AUTO_TEST_CASE(gating_and_responsibilities_sum_to_one) {
  for (ExpertCovariance c : {ExpertCovariance::kFull, ExpertCovariance::kDiagonal}) {
    DeepMixture m = RandomModel(c, 7);
    Rng rng(8);
    const Eigen::MatrixXd ctx = rng.StandardNormal(30, 2), th = rng.StandardNormal(30, 4);
    const Eigen::VectorXd z = m.LogNormalisers(rng.StandardNormal(500, 2));
    for (ContextNormaliser n : {ContextNormaliser::kBatch, ContextNormaliser::kGiven}) {
      const Eigen::MatrixXd g = m.LogGating(ctx, n, z), r = m.LogResponsibilities(ctx, th, n, z);
      BOOST_TEST((g.array().exp().rowwise().sum() - 1.0).abs().maxCoeff() <= 1e-14);
      BOOST_TEST((r.array().exp().rowwise().sum() - 1.0).abs().maxCoeff() <= 1e-14);
    }
    // The batch-normalised context densities are distributions over the batch.
    const Eigen::MatrixXd lc = m.LogContextDensities(ctx);
    BOOST_TEST((lc.array().exp().colwise().sum() - 1.0).abs().maxCoeff() <= 1e-14);
  }
}

// The reference's normaliser (over each batch) against one normaliser per iteration (over a large batch): on
// the whole support they are the same model; on a part of it, the batch version's gating changes with the
// batch, and a single context is always gated uniformly.
BOOST_AUTO_TEST_CASE(batch_and_given_normalisers_agree_on_the_whole_support_only) {
  DeepMixture m = RandomModel(ExpertCovariance::kFull, 9);
  Rng rng(10);
  const Eigen::MatrixXd support = rng.StandardNormal(200, 2);
  const Eigen::VectorXd z = m.LogNormalisers(support);
  const Eigen::MatrixXd batch = m.LogGating(support), given = m.LogGating(support, ContextNormaliser::kGiven, z);
  BOOST_TEST((batch - given).cwiseAbs().maxCoeff() <= 1e-12);
  // A part of the support: the batch gating of the same 10 contexts differs from the given one.
  const Eigen::MatrixXd part = support.topRows(10);
  const Eigen::MatrixXd pb = m.LogGating(part), pg = m.LogGating(part, ContextNormaliser::kGiven, z);
  BOOST_TEST((pg - given.topRows(10)).cwiseAbs().maxCoeff() <= 1e-12);  // a function of c alone
  BOOST_TEST((pb - pg).cwiseAbs().maxCoeff() > 1e-3);
  BOOST_TEST_MESSAGE("gating of 10 of 200 contexts, batch vs given normaliser: max |p_batch - p_given| = "
                     << (pb.array().exp() - pg.array().exp()).abs().maxCoeff() << "; on the whole support "
                     << (batch.array().exp() - given.array().exp()).abs().maxCoeff());
  const Eigen::MatrixXd single = m.LogGating(part.topRows(1));
  BOOST_TEST((single.array() - std::log(1.0 / 3.0)).abs().maxCoeff() <= 1e-15);
  BOOST_CHECK_EXCEPTION(m.LogGating(part, ContextNormaliser::kGiven, Eigen::VectorXd::Zero(2)), std::invalid_argument,
                        MessageHas({"log_normalisers.size()", "2"}));
}

BOOST_AUTO_TEST_CASE(act_follows_the_gating_and_a_seed_fixes_it) {
  DeepMixture m = RandomModel(ExpertCovariance::kFull, 11);
  Rng rng(12);
  const Eigen::MatrixXd one = Eigen::MatrixXd::Constant(1, 2, 0.4);
  const Eigen::VectorXd z = m.LogNormalisers(rng.StandardNormal(300, 2));
  const Eigen::RowVectorXd p = m.LogGating(one, ContextNormaliser::kGiven, z).row(0).array().exp();
  const Eigen::MatrixXd many = one.replicate(20000, 1);
  std::vector<int> comp;
  Rng a(13), b(13);
  const Eigen::MatrixXd t1 = m.Act(many, a, /*use_mean=*/true, &comp, ContextNormaliser::kGiven, z);
  const Eigen::MatrixXd t2 = m.Act(many, b, /*use_mean=*/true, nullptr, ContextNormaliser::kGiven, z);
  BOOST_TEST((t1.array() == t2.array()).all());
  std::vector<double> freq(3, 0.0);
  for (int o : comp) freq[o] += 1.0 / 20000.0;
  for (int o = 0; o < 3; ++o) {
    BOOST_TEST(std::abs(freq[o] - p(o)) <= 5.0 * std::sqrt(p(o) * (1 - p(o)) / 20000.0) + 1e-12);
    const Eigen::RowVectorXd mu = m.expert(o).Means(one).row(0);
    for (int n = 0; n < 200; ++n)
      if (comp[n] == o) BOOST_TEST((t1.row(n).array() == mu.array()).all());
  }
}

BOOST_AUTO_TEST_CASE(initialisation_is_the_reference_one) {
  DeepMixture m(SmallOptions());
  Rng rng(14);
  m.Initialize(rng);
  Rng r2(15);
  const Eigen::MatrixXd c = r2.StandardNormal(50, 2);
  for (int o = 0; o < m.size(); ++o) {
    BOOST_TEST(m.expert(o).Means(c).cwiseAbs().maxCoeff() < 0.1);  // output gain 0.01
    BOOST_TEST((m.expert(o).Cholesky() - Eigen::MatrixXd::Identity(4, 4)).cwiseAbs().maxCoeff() < 0.05);
  }
  // Energies near 0: the gating is nearly uniform.
  BOOST_TEST((m.LogGating(c).array().exp() - 1.0 / 3.0).abs().maxCoeff() < 0.02);
}

BOOST_AUTO_TEST_CASE(files_round_trip_bit_for_bit_and_malformed_blocks_are_named) {
  for (ExpertCovariance c : {ExpertCovariance::kFull, ExpertCovariance::kDiagonal}) {
    const DeepMixture m = RandomModel(c, 16);
    const std::string text = m.Serialize();
    const DeepMixture back = DeepMixture::Parse(text, "m.txt");
    BOOST_TEST((back == m));
    BOOST_TEST(back.Serialize() == text);
    BOOST_TEST(back.options().expert_hidden == std::vector<int>{8});
    BOOST_TEST(back.options().context_hidden == (std::vector<int>{6, 5}));
  }
  const std::string text = RandomModel(ExpertCovariance::kFull, 17).Serialize();
  auto rejects = [&](const std::string& bad, std::initializer_list<std::string> parts) {
    BOOST_CHECK_EXCEPTION(DeepMixture::Parse(bad, "m.txt"), std::invalid_argument, MessageHas(parts));
  };
  rejects("moeps-mixture 1\n", {"m.txt: line 1", "not a moeps deep-mixture file"});
  rejects(ReplaceLine(text, 1, "moeps-deep-mixture 9"), {"version 9"});
  rejects(ReplaceLine(text, LineOf(text, "covariance"), "covariance banana"), {"covariance", "banana"});
  rejects(ReplaceLine(text, LineOf(text, "min_std"), "min_std nan"), {"min_std"});
  // A number of expert 2's mean network.
  const int p2 = LineOf(text, "parameters", 5);  // experts and contexts alternate: the 5th block is expert 2
  rejects(ReplaceLine(text, p2, "parameters 1 2 x"), {"expert 2 mean network", "parameters"});
  // Context 1's network with the wrong output size.
  const int s1 = LineOf(text, "sizes", 4);
  rejects(ReplaceLine(text, s1, "sizes 2 6 5 3"), {"context 1 energy network"});
  rejects(ReplaceLine(text, LineOf(text, "cholesky_parameters", 2), "cholesky_parameters 1 2"),
          {"expert 1: ", "cholesky_parameters", "needs 10 values"});
  {  // cut inside context 2's network block, at a line boundary
    std::size_t pos = 0;
    for (int l = 0; l < LineOf(text, "context 2") + 3; ++l) pos = text.find('\n', pos) + 1;
    rejects(text.substr(0, pos), {"truncated", "context 2 energy network"});
    rejects(text.substr(0, text.rfind("end")), {"truncated", "'end'"});
  }
  rejects(ReplaceLine(text, LineOf(text, "expert 1"), "expert 2"), {"expected 'expert 1'"});
}

BOOST_AUTO_TEST_CASE(bad_options_are_named) {
  DeepMixtureOptions o = SmallOptions();
  o.components = 0;
  BOOST_CHECK_EXCEPTION(DeepMixture{o}, std::invalid_argument, MessageHas({"components", "0"}));
  o = SmallOptions();
  o.expert_hidden = {8, 0};
  BOOST_CHECK_EXCEPTION(DeepMixture{o}, std::invalid_argument, MessageHas({"expert_hidden[1]", "0"}));
  o = SmallOptions();
  o.init_std = 1e-6;
  BOOST_CHECK_EXCEPTION(DeepMixture{o}, std::invalid_argument, MessageHas({"init_std", "min_std"}));
  DeepMixture m(SmallOptions());
  BOOST_CHECK_EXCEPTION(m.Energies(Eigen::MatrixXd::Zero(3, 5)), std::invalid_argument, MessageHas({"contexts"}));
  BOOST_CHECK_EXCEPTION(m.expert(3), std::invalid_argument, MessageHas({"component", "3"}));
}
