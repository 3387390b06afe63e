#include "moeps/models/mlp.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#include <Eigen/QR>

#include "moeps/common/check.h"
#include "moeps/common/numbers.h"
#include "moeps/models/kernels.h"
#include "moeps/models/text_io.h"

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define MOEPS_MLP_X86 1
#define MOEPS_MLP_INLINE inline __attribute__((always_inline))
#else
#define MOEPS_MLP_X86 0
#define MOEPS_MLP_INLINE inline
#endif

namespace moeps {

namespace {

// Below this |x| tanh comes from its Taylor series; above it from 1 - 2 / (exp(2|x|) + 1). The cut is just
// above atanh(1/2) = 0.5493..., so on the exp side the result is >= 1/2 and the subtraction 1 - q (q <= 1/2)
// loses nothing: the error stays that of q (about 2 ulp of q, at most 1 ulp of the result) plus one rounding.
constexpr double kTanhSeriesCut = 0.55;

// tanh(x) = x + sum_{k>=1} c_k x^(2k+1) with c_k = 2^(2k+2) (2^(2k+2) - 1) B_(2k+2) / (2k+2)! (Bernoulli
// numbers B); the coefficients below are those exact rationals rounded to double. For |x| < 0.55 the terms
// after x^37 add less than 2^-56 relative to x (the ratio of successive terms tends to (2x / pi)^2 < 0.123).
// The x^3 term and beyond sum to less than 0.1 x there, so their rounding errors are damped tenfold and the
// result is within about 1 ulp.
constexpr double kTanhSeries[18] = {-0.33333333333333331,    0.13333333333333333,     -0.053968253968253971,
                                    0.021869488536155203,    -0.0088632355299021973,  0.0035921280365724811,
                                    -0.0014558343870513183,  0.00059002744094558595,  -0.00023912911424355248,
                                    9.6915379569294509e-05,  -3.9278323883316833e-05, 1.5918905069328964e-05,
                                    -6.4516892156554306e-06, 2.6147711512907546e-06,  -1.0597268320104654e-06,
                                    4.2949110782738057e-07,  -1.7406618963571648e-07, 7.0546369464009681e-08};

// Vectors of doubles (GCC/Clang vector extensions): two lanes (one SSE2 register) in the baseline copies below,
// four (one AVX register) in the AVX2 copies. Arithmetic on them is lane by lane, the same IEEE operation per
// lane as on a double (never fused: mlp.cc is compiled with -ffp-contract=off), so both copies give the same
// doubles. B holds the lanes' bits.
struct Lanes2 {
  static constexpr long kN = 2;
  using V = double __attribute__((vector_size(16)));
  using B = std::int64_t __attribute__((vector_size(16)));
};
struct Lanes4 {
  static constexpr long kN = 4;
  using V = double __attribute__((vector_size(32)));
  using B = std::int64_t __attribute__((vector_size(32)));
};

// A vector read from / written to any double address (no alignment beyond a double's): through memcpy, which
// the compilers turn into one unaligned vector load or store. (A vector typedef with a lowered alignment is
// GCC's form, but Clang's sanitizer still checks such accesses against the vector's natural alignment.)
template <typename V>
MOEPS_MLP_INLINE void Load(V* v, const double* p) {
  std::memcpy(v, p, sizeof *v);
}
template <typename V>
MOEPS_MLP_INLINE void Store(double* p, const V& v) {
  std::memcpy(p, &v, sizeof v);
}

// out[i] = tanh(x[i]) from e[i] = exp(2 |x[i]|), for i in [0, nb), L::kN at a time (the last group padded).
// Per lane: a = |x| (the sign bit cleared), the series a + (a s) p(s) with s = a^2 (Horner, a multiply then an
// add per coefficient), 1 - 2 / (e + 1), the series where a < kTanhSeriesCut, and the sign of x put back
// (copysign as bit operations). The result of each lane depends only on that lane's x and e, so a value gets
// the same double in any position of any batch. e = +inf (a > 354) gives 2 / inf = 0 and exactly 1; NaN
// propagates through e (a < cut is false for NaN).
template <typename L>
MOEPS_MLP_INLINE void TanhCombine(long nb, const double* x, const double* e, double* out) {
  using V = typename L::V;
  using B = typename L::B;
  constexpr long kN = L::kN;
  // Constants in every lane (a scalar with a vector broadcasts; c - 0 is c exactly).
  const B sign = B{} + std::numeric_limits<std::int64_t>::min();  // only the sign bit
  const V cut = kTanhSeriesCut - V{}, c17 = kTanhSeries[17] - V{};
  for (long i0 = 0; i0 < nb; i0 += kN) {
    const long m = std::min(kN, nb - i0);
    V xv, ev;
    if (m == kN) {
      Load(&xv, x + i0);
      Load(&ev, e + i0);
    } else {
      double xb[kN] = {}, eb[kN] = {};
      for (long r = 0; r < m; ++r) {
        xb[r] = x[i0 + r];
        eb[r] = e[i0 + r];
      }
      Load(&xv, xb);
      Load(&ev, eb);
    }
    const B xbits = reinterpret_cast<B>(xv);
    const V a = reinterpret_cast<V>(xbits & ~sign);
    const V s = a * a;
    V p = c17;
    for (int k = 16; k >= 0; --k) p = p * s + kTanhSeries[k];
    const V series = a + a * s * p;
    const V big = 1.0 - 2.0 / (ev + 1.0);
    const V mag = a < cut ? series : big;
    const V y = reinterpret_cast<V>((reinterpret_cast<B>(mag) & ~sign) | (xbits & sign));
    if (m == kN) {
      Store(out + i0, y);
    } else {
      for (long r = 0; r < m; ++r) out[i0 + r] = y[r];
    }
  }
}

// The baseline copies use the build's own instruction set: four lanes when that already has AVX2
// (MOEPS_NATIVE_ARCH=ON on such a machine, where kernels::ActiveIsa picks the baseline copy), else two.
#if defined(__AVX2__)
using BaselineLanes = Lanes4;
constexpr long kBaselineTileCols = 4;
#else
using BaselineLanes = Lanes2;
constexpr long kBaselineTileCols = 2;
#endif

void TanhCombineBaseline(long nb, const double* x, const double* e, double* out) {
  TanhCombine<BaselineLanes>(nb, x, e, out);
}

#if MOEPS_MLP_X86
__attribute__((target("avx2"))) void TanhCombineAvx2(long nb, const double* x, const double* e, double* out) {
  TanhCombine<Lanes4>(nb, x, e, out);
}
#endif

// Block length of the tanh (its exp scratch lives on the stack).
constexpr long kBlock = 64;

// z (n x cols, column-major, leading dimension n) = a w + 1 b^T for a (n x depth, column-major, leading dimension
// n), the weight w with entry (k, j) at w[k * wk + j * wj] and b (cols entries; null: 0). Every z(r, j) is
//   s = b_j;  s += a(r, 0) w(0, j);  s += a(r, 1) w(1, j);  ...  (k in order, one rounding per operation)
// whatever n is and wherever the row sits, so a row gives the same doubles alone or in a batch.
//
// All of it goes through register tiles of kTileRows rows x kCols columns: the tile's sums stay in vector
// registers for the whole k loop (each lane is one z(r, j), updated by a multiply and then an add), so a lane
// performs exactly the operations above. The columns beyond whole tiles take one-column tiles; the last rows
// (fewer than kTileRows) take partial tiles, whose missing lanes are loaded as 0 and never stored (lanes do
// not interact).
constexpr long kTileRows = 8;

// Rows [r0, r0 + rows) x columns [j0, j0 + kCols) of z; rows = kTileRows unless kPartial.
template <typename L, long kCols, bool kPartial>
MOEPS_MLP_INLINE void AffineTile(long n, long depth, long r0, long rows, long j0, const double* a, const double* w,
                                 long wk, long wj, const double* b, double* z) {
  using V = typename L::V;
  constexpr long kN = L::kN, kVecs = kTileRows / kN;
  V acc[kCols][kVecs];
  for (long j = 0; j < kCols; ++j) {
    // b_j in every lane: bj - 0 is bj exactly, -0 included (a + 0 would turn -0 into +0).
    const V bj = (b ? b[j0 + j] : 0.0) - V{};
    for (long v = 0; v < kVecs; ++v) acc[j][v] = bj;
  }
  const double* wt = w + j0 * wj;
  for (long k = 0; k < depth; ++k) {
    V ak[kVecs];
    if (kPartial) {
      double part[kTileRows] = {};
      for (long r = 0; r < rows; ++r) part[r] = a[k * n + r0 + r];
      for (long v = 0; v < kVecs; ++v) Load(&ak[v], part + kN * v);
    } else {
      for (long v = 0; v < kVecs; ++v) Load(&ak[v], a + k * n + r0 + kN * v);
    }
    for (long j = 0; j < kCols; ++j) {
      const double wkj = wt[k * wk + j * wj];
      for (long v = 0; v < kVecs; ++v) acc[j][v] += ak[v] * wkj;
    }
  }
  for (long j = 0; j < kCols; ++j) {
    double* zj = z + (j0 + j) * n + r0;
    if (kPartial) {
      for (long r = 0; r < rows; ++r) zj[r] = acc[j][r / kN][r % kN];
    } else {
      for (long v = 0; v < kVecs; ++v) Store(zj + kN * v, acc[j][v]);
    }
  }
}

template <typename L, long kCols, bool kPartial>
MOEPS_MLP_INLINE void AffineRows(long n, long depth, long cols, long r0, long rows, const double* a, const double* w,
                                 long wk, long wj, const double* b, double* z) {
  const long full_cols = cols - cols % kCols;
  for (long j0 = 0; j0 < full_cols; j0 += kCols)
    AffineTile<L, kCols, kPartial>(n, depth, r0, rows, j0, a, w, wk, wj, b, z);
  for (long j0 = full_cols; j0 < cols; ++j0) AffineTile<L, 1, kPartial>(n, depth, r0, rows, j0, a, w, wk, wj, b, z);
}

// kCols: the width of the main tiles (their sums take kCols * kTileRows / L::kN vector registers).
template <typename L, long kCols>
MOEPS_MLP_INLINE void AffineBody(long n, long depth, long cols, const double* a, const double* w, long wk, long wj,
                                 const double* b, double* z) {
  const long full_rows = n - n % kTileRows;
  for (long r0 = 0; r0 < full_rows; r0 += kTileRows)
    AffineRows<L, kCols, false>(n, depth, cols, r0, kTileRows, a, w, wk, wj, b, z);
  if (full_rows < n) AffineRows<L, kCols, true>(n, depth, cols, full_rows, n - full_rows, a, w, wk, wj, b, z);
}

// Baseline (SSE2, 16 registers of 2 doubles: tiles of 8 x 2, 8 registers of sums) and AVX2 (16 registers of 4:
// 8 x 4, again 8 registers of sums) copies of the same operations; the AVX2 one only multiplies and adds, it
// does not fuse them (no FMA), so both give the same doubles. The copy follows the kernels' instruction-set
// choice (models/kernels.h); a build whose own instruction set has AVX2 compiles the baseline copy with four
// lanes as well (see BaselineLanes).
void AffineBaseline(long n, long depth, long cols, const double* a, const double* w, long wk, long wj, const double* b,
                    double* z) {
  AffineBody<BaselineLanes, kBaselineTileCols>(n, depth, cols, a, w, wk, wj, b, z);
}

#if MOEPS_MLP_X86
__attribute__((target("avx2"))) void AffineAvx2(long n, long depth, long cols, const double* a, const double* w,
                                                long wk, long wj, const double* b, double* z) {
  AffineBody<Lanes4, 4>(n, depth, cols, a, w, wk, wj, b, z);
}
#endif

void Affine(long n, long depth, long cols, const double* a, const double* w, long wk, long wj, const double* b,
            double* z) {
#if MOEPS_MLP_X86
  if (kernels::ActiveIsa() == kernels::Isa::kAvx2) {
    AffineAvx2(n, depth, cols, a, w, wk, wj, b, z);
    return;
  }
#endif
  AffineBaseline(n, depth, cols, a, w, wk, wj, b, z);
}

void RequireFinite(const Eigen::Ref<const Eigen::VectorXd>& v, const char* field) {
  for (Eigen::Index i = 0; i < v.size(); ++i)
    MOEPS_REQUIRE(std::isfinite(v[i]), std::string(field) + "[" + std::to_string(i) + "]", v[i], "must be finite");
}

void AppendLine(std::string& out, const char* key, const Eigen::Ref<const Eigen::VectorXd>& v) {
  out += key;
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    out += ' ';
    AppendDouble(out, v[i]);
  }
  out += '\n';
}

constexpr const char* kMagic = "moeps-mlp";
constexpr int kVersion = 1;
constexpr long kMaxLayerSize = 100000;

}  // namespace

