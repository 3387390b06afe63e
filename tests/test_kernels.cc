// Tests of the per-sample kernels (models/kernels.h) and the responsibility cache built on them
// (objectives/svsl/responsibility_cache.h): the exp against std::exp, the densities against a direct
// triangular solve, the baseline and AVX2 copies bit for bit, values independent of the batch, and a cache
// that has seen any sequence of changes giving the doubles of a new one and the values of the mixture's own
// dense computation.
#define BOOST_TEST_MODULE kernels
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>

#include <Eigen/Dense>

#include "moeps/models/kernels.h"
#include "moeps/models/linalg.h"
#include "moeps/models/mixture.h"
#include "moeps/models/random.h"
#include "moeps/objectives/svsl/replay_buffer.h"
#include "moeps/objectives/svsl/responsibility_cache.h"

namespace k = moeps::kernels;
using moeps::Mixture;
using moeps::Rng;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Distance in units in the last place between two finite doubles of the same sign (or both zero).
std::int64_t UlpDistance(double a, double b) {
  if (a == b) return 0;
  std::int64_t ia, ib;
  std::memcpy(&ia, &a, sizeof ia);
  std::memcpy(&ib, &b, sizeof ib);
  if ((ia < 0) != (ib < 0)) return std::numeric_limits<std::int64_t>::max();
  return ia > ib ? ia - ib : ib - ia;
}

bool SameBits(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() &&
         std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<std::size_t>(a.size())) == 0;
}

// Restores the automatic choice when a test that forced one ends.
struct IsaGuard {
  k::Isa saved = k::ActiveIsa();
  ~IsaGuard() { k::ForceIsa(saved); }
};

std::vector<k::Isa> AvailableIsas() {
  std::vector<k::Isa> isas{k::Isa::kBaseline};
  if (k::IsaAvailable(k::Isa::kAvx2)) isas.push_back(k::Isa::kAvx2);
  else BOOST_TEST_MESSAGE("this CPU has no AVX2: only the baseline copy is tested");
  return isas;
}

Mixture RandomMixture(int m, int d, int components, Rng& rng) {
  Mixture mix(m, d);
  for (int o = 0; o < components; ++o) {
    Eigen::MatrixXd lc = 0.3 * rng.StandardNormal(m, m);
    lc = lc.triangularView<Eigen::Lower>();
    lc.diagonal() = (0.2 + 0.3 * rng.StandardNormal(m, 1).array().abs()).matrix();
    Eigen::MatrixXd le = 0.2 * rng.StandardNormal(d, d);
    le = le.triangularView<Eigen::Lower>();
    le.diagonal() = (0.1 + 0.5 * rng.StandardNormal(d, 1).array().abs()).matrix();
    mix.Add(moeps::LinearGaussian::FromCholesky(rng.StandardNormal(d, m), rng.StandardNormal(d, 1), le),
            moeps::Gaussian::FromCholesky(rng.StandardNormal(m, 1), lc));
  }
  return mix;
}

}  // namespace

BOOST_AUTO_TEST_CASE(exp_is_within_one_ulp_of_std_exp) {
  IsaGuard guard;
  Rng rng(1);
  const int n = 200000;
  Eigen::VectorXd x(n);
  for (int i = 0; i < n; ++i) x(i) = -745.0 + 1454.7 * rng.Uniform();      // the whole finite, non-zero range
  for (int i = 0; i < 2000; ++i) x(i) = 1e-3 * rng.Normal();               // near 0
  for (int i = 2000; i < 4000; ++i) x(i) = -708.4 - 36.0 * rng.Uniform();  // subnormal results
  for (k::Isa isa : AvailableIsas()) {
    k::ForceIsa(isa);
    Eigen::VectorXd got(n);
    k::Exp(n, x.data(), got.data());
    std::int64_t worst = 0;
    double worst_x = 0;
    for (int i = 0; i < n; ++i) {
      const std::int64_t u = UlpDistance(got(i), std::exp(x(i)));
      if (u > worst) worst = u, worst_x = x(i);
    }
    BOOST_TEST_CONTEXT(k::IsaName(isa) << ": worst at x = " << worst_x) { BOOST_TEST(worst <= 1); }
  }
}

