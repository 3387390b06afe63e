// Problems with known answers (ensmallen's problems/ idea), shared by tests, benchmarks and `moeps validate`.
//
// Each step problem is built backwards: pick the old distribution, the multipliers (eta*, omega*) and the new
// distribution, then choose the surrogate so that the closed-form update at (eta*, omega*) is exactly that new
// distribution, and epsilon = KL(new || old) (and H_min = H(new) when the entropy bound is meant to be active).
// By convexity of the dual, (eta*, omega*) is then its unique minimiser: the answer is known exactly.
#pragma once

#include <cstdint>

#include "moeps/models/categorical.h"
#include "moeps/models/gaussian.h"
#include "moeps/models/linear_gaussian.h"
#include "moeps/objectives/step.h"
#include "moeps/objectives/surrogate.h"

namespace moeps::validation {

struct KnownMoreProblem {
  Gaussian old;
  QuadraticModel surrogate;
  StepOptions options;  // epsilon, entropy bonus and (if active) the entropy bound set to match the answer
  double eta = 0, omega = 0;
  Gaussian expected;
};

struct KnownContextualMoreProblem {
  LinearGaussian old;
  ContextualQuadraticModel surrogate;
  Eigen::MatrixXd contexts;  // the batch the KL is averaged over
  StepOptions options;
  double eta = 0, omega = 0;
  LinearGaussian expected;
};

struct KnownRepsProblem {
  Categorical old;
  Eigen::VectorXd rewards;
  StepOptions options;
  double eta = 0, omega = 0;
  Categorical expected;
};

struct KnownProblemSpec {
  double entropy_bonus = 0.0;   // tau_H
  bool entropy_active = false;  // build it with omega* > 0 and H_min = H(new)
  double step_size = 0.3;       // how far the new distribution is from the old (sets epsilon)
};

KnownMoreProblem MakeKnownMoreProblem(int dim, std::uint64_t seed, const KnownProblemSpec& spec = {});
KnownContextualMoreProblem MakeKnownContextualMoreProblem(int dim, int context_dim, int num_contexts,
                                                          std::uint64_t seed, const KnownProblemSpec& spec = {});
KnownRepsProblem MakeKnownRepsProblem(int outcomes, std::uint64_t seed, const KnownProblemSpec& spec = {});

// Samples and rewards of an exactly quadratic reward (no noise): the sample-based steps must reproduce the
// closed-form answer of the problem they come from.
struct QuadraticSamples {
  Eigen::MatrixXd contexts;  // N x m (N x 0 for plain MORE)
  Eigen::MatrixXd theta;     // N x d
  Eigen::VectorXd rewards;
};
QuadraticSamples SampleQuadratic(const Gaussian& around, const QuadraticModel& reward, int n, std::uint64_t seed);
QuadraticSamples SampleContextualQuadratic(const LinearGaussian& around, const ContextualQuadraticModel& reward,
                                           const Eigen::MatrixXd& contexts, std::uint64_t seed);

// A random symmetric positive definite matrix with eigenvalues in [lo, hi].
Eigen::MatrixXd RandomSpd(int dim, double lo, double hi, Rng& rng);

}  // namespace moeps::validation
