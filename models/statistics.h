// Statistics for reports over runs (seeds), as the Di-SkilL paper aggregates them (Agarwal et al. 2021,
// "Deep RL at the edge of the statistical precipice"): the interquartile mean and its stratified-bootstrap
// interval.
#pragma once

#include <cstdint>
#include <vector>

namespace moeps {

// The interquartile mean: the mean of the values left after cutting floor(n / 4) from each end of the sorted
// values (scipy's trim_mean(x, 0.25), which the papers' rliable uses). n >= 1.
double InterquartileMean(std::vector<double> values);
// The IQM of `groups` (one vector of run scores per task, the IQM over all of them pooled) and its 95 %
// percentile interval from `reps` stratified bootstrap replicates: each replicate resamples every task's runs
// with replacement, within the task. Deterministic for a seed. Every group non-empty.
struct IqmInterval {
  double iqm = 0, lo = 0, hi = 0;
};
IqmInterval StratifiedBootstrapIqm(const std::vector<std::vector<double>>& groups, int reps, std::uint64_t seed);

}  // namespace moeps
