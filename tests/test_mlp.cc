// Tests of the small neural networks (models/mlp.h): the vectorised tanh, forward and backward passes against
// finite differences, orthogonal initialisation, Adam, gradient clipping and the text block.
#define BOOST_TEST_MODULE mlp
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "moeps/models/kernels.h"
#include "moeps/models/mlp.h"
#include "moeps/models/random.h"
#include "test_util.h"

using moeps::Adam;
using moeps::AdamOptions;
using moeps::Mlp;
using moeps::Rng;
using moeps_test::MessageHas;
using moeps_test::RelativeError;

namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

std::uint64_t Bits(double x) {
  std::uint64_t b = 0;
  std::memcpy(&b, &x, sizeof b);
  return b;
}

// |y - exact| in units of the ulp of the double nearest to exact (the spacing above |exact| rounded).
double UlpError(double y, long double exact) {
  const double e = static_cast<double>(exact);
  const double ulp = std::nextafter(std::abs(e), kInf) - std::abs(e);
  return static_cast<double>(std::abs(static_cast<long double>(y) - exact) / static_cast<long double>(ulp));
}

// A network with orthogonal weights (gain 1, so outputs are not tiny) and random biases.
Mlp RandomNet(const std::vector<int>& sizes, std::uint64_t seed) {
  Mlp net(sizes);
  Rng rng(seed);
  net.InitOrthogonal(rng, 1.0, 1.0);
  for (int l = 0; l < net.num_layers(); ++l) net.mutable_bias(l) = 0.5 * rng.StandardNormal(sizes[l + 1], 1);
  return net;
}

double WeightedSum(Mlp& net, const Eigen::MatrixXd& x, const Eigen::MatrixXd& w) {
  return (net.Forward(x).array() * w.array()).sum();
}

struct Shape {
  std::vector<int> sizes;
  int batch;
};

}  // namespace

BOOST_AUTO_TEST_CASE(tanh_is_within_two_ulp_over_the_whole_range) {
  std::vector<double> xs;
  // Magnitudes from subnormal to the largest double, 200 per decade, both signs.
  for (double u = -323.0; u < 308.25; u += 0.005) {
    const double a = std::pow(10.0, u);
    if (a > 0 && std::isfinite(a)) {
      xs.push_back(a);
      xs.push_back(-a);
    }
  }
  // A dense linear grid where tanh is neither x nor 1, and the neighbourhood of the series/exp cut at 0.55.
  for (double x = -25.0; x <= 25.0; x += 1.0 / 4096) xs.push_back(x);
  double c = 0.55;
  for (int i = 0; i < 2000; ++i) c = std::nextafter(c, 0.0);
  for (int i = 0; i < 4000; ++i, c = std::nextafter(c, 1.0)) {
    xs.push_back(c);
    xs.push_back(-c);
  }
  xs.push_back(std::numeric_limits<double>::denorm_min());
  xs.push_back(std::numeric_limits<double>::min());
  xs.push_back(std::numeric_limits<double>::max());

  std::vector<double> ys(xs.size());
  moeps::Tanh(static_cast<long>(xs.size()), xs.data(), ys.data());
  double worst = 0, worst_x = 0;
  for (std::size_t i = 0; i < xs.size(); ++i) {
    const double e = UlpError(ys[i], std::tanh(static_cast<long double>(xs[i])));
    if (e > worst) {
      worst = e;
      worst_x = xs[i];
    }
    // The one-value form and glibc's tanh (itself within 1 ulp) agree too.
    BOOST_REQUIRE_EQUAL(Bits(moeps::Tanh(xs[i])), Bits(ys[i]));
    BOOST_REQUIRE_LE(std::abs(ys[i] - std::tanh(xs[i])), 3 * (std::nextafter(std::abs(ys[i]), kInf) - std::abs(ys[i])));
  }
  BOOST_TEST_MESSAGE("tanh: max error " << worst << " ulp at x = " << worst_x << " over " << xs.size() << " points");
  BOOST_CHECK_LE(worst, 2.0);
}

BOOST_AUTO_TEST_CASE(tanh_special_values_and_in_place) {
  BOOST_CHECK(std::isnan(moeps::Tanh(kNan)));
  BOOST_CHECK_EQUAL(moeps::Tanh(kInf), 1.0);
  BOOST_CHECK_EQUAL(moeps::Tanh(-kInf), -1.0);
  BOOST_CHECK_EQUAL(Bits(moeps::Tanh(0.0)), Bits(0.0));
  BOOST_CHECK_EQUAL(Bits(moeps::Tanh(-0.0)), Bits(-0.0));
  BOOST_CHECK_EQUAL(moeps::Tanh(20.0), 1.0);  // tanh(20) rounds to 1
  BOOST_CHECK_EQUAL(moeps::Tanh(-1e300), -1.0);
  BOOST_CHECK_EQUAL(moeps::Tanh(1e-300), 1e-300);  // tanh(x) = x to double precision for tiny x
  // In place, over several blocks, with the special values mixed in.
  std::vector<double> x(203);
  for (std::size_t i = 0; i < x.size(); ++i) x[i] = -3.0 + 0.03 * static_cast<double>(i);
  x[5] = kNan;
  x[70] = kInf;
  x[150] = -kInf;
  std::vector<double> y = x;
  moeps::Tanh(static_cast<long>(y.size()), y.data(), y.data());
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (std::isnan(x[i])) BOOST_CHECK(std::isnan(y[i]));
    else BOOST_CHECK_EQUAL(Bits(y[i]), Bits(moeps::Tanh(x[i])));
  }
}