void Tanh(long n, const double* x, double* out) {
#if MOEPS_MLP_X86
  const bool avx2 = kernels::ActiveIsa() == kernels::Isa::kAvx2;
#endif
  double e[kBlock];
  for (long i0 = 0; i0 < n; i0 += kBlock) {
    const long nb = std::min(kBlock, n - i0);
    for (long i = 0; i < nb; ++i) e[i] = 2.0 * std::abs(x[i0 + i]);
    kernels::Exp(nb, e, e);
#if MOEPS_MLP_X86
    if (avx2) {
      TanhCombineAvx2(nb, x + i0, e, out + i0);
      continue;
    }
#endif
    TanhCombineBaseline(nb, x + i0, e, out + i0);
  }
}

double Tanh(double x) {
  double y = 0;
  Tanh(1, &x, &y);
  return y;
}

Mlp::Mlp(std::vector<int> sizes) : sizes_(std::move(sizes)) {
  MOEPS_REQUIRE(sizes_.size() >= 2, "sizes.size()", sizes_.size(), "an Mlp needs at least an input and an output size");
  for (std::size_t i = 0; i < sizes_.size(); ++i)
    MOEPS_REQUIRE(sizes_[i] >= 1 && sizes_[i] <= kMaxLayerSize, "sizes[" + std::to_string(i) + "]", sizes_[i],
                  "must be in [1, " + std::to_string(kMaxLayerSize) + "]");
  Eigen::Index total = 0;
  for (std::size_t l = 0; l + 1 < sizes_.size(); ++l) {
    offsets_.push_back(total);
    total += static_cast<Eigen::Index>(sizes_[l]) * sizes_[l + 1] + sizes_[l + 1];
  }
  params_ = Eigen::VectorXd::Zero(total);
  acts_.resize(sizes_.size());
  deltas_.resize(sizes_.size() - 1);
}