BOOST_AUTO_TEST_CASE(exp_special_values) {
  IsaGuard guard;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<double> x = {
      0.0,    -0.0,   -kInf, kInf,  nan,     -746.0,  -1e300,
      709.78, 709.79, 710.0, 1e300, -745.13, -744.44, std::log(std::numeric_limits<double>::min()),
      1.0,    -1.0};
  for (k::Isa isa : AvailableIsas()) {
    k::ForceIsa(isa);
    std::vector<double> got(x.size());
    k::Exp(static_cast<long>(x.size()), x.data(), got.data());
    BOOST_TEST_CONTEXT(k::IsaName(isa)) {
      BOOST_TEST(got[0] == 1.0);
      BOOST_TEST(got[1] == 1.0);
      BOOST_TEST(got[2] == 0.0);
      BOOST_TEST(got[3] == kInf);
      BOOST_TEST(std::isnan(got[4]));
      BOOST_TEST(got[5] == 0.0);
      BOOST_TEST(got[6] == 0.0);
      BOOST_TEST(UlpDistance(got[7], std::exp(709.78)) <= 1);
      BOOST_TEST(got[8] == kInf);  // e^709.79 > DBL_MAX
      BOOST_TEST(got[9] == kInf);
      BOOST_TEST(got[10] == kInf);
      for (std::size_t i = 11; i < x.size(); ++i) {  // braced: clang-format takes BOOST_TEST_CONTEXT for a call
        BOOST_TEST_CONTEXT("x = " << x[i]) { BOOST_TEST(UlpDistance(got[i], std::exp(x[i])) <= 1); }
      }
      BOOST_TEST(k::Exp(-1.0) == got[15]);  // the scalar form is the same function
    }
  }
}

BOOST_AUTO_TEST_CASE(exp_blocks_that_underflow_are_zero_and_mixed_blocks_are_computed) {
  // The vector form skips the polynomial for a block of values all below the underflow point; a block with one
  // value above it, or a NaN, or the tail after the last whole block, must still give the scalar form's double.
  IsaGuard guard;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  Rng rng(3);
  const int n = 64 * 32 + 17;  // whole blocks of every kind, and a tail
  Eigen::VectorXd x(n);
  for (int i = 0; i < n; ++i) x(i) = -746.0 - 1000.0 * rng.Uniform();
  x(0) = -kInf;
  for (int b = 1; b < 64; ++b) {
    const int i = 32 * b + static_cast<int>(32 * rng.Uniform());
    if (b % 4 == 1) x(i) = -745.0;  // rounds to the smallest subnormal, not to 0
    if (b % 4 == 2) x(i) = -3.0;
    if (b % 4 == 3) x(i) = nan;
  }
  x(n - 1) = -1.0;  // in the tail
  for (k::Isa isa : AvailableIsas()) {
    k::ForceIsa(isa);
    Eigen::VectorXd got(n);
    k::Exp(n, x.data(), got.data());
    int mismatches = 0;
    for (int i = 0; i < n; ++i) {
      const double want = k::Exp(x(i));
      mismatches += std::isnan(want) ? !std::isnan(got(i)) : !(std::memcmp(&want, &got(i), sizeof want) == 0);
    }
    BOOST_TEST_CONTEXT(k::IsaName(isa)) {
      BOOST_TEST(mismatches == 0);
      BOOST_TEST(got(0) == 0.0);
      BOOST_TEST(got(n - 1) == k::Exp(-1.0));
      BOOST_TEST(k::Exp(-745.0) > 0.0);
    }
  }
}

