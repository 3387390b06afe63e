#include "moeps/models/mlp.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/QR>

#include "moeps/common/check.h"
#include "moeps/common/numbers.h"
#include "moeps/models/kernels.h"
#include "moeps/models/text_io.h"

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define MOEPS_MLP_X86 1
#define MOEPS_MLP_INLINE inline __attribute__((always_inline))
#include <immintrin.h>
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

// The sign of x (its bits) put on mag: copysign as bit operations.
template <typename L>
MOEPS_MLP_INLINE void PutSign(typename L::V* mag, const typename L::B& xbits) {
  using V = typename L::V;
  using B = typename L::B;
  const B sign = B{} + std::numeric_limits<std::int64_t>::min();  // only the sign bit
  *mag = reinterpret_cast<V>((reinterpret_cast<B>(*mag) & ~sign) | (xbits & sign));
}

// Groups of kTanhGroup vectors go through the series side by side: each lane's Horner chain is a sequence of
// dependent multiplies and adds, and interleaving independent chains keeps the arithmetic units busy.
constexpr long kTanhGroup = 4;

// The two halves of the tanh, each on a packed array of arguments that all take it (Tanh below sorts a block's
// arguments into the two), L::kN at a time, the last group padded with zeros that are never stored. Per lane:
// a = |x| (the sign bit cleared), then
//   small (a < kTanhSeriesCut): the series a + (a s) p(s) with s = a^2 (Horner, a multiply then an add per
//     coefficient);
//   large (a >= kTanhSeriesCut, or NaN): 1 - 2 / (e + 1) from e = exp(2a) (kernels::Exp);
// and the sign of x put back (copysign as bit operations). A lane's result depends only on its own x, so a
// value gets the same double in any position of any batch. e = +inf (a > 354) gives 2 / inf = 0 and exactly 1;
// NaN propagates through e.
template <typename L>
MOEPS_MLP_INLINE void TanhSmall(long nb, const double* x, double* out) {
  using V = typename L::V;
  using B = typename L::B;
  constexpr long kN = L::kN, kG = kTanhGroup, kStep = kN * kG;
  const B sign = B{} + std::numeric_limits<std::int64_t>::min();
  // Constants in every lane (a scalar with a vector broadcasts; c - 0 is c exactly).
  const V c17 = kTanhSeries[17] - V{};
  for (long i0 = 0; i0 < nb; i0 += kStep) {
    const long m = std::min(kStep, nb - i0);
    double buf[kStep];
    const double* src = x + i0;
    if (m < kStep) {
      for (long r = 0; r < kStep; ++r) buf[r] = r < m ? src[r] : 0.0;
      src = buf;
    }
    B xbits[kG];
    V a[kG], s[kG], p[kG];
    for (long g = 0; g < kG; ++g) {
      V xv;
      Load(&xv, src + g * kN);
      xbits[g] = reinterpret_cast<B>(xv);
      a[g] = reinterpret_cast<V>(xbits[g] & ~sign);
      s[g] = a[g] * a[g];
      p[g] = c17;
    }
    for (int k = 16; k >= 0; --k)
      for (long g = 0; g < kG; ++g) p[g] = p[g] * s[g] + kTanhSeries[k];
    double* dst = m < kStep ? buf : out + i0;
    for (long g = 0; g < kG; ++g) {
      V y = a[g] + a[g] * s[g] * p[g];
      PutSign<L>(&y, xbits[g]);
      Store(dst + g * kN, y);
    }
    if (m < kStep)
      for (long r = 0; r < m; ++r) out[i0 + r] = buf[r];
  }
}

