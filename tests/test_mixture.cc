// Tests of the SVSL mixture (models/mixture.h): gating and responsibilities against a naive computation,
// log-space robustness, inference and joint sampling, the text format (exact round trip, malformed files),
// Remove and the expected mixture entropy.
#define BOOST_TEST_MODULE mixture
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "moeps/models/categorical.h"
#include "moeps/models/gaussian.h"
#include "moeps/models/linear_gaussian.h"
#include "moeps/models/mixture.h"
#include "moeps/models/random.h"
#include "test_util.h"

namespace tt = boost::test_tools;
using moeps::Categorical;
using moeps::Gaussian;
using moeps::LinearGaussian;
using moeps::Mixture;
using moeps::Rng;
using moeps_test::MessageHas;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
const double kPi = std::acos(-1.0);

// A small K = 3, m = 2, d = 2 mixture with overlapping components, varied covariances and prior (0.2, 0.3, 0.5).
Mixture SmallMixture() {
  Mixture mix(2, 2);
  for (int o = 0; o < 3; ++o) {
    Eigen::VectorXd mu(2);
    mu << 0.5 * o, -0.3 * o + 0.1;
    Eigen::MatrixXd gc(2, 2);
    gc << 1.0 + 0.3 * o, 0.2 * (o - 1), 0.2 * (o - 1), 0.6 + 0.2 * o;
    Eigen::MatrixXd gain(2, 2);
    gain << 0.5 - 0.2 * o, 0.1, -0.3, 0.2 * o;
    Eigen::VectorXd off(2);
    off << 0.4 * o - 0.2, 0.1 * o;
    Eigen::MatrixXd sc(2, 2);
    sc << 0.5 + 0.2 * o, -0.1, -0.1, 0.4 + 0.1 * o;
    mix.Add(LinearGaussian(gain, off, sc), Gaussian(mu, gc));
  }
  Eigen::VectorXd p(3);
  p << 0.2, 0.3, 0.5;
  mix.SetPrior(Categorical::FromProbabilities(p));
  return mix;
}

double NaiveDensity(const Eigen::VectorXd& x, const Eigen::VectorXd& mu, const Eigen::MatrixXd& s) {
  const Eigen::VectorXd d = x - mu;
  const double k = static_cast<double>(x.size());
  return std::exp(-0.5 * d.dot(s.inverse() * d)) / std::sqrt(std::pow(2 * kPi, k) * s.determinant());
}

Eigen::MatrixXd SomeContexts() {
  Eigen::MatrixXd c(5, 2);
  c << 0.0, 0.0,  //
      1.0, -0.5,  //
      -0.7, 0.4,  //
      0.3, 1.1,   //
      2.0, -1.0;
  return c;
}

Eigen::MatrixXd SomeTheta() {
  Eigen::MatrixXd t(5, 2);
  t << 0.1, 0.0,  //
      -0.3, 0.5,  //
      0.8, -0.2,  //
      0.0, 0.9,   //
      1.2, 0.3;
  return t;
}

std::string Replace(std::string s, const std::string& from, const std::string& to) {
  const auto pos = s.find(from);
  BOOST_REQUIRE_MESSAGE(pos != std::string::npos, "test setup: '" + from + "' not in the text");
  return s.replace(pos, from.size(), to);
}

// The first `lines` lines of the text.
std::string FirstLines(const std::string& s, int lines) {
  std::size_t pos = 0;
  for (int i = 0; i < lines; ++i) pos = s.find('\n', pos) + 1;
  return s.substr(0, pos);
}

}  // namespace

BOOST_AUTO_TEST_SUITE(gating)