BOOST_AUTO_TEST_CASE(densities_match_a_triangular_solve_and_do_not_depend_on_the_batch) {
  IsaGuard guard;
  Rng rng(2);
  for (const auto& [m, d] : std::vector<std::pair<int, int>>{{2, 10}, {4, 22}, {1, 1}, {3, 7}}) {
    const Mixture mix = RandomMixture(m, d, 5, rng);
    const int n = 53;  // not a multiple of the 8 lanes: the tail is computed one sample at a time
    const Eigen::MatrixXd c = rng.StandardNormal(n, m), th = rng.StandardNormal(n, d);
    std::vector<Eigen::MatrixXd> per_isa;
    for (k::Isa isa : AvailableIsas()) {
      k::ForceIsa(isa);
      const Eigen::MatrixXd e = mix.LogExpertDensities(c, th), g = mix.LogContextDensities(c);
      BOOST_TEST_CONTEXT(k::IsaName(isa) << " m = " << m << " d = " << d) {
        for (int o = 0; o < mix.size(); ++o) {
          const moeps::LinearGaussian& ex = mix.expert(o);
          const moeps::Gaussian& cx = mix.context(o);
          for (int i = 0; i < n; ++i) {
            const Eigen::VectorXd r = ex.cholesky().triangularView<Eigen::Lower>().solve(
                th.row(i).transpose() - ex.gain() * c.row(i).transpose() - ex.offset());
            const double want = -0.5 * (d * moeps::kLog2Pi + ex.log_det_covariance()) - 0.5 * r.squaredNorm();
            BOOST_TEST(e(i, o) == want, boost::test_tools::tolerance(1e-11));
            const Eigen::VectorXd rc =
                cx.cholesky().triangularView<Eigen::Lower>().solve(c.row(i).transpose() - cx.mean());
            const double want_c = -0.5 * (m * moeps::kLog2Pi + cx.log_det_covariance()) - 0.5 * rc.squaredNorm();
            BOOST_TEST(g(i, o) == want_c, boost::test_tools::tolerance(1e-11));
          }
          // One sample at a time, and a shifted subset, give the same doubles as the whole batch.
          for (int i = 0; i < n; i += 7) {
            Eigen::VectorXd one(1);
            mix.LogExpertDensity(o, c.middleRows(i, 1), th.middleRows(i, 1), one);
            BOOST_TEST(one(0) == e(i, o));
          }
          Eigen::VectorXd part(n - 3);
          mix.LogExpertDensity(o, c.bottomRows(n - 3), th.bottomRows(n - 3), part);
          BOOST_TEST(SameBits(part, e.col(o).tail(n - 3)));
        }
      }
      per_isa.push_back(e);
      per_isa.push_back(g);
    }
    if (per_isa.size() == 4) {
      BOOST_TEST(SameBits(per_isa[0], per_isa[2]));  // baseline and AVX2 copies: the same doubles
      BOOST_TEST(SameBits(per_isa[1], per_isa[3]));
    }
  }
}

BOOST_AUTO_TEST_CASE(copies_agree_bitwise_on_exp_and_gram) {
  IsaGuard guard;
  if (!k::IsaAvailable(k::Isa::kAvx2)) {
    BOOST_TEST_MESSAGE("no AVX2 on this CPU: nothing to compare");
    return;
  }
  Rng rng(3);
  const int n = 1003;
  Eigen::VectorXd x = 40.0 * rng.StandardNormal(n, 1);
  Eigen::VectorXd a(n), b(n);
  k::ForceIsa(k::Isa::kBaseline);
  k::Exp(n, x.data(), a.data());
  k::ForceIsa(k::Isa::kAvx2);
  k::Exp(n, x.data(), b.data());
  BOOST_TEST(SameBits(a, b));
  const Eigen::MatrixXd f = rng.StandardNormal(137, 91);
  std::vector<double> pack;
  Eigen::MatrixXd ga = Eigen::MatrixXd::Zero(91, 91), gb = ga;
  k::ForceIsa(k::Isa::kBaseline);
  k::GramLower(137, 91, f.data(), 137, ga.data(), 91, &pack);
  k::ForceIsa(k::Isa::kAvx2);
  k::GramLower(137, 91, f.data(), 137, gb.data(), 91, &pack);
  BOOST_TEST(SameBits(ga, gb));
}