BOOST_AUTO_TEST_CASE(gradients_match_central_differences) {
  // L = sum_ij w_ij y_ij with random w. Central differences with step h have a truncation error of about
  // h^2 / 6 |L'''| (~2e-13 for h = 1e-6 and third derivatives of order 1) and a rounding error of about
  // eps |L| / h (~2e-10 |L|): with |L| of order 1-10 both are far below 1e-7 of the gradient's norm, which is the
  // tolerance; a wrong term (a missing tanh', a transposed weight) is off by O(1).
  const std::vector<Shape> shapes = {{{2, 8, 1}, 1},    {{3, 6, 2}, 5},       {{1, 4, 4, 1}, 1},
                                     {{2, 5, 4, 3}, 7}, {{5, 16, 16, 2}, 50}, {{4, 3}, 3}};
  const double h = 1e-6;
  std::uint64_t seed = 1;
  for (const Shape& s : shapes) {
    BOOST_TEST_CONTEXT("sizes[1] = " << s.sizes[1] << ", layers " << s.sizes.size() - 1 << ", batch " << s.batch) {
      Mlp net = RandomNet(s.sizes, seed++);
      Rng rng(seed++);
      const Eigen::MatrixXd x = rng.StandardNormal(s.batch, s.sizes.front());
      const Eigen::MatrixXd w = rng.StandardNormal(s.batch, s.sizes.back());
      net.Forward(x);
      Eigen::VectorXd grad;
      Eigen::MatrixXd dx;
      net.Backward(w, &grad, &dx);
      BOOST_REQUIRE_EQUAL(grad.size(), net.num_parameters());
      BOOST_REQUIRE_EQUAL(dx.rows(), x.rows());
      BOOST_REQUIRE_EQUAL(dx.cols(), x.cols());

      Eigen::VectorXd fd(net.num_parameters());
      const Eigen::VectorXd p0 = net.parameters();
      for (Eigen::Index i = 0; i < p0.size(); ++i) {
        Eigen::VectorXd p = p0;
        p[i] = p0[i] + h;
        net.SetParameters(p);
        const double lp = WeightedSum(net, x, w);
        p[i] = p0[i] - h;
        net.SetParameters(p);
        const double lm = WeightedSum(net, x, w);
        fd[i] = (lp - lm) / (2 * h);
      }
      net.SetParameters(p0);
      BOOST_CHECK_LT(RelativeError(grad, fd), 1e-7);
      BOOST_CHECK_LT((grad - fd).cwiseAbs().maxCoeff(), 1e-7 * fd.cwiseAbs().maxCoeff());

      Eigen::MatrixXd fdx(x.rows(), x.cols());
      for (Eigen::Index r = 0; r < x.rows(); ++r)
        for (Eigen::Index c = 0; c < x.cols(); ++c) {
          Eigen::MatrixXd xp = x, xm = x;
          xp(r, c) += h;
          xm(r, c) -= h;
          fdx(r, c) = (WeightedSum(net, xp, w) - WeightedSum(net, xm, w)) / (2 * h);
        }
      BOOST_CHECK_LT(RelativeError(dx, fdx), 1e-7);

      // Without dl_dx the parameter gradient is the same.
      net.Forward(x);
      Eigen::VectorXd grad2;
      net.Backward(w, &grad2);
      BOOST_CHECK(grad2 == grad);
    }
  }
}

BOOST_AUTO_TEST_CASE(forward_on_a_batch_equals_forward_row_by_row_bit_for_bit) {
  // Each output element is formed by one fixed sequence of operations on its own row (models/mlp.h), so the
  // batch and the single rows give the same doubles; 150 rows cross the kernels' 64-row blocks.
  Mlp net = RandomNet({3, 32, 17, 2}, 7);
  Rng rng(8);
  const Eigen::MatrixXd x = 2.0 * rng.StandardNormal(150, 3);
  const Eigen::MatrixXd y = net.Forward(x);
  const double* buffer = net.Forward(x).data();
  BOOST_CHECK_EQUAL(buffer, net.Forward(x).data());  // the output buffer is reused
  for (Eigen::Index r = 0; r < x.rows(); ++r) {
    const Eigen::MatrixXd yr = net.Forward(x.row(r));
    for (Eigen::Index c = 0; c < y.cols(); ++c) BOOST_REQUIRE_EQUAL(Bits(yr(0, c)), Bits(y(r, c)));
  }
  // A network by hand for one row: tanh(x W0 + b0) W1 + b1.
  Mlp small = RandomNet({2, 3, 1}, 9);
  Eigen::MatrixXd x1(1, 2);
  x1 << 0.3, -1.1;
  const Eigen::MatrixXd hid = (x1 * small.weight(0) + small.bias(0).transpose()).array().tanh().matrix();
  const double expect = (hid * small.weight(1))(0, 0) + small.bias(1)[0];
  BOOST_CHECK_LT(RelativeError(small.Forward(x1)(0, 0), expect), 1e-14);
}