void Mlp::CheckLayer(int l) const {
  MOEPS_REQUIRE(l >= 0 && l < num_layers(), "layer", l, "must be in [0, " + std::to_string(num_layers()) + ")");
}

Eigen::Index Mlp::WeightOffset(int l) const { return offsets_[static_cast<std::size_t>(l)]; }

void Mlp::SetParameters(const Eigen::Ref<const Eigen::VectorXd>& p) {
  MOEPS_REQUIRE(p.size() == params_.size(), "parameters.size()", p.size(),
                "must be " + std::to_string(params_.size()) + " (num_parameters())");
  RequireFinite(p, "parameters");
  params_ = p;
}

Eigen::Map<const Eigen::MatrixXd> Mlp::weight(int l) const {
  CheckLayer(l);
  return {params_.data() + WeightOffset(l), sizes_[l], sizes_[l + 1]};
}

Eigen::Map<const Eigen::VectorXd> Mlp::bias(int l) const {
  CheckLayer(l);
  return {params_.data() + WeightOffset(l) + static_cast<Eigen::Index>(sizes_[l]) * sizes_[l + 1], sizes_[l + 1]};
}

Eigen::Map<Eigen::MatrixXd> Mlp::mutable_weight(int l) {
  CheckLayer(l);
  return {params_.data() + WeightOffset(l), sizes_[l], sizes_[l + 1]};
}