template <typename L>
MOEPS_MLP_INLINE void TanhLarge(long nb, const double* x, const double* e, double* out) {
  using V = typename L::V;
  using B = typename L::B;
  constexpr long kN = L::kN;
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
    V y = 1.0 - 2.0 / (ev + 1.0);
    PutSign<L>(&y, reinterpret_cast<B>(xv));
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

void TanhSmallBaseline(long nb, const double* x, double* out) { TanhSmall<BaselineLanes>(nb, x, out); }
void TanhLargeBaseline(long nb, const double* x, const double* e, double* out) {
  TanhLarge<BaselineLanes>(nb, x, e, out);
}

#if MOEPS_MLP_X86
__attribute__((target("avx2"))) void TanhSmallAvx2(long nb, const double* x, double* out) {
  TanhSmall<Lanes4>(nb, x, out);
}
__attribute__((target("avx2"))) void TanhLargeAvx2(long nb, const double* x, const double* e, double* out) {
  TanhLarge<Lanes4>(nb, x, e, out);
}
#endif

// Block length of the tanh (its scratch lives on the stack).
constexpr long kBlock = 256;

// The scalar way to sort a block's arguments for Tanh below (the baseline copy): the arguments that take the
// series go to xs, the others to xl, in order, without branches; is / il remember where each came from.
MOEPS_MLP_INLINE void SortScalar(long nb, const double* x, double* xs, int* is, long* ns_out, double* xl, int* il,
                                 long* nl_out) {
  long ns = 0, nl = 0;
  for (long i = 0; i < nb; ++i) {
    const double v = x[i];
    const long f = std::abs(v) < kTanhSeriesCut ? 1 : 0;  // 0 for NaN
    xs[ns] = v;
    is[ns] = static_cast<int>(i);
    xl[nl] = v;
    il[nl] = static_cast<int>(i);
    ns += f;
    nl += 1 - f;
  }
  *ns_out = ns;
  *nl_out = nl;
}

#if MOEPS_MLP_X86
// The AVX2 way, four arguments at a time: the lanes that take the series (a 4-bit mask m) are moved to the
// front of a vector by a permutation from kSort and stored at the end of xs, the others likewise at the end of
// xl; the masks are kept, and Unsort puts the results back with the inverse permutations and a blend. Only
// data moves, so the values are those of the scalar way.
struct SortTables {
  std::int32_t compress[16][8];  // lanes with bit l of m set, to the front (32-bit halves of the doubles)
  std::int32_t expand[16][8];    // the inverse: front lanes to the set lanes
  std::int64_t blend[16][4];     // -1 in the lanes of m
};
constexpr SortTables MakeSortTables() {
  SortTables t{};
  for (int m = 0; m < 16; ++m) {
    int k = 0;
    for (int l = 0; l < 4; ++l) {
      if (((m >> l) & 1) == 0) continue;
      t.compress[m][2 * k] = 2 * l;
      t.compress[m][2 * k + 1] = 2 * l + 1;
      t.expand[m][2 * l] = 2 * k;
      t.expand[m][2 * l + 1] = 2 * k + 1;
      t.blend[m][l] = -1;
      ++k;
    }
  }
  return t;
}
constexpr SortTables kSort = MakeSortTables();

// nb arguments, padded to whole vectors with zeros (which take the series; their results are never stored).
// xs and xl need room for nb + 4 values, masks for (nb + 3) / 4.
__attribute__((target("avx2,popcnt"))) void SortAvx2(long nb, const double* x, double* xs, long* ns_out, double* xl,
                                                     long* nl_out, unsigned char* masks) {
  const __m256d cut = _mm256_set1_pd(kTanhSeriesCut);
  const __m256d abs_mask = _mm256_castsi256_pd(_mm256_set1_epi64x(std::numeric_limits<std::int64_t>::max()));
  long ns = 0, nl = 0;
  for (long i = 0; i < nb; i += 4) {
    __m256d v;
    if (i + 4 <= nb) {
      v = _mm256_loadu_pd(x + i);
    } else {
      double pad[4] = {};
      for (long r = 0; r < nb - i; ++r) pad[r] = x[i + r];
      v = _mm256_loadu_pd(pad);
    }
    // |x| < cut, false for NaN (an ordered comparison).
    const int m = _mm256_movemask_pd(_mm256_cmp_pd(_mm256_and_pd(v, abs_mask), cut, _CMP_LT_OQ));
    masks[i / 4] = static_cast<unsigned char>(m);
    const __m256i vi = _mm256_castpd_si256(v);
    const __m256i cs = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(kSort.compress[m]));
    const __m256i cl = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(kSort.compress[m ^ 15]));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(xs + ns), _mm256_permutevar8x32_epi32(vi, cs));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(xl + nl), _mm256_permutevar8x32_epi32(vi, cl));
    const int c = __builtin_popcount(static_cast<unsigned>(m));
    ns += c;
    nl += 4 - c;
  }
  *ns_out = ns;
  *nl_out = nl;
}