namespace {

// The instruction-set copies of the kernels this CPU can run (models/kernels.h); the Mlp's products follow
// the same choice.
std::vector<moeps::kernels::Isa> Copies() {
  std::vector<moeps::kernels::Isa> out = {moeps::kernels::Isa::kBaseline};
  if (moeps::kernels::IsaAvailable(moeps::kernels::Isa::kAvx2)) out.push_back(moeps::kernels::Isa::kAvx2);
  return out;
}

// Plain Eigen forward and backward of the network (for L = sum w .* Y): the reference of the products.
struct Reference {
  Eigen::MatrixXd y, dx;
  Eigen::VectorXd grad;
};
Reference PlainEigen(const Mlp& net, const Eigen::MatrixXd& x, const Eigen::MatrixXd& w) {
  const int layers = net.num_layers();
  std::vector<Eigen::MatrixXd> acts = {x};
  for (int l = 0; l < layers; ++l) {
    Eigen::MatrixXd z = acts.back() * net.weight(l);
    z.rowwise() += net.bias(l).transpose();
    if (l + 1 < layers) z = z.array().tanh().matrix();
    acts.push_back(z);
  }
  Reference r;
  r.y = acts.back();
  r.grad.resize(net.num_parameters());
  Eigen::MatrixXd delta = w;
  Eigen::Index offset = net.num_parameters();
  for (int l = layers - 1; l >= 0; --l) {
    const Eigen::Index in = net.sizes()[l], out = net.sizes()[l + 1];
    offset -= in * out + out;
    r.grad.segment(offset, in * out) = (acts[l].transpose() * delta).reshaped();
    r.grad.segment(offset + in * out, out) = delta.colwise().sum().transpose();
    delta = delta * net.weight(l).transpose();
    if (l > 0) delta.array() *= 1.0 - acts[l].array().square();
  }
  r.dx = delta;
  return r;
}

}  // namespace

BOOST_AUTO_TEST_CASE(forward_rows_are_the_same_in_every_batch_size_and_copy) {
  // The products work in tiles of 8 rows x 2 or 4 columns, with one-column tiles for the remaining columns and
  // a zero-padded tile for the remaining rows: batch sizes below, at and across a tile, and output widths that are
  // not multiples of the tile (30, 1, 7, 2), give every row the doubles it has alone, in either copy.
  const std::vector<std::vector<int>> nets = {{5, 64, 64, 30}, {5, 16, 16, 1}, {3, 9, 7, 2}, {1, 5}};
  const moeps::kernels::Isa automatic = moeps::kernels::ActiveIsa();
  std::uint64_t seed = 100;
  for (const std::vector<int>& sizes : nets) {
    Mlp net = RandomNet(sizes, seed++);
    Rng rng(seed++);
    const Eigen::MatrixXd x = 2.0 * rng.StandardNormal(101, sizes.front());
    std::vector<Eigen::MatrixXd> alone;
    for (Eigen::Index r = 0; r < x.rows(); ++r) alone.push_back(net.Forward(x.row(r)));
    // The result is the network's (Eigen's products and tanh agree to rounding).
    const Reference ref = PlainEigen(net, x, Eigen::MatrixXd::Zero(x.rows(), sizes.back()));
    BOOST_CHECK_LT(RelativeError(net.Forward(x), ref.y), 1e-13);
    for (const moeps::kernels::Isa isa : Copies()) {
      moeps::kernels::ForceIsa(isa);
      for (const int batch : {1, 3, 7, 8, 9, 50, 101}) {
        BOOST_TEST_CONTEXT("sizes[1] = " << sizes[1] << ", output " << sizes.back() << ", copy "
                                         << moeps::kernels::IsaName(isa) << ", batch " << batch) {
          const Eigen::MatrixXd y = net.Forward(x.topRows(batch));
          for (Eigen::Index r = 0; r < batch; ++r)
            for (Eigen::Index c = 0; c < y.cols(); ++c)
              BOOST_REQUIRE_EQUAL(Bits(y(r, c)), Bits(alone[static_cast<std::size_t>(r)](0, c)));
        }
      }
    }
    moeps::kernels::ForceIsa(automatic);
  }
}