BOOST_AUTO_TEST_CASE(rows_sum_to_one_and_match_a_naive_computation) {
  const Mixture mix = SmallMixture();
  const Eigen::MatrixXd c = SomeContexts(), th = SomeTheta();
  const Eigen::MatrixXd lg = mix.LogGating(c), lr = mix.LogResponsibilities(c, th);
  const Eigen::VectorXd prior = mix.prior().probabilities();
  for (Eigen::Index i = 0; i < c.rows(); ++i) {
    BOOST_TEST(lg.row(i).array().exp().sum() == 1.0, tt::tolerance(1e-14));
    BOOST_TEST(lr.row(i).array().exp().sum() == 1.0, tt::tolerance(1e-14));
    Eigen::VectorXd joint_c(3), joint_t(3);
    for (int o = 0; o < 3; ++o) {
      joint_c(o) = NaiveDensity(c.row(i).transpose(), mix.context(o).mean(), mix.context(o).covariance()) * prior(o);
      const Eigen::VectorXd mean = mix.expert(o).gain() * c.row(i).transpose() + mix.expert(o).offset();
      joint_t(o) = NaiveDensity(th.row(i).transpose(), mean, mix.expert(o).covariance());
    }
    const Eigen::VectorXd gating = joint_c / joint_c.sum();
    const Eigen::VectorXd resp_joint = joint_t.cwiseProduct(gating);
    const Eigen::VectorXd resp = resp_joint / resp_joint.sum();
    for (int o = 0; o < 3; ++o) {
      BOOST_TEST(std::exp(lg(i, o)) == gating(o), tt::tolerance(1e-12));
      BOOST_TEST(std::exp(lr(i, o)) == resp(o), tt::tolerance(1e-12));
      BOOST_TEST(mix.LogContextDensities(c)(i, o) == std::log(joint_c(o) / prior(o)), tt::tolerance(1e-12));
    }
    BOOST_TEST(std::exp(mix.LogContextMarginal(c)(i)) == joint_c.sum(), tt::tolerance(1e-12));
    BOOST_TEST(std::exp(mix.LogDensity(c, th)(i)) == joint_t.dot(gating), tt::tolerance(1e-12));
  }
  // Gating with another prior (the frozen pi_hat of the prior phase).
  const Categorical other = Categorical::Uniform(3);
  const Eigen::MatrixXd lu = mix.LogGating(c, other);
  const Eigen::MatrixXd dens = mix.LogContextDensities(c);
  for (Eigen::Index i = 0; i < c.rows(); ++i) {
    const Eigen::VectorXd e = dens.row(i).transpose().array().exp();
    for (int o = 0; o < 3; ++o) BOOST_TEST(std::exp(lu(i, o)) == e(o) / e.sum(), tt::tolerance(1e-12));
  }
}

BOOST_AUTO_TEST_CASE(far_away_contexts_stay_finite) {
  const Mixture mix = SmallMixture();
  Eigen::MatrixXd c(4, 2), th(4, 2);
  c << 1e3, -1e3,  //
      -5e4, 2e4,   //
      1e6, 1e6,    //
      400.0, 0.0;
  th << 0.0, 0.0,  //
      1e4, -1e4,   //
      -1e5, 3.0,   //
      50.0, 50.0;
  // The densities underflow in linear space ...
  BOOST_TEST(std::exp(mix.LogContextDensities(c).maxCoeff()) == 0.0);
  // ... but log gating and responsibilities are finite and normalised.
  const Eigen::MatrixXd lg = mix.LogGating(c), lr = mix.LogResponsibilities(c, th);
  BOOST_TEST(lg.allFinite());
  BOOST_TEST(lr.allFinite());
  BOOST_TEST(mix.LogDensity(c, th).allFinite());
  BOOST_TEST(mix.LogContextMarginal(c).allFinite());
  for (Eigen::Index i = 0; i < c.rows(); ++i) {
    BOOST_TEST(lg.row(i).array().exp().sum() == 1.0, tt::tolerance(1e-12));
    BOOST_TEST(lr.row(i).array().exp().sum() == 1.0, tt::tolerance(1e-12));
    BOOST_TEST(lg.row(i).maxCoeff() <= 0.0);
  }
  // Acting there still works.
  Rng rng(3);
  const Eigen::MatrixXd a = mix.Act(c, rng, false);
  BOOST_TEST(a.allFinite());
}