// out[i] for i in [0, nb) from the sorted results ys (series) and yl (the rest) and the masks of SortAvx2. Reads
// up to 4 values past the end of ys and yl (set by the caller, never used).
__attribute__((target("avx2,popcnt"))) void UnsortAvx2(long nb, const double* ys, const double* yl,
                                                       const unsigned char* masks, double* out) {
  long ks = 0, kl = 0;
  for (long i = 0; i < nb; i += 4) {
    const int m = masks[i / 4];
    const __m256i es = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(kSort.expand[m]));
    const __m256i el = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(kSort.expand[m ^ 15]));
    const __m256i s = _mm256_permutevar8x32_epi32(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(ys + ks)), es);
    const __m256i l = _mm256_permutevar8x32_epi32(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(yl + kl)), el);
    const __m256d b = _mm256_castsi256_pd(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(kSort.blend[m])));
    const __m256d y = _mm256_blendv_pd(_mm256_castsi256_pd(l), _mm256_castsi256_pd(s), b);
    if (i + 4 <= nb) {
      _mm256_storeu_pd(out + i, y);
    } else {
      double part[4];
      _mm256_storeu_pd(part, y);
      for (long r = 0; r < nb - i; ++r) out[i + r] = part[r];
    }
    const int c = __builtin_popcount(static_cast<unsigned>(m));
    ks += c;
    kl += 4 - c;
  }
}
#endif

// z (n x cols, column-major, leading dimension n) = a w + 1 b^T for a (n x depth, column-major, leading dimension
// n), the weight w with entry (k, j) at w[k * wk + j * wj] and b (cols entries; null: 0). Every z(r, j) is
//   s = b_j;  s += a(r, 0) w(0, j);  s += a(r, 1) w(1, j);  ...  (k in order, one rounding per operation)
// whatever n is and wherever the row sits, so a row gives the same doubles alone or in a batch.
//
// All of it goes through register tiles of kTileRows rows x kCols columns: the tile's sums stay in vector
// registers for the whole k loop (each lane is one z(r, j), updated by a multiply and then an add), so a lane
// performs exactly the operations above. The columns beyond whole tiles take one-column tiles. The last rows
// (fewer than kTileRows) are copied once into a zero-padded tile-high buffer (scratch) and computed there like
// whole tiles; only their real rows are copied out (lanes do not interact, so the padding changes nothing).
constexpr long kTileRows = 8;

// Rows [r0, r0 + kTileRows) x columns [j0, j0 + kCols) of z; a and z have leading dimension n.
template <typename L, long kCols>
MOEPS_MLP_INLINE void AffineTile(long n, long depth, long r0, long j0, const double* a, const double* w, long wk,
                                 long wj, const double* b, double* z) {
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
    for (long v = 0; v < kVecs; ++v) Load(&ak[v], a + k * n + r0 + kN * v);
    for (long j = 0; j < kCols; ++j) {
      const double wkj = wt[k * wk + j * wj];
      for (long v = 0; v < kVecs; ++v) acc[j][v] += ak[v] * wkj;
    }
  }
  for (long j = 0; j < kCols; ++j) {
    double* zj = z + (j0 + j) * n + r0;
    for (long v = 0; v < kVecs; ++v) Store(zj + kN * v, acc[j][v]);
  }
}

template <typename L, long kCols>
MOEPS_MLP_INLINE void AffineRows(long n, long depth, long cols, long r0, const double* a, const double* w, long wk,
                                 long wj, const double* b, double* z) {
  const long full_cols = cols - cols % kCols;
  for (long j0 = 0; j0 < full_cols; j0 += kCols) AffineTile<L, kCols>(n, depth, r0, j0, a, w, wk, wj, b, z);
  for (long j0 = full_cols; j0 < cols; ++j0) AffineTile<L, 1>(n, depth, r0, j0, a, w, wk, wj, b, z);
}

