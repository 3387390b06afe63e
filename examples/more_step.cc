// One MORE step on your own samples: draw from a Gaussian, score the samples, and let MoreStep fit a quadratic
// surrogate and solve its dual for the new Gaussian within the KL bound epsilon.
#include <cstdio>

#include <moeps/models/gaussian.h>
#include <moeps/models/random.h>
#include <moeps/objectives/more_step.h>

int main() {
  const Eigen::VectorXd target = (Eigen::VectorXd(3) << 1.0, -2.0, 0.5).finished();
  const moeps::Gaussian old(Eigen::VectorXd::Zero(3), Eigen::MatrixXd::Identity(3, 3));

  moeps::Rng rng(7);
  const Eigen::MatrixXd samples = old.Sample(60, rng);  // N x d rows
  Eigen::VectorXd rewards(samples.rows());
  for (int i = 0; i < samples.rows(); ++i) rewards[i] = -(samples.row(i).transpose() - target).squaredNorm();

  moeps::StepOptions so;
  so.epsilon = 0.1;  // KL(new || old) <= 0.1
  const moeps::MoreStep step(so);
  const auto res = step.Update(old, samples, rewards);
  std::printf("%s\n", res.summary.BriefReport().c_str());

  const double before = (old.mean() - target).norm(), after = (res.distribution.mean() - target).norm();
  const double kl = res.distribution.KL(old);
  std::printf("distance of the mean to the optimum: %.4f -> %.4f, KL = %.4f (bound %.2f)\n", before, after, kl,
              so.epsilon);
  const bool ok = res.summary.accepted && after < before && kl <= so.epsilon * (1 + so.kl_slack);
  std::printf("more_step: %s\n", ok ? "OK" : "FAILED");
  return ok ? 0 : 1;
}