BOOST_AUTO_TEST_CASE(minus_infinity_prior_entries_give_zero_gating) {
  Mixture mix = SmallMixture();
  Eigen::VectorXd lp(3);
  lp << std::log(0.25), -kInf, std::log(0.75);
  mix.SetPrior(Categorical::FromLogits(lp));
  const Eigen::MatrixXd lg = mix.LogGating(SomeContexts());
  for (Eigen::Index i = 0; i < lg.rows(); ++i) {
    BOOST_TEST(lg(i, 1) == -kInf);
    BOOST_TEST(std::isfinite(lg(i, 0)));
    BOOST_TEST(lg.row(i).array().exp().sum() == 1.0, tt::tolerance(1e-14));
  }
  Rng rng(5);
  std::vector<int> comp;
  mix.Act(Eigen::MatrixXd::Zero(500, 2), rng, true, &comp);
  for (int o : comp) BOOST_TEST(o != 1);
}

BOOST_AUTO_TEST_SUITE_END()

BOOST_AUTO_TEST_SUITE(sampling)

BOOST_AUTO_TEST_CASE(act_with_use_mean_returns_the_expert_means) {
  const Mixture mix = SmallMixture();
  Rng rng(11);
  Eigen::MatrixXd c = Eigen::MatrixXd::Zero(300, 2);
  for (int i = 0; i < 300; ++i) c.row(i) << 0.01 * i - 1.5, std::sin(0.1 * i);
  std::vector<int> comp;
  const Eigen::MatrixXd th = mix.Act(c, rng, /*use_mean=*/true, &comp);
  BOOST_REQUIRE(comp.size() == 300u);
  std::vector<int> seen(3, 0);
  for (int i = 0; i < 300; ++i) {
    const int o = comp[i];
    BOOST_REQUIRE(o >= 0 && o < 3);
    ++seen[o];
    const Eigen::MatrixXd mean = mix.expert(o).Mean(c.row(i));
    BOOST_TEST((th.row(i) - mean.row(0)).cwiseAbs().maxCoeff() <= 1e-14);
  }
  for (int o = 0; o < 3; ++o) BOOST_TEST(seen[o] > 0);  // the gating is not degenerate here
  // Without use_mean the draws differ from the means.
  Rng rng2(11);
  const Eigen::MatrixXd noisy = mix.Act(c, rng2, false);
  BOOST_TEST((noisy - th).cwiseAbs().maxCoeff() > 0.1);
}

BOOST_AUTO_TEST_CASE(joint_sample_proportions_follow_the_prior) {
  Mixture mix = SmallMixture();
  Eigen::VectorXd p(3);
  p << 0.15, 0.25, 0.6;
  mix.SetPrior(Categorical::FromProbabilities(p));
  const int n = 30000;
  Rng rng(2024);
  std::vector<int> comp;
  Eigen::MatrixXd c, th;
  mix.SampleJoint(n, rng, &comp, &c, &th);
  BOOST_REQUIRE(c.rows() == n);
  BOOST_REQUIRE(th.rows() == n);
  Eigen::VectorXd count = Eigen::VectorXd::Zero(3);
  for (int o : comp) count(o) += 1;
  double chi2 = 0;
  for (int o = 0; o < 3; ++o) chi2 += std::pow(count(o) - n * p(o), 2) / (n * p(o));
  BOOST_TEST_MESSAGE("chi^2 (2 dof) = " << chi2 << ", counts " << count.transpose());
  BOOST_TEST(chi2 < 13.8);  // the 0.999 quantile of chi^2 with 2 degrees of freedom
  // The contexts of component o follow pi(c|o): their mean is within 5 standard errors.
  for (int o = 0; o < 3; ++o) {
    Eigen::Vector2d sum = Eigen::Vector2d::Zero();
    for (int i = 0; i < n; ++i)
      if (comp[i] == o) sum += c.row(i).transpose();
    const Eigen::Vector2d mean = sum / count(o);
    const Eigen::Vector2d se = (mix.context(o).covariance().diagonal() / count(o)).cwiseSqrt();
    BOOST_TEST(((mean - mix.context(o).mean()).cwiseQuotient(se)).cwiseAbs().maxCoeff() < 5.0);
  }
}

