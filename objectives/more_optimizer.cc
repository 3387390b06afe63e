#include "moeps/objectives/more_optimizer.h"

#include <cmath>

#include <Eigen/Eigenvalues>

#include "moeps/models/linalg.h"
#include "moeps/common/check.h"

namespace moeps {

bool MoreOptimizerOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (population < 0) return fail(FieldMessage("optimizer.population", population, "must be >= 0 (0 = automatic)"));
  if (buffer_size < 0) return fail(FieldMessage("optimizer.buffer_size", buffer_size, "must be >= 0 (0 = automatic)"));
  if (!(kl_bound > 0) || !std::isfinite(kl_bound))
    return fail(FieldMessage("optimizer.kl_bound", kl_bound, "must be positive and finite"));
  if (!(max_entropy_loss >= 0) || !std::isfinite(max_entropy_loss))
    return fail(FieldMessage("optimizer.max_entropy_loss", max_entropy_loss, "must be >= 0 and finite"));
  if (max_evaluations < 1) return fail(FieldMessage("optimizer.max_evaluations", max_evaluations, "must be >= 1"));
  if (std::isnan(target_value)) return fail(FieldMessage("optimizer.target_value", target_value, "must not be NaN"));
  if (stagnation_iterations < 0)
    return fail(FieldMessage("optimizer.stagnation_iterations", stagnation_iterations, "must be >= 0"));
  if (!(min_stddev >= 0) || !std::isfinite(min_stddev))
    return fail(FieldMessage("optimizer.min_stddev", min_stddev, "must be >= 0 and finite"));
  return solver.IsValid(why);
}

MoreOptimizer::MoreOptimizer(const Eigen::VectorXd& x0, double sigma0, MoreOptimizerOptions options)
    : options_(std::move(options)), rng_(options_.seed) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument(why);
  MOEPS_REQUIRE(x0.size() >= 1, "x0.size()", x0.size(), "must be >= 1");
  RequireFinite("x0", x0);
  MOEPS_REQUIRE(sigma0 > 0 && std::isfinite(sigma0), "sigma0", sigma0, "must be positive and finite");
  const int d = static_cast<int>(x0.size());
  if (options_.population == 0) options_.population = std::max(8, 2 * d);
  if (options_.buffer_size == 0) options_.buffer_size = RecommendedSampleCount(d);
  MOEPS_REQUIRE(options_.buffer_size >= QuadraticFeatureCount(d), "optimizer.buffer_size", options_.buffer_size,
                "must be >= the number of quadratic features (" + std::to_string(QuadraticFeatureCount(d)) + ")");
  dist_ = Gaussian(x0, sigma0 * sigma0 * Eigen::MatrixXd::Identity(d, d));
  buffer_x_.resize(options_.buffer_size, d);
  buffer_f_.resize(options_.buffer_size);
  best_x_ = x0;
  StepOptions so;
  so.epsilon = options_.kl_bound;
  so.solver = options_.solver;
  step_ = std::make_unique<MoreStep>(so);
}

Eigen::MatrixXd MoreOptimizer::Ask() {
  asked_ = true;
  return dist_.Sample(options_.population, rng_);
}

void MoreOptimizer::Tell(const Eigen::Ref<const Eigen::MatrixXd>& points,
                         const Eigen::Ref<const Eigen::VectorXd>& values) {
  MOEPS_REQUIRE(asked_, "Tell()", "called before Ask()", "call Ask() first");
  RequireRows("points", points, -1, dist_.dim());
  MOEPS_REQUIRE(values.size() == points.rows(), "values.size()", values.size(),
                "must equal the number of points (" + std::to_string(points.rows()) + ")");
  RequireFinite("points", points);
  RequireFinite("values", values);
  asked_ = false;
  ++iterations_;
  evaluations_ += points.rows();
  bool improved = false;
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    if (values(i) < best_f_) {
      best_f_ = values(i);
      best_x_ = points.row(i).transpose();
      improved = true;
    }
    buffer_x_.row(buffer_next_) = points.row(i);
    buffer_f_(buffer_next_) = values(i);
    buffer_next_ = (buffer_next_ + 1) % options_.buffer_size;
    buffer_count_ = std::min(buffer_count_ + 1, options_.buffer_size);
  }
  last_mean_f_ = values.mean();
  since_improvement_ = improved ? 0 : since_improvement_ + 1;

  if (buffer_count_ >= QuadraticFeatureCount(dist_.dim())) {
    const Eigen::MatrixXd x = buffer_x_.topRows(buffer_count_);
    const Eigen::VectorXd r = -buffer_f_.head(buffer_count_);
    StepOptions so = step_->options();
    if (options_.max_entropy_loss > 0) {
      // H_min = gamma (H_old - h0) + h0 equals H_old - delta for h0 = H_old - D, gamma = 1 - delta / D.
      constexpr double D = 1e3;
      so.entropy_bound.enabled = true;
      so.entropy_bound.h0 = dist_.Entropy() - D;
      so.entropy_bound.gamma = 1.0 - options_.max_entropy_loss / D;
    }
    const MoreStep step(so);
    StepResult<Gaussian> res = step.Update(dist_, x, r, Eigen::VectorXd(), warm_.eta > 0 ? &warm_ : nullptr);
    last_step_ = res.summary;
    if (res.summary.accepted) {
      dist_ = std::move(res.distribution);
      warm_ = res.summary.multipliers();
    } else {
      ++rejected_;
    }
  }

  const double max_sd =
      std::sqrt(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(dist_.covariance(), Eigen::EigenvaluesOnly)
                    .eigenvalues()
                    .maxCoeff());
  if (best_f_ <= options_.target_value) stop_reason_ = "target value reached";
  else if (evaluations_ + options_.population > options_.max_evaluations) stop_reason_ = "evaluation budget exhausted";
  else if (options_.stagnation_iterations > 0 && since_improvement_ >= options_.stagnation_iterations)
    stop_reason_ = "stagnation: no improvement for " + std::to_string(since_improvement_) + " iterations";
  else if (max_sd < options_.min_stddev) stop_reason_ = "search distribution collapsed (max stddev < min_stddev)";
}

MinimizeResult Minimize(const std::function<double(const Eigen::VectorXd&)>& f, const Eigen::VectorXd& x0,
                        double sigma0, const MoreOptimizerOptions& options,
                        const std::function<bool(const MoreOptimizerProgress&)>& progress) {
  MOEPS_REQUIRE(static_cast<bool>(f), "f", "empty", "needs an objective function");
  MoreOptimizer opt(x0, sigma0, options);
  while (!opt.Done()) {
    const Eigen::MatrixXd x = opt.Ask();
    Eigen::VectorXd v(x.rows());
    for (Eigen::Index i = 0; i < x.rows(); ++i) v(i) = f(x.row(i).transpose());
    opt.Tell(x, v);
    if (progress) {
      MoreOptimizerProgress p;
      p.iteration = opt.iterations();
      p.evaluations = opt.evaluations();
      p.best_value = opt.best_value();
      p.mean_value = opt.last_population_mean();
      p.max_stddev = std::sqrt(opt.distribution().covariance().diagonal().maxCoeff());
      p.step = &opt.last_step();
      if (!progress(p)) break;
    }
  }
  MinimizeResult r;
  r.x = opt.best_point();
  r.value = opt.best_value();
  r.evaluations = opt.evaluations();
  r.iterations = opt.iterations();
  r.rejected_steps = opt.rejected_steps();
  r.reached_target = opt.best_value() <= options.target_value;
  r.stop_reason = opt.Done() ? opt.stop_reason() : "stopped by the progress callback";
  return r;
}

}  // namespace moeps
