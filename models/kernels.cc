// Compiled with -ffp-contract=off -fno-trapping-math (CMakeLists.txt): see kernels.h for why.
#include "moeps/models/kernels.h"

#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string>

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define MOEPS_KERNELS_X86 1
#define MOEPS_INLINE inline __attribute__((always_inline))
#define MOEPS_TARGET_AVX2 __attribute__((target("avx2")))
#else
#define MOEPS_KERNELS_X86 0
#define MOEPS_INLINE inline
#endif

namespace moeps::kernels {

namespace {

// Vectors of two (one SSE2 register) and four (one AVX register) doubles, and of their bits.
typedef double V2 __attribute__((vector_size(16)));
typedef double V4 __attribute__((vector_size(32)));
typedef std::int64_t I2 __attribute__((vector_size(16)));
typedef std::int64_t I4 __attribute__((vector_size(32)));

// ---------------------------------------------------------------- exp
// x = k ln 2 + r with |r| <= ln(2) / 2 (Cody-Waite: ln 2 in two parts, the high one with enough trailing zero
// bits that k * kLn2Hi is exact for |k| < 2^20), e^r by its Taylor series to r^13 (truncation error
// < 0.347^14 / 14! = 4.2e-18, below half an ulp of e^r), then e^x = e^r 2^k1 2^k2 with k1 + k2 = k, both in
// [-539, 513] so that each power of two is a normal number and a subnormal result is rounded only once.
// Everything is branch-free (comparisons become selects) and uses only double arithmetic plus 64-bit integer
// adds and left shifts, so the compiler vectorises it with SSE2 as well as with AVX2.
constexpr double kLog2e = 1.4426950408889634074;
constexpr double kShift = 6755399441055744.0;          // 1.5 * 2^52: adding it rounds a |value| < 2^51 to an integer
constexpr double kLn2Hi = 6.93147180369123816490e-01;  // 0x3fe62e42fee00000
constexpr double kLn2Lo = 1.90821492927058770002e-10;  // ln 2 - kLn2Hi
constexpr double kExpLowest = -746.0;                  // e^-746 < half the smallest subnormal: rounds to 0
constexpr double kExpHighest = 710.0;                  // e^710 > DBL_MAX: overflows to inf

MOEPS_INLINE std::uint64_t Bits(double v) {
  std::uint64_t u;
  std::memcpy(&u, &v, sizeof u);
  return u;
}
MOEPS_INLINE double FromBits(std::uint64_t u) {
  double v;
  std::memcpy(&v, &u, sizeof v);
  return v;
}
// 2^k for an integer-valued k in [-1022, 1023] (as a double).
MOEPS_INLINE double Pow2(double k) { return FromBits((Bits(k + kShift) + 1023u) << 52); }

// e^r's Taylor coefficients for Horner's scheme: 1/13! first, then 1/12!, ..., 1/1!, 1/0!.
constexpr double kExpTaylorTop = 1.0 / 6227020800.0;
constexpr double kExpTaylor[13] = {1.0 / 479001600.0,
                                   1.0 / 39916800.0,
                                   1.0 / 3628800.0,
                                   1.0 / 362880.0,
                                   1.0 / 40320.0,
                                   1.0 / 5040.0,
                                   1.0 / 720.0,
                                   1.0 / 120.0,
                                   1.0 / 24.0,
                                   1.0 / 6.0,
                                   0.5,
                                   1.0,
                                   1.0};

MOEPS_INLINE double ExpOne(double x) {
  double xc = x < kExpLowest ? kExpLowest : x;  // NaN fails both tests and stays NaN
  xc = xc > kExpHighest ? kExpHighest : xc;
  const double kd = (xc * kLog2e + kShift) - kShift;  // round(x / ln 2)
  const double r = (xc - kd * kLn2Hi) - kd * kLn2Lo;
  double p = kExpTaylorTop;
  for (double c : kExpTaylor) p = p * r + c;
  const double k1 = (kd * 0.5 + kShift) - kShift;
  const double k2 = kd - k1;
  return (p * Pow2(k1)) * Pow2(k2);
}

// ExpOne on kExpGroup vectors of kN lanes at once (GCC/Clang vector extensions; I holds a lane's bits): per lane
// exactly ExpOne's operations in its order (never fused: this file is compiled with -ffp-contract=off), so the
// same doubles. The vectors' chains are interleaved: each is a long sequence of dependent multiplies and adds,
// and independent chains side by side keep the arithmetic units busy (one chain at a time waits on latency).
// Reads all kExpGroup * kN inputs before it writes, so out may be x.
constexpr int kExpGroup = 4;
template <typename V, typename I, int kN>
MOEPS_INLINE void ExpGroupOf(const double* x, double* out) {
  constexpr int kG = kExpGroup;
  const V lowest = kExpLowest - V{}, highest = kExpHighest - V{}, shift = kShift - V{};
  V xc[kG], kd[kG], r[kG], p[kG];
  for (int g = 0; g < kG; ++g) {
    V v;
    std::memcpy(&v, x + g * kN, sizeof v);
    v = v < lowest ? lowest : v;  // NaN fails both tests and stays NaN
    xc[g] = v > highest ? highest : v;
    kd[g] = (xc[g] * kLog2e + shift) - shift;
    r[g] = (xc[g] - kd[g] * kLn2Hi) - kd[g] * kLn2Lo;
    p[g] = kExpTaylorTop - V{};
  }
  for (double c : kExpTaylor)
    for (int g = 0; g < kG; ++g) p[g] = p[g] * r[g] + c;
  for (int g = 0; g < kG; ++g) {
    const V k1 = (kd[g] * 0.5 + shift) - shift;
    const V k2 = kd[g] - k1;
    const I b1 = (reinterpret_cast<I>(k1 + shift) + 1023) << 52;
    const I b2 = (reinterpret_cast<I>(k2 + shift) + 1023) << 52;
    const V y = (p[g] * reinterpret_cast<V>(b1)) * reinterpret_cast<V>(b2);
    std::memcpy(out + g * kN, &y, sizeof y);
  }
}

// Blocks of kExpBlock values; a block wholly below kExpLowest is written as zeros without the polynomial (ExpOne
// gives exactly 0 there too). Such blocks are common: a far component's shifted joint density underflows for
// every sample of a buffer. The rest goes through ExpGroupOf, the last values padded with zeros.
constexpr int kExpBlock = 32;
template <typename V, typename I, int kN>
MOEPS_INLINE void ExpLoop(long n, const double* x, double* out) {
  constexpr int kStep = kExpGroup * kN;
  static_assert(kExpBlock % kStep == 0, "a block is whole groups");
  long i = 0;
  for (; i + kExpBlock <= n; i += kExpBlock) {
    int under = 0;
    for (int l = 0; l < kExpBlock; ++l) under += x[i + l] < kExpLowest ? 1 : 0;
    if (under == kExpBlock) {
      for (int l = 0; l < kExpBlock; ++l) out[i + l] = 0.0;
    } else {
      for (int l = 0; l < kExpBlock; l += kStep) ExpGroupOf<V, I, kN>(x + i + l, out + i + l);
    }
  }
  for (; i + kStep <= n; i += kStep) ExpGroupOf<V, I, kN>(x + i, out + i);
  if (i < n) {
    double buf[kStep] = {};
    for (long l = 0; l < n - i; ++l) buf[l] = x[i + l];
    ExpGroupOf<V, I, kN>(buf, buf);
    for (long l = 0; l < n - i; ++l) out[i + l] = buf[l];
  }
}

// ---------------------------------------------------------------- whitened Gaussian log densities
// L samples at a time, each lane with the same operations in the same order (the main loop runs 8 lanes, the
// tail 1): per row r of the whitened residual z_r = -offset_r - sum_j gain_rj c_j + sum_{j<=r} inv_l_rj theta_j,
// acc += z_r^2, out = log_norm - 0.5 acc.
template <int L>
MOEPS_INLINE void DensityLanes(int d, int m, const double* theta, long ld_theta, const double* contexts,
                               long ld_contexts, const double* inv_l, long ld_inv_l, const double* gain, long ld_gain,
                               const double* offset, double log_norm, double* out) {
  double acc[L];
  for (int l = 0; l < L; ++l) acc[l] = 0.0;
  for (int r = 0; r < d; ++r) {
    double z[L];
    for (int l = 0; l < L; ++l) z[l] = -offset[r];
    for (int j = 0; j < m; ++j) {
      const double g = gain[r + j * ld_gain];
      const double* c = contexts + j * ld_contexts;
      for (int l = 0; l < L; ++l) z[l] -= g * c[l];
    }
    for (int j = 0; j <= r; ++j) {
      const double a = inv_l[r + j * ld_inv_l];
      const double* t = theta + j * ld_theta;
      for (int l = 0; l < L; ++l) z[l] += a * t[l];
    }
    for (int l = 0; l < L; ++l) acc[l] += z[l] * z[l];
  }
  for (int l = 0; l < L; ++l) out[l] = log_norm - 0.5 * acc[l];
}

MOEPS_INLINE void DensityLoop(long n, int d, int m, const double* theta, long ld_theta, const double* contexts,
                              long ld_contexts, const double* inv_l, long ld_inv_l, const double* gain, long ld_gain,
                              const double* offset, double log_norm, double* out) {
  constexpr int kLanes = 8;
  // Without a gain (m = 0) contexts may be null, and null + i is undefined: it is then never offset nor read.
  auto ctx = [&](long i) { return m > 0 ? contexts + i : contexts; };
  long i = 0;
  for (; i + kLanes <= n; i += kLanes)
    DensityLanes<kLanes>(d, m, theta + i, ld_theta, ctx(i), ld_contexts, inv_l, ld_inv_l, gain, ld_gain, offset,
                         log_norm, out + i);
  for (; i < n; ++i)
    DensityLanes<1>(d, m, theta + i, ld_theta, ctx(i), ld_contexts, inv_l, ld_inv_l, gain, ld_gain, offset, log_norm,
                    out + i);
}

// ---------------------------------------------------------------- Gram matrix
// Blocks of entries of the lower triangle held in accumulators while the n rows stream past: each entry
// starts from gram(i, j) and adds x(r, i) x(r, j) for r = 0, 1, ..., whatever the block sizes (the AVX2 copy
// uses blocks twice as tall as the baseline one), so every copy gives the naive loop's doubles. xt is x
// transposed, padded with zero rows to fp = (f rounded up to a multiple of 8) + 8, so that every block reads
// inside it.
// V is a GCC/clang vector of W doubles (16 bytes in the baseline copy, 32 in the AVX2 one): a block is 2W rows
// by 6 columns, twelve vector accumulators (with the two row vectors and a broadcast, 15 of the 16 vector
// registers either instruction set has). Vector arithmetic is lane-wise IEEE arithmetic, so each entry gets
// the naive loop's sequence of multiplies and adds.
template <typename V, int W>
MOEPS_INLINE void GramBlock(long n, int fp, const double* xt, int i0, int j0, int f, double* gram, long ld_gram) {
  constexpr int kBi = 2 * W, kBj = 6;
  double init[kBj][kBi];
  for (int c = 0; c < kBj; ++c)
    for (int l = 0; l < kBi; ++l) {
      const int i = i0 + l, j = j0 + c;
      init[c][l] = (i < f && j < f && i >= j) ? gram[i + j * ld_gram] : 0.0;
    }
  V acc[kBj][2];
  std::memcpy(acc, init, sizeof acc);
  for (long r = 0; r < n; ++r) {
    const double* row = xt + r * fp;
    V a0, a1;
    std::memcpy(&a0, row + i0, sizeof a0);
    std::memcpy(&a1, row + i0 + W, sizeof a1);
    for (int c = 0; c < kBj; ++c) {
      V b;
      for (int l = 0; l < W; ++l) b[l] = row[j0 + c];
      acc[c][0] += a0 * b;
      acc[c][1] += a1 * b;
    }
  }
  std::memcpy(init, acc, sizeof acc);
  for (int c = 0; c < kBj; ++c)
    for (int l = 0; l < kBi; ++l) {
      const int i = i0 + l, j = j0 + c;
      if (i < f && j < f && i >= j) gram[i + j * ld_gram] = init[c][l];
    }
}

template <typename V, int W>
MOEPS_INLINE void GramLoop(long n, int f, int fp, const double* xt, double* gram, long ld_gram) {
  constexpr int kBi = 2 * W, kBj = 6;
  for (int j0 = 0; j0 < f; j0 += kBj)
    for (int i0 = j0 / kBi * kBi; i0 < f; i0 += kBi) GramBlock<V, W>(n, fp, xt, i0, j0, f, gram, ld_gram);
}

// ---------------------------------------------------------------- Cholesky
// Column j: pivot sqrt(a_jj), the column below it scaled by its inverse, then every later column k receives
// a_ik -= a_ij a_kj. The panel of kB columns is factorised this way; the columns after it get the panel's kB
// updates in one pass, subtracted one after the other in column order, as the unblocked algorithm does.
MOEPS_INLINE bool CholeskyLoop(int n, double* a, long lda) {
  constexpr int kB = 8;
  for (int j0 = 0; j0 < n; j0 += kB) {
    const int jb = n - j0 < kB ? n - j0 : kB;
    for (int j = j0; j < j0 + jb; ++j) {
      double* cj = a + j * lda;
      const double pivot = cj[j];
      if (!(pivot > 0.0)) return false;
      const double d = std::sqrt(pivot);
      cj[j] = d;
      const double inv = 1.0 / d;
      for (int i = j + 1; i < n; ++i) cj[i] *= inv;
      for (int k = j + 1; k < j0 + jb; ++k) {
        const double f = cj[k];
        double* ck = a + k * lda;
        for (int i = k; i < n; ++i) ck[i] -= cj[i] * f;
      }
    }
    if (jb < kB) break;
    const double* panel = a + j0 * lda;
    for (int k = j0 + kB; k < n; ++k) {
      double f[kB];
      for (int p = 0; p < kB; ++p) f[p] = panel[k + p * lda];
      double* ck = a + k * lda;
      for (int i = k; i < n; ++i) {
        double v = ck[i];
        for (int p = 0; p < kB; ++p) v -= panel[i + p * lda] * f[p];
        ck[i] = v;
      }
    }
  }
  return true;
}

// ---------------------------------------------------------------- the two copies and the dispatch
void ExpBaseline(long n, const double* x, double* out) { ExpLoop<V2, I2, 2>(n, x, out); }
void DensityBaseline(long n, int d, int m, const double* theta, long ld_theta, const double* contexts, long ld_contexts,
                     const double* inv_l, long ld_inv_l, const double* gain, long ld_gain, const double* offset,
                     double log_norm, double* out) {
  DensityLoop(n, d, m, theta, ld_theta, contexts, ld_contexts, inv_l, ld_inv_l, gain, ld_gain, offset, log_norm, out);
}
void GramBaseline(long n, int f, int fp, const double* xt, double* gram, long ld_gram) {
  GramLoop<V2, 2>(n, f, fp, xt, gram, ld_gram);
}
bool CholeskyBaseline(int n, double* a, long lda) { return CholeskyLoop(n, a, lda); }
#if MOEPS_KERNELS_X86
MOEPS_TARGET_AVX2 bool CholeskyAvx2(int n, double* a, long lda) { return CholeskyLoop(n, a, lda); }
MOEPS_TARGET_AVX2 void GramAvx2(long n, int f, int fp, const double* xt, double* gram, long ld_gram) {
  GramLoop<V4, 4>(n, f, fp, xt, gram, ld_gram);
}
MOEPS_TARGET_AVX2 void ExpAvx2(long n, const double* x, double* out) { ExpLoop<V4, I4, 4>(n, x, out); }
MOEPS_TARGET_AVX2 void DensityAvx2(long n, int d, int m, const double* theta, long ld_theta, const double* contexts,
                                   long ld_contexts, const double* inv_l, long ld_inv_l, const double* gain,
                                   long ld_gain, const double* offset, double log_norm, double* out) {
  DensityLoop(n, d, m, theta, ld_theta, contexts, ld_contexts, inv_l, ld_inv_l, gain, ld_gain, offset, log_norm, out);
}
#endif

bool CpuHas(Isa isa) {
  if (isa == Isa::kBaseline) return true;
#if MOEPS_KERNELS_X86
  return __builtin_cpu_supports("avx2");
#else
  return false;
#endif
}

// A build for a CPU with AVX2 or wider (MOEPS_NATIVE_ARCH=ON on such a machine) compiles the baseline copy for
// that instruction set already, possibly wider than AVX2: then it is the better one.
Isa BestIsa() {
#if defined(__AVX2__)
  return Isa::kBaseline;
#else
  return CpuHas(Isa::kAvx2) ? Isa::kAvx2 : Isa::kBaseline;
#endif
}

// The environment variable MOEPS_KERNELS (baseline or avx2) chooses the copy for a whole program, e.g. to
// check that a run's results do not depend on it; unset or empty: the widest available.
Isa InitialIsa() {
  const char* env = std::getenv("MOEPS_KERNELS");
  if (env == nullptr || *env == '\0') return BestIsa();
  const std::string v = env;
  Isa isa;
  if (v == "baseline") isa = Isa::kBaseline;
  else if (v == "avx2") isa = Isa::kAvx2;
  else throw std::invalid_argument("MOEPS_KERNELS = " + v + ": must be baseline or avx2 (or unset)");
  if (!CpuHas(isa)) throw std::invalid_argument("MOEPS_KERNELS = " + v + ": not available on this CPU or build");
  return isa;
}

std::atomic<int>& Active() {
  static std::atomic<int> active{static_cast<int>(InitialIsa())};
  return active;
}

}  // namespace

Isa ActiveIsa() { return static_cast<Isa>(Active().load(std::memory_order_relaxed)); }

bool IsaAvailable(Isa isa) { return CpuHas(isa); }

const char* IsaName(Isa isa) { return isa == Isa::kAvx2 ? "avx2" : "baseline"; }

void ForceIsa(Isa isa) {
  if (!CpuHas(isa))
    throw std::invalid_argument(std::string("kernel instruction set = ") + IsaName(isa) +
                                ": not available on this CPU or in this build");
  Active().store(static_cast<int>(isa), std::memory_order_relaxed);
}

void LogGaussianDensities(long n, int d, int m, const double* theta, long ld_theta, const double* contexts,
                          long ld_contexts, const double* inv_l, long ld_inv_l, const double* gain, long ld_gain,
                          const double* offset, double log_norm, double* out) {
#if MOEPS_KERNELS_X86
  if (ActiveIsa() == Isa::kAvx2) {
    DensityAvx2(n, d, m, theta, ld_theta, contexts, ld_contexts, inv_l, ld_inv_l, gain, ld_gain, offset, log_norm, out);
    return;
  }
#endif
  DensityBaseline(n, d, m, theta, ld_theta, contexts, ld_contexts, inv_l, ld_inv_l, gain, ld_gain, offset, log_norm,
                  out);
}

void Exp(long n, const double* x, double* out) {
#if MOEPS_KERNELS_X86
  if (ActiveIsa() == Isa::kAvx2) {
    ExpAvx2(n, x, out);
    return;
  }
#endif
  ExpBaseline(n, x, out);
}

double Exp(double x) { return ExpOne(x); }

void GramLower(long n, int f, const double* x, long ld_x, double* gram, long ld_gram, std::vector<double>* pack) {
  if (n <= 0 || f <= 0) return;
  const int fp = (f + 7) / 8 * 8 + 8;
  if (pack->size() < static_cast<std::size_t>(fp) * static_cast<std::size_t>(n))
    pack->resize(static_cast<std::size_t>(fp) * static_cast<std::size_t>(n));
  double* xt = pack->data();
  for (long r = 0; r < n; ++r) {
    for (int i = 0; i < f; ++i) xt[r * fp + i] = x[r + i * ld_x];
    for (int i = f; i < fp; ++i) xt[r * fp + i] = 0.0;
  }
#if MOEPS_KERNELS_X86
  if (ActiveIsa() == Isa::kAvx2) {
    GramAvx2(n, f, fp, xt, gram, ld_gram);
    return;
  }
#endif
  GramBaseline(n, f, fp, xt, gram, ld_gram);
}

bool CholeskyLower(int n, double* a, long lda) {
#if MOEPS_KERNELS_X86
  if (ActiveIsa() == Isa::kAvx2) return CholeskyAvx2(n, a, lda);
#endif
  return CholeskyBaseline(n, a, lda);
}

}  // namespace moeps::kernels