BOOST_AUTO_TEST_CASE(tanh_sorted_halves_give_each_value_its_own_double_in_both_copies) {
  // Tanh sorts each block's arguments into the series half (|x| < 0.55) and the exp half and puts the results
  // back: arguments of both halves interleaved at random (every 4-lane pattern occurs), the special values
  // mixed in, lengths below, at and across the 256-value blocks and the 4-value vectors. Each result must be
  // the value's own double (the one-value form, the same in both copies).
  Rng rng(77);
  const std::vector<double> specials = {
      kNan,  kInf, -kInf, 0.0, -0.0, 0.55, -0.55, std::nextafter(0.55, 0.0), std::numeric_limits<double>::denorm_min(),
      1e300, -20.0};
  std::vector<double> x(1031);
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double u = rng.Uniform();
    const double mag = u < 0.45 ? 0.55 * rng.Uniform() : 0.55 + 6.0 * rng.Uniform();
    x[i] = rng.Uniform() < 0.5 ? -mag : mag;
    if (i % 37 == 5) x[i] = specials[(i / 37) % specials.size()];
  }
  const moeps::kernels::Isa automatic = moeps::kernels::ActiveIsa();
  std::vector<std::vector<double>> per_copy;
  for (const moeps::kernels::Isa isa : Copies()) {
    moeps::kernels::ForceIsa(isa);
    std::vector<double> alone(x.size());
    for (std::size_t i = 0; i < x.size(); ++i) alone[i] = moeps::Tanh(x[i]);
    for (const long n : {1L, 3L, 4L, 5L, 255L, 256L, 257L, 600L, 1031L}) {
      BOOST_TEST_CONTEXT("copy " << moeps::kernels::IsaName(isa) << ", n = " << n) {
        std::vector<double> y(static_cast<std::size_t>(n));
        moeps::Tanh(n, x.data() + (x.size() - static_cast<std::size_t>(n)), y.data());
        for (long i = 0; i < n; ++i)
          BOOST_REQUIRE_EQUAL(Bits(y[static_cast<std::size_t>(i)]),
                              Bits(alone[x.size() - static_cast<std::size_t>(n) + static_cast<std::size_t>(i)]));
        std::vector<double> in_place(x.begin(), x.begin() + n);
        moeps::Tanh(n, in_place.data(), in_place.data());
        for (long i = 0; i < n; ++i)
          BOOST_REQUIRE_EQUAL(Bits(in_place[static_cast<std::size_t>(i)]), Bits(alone[static_cast<std::size_t>(i)]));
      }
    }
    per_copy.push_back(alone);
  }
  moeps::kernels::ForceIsa(automatic);
  for (std::size_t c = 1; c < per_copy.size(); ++c)
    for (std::size_t i = 0; i < x.size(); ++i) BOOST_REQUIRE_EQUAL(Bits(per_copy[c][i]), Bits(per_copy[0][i]));
}

BOOST_AUTO_TEST_CASE(backward_matches_plain_eigen_products_and_the_copies_agree) {
  // At the Di-SkilL sizes (tiles, remainder columns and rows in every product): the parameter gradient and
  // dL/dX equal plain Eigen products to rounding (1e-12 relative; a wrong index or a dropped tile is O(1)), and
  // the baseline and AVX2 copies give the same doubles.
  const std::vector<Shape> shapes = {
      {{5, 64, 64, 30}, 50}, {{5, 128, 128, 23}, 53}, {{5, 8, 8, 1}, 50}, {{5, 16, 16, 1}, 5000}, {{2, 3}, 1}};
  const moeps::kernels::Isa automatic = moeps::kernels::ActiveIsa();
  std::uint64_t seed = 200;
  for (const Shape& s : shapes) {
    BOOST_TEST_CONTEXT("sizes[1] = " << s.sizes[1] << ", output " << s.sizes.back() << ", batch " << s.batch) {
      Mlp net = RandomNet(s.sizes, seed++);
      Rng rng(seed++);
      const Eigen::MatrixXd x = rng.StandardNormal(s.batch, s.sizes.front());
      const Eigen::MatrixXd w = rng.StandardNormal(s.batch, s.sizes.back());
      const Reference ref = PlainEigen(net, x, w);
      std::vector<Eigen::VectorXd> grads;
      std::vector<Eigen::MatrixXd> dxs;
      for (const moeps::kernels::Isa isa : Copies()) {
        moeps::kernels::ForceIsa(isa);
        Eigen::VectorXd grad;
        Eigen::MatrixXd dx;
        net.Forward(x);
        net.Backward(w, &grad, &dx);
        BOOST_CHECK_LT(RelativeError(grad, ref.grad), 1e-12);
        BOOST_CHECK_LT(RelativeError(dx, ref.dx), 1e-12);
        grads.push_back(grad);
        dxs.push_back(dx);
      }
      moeps::kernels::ForceIsa(automatic);
      for (std::size_t i = 1; i < grads.size(); ++i) {
        for (Eigen::Index k = 0; k < grads[0].size(); ++k) BOOST_REQUIRE_EQUAL(Bits(grads[i][k]), Bits(grads[0][k]));
        for (Eigen::Index k = 0; k < dxs[0].size(); ++k)
          BOOST_REQUIRE_EQUAL(Bits(dxs[i].data()[k]), Bits(dxs[0].data()[k]));
      }
    }
  }
}

