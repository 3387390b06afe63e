// The contextual-MORE step problems timed by `moeps bench step` and by the stand-alone consumer program
// (bench/consumer/consumer_step.cc): one definition, so both time the same step on the same samples.
#pragma once

#include <cstdint>

#include <Eigen/Core>

#include "moeps/bench/bench_util.h"
#include "moeps/models/linear_gaussian.h"
#include "moeps/models/random.h"
#include "moeps/validation/known_problems.h"

namespace moeps::bench {

struct ContextualStepProblem {
  LinearGaussian old;
  Eigen::MatrixXd contexts, theta;
  Eigen::VectorXd rewards;
};

// Samples of the old distribution (d parameters, m context dimensions, n samples) with a noisy
// reacher-like reward; deterministic in `seed`.
inline ContextualStepProblem MakeContextualStepProblem(int d, int m, int n, std::uint64_t seed) {
  Rng rng(seed);
  ContextualStepProblem p;
  p.old = LinearGaussian(0.1 * rng.StandardNormal(d, m), 0.2 * rng.StandardNormal(d, 1),
                         validation::RandomSpd(d, 0.02, 0.1, rng));
  p.contexts = util::ReacherContexts(n, m, rng);
  p.theta = p.old.Sample(p.contexts, rng);
  p.rewards.resize(n);
  for (int i = 0; i < n; ++i)
    p.rewards(i) =
        util::ReacherLikeReward(p.contexts.row(i).transpose(), p.theta.row(i).transpose()) + 0.1 * rng.Normal();
  return p;
}

}  // namespace moeps::bench