Eigen::Map<Eigen::VectorXd> Mlp::mutable_bias(int l) {
  CheckLayer(l);
  return {params_.data() + WeightOffset(l) + static_cast<Eigen::Index>(sizes_[l]) * sizes_[l + 1], sizes_[l + 1]};
}

void Mlp::InitOrthogonal(Rng& rng, double hidden_gain, double output_gain) {
  MOEPS_REQUIRE(std::isfinite(hidden_gain), "hidden_gain", hidden_gain, "must be finite");
  MOEPS_REQUIRE(std::isfinite(output_gain), "output_gain", output_gain, "must be finite");
  for (int l = 0; l < num_layers(); ++l) {
    const int r = sizes_[l], c = sizes_[l + 1];
    const int big = std::max(r, c), small = std::min(r, c);
    const Eigen::MatrixXd g = rng.StandardNormal(big, small);
    const Eigen::HouseholderQR<Eigen::MatrixXd> qr(g);
    Eigen::MatrixXd q = qr.householderQ() * Eigen::MatrixXd::Identity(big, small);
    // QR is unique only up to the signs of R's diagonal; fixing them (R_ii > 0) makes Q Haar-distributed.
    for (int j = 0; j < small; ++j)
      if (qr.matrixQR()(j, j) < 0) q.col(j) = -q.col(j);
    const double gain = l + 1 == num_layers() ? output_gain : hidden_gain;
    if (r >= c) mutable_weight(l) = gain * q;
    else mutable_weight(l) = gain * q.transpose();
    mutable_bias(l).setZero();
  }
}