BOOST_AUTO_TEST_CASE(orthogonal_init_has_orthonormal_rows_or_columns_times_gain) {
  const double g = std::sqrt(2.0);
  Mlp net({3, 64, 128, 5});
  Rng rng(11);
  net.InitOrthogonal(rng, g, 0.01);
  // 3 x 64: orthonormal rows; 64 x 128: rows; 128 x 5: columns.
  const Eigen::MatrixXd w0 = net.weight(0), w1 = net.weight(1), w2 = net.weight(2);
  BOOST_CHECK_LT((w0 * w0.transpose() - g * g * Eigen::MatrixXd::Identity(3, 3)).cwiseAbs().maxCoeff(), 1e-12);
  BOOST_CHECK_LT((w1 * w1.transpose() - g * g * Eigen::MatrixXd::Identity(64, 64)).cwiseAbs().maxCoeff(), 1e-12);
  BOOST_CHECK_LT((w2.transpose() * w2 - 1e-4 * Eigen::MatrixXd::Identity(5, 5)).cwiseAbs().maxCoeff(), 1e-12);
  for (int l = 0; l < 3; ++l) BOOST_CHECK(net.bias(l).isZero(0.0));
  // Square: both.
  Mlp sq({16, 16});
  sq.InitOrthogonal(rng, 1.0, 1.5);
  const Eigen::MatrixXd ws = sq.weight(0);
  BOOST_CHECK_LT((ws * ws.transpose() - 2.25 * Eigen::MatrixXd::Identity(16, 16)).cwiseAbs().maxCoeff(), 1e-12);
  BOOST_CHECK_LT((ws.transpose() * ws - 2.25 * Eigen::MatrixXd::Identity(16, 16)).cwiseAbs().maxCoeff(), 1e-12);
  // The sign fix makes the distribution symmetric: over many 1 x 1 layers (Q = +-1) both signs are equally
  // likely (a QR without the fix would give the sign of R's diagonal convention every time).
  int positive = 0;
  for (int i = 0; i < 400; ++i) {
    Mlp one({1, 1});
    one.InitOrthogonal(rng, 1.0, 1.0);
    BOOST_REQUIRE_EQUAL(std::abs(one.weight(0)(0, 0)), 1.0);
    positive += one.weight(0)(0, 0) > 0;
  }
  BOOST_CHECK(positive > 150 && positive < 250);  // binomial(400, 1/2): 5 standard deviations each side
}

BOOST_AUTO_TEST_CASE(the_same_seed_gives_the_same_init_another_seed_another) {
  Mlp a({2, 16, 16, 1}), b({2, 16, 16, 1}), c({2, 16, 16, 1});
  Rng ra(5), rb(5), rc(6);
  a.InitOrthogonal(ra, std::sqrt(2.0), 0.01);
  b.InitOrthogonal(rb, std::sqrt(2.0), 0.01);
  c.InitOrthogonal(rc, std::sqrt(2.0), 0.01);
  BOOST_CHECK(a.parameters() == b.parameters());
  BOOST_CHECK(a.parameters() != c.parameters());
  BOOST_CHECK_GT((a.weight(0) - c.weight(0)).norm(), 0.1);
}

BOOST_AUTO_TEST_CASE(adam_steps_match_the_formulas) {
  AdamOptions o;
  o.learning_rate = 0.1;
  o.beta1 = 0.8;
  o.beta2 = 0.95;
  o.eps = 1e-3;
  Adam adam(2, o);
  Eigen::VectorXd p(2);
  p << 1.0, -2.0;
  const double g[3][2] = {{0.5, -3.0}, {-0.25, 1.0}, {2.0, 0.0}};
  double hp[2] = {1.0, -2.0}, hm[2] = {0, 0}, hv[2] = {0, 0};
  for (int t = 1; t <= 3; ++t) {
    Eigen::VectorXd grad(2);
    grad << g[t - 1][0], g[t - 1][1];
    adam.Step(p, grad);
    for (int i = 0; i < 2; ++i) {
      const double b1 = 0.8, b2 = 0.95, gi = g[t - 1][i];
      hm[i] = b1 * hm[i] + (1 - b1) * gi;
      hv[i] = b2 * hv[i] + (1 - b2) * (gi * gi);
      const double mhat = hm[i] / (1 - std::pow(b1, t)), vhat = hv[i] / (1 - std::pow(b2, t));
      hp[i] -= 0.1 * mhat / (std::sqrt(vhat) + 1e-3);
      BOOST_CHECK_EQUAL(adam.first_moment()[i], hm[i]);
      BOOST_CHECK_EQUAL(adam.second_moment()[i], hv[i]);
      BOOST_CHECK_EQUAL(p[i], hp[i]);
    }
    BOOST_CHECK_EQUAL(adam.step(), t);
  }
  // The first step of Adam moves each parameter by learning_rate |g| / (|g| + eps) against the gradient's sign:
  // 0.1 * 0.5 / 0.501 and 0.1 * 3 / 3.001.
  Adam fresh(2, o);
  Eigen::VectorXd q(2);
  q << 1.0, -2.0;
  Eigen::VectorXd g0(2);
  g0 << 0.5, -3.0;
  fresh.Step(q, g0);
  BOOST_CHECK_LT(std::abs((1.0 - q[0]) - 0.1 * 0.5 / 0.501), 1e-15);
  BOOST_CHECK_LT(std::abs((q[1] + 2.0) - 0.1 * 3.0 / 3.001), 1e-15);
  // SetState restores a state: the next step is the same as the original's.
  Adam copy(2, o);
  copy.SetState(adam.first_moment(), adam.second_moment(), adam.step());
  Eigen::VectorXd pa = p, pb = p, g4(2);
  g4 << 0.1, 0.2;
  adam.Step(pa, g4);
  copy.Step(pb, g4);
  BOOST_CHECK(pa == pb);
}