// kCols: the width of the main tiles (their sums take kCols * kTileRows / L::kN vector registers).
template <typename L, long kCols>
MOEPS_MLP_INLINE void AffineBody(long n, long depth, long cols, const double* a, const double* w, long wk, long wj,
                                 const double* b, double* z, double* pad_a, double* pad_z) {
  const long full_rows = n - n % kTileRows;
  for (long r0 = 0; r0 < full_rows; r0 += kTileRows) AffineRows<L, kCols>(n, depth, cols, r0, a, w, wk, wj, b, z);
  if (full_rows == n) return;
  const long rows = n - full_rows;
  for (long k = 0; k < depth; ++k)
    for (long r = 0; r < kTileRows; ++r) pad_a[k * kTileRows + r] = r < rows ? a[k * n + full_rows + r] : 0.0;
  AffineRows<L, kCols>(kTileRows, depth, cols, 0, pad_a, w, wk, wj, b, pad_z);
  for (long j = 0; j < cols; ++j)
    for (long r = 0; r < rows; ++r) z[j * n + full_rows + r] = pad_z[j * kTileRows + r];
}

// Baseline (SSE2, 16 registers of 2 doubles: tiles of 8 x 2, 8 registers of sums) and AVX2 (16 registers of 4:
// 8 x 4, again 8 registers of sums) copies of the same operations; the AVX2 one only multiplies and adds, it
// does not fuse them (no FMA), so both give the same doubles. The copy follows the kernels' instruction-set
// choice (models/kernels.h); a build whose own instruction set has AVX2 compiles the baseline copy with four
// lanes as well (see BaselineLanes).
void AffineBaseline(long n, long depth, long cols, const double* a, const double* w, long wk, long wj, const double* b,
                    double* z, double* pad_a, double* pad_z) {
  AffineBody<BaselineLanes, kBaselineTileCols>(n, depth, cols, a, w, wk, wj, b, z, pad_a, pad_z);
}

#if MOEPS_MLP_X86
__attribute__((target("avx2"))) void AffineAvx2(long n, long depth, long cols, const double* a, const double* w,
                                                long wk, long wj, const double* b, double* z, double* pad_a,
                                                double* pad_z) {
  AffineBody<Lanes4, 4>(n, depth, cols, a, w, wk, wj, b, z, pad_a, pad_z);
}
#endif

// scratch: the padded last rows (resized as needed, kept for the next call).
void Affine(long n, long depth, long cols, const double* a, const double* w, long wk, long wj, const double* b,
            double* z, std::vector<double>* scratch) {
  double* pad_a = nullptr;
  double* pad_z = nullptr;
  if (n % kTileRows != 0) {
    const std::size_t need = static_cast<std::size_t>(kTileRows) * static_cast<std::size_t>(depth + cols);
    if (scratch->size() < need) scratch->resize(need);
    pad_a = scratch->data();
    pad_z = pad_a + kTileRows * depth;
  }
#if MOEPS_MLP_X86
  if (kernels::ActiveIsa() == kernels::Isa::kAvx2) {
    AffineAvx2(n, depth, cols, a, w, wk, wj, b, z, pad_a, pad_z);
    return;
  }
#endif
  AffineBaseline(n, depth, cols, a, w, wk, wj, b, z, pad_a, pad_z);
}

// Adam's element update, the same IEEE operations per element in every copy (correctly rounded multiplies,
// adds, divisions and square roots, never fused), so the copies give the same doubles:
//   m = beta1 m + (1 - beta1) g,   v = beta2 v + (1 - beta2) (g g),
//   p = p - (learning_rate (m / c1)) / (sqrt(v / c2) + eps).
// The scalar loop's three divisions and square root per parameter were a third of an expert-sized training
// step; the copies below do them two (SSE2) or four (AVX2) at a time. Element i reads and writes only index i,
// so p and g may be the same array.
struct AdamConstants {
  double beta1, beta2, one_minus_beta1, one_minus_beta2, c1, c2, learning_rate, eps;
};

