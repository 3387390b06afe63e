// MoreOptimizer: MORE as a stand-alone black-box minimiser (Abdolmaleki et al. 2015), for users who only
// want a MORE solver. Each iteration draws `population` points from a Gaussian search distribution, keeps
// the last `buffer_size` evaluated points, fits a quadratic surrogate of -f to them (QuadraticRidge, whitened
// by the current distribution) and takes one KL-bounded MORE step (exact dual solver by default).
//
//   Ask/tell:   MoreOptimizer opt(x0, sigma0, options);
//               while (!opt.Done()) { auto X = opt.Ask(); opt.Tell(X, f(X)); }
//   One call:   MinimizeResult r = Minimize(f, x0, sigma0, options);
//
// A step whose dual fails or diverges is rejected (the distribution is kept) and counted.
#pragma once

#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <string>

#include "moeps/models/gaussian.h"
#include "moeps/models/random.h"
#include "moeps/objectives/more_step.h"

namespace moeps {

struct MoreOptimizerOptions {
  int population = 0;     // new samples per iteration; 0 = max(8, 2 d)
  int buffer_size = 0;    // samples used by each fit; 0 = RecommendedSampleCount(d) (1.5 x features)
  double kl_bound = 0.2;  // epsilon of every step
  // Entropy-loss bound H >= H_old - max_entropy_loss per iteration (0 = off). It keeps the search
  // distribution from collapsing early in curved valleys (10-D Rosenbrock fails without it).
  double max_entropy_loss = 0.1;
  // Stopping criteria (any one stops): evaluations, target value, stagnation, collapsed distribution.
  long max_evaluations = 100000;
  double target_value = -std::numeric_limits<double>::infinity();
  int stagnation_iterations = 0;  // stop if the best value did not improve for this many iterations (0 = off)
  double min_stddev = 1e-14;      // stop when the largest standard deviation falls below this
  std::uint64_t seed = 0;
  SolverOptions solver;

  bool IsValid(std::string* why) const;
};

struct MoreOptimizerProgress {
  int iteration = 0;
  long evaluations = 0;
  double best_value = 0.0;
  double mean_value = 0.0;  // mean f of this iteration's population
  double max_stddev = 0.0;
  const StepSummary* step = nullptr;
};

class MoreOptimizer {
 public:
  // Throws std::invalid_argument for invalid options, a non-finite x0 or sigma0 <= 0.
  MoreOptimizer(const Eigen::VectorXd& x0, double sigma0, MoreOptimizerOptions options);

  // The next population (population x d). Call Tell() with their values before the next Ask().
  Eigen::MatrixXd Ask();
  // values: f at the rows of `points`. Non-finite values are an error (std::invalid_argument).
  void Tell(const Eigen::Ref<const Eigen::MatrixXd>& points, const Eigen::Ref<const Eigen::VectorXd>& values);

  bool Done() const { return !stop_reason_.empty(); }
  const std::string& stop_reason() const { return stop_reason_; }
  const Gaussian& distribution() const { return dist_; }
  const Eigen::VectorXd& best_point() const { return best_x_; }
  double best_value() const { return best_f_; }
  long evaluations() const { return evaluations_; }
  int iterations() const { return iterations_; }
  int rejected_steps() const { return rejected_; }
  const StepSummary& last_step() const { return last_step_; }
  const MoreOptimizerOptions& options() const { return options_; }

 private:
  MoreOptimizerOptions options_;
  Gaussian dist_;
  Rng rng_;
  Eigen::MatrixXd buffer_x_;  // ring buffer of the last buffer_size points
  Eigen::VectorXd buffer_f_;
  int buffer_count_ = 0, buffer_next_ = 0;
  Eigen::VectorXd best_x_;
  double best_f_ = std::numeric_limits<double>::infinity();
  long evaluations_ = 0;
  int iterations_ = 0, rejected_ = 0, since_improvement_ = 0;
  bool asked_ = false;
  Multipliers warm_;
  StepSummary last_step_;
  std::string stop_reason_;
  std::unique_ptr<MoreStep> step_;
  double last_mean_f_ = 0.0;
  friend struct MinimizeAccess;

 public:
  double last_population_mean() const { return last_mean_f_; }
};

struct MinimizeResult {
  Eigen::VectorXd x;
  double value = 0.0;
  long evaluations = 0;
  int iterations = 0;
  int rejected_steps = 0;
  bool reached_target = false;
  std::string stop_reason;
};

// Minimises f from N(x0, sigma0^2 I). progress (optional) is called after every iteration; returning false stops.
MinimizeResult Minimize(const std::function<double(const Eigen::VectorXd&)>& f, const Eigen::VectorXd& x0,
                        double sigma0, const MoreOptimizerOptions& options,
                        const std::function<bool(const MoreOptimizerProgress&)>& progress = nullptr);

}  // namespace moeps