BOOST_AUTO_TEST_CASE(adam_copies_give_the_formulas_doubles_at_every_length) {
  // Adam's update runs two or four parameters at a time (with a scalar tail): at lengths below, at and across
  // the vector widths, in every copy, each parameter and moment must be the double of the scalar formula above,
  // over steps whose gradients include zeros, tiny and huge values (and with the gradient stored in the
  // parameter vector itself, which the update reads before writing).
  AdamOptions o;
  o.learning_rate = 3e-4;
  o.beta1 = 0.9;
  o.beta2 = 0.999;
  o.eps = 1e-8;
  Rng rng(2026);
  const moeps::kernels::Isa automatic = moeps::kernels::ActiveIsa();
  for (const moeps::kernels::Isa isa : Copies()) {
    moeps::kernels::ForceIsa(isa);
    for (const long n : {1L, 2L, 3L, 4L, 5L, 7L, 8L, 9L, 33L, 4099L}) {
      BOOST_TEST_CONTEXT("copy " << moeps::kernels::IsaName(isa) << ", n = " << n) {
        Adam adam(n, o);
        Eigen::VectorXd p = rng.StandardNormal(static_cast<int>(n), 1).col(0);
        std::vector<double> hp(p.data(), p.data() + n), hm(static_cast<std::size_t>(n), 0.0), hv = hm;
        for (int t = 1; t <= 4; ++t) {
          Eigen::VectorXd grad = rng.StandardNormal(static_cast<int>(n), 1).col(0);
          for (long i = 0; i < n; i += 3) grad[i] *= (i % 2 == 0) ? 0.0 : 1e-200;
          if (n > 4) grad[n - 1] = 1e150;
          for (long i = 0; i < n; ++i) {
            const auto k = static_cast<std::size_t>(i);
            const double gi = grad[i];
            hm[k] = o.beta1 * hm[k] + (1 - o.beta1) * gi;
            hv[k] = o.beta2 * hv[k] + (1 - o.beta2) * (gi * gi);
            const double mhat = hm[k] / (1 - std::pow(o.beta1, t)), vhat = hv[k] / (1 - std::pow(o.beta2, t));
            hp[k] -= o.learning_rate * mhat / (std::sqrt(vhat) + o.eps);
          }
          adam.Step(p, grad);
          for (long i = 0; i < n; ++i) {
            const auto k = static_cast<std::size_t>(i);
            BOOST_REQUIRE_EQUAL(Bits(adam.first_moment()[i]), Bits(hm[k]));
            BOOST_REQUIRE_EQUAL(Bits(adam.second_moment()[i]), Bits(hv[k]));
            BOOST_REQUIRE_EQUAL(Bits(p[i]), Bits(hp[k]));
          }
        }
        // The gradient in the parameters' own storage: p becomes p - step(p), as with a copied gradient.
        Adam same(n, o), copied(n, o);
        Eigen::VectorXd a = p, b = p;
        const Eigen::VectorXd g = p;
        same.Step(a, a);
        copied.Step(b, g);
        for (long i = 0; i < n; ++i) BOOST_REQUIRE_EQUAL(Bits(a[i]), Bits(b[i]));
      }
    }
  }
  moeps::kernels::ForceIsa(automatic);
}

BOOST_AUTO_TEST_CASE(adam_fits_a_small_regression) {
  // 2-16-16-1 on y = sin(2 x0) cos(x1) over [-1.5, 1.5]^2 (256 samples, full batch, mean squared error). The
  // initial loss is the target's variance (about 0.22, the output gain is 0.01); 3,000 Adam steps at learning
  // rate 0.01 bring it below 2e-3 (this build reaches 9.2e-6 from 0.26; the bound leaves room for other compilers'
  // rounding, not for a broken gradient, which stays near the variance).
  Rng rng(21);
  const int n = 256;
  Eigen::MatrixXd x(n, 2), y(n, 1);
  for (int i = 0; i < n; ++i) {
    x(i, 0) = -1.5 + 3.0 * rng.Uniform();
    x(i, 1) = -1.5 + 3.0 * rng.Uniform();
    y(i, 0) = std::sin(2 * x(i, 0)) * std::cos(x(i, 1));
  }
  Mlp net({2, 16, 16, 1});
  net.InitOrthogonal(rng, std::sqrt(2.0), 0.01);
  AdamOptions o;
  o.learning_rate = 0.01;
  Adam adam(net.num_parameters(), o);
  Eigen::VectorXd grad;
  Eigen::MatrixXd dy;
  const auto loss = [&] { return (net.Forward(x) - y).squaredNorm() / n; };
  const double first = loss();
  double last = first;
  for (int it = 0; it < 3000; ++it) {
    const Eigen::MatrixXd& out = net.Forward(x);
    last = (out - y).squaredNorm() / n;
    dy = (2.0 / n) * (out - y);
    net.Backward(dy, &grad);
    moeps::ClipGradientNorm(grad, 10.0);
    adam.Step(net.mutable_parameters(), grad);
  }
  last = loss();
  BOOST_TEST_MESSAGE("regression: mse " << first << " -> " << last);
  BOOST_CHECK_GT(first, 0.1);
  BOOST_CHECK_LT(last, 2e-3);
}