BOOST_AUTO_TEST_CASE(single_component_mixture_entropy_is_the_expert_entropy) {
  Mixture mix(2, 3);
  Eigen::MatrixXd gain(3, 2);
  gain << 0.5, -0.2, 0.1, 0.3, -0.4, 0.0;
  Eigen::MatrixXd cov(3, 3);
  cov << 0.8, 0.1, 0.0, 0.1, 0.5, -0.05, 0.0, -0.05, 0.3;
  mix.Add(LinearGaussian(gain, Eigen::Vector3d(0.1, -0.2, 0.3), cov),
          Gaussian(Eigen::Vector2d::Zero(), Eigen::Matrix2d::Identity()));
  const double h = mix.expert(0).Entropy();
  BOOST_TEST(h == 0.5 * std::log(std::pow(2 * kPi * std::exp(1.0), 3) * cov.determinant()), tt::tolerance(1e-12));
  Rng rng(9);
  const Eigen::MatrixXd contexts = Gaussian(Eigen::Vector2d::Zero(), Eigen::Matrix2d::Identity()).Sample(40, rng);
  const int draws = 250;
  const double est = mix.ExpectedMixtureEntropy(contexts, draws, rng);
  // -log N(theta) has variance d/2 under the Gaussian itself.
  const double se = std::sqrt(3.0 / 2.0 / (40.0 * draws));
  BOOST_TEST_MESSAGE("MC entropy " << est << " vs analytic " << h << " (se " << se << ")");
  BOOST_TEST(std::abs(est - h) <= 4 * se);
}

BOOST_AUTO_TEST_SUITE_END()

BOOST_AUTO_TEST_SUITE(edit)

BOOST_AUTO_TEST_CASE(remove_renormalises_the_prior) {
  Mixture mix = SmallMixture();  // prior 0.2, 0.3, 0.5
  const Gaussian ctx2 = mix.context(2);
  mix.Remove(1);
  BOOST_REQUIRE(mix.size() == 2);
  BOOST_TEST(mix.prior().probabilities()(0) == 0.2 / 0.7, tt::tolerance(1e-14));
  BOOST_TEST(mix.prior().probabilities()(1) == 0.5 / 0.7, tt::tolerance(1e-14));
  BOOST_TEST(mix.context(1).mean() == ctx2.mean());
  // A uniform prior stays uniform.
  Mixture u = SmallMixture();
  u.SetUniformPrior();
  u.Remove(0);
  BOOST_TEST(u.prior().probabilities()(0) == 0.5, tt::tolerance(1e-15));
  BOOST_TEST(u.prior().probabilities()(1) == 0.5, tt::tolerance(1e-15));
  // Removing the only component with mass leaves a uniform prior over the rest.
  Mixture z = SmallMixture();
  Eigen::VectorXd lp(3);
  lp << -kInf, 0.0, -kInf;
  z.SetPrior(Categorical::FromLogits(lp));
  z.Remove(1);
  BOOST_TEST(z.prior().probabilities()(0) == 0.5, tt::tolerance(1e-15));
  // Down to empty and out of range.
  z.Remove(0);
  z.Remove(0);
  BOOST_TEST(z.size() == 0);
  BOOST_CHECK_EXCEPTION(z.Remove(0), std::invalid_argument, (MessageHas{"component", "[0, 0)"}));
  // Add makes the prior uniform.
  Mixture a = SmallMixture();
  a.Add(a.expert(0), a.context(0));
  BOOST_TEST(a.prior().probabilities()(3) == 0.25, tt::tolerance(1e-15));
}

BOOST_AUTO_TEST_SUITE_END()

BOOST_AUTO_TEST_SUITE(text_format)