MOEPS_MLP_INLINE void AdamScalar(long i0, long n, double* p, const double* g, double* m, double* v,
                                 const AdamConstants& k) {
  for (long i = i0; i < n; ++i) {
    const double gi = g[i];
    m[i] = k.beta1 * m[i] + k.one_minus_beta1 * gi;
    v[i] = k.beta2 * v[i] + k.one_minus_beta2 * (gi * gi);
    p[i] = p[i] - k.learning_rate * (m[i] / k.c1) / (std::sqrt(v[i] / k.c2) + k.eps);
  }
}

#if MOEPS_MLP_X86
void AdamSse2(long n, double* p, const double* g, double* m, double* v, const AdamConstants& k) {
  const __m128d b1 = _mm_set1_pd(k.beta1), b2 = _mm_set1_pd(k.beta2), ob1 = _mm_set1_pd(k.one_minus_beta1),
                ob2 = _mm_set1_pd(k.one_minus_beta2), c1 = _mm_set1_pd(k.c1), c2 = _mm_set1_pd(k.c2),
                lr = _mm_set1_pd(k.learning_rate), eps = _mm_set1_pd(k.eps);
  long i = 0;
  for (; i + 2 <= n; i += 2) {
    const __m128d gi = _mm_loadu_pd(g + i);
    const __m128d mi = _mm_add_pd(_mm_mul_pd(b1, _mm_loadu_pd(m + i)), _mm_mul_pd(ob1, gi));
    const __m128d vi = _mm_add_pd(_mm_mul_pd(b2, _mm_loadu_pd(v + i)), _mm_mul_pd(ob2, _mm_mul_pd(gi, gi)));
    _mm_storeu_pd(m + i, mi);
    _mm_storeu_pd(v + i, vi);
    const __m128d step =
        _mm_div_pd(_mm_mul_pd(lr, _mm_div_pd(mi, c1)), _mm_add_pd(_mm_sqrt_pd(_mm_div_pd(vi, c2)), eps));
    _mm_storeu_pd(p + i, _mm_sub_pd(_mm_loadu_pd(p + i), step));
  }
  AdamScalar(i, n, p, g, m, v, k);
}

__attribute__((target("avx2"))) void AdamAvx2(long n, double* p, const double* g, double* m, double* v,
                                              const AdamConstants& k) {
  const __m256d b1 = _mm256_set1_pd(k.beta1), b2 = _mm256_set1_pd(k.beta2), ob1 = _mm256_set1_pd(k.one_minus_beta1),
                ob2 = _mm256_set1_pd(k.one_minus_beta2), c1 = _mm256_set1_pd(k.c1), c2 = _mm256_set1_pd(k.c2),
                lr = _mm256_set1_pd(k.learning_rate), eps = _mm256_set1_pd(k.eps);
  long i = 0;
  for (; i + 4 <= n; i += 4) {
    const __m256d gi = _mm256_loadu_pd(g + i);
    const __m256d mi = _mm256_add_pd(_mm256_mul_pd(b1, _mm256_loadu_pd(m + i)), _mm256_mul_pd(ob1, gi));
    const __m256d vi =
        _mm256_add_pd(_mm256_mul_pd(b2, _mm256_loadu_pd(v + i)), _mm256_mul_pd(ob2, _mm256_mul_pd(gi, gi)));
    _mm256_storeu_pd(m + i, mi);
    _mm256_storeu_pd(v + i, vi);
    const __m256d step = _mm256_div_pd(_mm256_mul_pd(lr, _mm256_div_pd(mi, c1)),
                                       _mm256_add_pd(_mm256_sqrt_pd(_mm256_div_pd(vi, c2)), eps));
    _mm256_storeu_pd(p + i, _mm256_sub_pd(_mm256_loadu_pd(p + i), step));
  }
  AdamScalar(i, n, p, g, m, v, k);
}
#endif