BOOST_AUTO_TEST_CASE(force_isa_refuses_what_the_cpu_lacks) {
  IsaGuard guard;
  if (k::IsaAvailable(k::Isa::kAvx2)) {
    BOOST_TEST_MESSAGE("this CPU has AVX2: nothing to refuse");
  } else {
    BOOST_CHECK_THROW(k::ForceIsa(k::Isa::kAvx2), std::invalid_argument);
  }
  BOOST_CHECK_NO_THROW(k::ForceIsa(k::Isa::kBaseline));
}

// ---------------------------------------------------------------- the responsibility cache

namespace {

// The cache's outputs for every component, side by side (N x 2K).
Eigen::MatrixXd CacheOutputs(const moeps::ResponsibilityCache& c, int components) {
  Eigen::MatrixXd out(c.rows(), 2 * components);
  for (int o = 0; o < components; ++o) {
    out.col(o) = c.LogResponsibility(o);
    out.col(components + o) = c.LogGating(o);
  }
  return out;
}

void CheckAgainstMixture(const Mixture& mix, const moeps::ReplayBuffer& b, const moeps::ResponsibilityCache& c) {
  const Eigen::MatrixXd resp = mix.LogResponsibilities(b.contexts.topRows(b.count), b.theta.topRows(b.count));
  const Eigen::MatrixXd gating = mix.LogGating(b.contexts.topRows(b.count));
  for (int o = 0; o < mix.size(); ++o) {
    const Eigen::VectorXd r = c.LogResponsibility(o), g = c.LogGating(o);
    for (int i = 0; i < b.count; ++i) {
      // log-probabilities near 0 are compared absolutely, very negative ones relatively; -inf (a component
      // with pi(o) = 0) must be -inf in both.
      BOOST_TEST((r(i) == resp(i, o) || std::abs(r(i) - resp(i, o)) <= 1e-10 * (1.0 + std::abs(resp(i, o)))));
      BOOST_TEST((g(i) == gating(i, o) || std::abs(g(i) - gating(i, o)) <= 1e-10 * (1.0 + std::abs(gating(i, o)))));
    }
  }
}

}  // namespace

BOOST_AUTO_TEST_CASE(cache_equals_a_new_cache_and_the_dense_computation_after_any_changes) {
  Rng rng(4);
  const int m = 2, d = 6;
  Mixture mix = RandomMixture(m, d, 4, rng);
  moeps::ReplayBuffer b;
  b.Reset(40, m, d);
  b.Push(rng.StandardNormal(40, m), rng.StandardNormal(40, d), Eigen::VectorXd::Zero(40));
  moeps::ResponsibilityCache warm;
  long computed_before = 0;
  for (int step = 0; step < 40; ++step) {
    switch (step % 8) {
      case 0: {  // a new expert for one component
        const Mixture other = RandomMixture(m, d, 1, rng);
        mix.SetExpert(step % mix.size(), other.expert(0));
        break;
      }
      case 1: {
        const Mixture other = RandomMixture(m, d, 1, rng);
        mix.SetContext((step / 8) % mix.size(), other.context(0));
        break;
      }
      case 2:  // fresh samples overwrite part of the buffer (wrapping around)
        b.Push(rng.StandardNormal(13, m), rng.StandardNormal(13, d), Eigen::VectorXd::Zero(13));
        break;
      case 3: mix.SetPrior(moeps::Categorical::FromLogits(3.0 * rng.StandardNormal(mix.size(), 1))); break;
      case 4: {
        const Mixture other = RandomMixture(m, d, 1, rng);
        mix.Add(other.expert(0), other.context(0));
        break;
      }
      case 5:
        if (mix.size() > 2) mix.Remove(1);
        break;
      case 6: {  // a prior with exact zeros, and far-away samples (the rows computed without the shift)
        Eigen::VectorXd lp = Eigen::VectorXd::Zero(mix.size());
        lp(0) = -kInf;
        mix.SetPrior(moeps::Categorical::FromLogits(lp));
        b.Push(40.0 * rng.StandardNormal(3, m), rng.StandardNormal(3, d), Eigen::VectorXd::Zero(3));
        break;
      }
      default:  // nothing changed
        break;
    }
    const bool gating = step % 3 != 0;  // some updates defer the gating's exps (as the component step does)
    warm.Update(mix, b.contexts.topRows(b.count), b.theta.topRows(b.count), b.stamps, gating);
    moeps::ResponsibilityCache cold;
    cold.Update(mix, b.contexts.topRows(b.count), b.theta.topRows(b.count), b.stamps);
    BOOST_TEST_CONTEXT("step " << step) {
      if (gating) {
        BOOST_TEST(SameBits(CacheOutputs(warm, mix.size()), CacheOutputs(cold, mix.size())));
        CheckAgainstMixture(mix, b, warm);
      } else {
        for (int o = 0; o < mix.size(); ++o) BOOST_TEST(SameBits(warm.LogResponsibility(o), cold.LogResponsibility(o)));
        BOOST_CHECK_THROW(warm.LogGating(0), std::invalid_argument);
      }
      if (step % 8 == 7) BOOST_TEST(warm.densities_computed() == computed_before);  // nothing recomputed
    }
    computed_before = warm.densities_computed();
  }
  BOOST_TEST(warm.densities_computed() < warm.densities_requested() / 2);
}