BOOST_AUTO_TEST_CASE(clipping_keeps_the_direction_and_sets_the_norm) {
  Rng rng(31);
  const Eigen::VectorXd g0 = 5.0 * rng.StandardNormal(40, 1);
  Eigen::VectorXd g = g0;
  const double norm = moeps::ClipGradientNorm(g, 1.5);
  BOOST_CHECK_EQUAL(norm, g0.norm());
  BOOST_CHECK_LT(std::abs(g.norm() - 1.5), 4 * 1.5 * std::numeric_limits<double>::epsilon());
  BOOST_CHECK_LT(std::abs(g.dot(g0) / (g.norm() * g0.norm()) - 1.0), 1e-15);
  const double ratio = g[0] / g0[0];
  BOOST_CHECK_LT((g - ratio * g0).cwiseAbs().maxCoeff(), 1e-15);
  // A gradient within the limit is left alone.
  Eigen::VectorXd small = g0 / (2 * g0.norm());
  const Eigen::VectorXd before = small;
  BOOST_CHECK_EQUAL(moeps::ClipGradientNorm(small, 1.0), before.norm());
  BOOST_CHECK(small == before);
  BOOST_CHECK_EXCEPTION(moeps::ClipGradientNorm(small, 0.0), std::invalid_argument, MessageHas({"max_norm = 0"}));
  BOOST_CHECK_EXCEPTION(moeps::ClipGradientNorm(small, kNan), std::invalid_argument, MessageHas({"max_norm"}));
}

BOOST_AUTO_TEST_CASE(save_load_round_trips_bit_for_bit) {
  Mlp net = RandomNet({3, 7, 5, 2}, 41);
  AdamOptions o;
  o.learning_rate = 3e-4;
  o.beta2 = 0.9999;
  Adam adam(net.num_parameters(), o);
  Rng rng(42);
  for (int i = 0; i < 3; ++i) {
    net.Forward(rng.StandardNormal(4, 3));
    Eigen::VectorXd grad;
    net.Backward(rng.StandardNormal(4, 2), &grad);
    adam.Step(net.mutable_parameters(), grad);
  }
  // Values whose text form is special: -0, the smallest subnormal, a short decimal.
  net.mutable_bias(1)[2] = -0.0;
  net.mutable_bias(1)[3] = 4.9406564584124654e-324;
  net.mutable_bias(1)[4] = 0.1;
  const std::string text = moeps::SerializeMlp(net, adam);
  const moeps::MlpState back = moeps::ParseMlp(text, "block");
  BOOST_CHECK(back.net.sizes() == net.sizes());
  for (Eigen::Index i = 0; i < net.num_parameters(); ++i) {
    BOOST_REQUIRE_EQUAL(Bits(back.net.parameters()[i]), Bits(net.parameters()[i]));
    BOOST_REQUIRE_EQUAL(Bits(back.adam.first_moment()[i]), Bits(adam.first_moment()[i]));
    BOOST_REQUIRE_EQUAL(Bits(back.adam.second_moment()[i]), Bits(adam.second_moment()[i]));
  }
  BOOST_CHECK_EQUAL(back.adam.step(), 3);
  BOOST_CHECK_EQUAL(back.adam.options().learning_rate, 3e-4);
  BOOST_CHECK_EQUAL(back.adam.options().beta1, 0.9);
  BOOST_CHECK_EQUAL(back.adam.options().beta2, 0.9999);
  BOOST_CHECK_EQUAL(back.adam.options().eps, 1e-8);
  BOOST_CHECK_EQUAL(moeps::SerializeMlp(back.net, back.adam), text);
  // The shortest forms are used.
  BOOST_CHECK(text.find(" 0.1 ") != std::string::npos);
  BOOST_CHECK(text.find(" -0 ") != std::string::npos);
  BOOST_CHECK(text.find("adam_learning_rate 0.0003\n") != std::string::npos);
}