const Eigen::MatrixXd& Mlp::Forward(const Eigen::Ref<const Eigen::MatrixXd>& x) {
  MOEPS_REQUIRE(num_layers() > 0, "Mlp", "empty", "Forward needs a network with sizes");
  MOEPS_REQUIRE(x.cols() == input_dim(), "x.cols()", x.cols(), "must be the input size " + std::to_string(input_dim()));
  MOEPS_REQUIRE(x.rows() >= 1, "x.rows()", x.rows(), "must be >= 1");
  const Eigen::Index n = x.rows();
  acts_[0] = x;  // resize() keeps the storage when the size is unchanged
  for (int l = 0; l < num_layers(); ++l) {
    Eigen::MatrixXd& z = acts_[static_cast<std::size_t>(l) + 1];
    z.resize(n, sizes_[l + 1]);
    const Eigen::MatrixXd& a = acts_[static_cast<std::size_t>(l)];
    const double* w = params_.data() + WeightOffset(l);
    Affine(n, sizes_[l], sizes_[l + 1], a.data(), w, 1, sizes_[l],
           w + static_cast<Eigen::Index>(sizes_[l]) * sizes_[l + 1], z.data());
    if (l + 1 < num_layers()) Tanh(z.size(), z.data(), z.data());
  }
  batch_ = n;
  return acts_.back();
}

void Mlp::Backward(const Eigen::Ref<const Eigen::MatrixXd>& dl_dy, Eigen::VectorXd* grad, Eigen::MatrixXd* dl_dx) {
  MOEPS_REQUIRE(batch_ > 0, "Mlp", "no forward pass", "Backward needs a Forward first");
  MOEPS_REQUIRE(dl_dy.rows() == batch_ && dl_dy.cols() == output_dim(), "dl_dy",
                std::to_string(dl_dy.rows()) + " x " + std::to_string(dl_dy.cols()),
                "must be " + std::to_string(batch_) + " x " + std::to_string(output_dim()) + " (the last Forward)");
  MOEPS_CHECK(grad != nullptr, "Backward needs a gradient output");
  const Eigen::Index n = batch_;
  grad->resize(params_.size());
  const int last = num_layers() - 1;
  deltas_[static_cast<std::size_t>(last)] = dl_dy;
  for (int l = last; l >= 0; --l) {
    const Eigen::MatrixXd& delta = deltas_[static_cast<std::size_t>(l)];
    const Eigen::MatrixXd& a = acts_[static_cast<std::size_t>(l)];
    const int in = sizes_[l], out = sizes_[l + 1];
    // dL/dW_l = A_l^T delta, dL/db_l = column sums of delta (sums over the samples). The weight gradient is the
    // same tiled product as the forward pass with the roles swapped: its rows are the in inputs, its depth the
    // n samples, so it reads A_l transposed (copied once into a buffer, in x n) and delta as the weight (entry
    // (r, j) at r + j * n). Each entry is summed over the samples in order.
    Eigen::Map<Eigen::MatrixXd> gw(grad->data() + WeightOffset(l), in, out);
    Eigen::Map<Eigen::VectorXd> gb(grad->data() + WeightOffset(l) + static_cast<Eigen::Index>(in) * out, out);
    transposed_.resize(in, n);
    transposed_.noalias() = a.transpose();
    Affine(in, n, out, transposed_.data(), delta.data(), 1, n, nullptr, gw.data());
    for (int j = 0; j < out; ++j) gb[j] = delta.col(j).sum();
    if (l == 0 && dl_dx == nullptr) break;
    // dL/dA_l = delta W_l^T; for a hidden layer's output (l > 0) times tanh' = 1 - A_l^2.
    Eigen::MatrixXd& prev = l > 0 ? deltas_[static_cast<std::size_t>(l) - 1] : *dl_dx;
    prev.resize(n, in);
    // prev(r, i) = sum_j delta(r, j) W_l(i, j): the weight read transposed, entry (j, i) at i + j * in.
    Affine(n, out, in, delta.data(), params_.data() + WeightOffset(l), in, 1, nullptr, prev.data());
    if (l > 0) prev.array() *= 1.0 - a.array().square();
  }
}