BOOST_AUTO_TEST_CASE(cache_recomputes_one_column_when_one_expert_changes) {
  Rng rng(5);
  Mixture mix = RandomMixture(2, 5, 6, rng);
  moeps::ReplayBuffer b;
  b.Reset(30, 2, 5);
  b.Push(rng.StandardNormal(30, 2), rng.StandardNormal(30, 5), Eigen::VectorXd::Zero(30));
  moeps::ResponsibilityCache c;
  c.Update(mix, b.contexts, b.theta, b.stamps);
  BOOST_TEST(c.densities_computed() == 30 * 6);
  mix.SetExpert(3, RandomMixture(2, 5, 1, rng).expert(0));
  c.Update(mix, b.contexts, b.theta, b.stamps);
  BOOST_TEST(c.densities_computed() == 30 * 6 + 30);
  b.Push(rng.StandardNormal(4, 2), rng.StandardNormal(4, 5), Eigen::VectorXd::Zero(4));
  c.Update(mix, b.contexts, b.theta, b.stamps);
  BOOST_TEST(c.densities_computed() == 30 * 6 + 30 + 4 * 6);
  // Unknown stamps (0) are always recomputed.
  std::vector<std::uint64_t> zeros(30, 0);
  c.Update(mix, b.contexts, b.theta, zeros);
  BOOST_TEST(c.densities_computed() == 30 * 6 + 30 + 4 * 6 + 30 * 6);
  BOOST_CHECK_THROW(c.LogResponsibility(6), std::invalid_argument);
  BOOST_CHECK_THROW(c.Update(mix, b.contexts, b.theta, std::vector<std::uint64_t>(3, 1)), std::invalid_argument);
}

