// Internal (not installed): the per-sample kernels behind the mixture's densities and log-sum-exps.
//
// Every kernel computes each output element with one fixed sequence of IEEE operations that depends only on
// that element's inputs: not on how many elements are computed together, where they sit in memory, or which
// instruction set runs the loop. So a value computed for one row, for a subset of rows or inside a large batch
// is the same double, which lets callers cache values and recompute only what changed (objectives/svsl/
// responsibility_cache.h) without changing any result.
//
// Runtime dispatch: the library is compiled for the baseline x86-64 instruction set by default
// (MOEPS_NATIVE_ARCH=OFF), which vectorises two doubles at a time. On a CPU with AVX2 the same loops run from
// a second copy compiled for AVX2 (four doubles at a time), chosen once at the first call. ("baseline" is the
// copy compiled with the build's own flags: in a MOEPS_NATIVE_ARCH=ON build for an AVX2 or AVX-512 machine it
// is already at least as wide, and it is the one chosen.) That source file is
// compiled with -ffp-contract=off, so neither copy fuses a multiply and an add: both give bit-identical results
// on every x86-64 CPU (tests/test_kernels.cc compares them). The environment variable MOEPS_KERNELS=baseline
// (or avx2) fixes the choice for a program; any other value is refused at the first kernel call.
#pragma once

#include <vector>

namespace moeps::kernels {

enum class Isa { kBaseline, kAvx2 };
// The instruction set the kernels run with (the widest available unless ForceIsa chose one).
Isa ActiveIsa();
bool IsaAvailable(Isa isa);
// Tests and benches: run the kernels with `isa` (std::invalid_argument if this CPU or build lacks it).
void ForceIsa(Isa isa);
const char* IsaName(Isa isa);

// out[i] = log_norm - 0.5 |inv_l theta_i - gain c_i - offset|^2 for i in [0, n): the log density of the
// linear-Gaussian N(theta | K c + k, L L^T) in whitened form (inv_l = L^-1, gain = L^-1 K, offset = L^-1 k,
// log_norm = -0.5 (d log 2 pi + log det L L^T)); with m = 0 the plain Gaussian N(theta | mu, L L^T).
// Column-major: theta n x d (leading dimension ld_theta), contexts n x m (ld_contexts), inv_l d x d lower
// triangular (its upper part is not read), gain d x m, offset d.
void LogGaussianDensities(long n, int d, int m, const double* theta, long ld_theta, const double* contexts,
                          long ld_contexts, const double* inv_l, long ld_inv_l, const double* gain, long ld_gain,
                          const double* offset, double log_norm, double* out);

// The lower triangle (i >= j) of gram += x^T x for x n x f (column-major, leading dimension ld_x) into gram
// (f x f, column-major, leading dimension ld_gram; the strict upper triangle is not touched): each entry is
// accumulated as for (r = 0; r < n; ++r) gram(i, j) += x(r, i) * x(r, j), bit for bit. pack holds the
// transposed copy of x the kernel streams (resized as needed, reused across calls: no allocation once it
// has grown).
void GramLower(long n, int f, const double* x, long ld_x, double* gram, long ld_gram, std::vector<double>* pack);

// out[i] = exp(x[i]) for i in [0, n) (in place allowed), within 1 ulp of the exact value: 0 for x < -745.2
// (and -inf), +inf for x > 709.79, NaN for NaN; subnormal results are rounded once.
void Exp(long n, const double* x, double* out);

// The same exp for one value (the baseline code path; equal to Exp's element).
double Exp(double x);

}  // namespace moeps::kernels