Adam::Adam(Eigen::Index n, const AdamOptions& options) : options_(options) {
  MOEPS_REQUIRE(n >= 0, "n", n, "must be >= 0");
  const AdamOptions& o = options;
  MOEPS_REQUIRE(std::isfinite(o.learning_rate) && o.learning_rate > 0, "learning_rate", o.learning_rate,
                "must be finite and > 0");
  MOEPS_REQUIRE(o.beta1 >= 0 && o.beta1 < 1, "beta1", o.beta1, "must be in [0, 1)");
  MOEPS_REQUIRE(o.beta2 >= 0 && o.beta2 < 1, "beta2", o.beta2, "must be in [0, 1)");
  MOEPS_REQUIRE(std::isfinite(o.eps) && o.eps > 0, "eps", o.eps, "must be finite and > 0");
  m_ = Eigen::VectorXd::Zero(n);
  v_ = Eigen::VectorXd::Zero(n);
}

void Adam::Step(Eigen::Ref<Eigen::VectorXd> params, const Eigen::Ref<const Eigen::VectorXd>& grad) {
  MOEPS_REQUIRE(params.size() == size(), "params.size()", params.size(), "must be " + std::to_string(size()));
  MOEPS_REQUIRE(grad.size() == size(), "grad.size()", grad.size(), "must be " + std::to_string(size()));
  ++step_;
  const AdamOptions& o = options_;
  const double t = static_cast<double>(step_);
  const double c1 = 1.0 - std::pow(o.beta1, t);
  const double c2 = 1.0 - std::pow(o.beta2, t);
  for (Eigen::Index i = 0; i < size(); ++i) {
    const double g = grad[i];
    m_[i] = o.beta1 * m_[i] + (1.0 - o.beta1) * g;
    v_[i] = o.beta2 * v_[i] + (1.0 - o.beta2) * (g * g);
    params[i] -= o.learning_rate * (m_[i] / c1) / (std::sqrt(v_[i] / c2) + o.eps);
  }
}

void Adam::SetState(const Eigen::Ref<const Eigen::VectorXd>& m, const Eigen::Ref<const Eigen::VectorXd>& v, long step) {
  MOEPS_REQUIRE(m.size() == size(), "first_moment.size()", m.size(), "must be " + std::to_string(size()));
  MOEPS_REQUIRE(v.size() == size(), "second_moment.size()", v.size(), "must be " + std::to_string(size()));
  MOEPS_REQUIRE(step >= 0, "step", step, "must be >= 0");
  RequireFinite(m, "first_moment");
  RequireFinite(v, "second_moment");
  for (Eigen::Index i = 0; i < v.size(); ++i)
    MOEPS_REQUIRE(v[i] >= 0, "second_moment[" + std::to_string(i) + "]", v[i], "must be >= 0");
  m_ = m;
  v_ = v;
  step_ = step;
}