BOOST_AUTO_TEST_CASE(shifted_exp_rows_fall_back_where_the_weighted_sum_underflows) {
  moeps::ShiftedExpRows s;
  s.x.resize(3, 2);
  s.x << 0.0, -800.0,  // the largest entry has weight 0: the shifted sum underflows to 0
      -3.0, -1.0,      // an ordinary row
      -kInf, -kInf;    // no finite entry
  s.Refresh({1, 1, 1}, {1, 1});
  Eigen::VectorXd log_w(2), w(2);
  log_w << -kInf, 0.0;
  w << 0.0, 1.0;
  const Eigen::VectorXd lse = s.LogSumExp(log_w, w);
  BOOST_TEST(lse(0) == -800.0);
  BOOST_TEST(lse(1) == -1.0, boost::test_tools::tolerance(1e-15));
  BOOST_TEST(lse(2) == -kInf);
  log_w << std::log(0.25), std::log(0.75);
  w << 0.25, 0.75;
  const Eigen::VectorXd lse2 = s.LogSumExp(log_w, w);
  BOOST_TEST(lse2(1) == std::log(0.25 * std::exp(-3.0) + 0.75 * std::exp(-1.0)), boost::test_tools::tolerance(1e-15));
  BOOST_TEST(lse2(0) == std::log(0.25), boost::test_tools::tolerance(1e-15));
  BOOST_CHECK_THROW(s.LogSumExp(Eigen::VectorXd::Zero(3), Eigen::VectorXd::Ones(3)), std::invalid_argument);
  BOOST_CHECK_THROW(s.Refresh({1, 1}, {1, 1}), std::invalid_argument);
}

// The Cholesky kernel: L L^T reproduces the matrix, the upper triangle is untouched, the copies agree bit for
// bit, the result equals the unblocked algorithm's doubles, and a matrix that is not positive definite (or holds
// a NaN) is reported.
BOOST_AUTO_TEST_CASE(cholesky_kernel) {
  IsaGuard guard;
  Rng rng(6);
  for (int n : {1, 3, 7, 8, 9, 16, 91, 171}) {
    const Eigen::MatrixXd x = rng.StandardNormal(n + 5, n);
    Eigen::MatrixXd a = x.transpose() * x;
    a.diagonal().array() += 0.1;
    Eigen::MatrixXd naive = a;  // the unblocked right-looking algorithm, written out
    for (int j = 0; j < n; ++j) {
      naive(j, j) = std::sqrt(naive(j, j));
      const double inv = 1.0 / naive(j, j);
      for (int i = j + 1; i < n; ++i) naive(i, j) *= inv;
      for (int k = j + 1; k < n; ++k)
        for (int i = k; i < n; ++i) naive(i, k) -= naive(i, j) * naive(k, j);
    }
    std::vector<Eigen::MatrixXd> per_isa;
    for (k::Isa isa : AvailableIsas()) {
      k::ForceIsa(isa);
      Eigen::MatrixXd got = a;
      got.triangularView<Eigen::StrictlyUpper>().setConstant(7.0);
      BOOST_TEST_CONTEXT(k::IsaName(isa) << " n = " << n) {
        BOOST_TEST(k::CholeskyLower(n, got.data(), n));
        const Eigen::MatrixXd l = got.triangularView<Eigen::Lower>();
        BOOST_TEST((l * l.transpose() - a).cwiseAbs().maxCoeff() <= 1e-12 * a.cwiseAbs().maxCoeff());
        BOOST_TEST(
            (got.triangularView<Eigen::StrictlyUpper>().toDenseMatrix().array() ==
             Eigen::MatrixXd(Eigen::MatrixXd::Constant(n, n, 7.0).triangularView<Eigen::StrictlyUpper>()).array())
                .all());
        const Eigen::MatrixXd nl = naive.triangularView<Eigen::Lower>();
        BOOST_TEST(SameBits(l, nl));
      }
      per_isa.push_back(got);
    }
    if (per_isa.size() == 2) BOOST_TEST(SameBits(per_isa[0], per_isa[1]));
  }
  Eigen::MatrixXd indefinite(2, 2);
  indefinite << 1.0, 0.0, 2.0, 1.0;  // lower triangle [1; 2 1]: 1 - 4 < 0 at the second pivot
  BOOST_TEST(!k::CholeskyLower(2, indefinite.data(), 2));
  Eigen::MatrixXd nan = Eigen::MatrixXd::Identity(3, 3);
  nan(1, 1) = std::numeric_limits<double>::quiet_NaN();
  BOOST_TEST(!k::CholeskyLower(3, nan.data(), 3));
}