BOOST_AUTO_TEST_CASE(round_trip_is_exact_including_minus_inf_prior) {
  Mixture mix = SmallMixture();
  // Numbers that need all 17 digits, and a -inf log prior entry.
  LinearGaussian e = mix.expert(0);
  Eigen::MatrixXd gain = e.gain();
  gain(0, 1) = 1.0 / 3.0;
  gain(1, 0) = -std::exp(-40.0);
  mix.SetExpert(0, LinearGaussian::FromCholesky(gain, e.offset() * std::sqrt(2.0), e.cholesky()));
  Eigen::VectorXd lp(3);
  lp << std::log(0.3), -kInf, std::log(0.7);
  mix.SetPrior(Categorical::FromLogits(lp));
  const std::string text = mix.Serialize();
  const Mixture back = Mixture::Parse(text);
  BOOST_TEST((back == mix));
  BOOST_TEST(back.Serialize() == text);
  BOOST_TEST(back.prior().log_probabilities()(1) == -kInf);
  // Save / Load through a file.
  const std::string path = "test_mixture_roundtrip.txt";
  mix.Save(path);
  BOOST_TEST((Mixture::Load(path) == mix));
  std::remove(path.c_str());
  // operator== sees a change in the last bit.
  Mixture changed = mix;
  Eigen::VectorXd off = mix.expert(2).offset();
  off(1) = std::nextafter(off(1), 1e9);
  changed.SetExpert(2, LinearGaussian::FromCholesky(mix.expert(2).gain(), off, mix.expert(2).cholesky()));
  BOOST_TEST(!(changed == mix));
  // An empty mixture round-trips too.
  const Mixture empty(2, 3);
  BOOST_TEST((Mixture::Parse(empty.Serialize()) == empty));
}

