#include "moeps/models/categorical.h"

#include <cmath>
#include <limits>

#include "moeps/models/linalg.h"
#include "moeps/common/check.h"

namespace moeps {

Categorical Categorical::FromLogits(const Eigen::VectorXd& log_weights) {
  MOEPS_REQUIRE(log_weights.size() >= 1, "categorical.size", log_weights.size(), "must be >= 1");
  for (Eigen::Index i = 0; i < log_weights.size(); ++i)
    MOEPS_REQUIRE(!std::isnan(log_weights(i)) && log_weights(i) < std::numeric_limits<double>::infinity(),
                  "categorical.log_weights(" + std::to_string(i) + ")", log_weights(i), "must be finite or -inf");
  const double lse = LogSumExp(log_weights);
  MOEPS_REQUIRE(std::isfinite(lse), "categorical.log_weights", "all -inf", "need at least one finite entry");
  Categorical c;
  c.log_p_ = log_weights.array() - lse;
  return c;
}

Eigen::VectorXd Categorical::probabilities() const {
  return (log_p_.array() == -std::numeric_limits<double>::infinity()).select(0.0, log_p_.array().exp()).matrix();
}

Categorical Categorical::FromLogProbabilities(const Eigen::VectorXd& log_p) {
  (void)FromLogits(log_p);  // checks every entry
  const double lse = LogSumExp(log_p);
  MOEPS_REQUIRE(std::abs(lse) <= 1e-9, "categorical.log_probabilities (log-sum-exp)", lse,
                "must be 0 to 1e-9 (the probabilities must sum to one)");
  Categorical c;
  c.log_p_ = log_p;
  return c;
}

Categorical Categorical::FromProbabilities(const Eigen::VectorXd& p) {
  for (Eigen::Index i = 0; i < p.size(); ++i)
    MOEPS_REQUIRE(std::isfinite(p(i)) && p(i) >= 0, "categorical.probabilities(" + std::to_string(i) + ")", p(i),
                  "must be finite and >= 0");
  return FromLogits(p.array().log().matrix());
}

Categorical Categorical::Uniform(int k) {
  MOEPS_REQUIRE(k >= 1, "categorical.size", k, "must be >= 1");
  return FromLogits(Eigen::VectorXd::Zero(k));
}

std::vector<int> Categorical::Sample(int n, Rng& rng) const {
  MOEPS_REQUIRE(n >= 0, "n", n, "must be >= 0");
  const Eigen::VectorXd p = probabilities();
  std::vector<double> cdf(p.size());
  double acc = 0;
  for (Eigen::Index i = 0; i < p.size(); ++i) cdf[i] = (acc += p(i));
  std::vector<int> out(n);
  for (int s = 0; s < n; ++s) {
    const double u = rng.Uniform() * acc;
    int k = 0;
    while (k + 1 < size() && cdf[k] <= u) ++k;
    while (k > 0 && p(k) == 0) --k;  // never return an impossible outcome
    out[s] = k;
  }
  return out;
}

double Categorical::Entropy() const {
  double h = 0;
  for (Eigen::Index i = 0; i < log_p_.size(); ++i)
    if (std::isfinite(log_p_(i))) h -= std::exp(log_p_(i)) * log_p_(i);
  return h;
}

double Categorical::KL(const Categorical& other) const {
  MOEPS_REQUIRE(other.size() == size(), "other.size()", other.size(), "must equal size() = " + std::to_string(size()));
  double kl = 0;
  for (Eigen::Index i = 0; i < log_p_.size(); ++i) {
    if (!std::isfinite(log_p_(i))) continue;
    if (!std::isfinite(other.log_p_(i))) return std::numeric_limits<double>::infinity();
    kl += std::exp(log_p_(i)) * (log_p_(i) - other.log_p_(i));
  }
  return std::max(0.0, kl);
}

}  // namespace moeps
