// The SVSL objective checks of docs/formulas.md Sec. 7, items 1-3 (paper Eqs. 3, 4, 11), run by `moeps validate` and by
// the tests.
//
//   svsl.eq3_eq4.per_sample     Eq. 3's integrand R - alpha log pi(theta|c) - beta log pi(c) equals Eq. 4's
//                               R + alpha log pi(o|c,theta) + (beta-alpha) log pi(o|c) - alpha log pi(theta|c,o)
//                               - beta log pi(c|o) - beta log pi(o) on every shared joint sample (o, c, theta)
//                               (max relative difference; the scale is the sum of the terms' magnitudes).
//   svsl.eq3_eq4.expectation    the MC estimate of Eq. 3 vs Eq. 4 with its entropies H[pi(theta|c,o)],
//                               H[pi(c|o)], H[pi(o)] in closed form, in units of the paired MC standard error.
//   svsl.eq11.identity          J - L(pi; pi~) = alpha E KL(pi(o|c,theta) || pi~(o|c,theta))
//                               + (beta-alpha) E KL(pi(o|c) || pi~(o|c)) per sample, pi~ from a perturbed mixture
//                               (J and L estimated with o summed out; KLs by Categorical::KL).
//   svsl.eq11.library_rewards   the same gap computed from the library's ContextRewards (sampled o) agrees
//                               with the KL terms within 3 paired MC standard errors.
//   svsl.eq11.gap_nonnegative   the gap is >= 0 on every sample when beta >= alpha.
//   svsl.eq11.beta_below_alpha  reported, always passed: with beta < alpha the gap can be negative.
//   svsl.eq11.tight             pi~ = pi (a Serialize/Parse copy): the gap is 0.
//   svsl.monotone               a short single-component SvslTrainer run on the planar reacher: the large-sample
//                               estimate of J (common random numbers) never drops by more than 3 paired
//                               standard errors between consecutive estimates.
#pragma once

#include <cstdint>
#include <vector>

#include "moeps/models/mixture.h"
#include "moeps/validation/checks.h"

namespace moeps::validation {

// model == nullptr: a random K = 4, m = 2, d = 3 mixture (varied covariances, non-uniform prior, contexts in the
// planar reacher's box). Otherwise the given model; its reward R is the planar reacher's when d = 10 and m = 2,
// else a fixed quadratic. Deterministic for a seed.
std::vector<CheckResult> RunSvslChecks(const Mixture* model, std::uint64_t seed);

// The random test mixture used when no model is given.
Mixture RandomSvslTestMixture(std::uint64_t seed);

}  // namespace moeps::validation