BOOST_AUTO_TEST_CASE(malformed_files_name_the_line_and_field) {
  const std::string good = SmallMixture().Serialize();
  // Line numbers of the format: 1 magic, 2 context_dim, 3 parameter_dim, 4 components, 5 log_prior,
  // 6 component 0, 7 context_mean, 8 context_cholesky, 9 expert_gain, 10 expert_offset, 11 expert_cholesky, ...
  auto parse = [](const std::string& t) { return Mixture::Parse(t, "bad.txt"); };
  BOOST_CHECK_EXCEPTION(parse(Replace(good, "moeps-mixture 1", "moeps-mixtur 1")), std::invalid_argument,
                        (MessageHas{"bad.txt", "line 1", "not a moeps mixture file"}));
  BOOST_CHECK_EXCEPTION(parse(Replace(good, "moeps-mixture 1", "moeps-mixture 7")), std::invalid_argument,
                        (MessageHas{"line 1", "version 7"}));
  BOOST_CHECK_EXCEPTION(parse(""), std::invalid_argument, (MessageHas{"bad.txt", "line 1", "truncated"}));
  // Truncated at several points: after the header, inside the prior, after component 0, before 'end'.
  BOOST_CHECK_EXCEPTION(parse(FirstLines(good, 1)), std::invalid_argument,
                        (MessageHas{"line 2", "truncated", "context_dim"}));
  BOOST_CHECK_EXCEPTION(parse(FirstLines(good, 4)), std::invalid_argument,
                        (MessageHas{"line 5", "truncated", "log_prior"}));
  BOOST_CHECK_EXCEPTION(parse(FirstLines(good, 8)), std::invalid_argument,
                        (MessageHas{"line 9", "truncated", "expert_gain"}));
  BOOST_CHECK_EXCEPTION(parse(FirstLines(good, 11)), std::invalid_argument,
                        (MessageHas{"line 12", "truncated", "component"}));
  BOOST_CHECK_EXCEPTION(parse(FirstLines(good, 23)), std::invalid_argument,
                        (MessageHas{"line 24", "truncated", "end"}));
  // A line cut in the middle: too few numbers.
  {
    const std::string cut = FirstLines(good, 8) + "expert_gain 0.5 0.1\n";
    BOOST_CHECK_EXCEPTION(parse(cut), std::invalid_argument,
                          (MessageHas{"line 9", "expert_gain", "needs 4 values, found 2"}));
  }
  // A non-number.
  BOOST_CHECK_EXCEPTION(parse(Replace(good, "context_dim 2", "context_dim two")), std::invalid_argument,
                        (MessageHas{"line 2", "context_dim = 'two': must be an integer in [1, 10000]"}));
  {
    // The first value of expert_offset becomes "1.0x".
    const auto start = good.find("expert_offset ") + 14;
    const auto stop = good.find(' ', start);
    const std::string t = good.substr(0, start) + "1.0x" + good.substr(stop);
    BOOST_CHECK_EXCEPTION(parse(t), std::invalid_argument,
                          (MessageHas{"line 10", "component 0: expert_offset(0) = '1.0x': must be a number"}));
  }
  // A wrong count.
  BOOST_CHECK_EXCEPTION(parse(Replace(good, "components 3", "components 4")), std::invalid_argument,
                        (MessageHas{"line 5", "log_prior", "needs 4 values, found 3"}));
  BOOST_CHECK_EXCEPTION(parse(Replace(good, "components 3", "components 2")), std::invalid_argument,
                        (MessageHas{"log_prior", "needs 2 values, found 3"}));
  // A non-finite context number.
  {
    const auto pos = good.find("context_mean ");
    const std::string t = good.substr(0, pos) + "context_mean nan" + good.substr(good.find(' ', pos + 13));
    BOOST_CHECK_EXCEPTION(parse(t), std::invalid_argument,
                          (MessageHas{"line 7", "component 0: context_mean(0) = 'nan': must be a finite number"}));
  }
  // A Cholesky factor that is not positive definite (zero diagonal).
  {
    const auto pos = good.find("expert_cholesky ");
    const auto end = good.find('\n', pos);
    const std::string t = good.substr(0, pos) + "expert_cholesky 0 0 0 1" + good.substr(end);
    BOOST_CHECK_EXCEPTION(parse(t), std::invalid_argument,
                          (MessageHas{"bad.txt: line 11: component 0: expert_cholesky(0, 0) = 0: must be > 0"}));
  }
  {
    const auto pos = good.find("context_cholesky ");
    const auto end = good.find('\n', pos);
    const std::string t = good.substr(0, pos) + "context_cholesky 1 0 0 0" + good.substr(end);
    BOOST_CHECK_EXCEPTION(parse(t), std::invalid_argument,
                          (MessageHas{"bad.txt: line 8: component 0: context_cholesky(1, 1) = 0: must be > 0"}));
  }
  // Components out of order, a prior that does not sum to one, trailing junk instead of 'end'.
  BOOST_CHECK_EXCEPTION(parse(Replace(good, "component 1", "component 2")), std::invalid_argument,
                        (MessageHas{"line 12", "component"}));
  BOOST_CHECK_EXCEPTION(parse(Replace(good, "log_prior -", "log_prior 0")), std::invalid_argument,
                        (MessageHas{"log_prior", "sum to one"}));
  BOOST_CHECK_EXCEPTION(parse(Replace(good, "end\n", "fin\n")), std::invalid_argument,
                        (MessageHas{"line 24", "expected 'end'"}));
  BOOST_CHECK_EXCEPTION(Mixture::Load("/nonexistent/dir/model.txt"), std::invalid_argument,
                        (MessageHas{"/nonexistent/dir/model.txt: No such file or directory"}));
  // A directory is not read as an empty (truncated) model.
  BOOST_CHECK_EXCEPTION(Mixture::Load("."), std::invalid_argument, (MessageHas{".: is a directory"}));
}

// Replaces the whole line that starts with key (the first such line) by key + " " + values.
std::string ReplaceLine(const std::string& text, const std::string& key, const std::string& values) {
  const auto pos = text.find(key + " ");
  const auto end = text.find('\n', pos);
  return text.substr(0, pos) + key + " " + values + text.substr(end);
}

