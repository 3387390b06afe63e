// The MORE optimizer driven by ask/tell: you own the evaluation loop (a simulator, a cluster, ...).
#include <cstdio>

#include <moeps/objectives/more_optimizer.h>

int main() {
  moeps::MoreOptimizerOptions o;
  o.target_value = 1e-8;
  o.max_evaluations = 20000;
  o.seed = 1;
  const Eigen::VectorXd optimum = Eigen::VectorXd::LinSpaced(5, -1.0, 1.0);
  moeps::MoreOptimizer opt(Eigen::VectorXd::Zero(5), 1.0, o);
  while (!opt.Done()) {
    const Eigen::MatrixXd points = opt.Ask();  // population x d
    Eigen::VectorXd values(points.rows());
    for (int i = 0; i < points.rows(); ++i) values[i] = (points.row(i).transpose() - optimum).squaredNorm();
    opt.Tell(points, values);
  }
  const double error = (opt.best_point() - optimum).norm();
  std::printf("f = %.3g after %ld evaluations, %d iterations (%s), |x - x*| = %.2g\n", opt.best_value(),
              opt.evaluations(), opt.iterations(), opt.stop_reason().c_str(), error);
  const bool ok = opt.best_value() <= o.target_value && error < 1e-3;
  std::printf("ask_tell: %s\n", ok ? "OK" : "FAILED");
  return ok ? 0 : 1;
}