// The copy follows the kernels' instruction-set choice (models/kernels.h), as Affine and Tanh do.
void AdamUpdate(long n, double* p, const double* g, double* m, double* v, const AdamConstants& k) {
#if MOEPS_MLP_X86
  if (kernels::ActiveIsa() == kernels::Isa::kAvx2) {
    AdamAvx2(n, p, g, m, v, k);
  } else {
    AdamSse2(n, p, g, m, v, k);
  }
#else
  AdamScalar(0, n, p, g, m, v, k);
#endif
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
  // Each block's arguments are sorted (in order) into those that take the series and the rest, so that each
  // half is computed only where it is used; the results go back to their places. The whole block is read
  // before any of it is written, so out may be x.
  double xs[kBlock + 4], xl[kBlock + 4], e[kBlock + 4];
  for (long i0 = 0; i0 < n; i0 += kBlock) {
    const long nb = std::min(kBlock, n - i0);
    double* o = out + i0;
    long ns = 0, nl = 0;
#if MOEPS_MLP_X86
    if (avx2) {
      unsigned char masks[kBlock / 4];
      SortAvx2(nb, x + i0, xs, &ns, xl, &nl, masks);
      for (long i = 0; i < nl; ++i) e[i] = 2.0 * std::abs(xl[i]);
      kernels::Exp(nl, e, e);
      TanhLargeAvx2(nl, xl, e, e);
      TanhSmallAvx2(ns, xs, xs);
      for (long i = 0; i < 4; ++i) xs[ns + i] = e[nl + i] = 0.0;  // read by UnsortAvx2, not used
      UnsortAvx2(nb, xs, e, masks, o);
      continue;
    }
#endif
    int is[kBlock], il[kBlock];
    SortScalar(nb, x + i0, xs, is, &ns, xl, il, &nl);
    for (long i = 0; i < nl; ++i) e[i] = 2.0 * std::abs(xl[i]);
    kernels::Exp(nl, e, e);
    TanhLargeBaseline(nl, xl, e, e);
    TanhSmallBaseline(ns, xs, xs);
    for (long i = 0; i < nl; ++i) o[il[i]] = e[i];
    for (long i = 0; i < ns; ++i) o[is[i]] = xs[i];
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
           w + static_cast<Eigen::Index>(sizes_[l]) * sizes_[l + 1], z.data(), &pad_);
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
    // A_l^T in blocks of 8 samples: each read is a run of 8 consecutive samples of one unit, the writes stay
    // within 8 columns of the copy (a column-by-column copy strides through all of A_l for every sample).
    double* t = transposed_.data();
    const double* src = a.data();
    for (Eigen::Index r0 = 0; r0 < n; r0 += 8) {
      const Eigen::Index r1 = std::min<Eigen::Index>(n, r0 + 8);
      for (int i = 0; i < in; ++i)
        for (Eigen::Index r = r0; r < r1; ++r) t[r * in + i] = src[r + i * n];
    }
    Affine(in, n, out, transposed_.data(), delta.data(), 1, n, nullptr, gw.data(), &pad_);
    for (int j = 0; j < out; ++j) gb[j] = delta.col(j).sum();
    if (l == 0 && dl_dx == nullptr) break;
    // dL/dA_l = delta W_l^T; for a hidden layer's output (l > 0) times tanh' = 1 - A_l^2.
    Eigen::MatrixXd& prev = l > 0 ? deltas_[static_cast<std::size_t>(l) - 1] : *dl_dx;
    prev.resize(n, in);
    // prev(r, i) = sum_j delta(r, j) W_l(i, j): the weight read transposed, entry (j, i) at i + j * in.
    Affine(n, out, in, delta.data(), params_.data() + WeightOffset(l), in, 1, nullptr, prev.data(), &pad_);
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
  AdamConstants k;
  k.beta1 = o.beta1;
  k.beta2 = o.beta2;
  k.one_minus_beta1 = 1.0 - o.beta1;
  k.one_minus_beta2 = 1.0 - o.beta2;
  k.c1 = 1.0 - std::pow(o.beta1, t);
  k.c2 = 1.0 - std::pow(o.beta2, t);
  k.learning_rate = o.learning_rate;
  k.eps = o.eps;
  // params and grad may be views of the same storage as each other (not of m_ or v_, which are private).
  AdamUpdate(size(), params.data(), grad.data(), m_.data(), v_.data(), k);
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
