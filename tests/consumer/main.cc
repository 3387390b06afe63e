#include <cstdio>

#include <moeps/objectives/more_optimizer.h>

int main() {
  moeps::MoreOptimizerOptions o;
  o.target_value = 1e-6;
  o.max_evaluations = 20000;
  auto r = moeps::Minimize([](const Eigen::VectorXd& x) { return x.squaredNorm(); }, Eigen::VectorXd::Ones(3), 1.0, o);
  std::printf("consumer: f = %g after %ld evaluations\n", r.value, r.evaluations);
  return r.reached_target ? 0 : 1;
}
