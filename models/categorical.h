// Categorical distribution over {0..K-1}, held as normalised log-probabilities (log space everywhere, so a
// probability of 1e-300 is no problem). SVSL's prior pi(o); REPS's q.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "moeps/models/random.h"

namespace moeps {

class Categorical {
 public:
  Categorical() = default;
  // From unnormalised log-probabilities (entries may be -inf, not all; none may be NaN or +inf).
  static Categorical FromLogits(const Eigen::VectorXd& log_weights);
  // From probabilities (non-negative, finite, positive sum; normalised here).
  static Categorical FromProbabilities(const Eigen::VectorXd& probabilities);
  static Categorical Uniform(int k);
  // Takes already normalised log-probabilities as they are (bit-exact; for files). Throws unless
  // |LSE(log_p)| <= 1e-9 and every entry is finite or -inf.
  static Categorical FromLogProbabilities(const Eigen::VectorXd& log_p);

  int size() const { return static_cast<int>(log_p_.size()); }
  const Eigen::VectorXd& log_probabilities() const { return log_p_; }
  // exp(log_probabilities()); an entry of -inf gives exactly 0 (a vectorised exp clamps its argument and would
  // return the smallest normal number instead).
  Eigen::VectorXd probabilities() const;

  std::vector<int> Sample(int n, Rng& rng) const;
  double Entropy() const;
  // KL(this || other); +inf if this puts mass where other has none.
  double KL(const Categorical& other) const;

 private:
  Eigen::VectorXd log_p_;
};

}  // namespace moeps