BOOST_AUTO_TEST_CASE(malformed_blocks_are_rejected_by_field) {
  Mlp net = RandomNet({2, 3, 1}, 51);  // 13 parameters
  const Adam adam(net.num_parameters(), AdamOptions{});
  const std::string good = moeps::SerializeMlp(net, adam);
  std::vector<std::string> lines;
  for (std::size_t p = 0, q; p < good.size(); p = q + 1) {
    q = good.find('\n', p);
    lines.push_back(good.substr(p, q - p));
  }
  BOOST_REQUIRE_EQUAL(lines.size(), 11u);
  const auto with = [&](std::size_t i, const std::string& line) {
    std::string s;
    for (std::size_t k = 0; k < lines.size(); ++k) s += (k == i ? line : lines[k]) + "\n";
    return s;
  };
  const auto rejects = [](const std::string& text, std::initializer_list<std::string> parts) {
    BOOST_CHECK_EXCEPTION(moeps::ParseMlp(text, "blk"), std::invalid_argument, MessageHas(parts));
  };
  const std::string zeros13 = " 0 0 0 0 0 0 0 0 0 0 0 0 0";
  rejects(with(0, "moeps-mixture 1"), {"blk: line 1", "not a moeps mlp block"});
  rejects(with(0, "moeps-mlp 2"), {"line 1", "format version 2"});
  rejects(with(1, "sizes 2 x 1"), {"line 2", "sizes[1] = 'x'"});
  rejects(with(1, "sizes 2 0 1"), {"line 2", "sizes[1]"});
  rejects(with(1, "sizes 2"), {"line 2", "'sizes' needs at least 2 values"});
  rejects(with(1, "sizes 2 4 1"), {"line 3", "'parameters' needs 17 values, found 13"});
  rejects(with(2, "parameters 1 2 3"), {"line 3", "'parameters' needs 13 values, found 3"});
  rejects(with(2, "parameters 1 2 nan 4 5 6 7 8 9 10 11 12 13"), {"line 3", "parameters(2) = 'nan'"});
  rejects(with(2, "parameters 1 2 3 4 5 6 7 8 9 10 11 12 inf"), {"line 3", "parameters(12) = 'inf'"});
  rejects(with(2, "parameters 1 2 3 4 abc 6 7 8 9 10 11 12 13"), {"line 3", "parameters(4) = 'abc'"});
  rejects(with(3, "adam_learning_rate -1"), {"line 4", "adam_learning_rate: learning_rate = -1"});
  rejects(with(3, "adam_learning_rate nan"), {"line 4", "adam_learning_rate = 'nan'"});
  rejects(with(4, "adam_beta1 1"), {"line 5", "beta1 = 1"});
  rejects(with(5, "adam_beta2 1.5"), {"line 6", "beta2 = 1.5"});
  rejects(with(6, "adam_eps 0"), {"line 7", "eps = 0"});
  rejects(with(7, "adam_step -1"), {"line 8", "adam_step"});
  rejects(with(7, "adam_step 1.5"), {"line 8", "adam_step"});
  rejects(with(8, "adam_first_moment" + zeros13.substr(2)), {"line 9", "'adam_first_moment' needs 13 values"});
  rejects(with(8, "adam_first_moment 0 0 0 0 0 0 0 0 0 0 0 nan 0"), {"line 9", "adam_first_moment(11) = 'nan'"});
  rejects(with(9, "adam_second_moment -1" + zeros13.substr(2)), {"line 10", "second_moment[0] = -1"});
  rejects(with(9, "adam_first_moment" + zeros13), {"line 10", "expected 'adam_second_moment'"});
  rejects(with(10, "ends"), {"line 11", "expected 'end'"});
  // Truncated: every proper prefix made of whole lines is rejected as truncated.
  for (std::size_t keep = 0; keep < lines.size(); ++keep) {
    std::string s;
    for (std::size_t k = 0; k < keep; ++k) s += lines[k] + "\n";
    rejects(s, {"truncated"});
  }
  // A line cut in the middle.
  rejects(good.substr(0, good.find("adam_second_moment") + 25), {"'adam_second_moment' needs 13 values"});
  BOOST_CHECK_NO_THROW(moeps::ParseMlp(good));
}

BOOST_AUTO_TEST_CASE(bad_arguments_name_the_field) {
  BOOST_CHECK_EXCEPTION(Mlp({2}), std::invalid_argument, MessageHas({"sizes.size() = 1"}));
  BOOST_CHECK_EXCEPTION(Mlp({2, 0, 1}), std::invalid_argument, MessageHas({"sizes[1] = 0"}));
  BOOST_CHECK_EXCEPTION(Mlp({-3, 1}), std::invalid_argument, MessageHas({"sizes[0] = -3"}));
  Mlp net({2, 4, 1});
  BOOST_CHECK_EXCEPTION(net.Backward(Eigen::MatrixXd::Zero(1, 1), nullptr), std::invalid_argument,
                        MessageHas({"Backward needs a Forward first"}));
  BOOST_CHECK_EXCEPTION(net.Forward(Eigen::MatrixXd::Zero(3, 3)), std::invalid_argument,
                        MessageHas({"x.cols() = 3", "input size 2"}));
  BOOST_CHECK_EXCEPTION(net.Forward(Eigen::MatrixXd::Zero(0, 2)), std::invalid_argument, MessageHas({"x.rows() = 0"}));
  net.Forward(Eigen::MatrixXd::Zero(3, 2));
  Eigen::VectorXd grad;
  BOOST_CHECK_EXCEPTION(net.Backward(Eigen::MatrixXd::Zero(2, 1), &grad), std::invalid_argument,
                        MessageHas({"dl_dy = 2 x 1", "must be 3 x 1"}));
  BOOST_CHECK_EXCEPTION(net.SetParameters(Eigen::VectorXd::Zero(3)), std::invalid_argument,
                        MessageHas({"parameters.size() = 3", "17"}));
  Eigen::VectorXd p = Eigen::VectorXd::Zero(17);
  p[4] = kInf;
  BOOST_CHECK_EXCEPTION(net.SetParameters(p), std::invalid_argument, MessageHas({"parameters[4] = inf"}));
  BOOST_CHECK_EXCEPTION(net.weight(2), std::invalid_argument, MessageHas({"layer = 2"}));
  Rng rng(1);
  BOOST_CHECK_EXCEPTION(net.InitOrthogonal(rng, kNan, 1.0), std::invalid_argument, MessageHas({"hidden_gain"}));
  AdamOptions o;
  o.eps = -1;
  BOOST_CHECK_EXCEPTION(Adam(3, o), std::invalid_argument, MessageHas({"eps = -1"}));
  Adam adam(3, AdamOptions{});
  Eigen::VectorXd q = Eigen::VectorXd::Zero(3);
  BOOST_CHECK_EXCEPTION(adam.Step(q, Eigen::VectorXd::Zero(2)), std::invalid_argument, MessageHas({"grad.size() = 2"}));
  BOOST_CHECK_EXCEPTION(adam.SetState(q, -Eigen::VectorXd::Ones(3), 1), std::invalid_argument,
                        MessageHas({"second_moment[0] = -1"}));
  BOOST_CHECK_EXCEPTION(moeps::SerializeMlp(net, adam), std::invalid_argument, MessageHas({"adam.size() = 3"}));
}