BOOST_AUTO_TEST_CASE(cholesky_factors_must_be_lower_triangular) {
  const std::string good = SmallMixture().Serialize();
  auto parse = [](const std::string& t) { return Mixture::Parse(t, "bad.txt"); };
  // Until now a non-zero entry above the diagonal was dropped: the file loaded as another distribution.
  BOOST_CHECK_EXCEPTION(
      parse(ReplaceLine(good, "context_cholesky", "1 0.5 0 1")), std::invalid_argument,
      (MessageHas{"bad.txt: line 8: component 0: context_cholesky(0, 1) = 0.5: must be 0", "lower triangular"}));
  BOOST_CHECK_EXCEPTION(parse(ReplaceLine(good, "expert_cholesky", "1 -1e-300 0 1")), std::invalid_argument,
                        (MessageHas{"line 11: component 0: expert_cholesky(0, 1) = -1e-300: must be 0"}));
  BOOST_CHECK_EXCEPTION(parse(ReplaceLine(good, "expert_cholesky", "-1 0 0 1")), std::invalid_argument,
                        (MessageHas{"line 11: component 0: expert_cholesky(0, 0) = -1: must be > 0"}));
  BOOST_CHECK_EXCEPTION(parse(ReplaceLine(good, "expert_cholesky", "1 0 inf 1")), std::invalid_argument,
                        (MessageHas{"line 11: component 0: expert_cholesky(1, 0) = 'inf': must be a finite number"}));
  BOOST_CHECK_EXCEPTION(parse(ReplaceLine(good, "expert_cholesky", "1 0 0 1 0")), std::invalid_argument,
                        (MessageHas{"line 11: component 0: 'expert_cholesky' needs 4 values, found 5"}));
  // A negative zero above the diagonal is a zero.
  BOOST_CHECK_NO_THROW(parse(ReplaceLine(good, "expert_cholesky", "1 -0 0 1")));
}

BOOST_AUTO_TEST_CASE(numbers_in_model_files) {
  const std::string good = SmallMixture().Serialize();
  auto parse = [](const std::string& t) { return Mixture::Parse(t, "bad.txt"); };
  // Integers do not wrap: 2^32 + 2 is not 2.
  BOOST_CHECK_EXCEPTION(parse(Replace(good, "context_dim 2", "context_dim 4294967298")), std::invalid_argument,
                        (MessageHas{"line 2: context_dim = '4294967298': must be an integer in [1, 10000]"}));
  BOOST_CHECK_EXCEPTION(parse(Replace(good, "components 3", "components 3.0")), std::invalid_argument,
                        (MessageHas{"line 4: components = '3.0'"}));
  BOOST_CHECK_EXCEPTION(parse(Replace(good, "components 3", "components 0x3")), std::invalid_argument,
                        (MessageHas{"line 4: components = '0x3'"}));
  // Out of double range, and a 10 MB token quoted only in part.
  BOOST_CHECK_EXCEPTION(parse(ReplaceLine(good, "expert_offset", "1e999 0")), std::invalid_argument,
                        (MessageHas{"line 10: component 0: expert_offset(0) = '1e999': is outside the range"}));
  try {
    // NOLINTNEXTLINE(bugprone-string-constructor): a 10 MB token on purpose
    parse(ReplaceLine(good, "expert_offset", std::string(10000000, '9') + "x 0"));
    BOOST_FAIL("no exception");
  } catch (const std::invalid_argument& e) {
    BOOST_TEST(std::string(e.what()).size() < 300u);
    BOOST_TEST(std::string(e.what()).find("... (10000001 characters)': must be a number") != std::string::npos);
  }
  // Subnormal numbers, -0 and the extremes are written and read back exactly (a subnormal was refused).
  Mixture mix = SmallMixture();
  Eigen::MatrixXd gain = mix.expert(1).gain();
  gain(0, 0) = std::numeric_limits<double>::denorm_min();
  gain(0, 1) = -2.5e-310;
  gain(1, 0) = -0.0;
  gain(1, 1) = std::numeric_limits<double>::max();
  Eigen::VectorXd off = mix.expert(1).offset();
  off(0) = std::numeric_limits<double>::lowest();
  off(1) = std::numeric_limits<double>::min();
  mix.SetExpert(1, LinearGaussian::FromCholesky(gain, off, mix.expert(1).cholesky()));
  const std::string text = mix.Serialize();
  const Mixture back = Mixture::Parse(text);
  BOOST_TEST((back == mix));
  BOOST_TEST(std::signbit(back.expert(1).gain()(1, 0)));
  BOOST_TEST(back.Serialize() == text);
}

BOOST_AUTO_TEST_SUITE_END()
