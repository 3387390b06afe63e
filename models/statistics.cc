#include "moeps/models/statistics.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "moeps/common/check.h"
#include "moeps/models/random.h"

namespace moeps {

double InterquartileMean(std::vector<double> v) {
  MOEPS_REQUIRE(!v.empty(), "values", "(none)", "the interquartile mean needs at least one value");
  std::sort(v.begin(), v.end());
  const std::size_t cut = v.size() / 4;
  double s = 0;
  for (std::size_t i = cut; i < v.size() - cut; ++i) s += v[i];
  return s / static_cast<double>(v.size() - 2 * cut);
}

IqmInterval StratifiedBootstrapIqm(const std::vector<std::vector<double>>& groups, int reps, std::uint64_t seed) {
  MOEPS_REQUIRE(!groups.empty(), "groups", "(none)", "needs at least one task");
  MOEPS_REQUIRE(reps >= 1, "reps", reps, "must be >= 1");
  std::vector<double> all;
  for (std::size_t g = 0; g < groups.size(); ++g) {
    MOEPS_REQUIRE(!groups[g].empty(), "groups[" + std::to_string(g) + "]", "(empty)", "needs at least one run");
    all.insert(all.end(), groups[g].begin(), groups[g].end());
  }
  IqmInterval out;
  out.iqm = InterquartileMean(all);
  Rng rng(seed);
  std::vector<double> stats(static_cast<std::size_t>(reps)), sample(all.size());
  for (int r = 0; r < reps; ++r) {
    std::size_t at = 0;
    for (const std::vector<double>& g : groups)
      for (std::size_t i = 0; i < g.size(); ++i) sample[at++] = g[rng.UniformInt(g.size())];
    stats[static_cast<std::size_t>(r)] = InterquartileMean(sample);
  }
  std::sort(stats.begin(), stats.end());
  // Percentiles by linear interpolation between order statistics (numpy's default).
  auto pct = [&](double q) {
    const double pos = q * (reps - 1);
    const std::size_t lo = static_cast<std::size_t>(std::floor(pos));
    const std::size_t hi = std::min<std::size_t>(lo + 1, stats.size() - 1);
    return stats[lo] + (pos - lo) * (stats[hi] - stats[lo]);
  };
  out.lo = pct(0.025);
  out.hi = pct(0.975);
  return out;
}

}  // namespace moeps