double ClipGradientNorm(Eigen::Ref<Eigen::VectorXd> grad, double max_norm) {
  MOEPS_REQUIRE(std::isfinite(max_norm) && max_norm > 0, "max_norm", max_norm, "must be finite and > 0");
  const double norm = grad.norm();
  if (std::isfinite(norm) && norm > max_norm) grad *= max_norm / norm;
  return norm;
}

std::string SerializeMlp(const Mlp& net, const Adam& adam) {
  MOEPS_REQUIRE(adam.size() == net.num_parameters(), "adam.size()", adam.size(),
                "must be the network's num_parameters() " + std::to_string(net.num_parameters()));
  MOEPS_REQUIRE(net.num_layers() > 0, "net", "empty", "an Mlp without sizes cannot be saved");
  std::string out;
  out.reserve(static_cast<std::size_t>(net.num_parameters()) * 3 * 24 + 256);
  out += kMagic;
  out += ' ';
  out += std::to_string(kVersion);
  out += "\nsizes";
  for (int s : net.sizes()) out += ' ' + std::to_string(s);
  out += '\n';
  AppendLine(out, "parameters", net.parameters());
  const AdamOptions& o = adam.options();
  const auto one = [&out](const char* key, double x) {
    out += key;
    out += ' ';
    AppendDouble(out, x);
    out += '\n';
  };
  one("adam_learning_rate", o.learning_rate);
  one("adam_beta1", o.beta1);
  one("adam_beta2", o.beta2);
  one("adam_eps", o.eps);
  out += "adam_step " + std::to_string(adam.step()) + '\n';
  AppendLine(out, "adam_first_moment", adam.first_moment());
  AppendLine(out, "adam_second_moment", adam.second_moment());
  out += "end\n";
  return out;
}

MlpState ParseMlp(const std::string& text, const std::string& source) {
  TextReader r(text, source);
  {
    const std::vector<std::string> head = r.Next("'" + std::string(kMagic) + " " + std::to_string(kVersion) + "'");
    if (head.size() != 2 || head[0] != kMagic)
      r.Fail("not a moeps mlp block (first line must be '" + std::string(kMagic) + " <version>')");
    const long version = r.Integer("version", head[1], 0, 1000000);
    if (version != kVersion)
      r.Fail("format version " + std::to_string(version) + " is not supported (this build reads version " +
             std::to_string(kVersion) + ")");
  }
  const std::vector<std::string> size_tokens = r.Expect("sizes", -1);
  if (size_tokens.size() < 2)
    r.Fail("'sizes' needs at least 2 values (input and output), found " + std::to_string(size_tokens.size()));
  std::vector<int> sizes;
  for (std::size_t i = 0; i < size_tokens.size(); ++i)
    sizes.push_back(static_cast<int>(r.Integer("sizes[" + std::to_string(i) + "]", size_tokens[i], 1, kMaxLayerSize)));
  MlpState s;
  s.net = Mlp(sizes);
  const Eigen::Index p = s.net.num_parameters();
  const Eigen::VectorXd params = r.ExpectMatrix("parameters", 1, p).transpose();
  s.net.SetParameters(params);
  // Each option is checked on its own line (the others still hold their valid defaults), so an error names it.
  AdamOptions o;
  const auto option = [&r, &o](const char* key, double* field) {
    *field = r.Number(key, r.Expect(key, 1)[0], NonFinite::kReject);
    r.Checked(key, [&o] { return Adam(0, o); });
  };
  option("adam_learning_rate", &o.learning_rate);
  option("adam_beta1", &o.beta1);
  option("adam_beta2", &o.beta2);
  option("adam_eps", &o.eps);
  s.adam = Adam(p, o);
  const long step = r.ExpectInteger("adam_step", 0, std::numeric_limits<long>::max());
  const Eigen::VectorXd m = r.ExpectMatrix("adam_first_moment", 1, p).transpose();
  const Eigen::VectorXd v = r.ExpectMatrix("adam_second_moment", 1, p).transpose();
  r.Checked("adam state", [&] {
    s.adam.SetState(m, v, step);
    return 0;
  });
  if (r.Expect("end", 0).size() != 0) r.Fail("expected 'end'");
  return s;
}

}  // namespace moeps
