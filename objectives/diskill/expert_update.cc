#include "moeps/objectives/diskill/expert_update.h"

#include <chrono>
#include <cmath>
#include <limits>
#include <string>

#include "moeps/common/check.h"
#include "moeps/common/numbers.h"
#include "moeps/models/linalg.h"

namespace moeps {

bool ExpertUpdateOptions::IsValid(std::string* why) const {
  std::string local;
  std::string& w = why ? *why : local;
  auto fail = [&](const std::string& field, double v, const std::string& rule) {
    w = FieldMessage(field, v, rule);
    return false;
  };
  if (!(std::isfinite(epsilon_mean) && epsilon_mean > 0))
    return fail("epsilon_mean", epsilon_mean, "must be finite and > 0");
  if (!(std::isfinite(epsilon_cov) && epsilon_cov > 0))
    return fail("epsilon_cov", epsilon_cov, "must be finite and > 0");
  if (!std::isfinite(entropy_coefficient)) return fail("entropy_coefficient", entropy_coefficient, "must be finite");
  if (!(std::isfinite(trust_region_coefficient) && trust_region_coefficient >= 0))
    return fail("trust_region_coefficient", trust_region_coefficient, "must be finite and >= 0");
  if (epochs < 0 || epochs > 1000000) return fail("epochs", epochs, "must be in [0, 1000000]");
  std::string inner;
  if (!solver.IsValid(&inner)) {
    w = "solver: " + inner;
    return false;
  }
  return true;
}

void FillOldPolicy(DeepExpert* expert, ExpertBatch* batch) {
  MOEPS_REQUIRE(expert && batch, "FillOldPolicy", "null", "needs an expert and a batch");
  batch->old_means = expert->Means(batch->contexts);
  batch->old_cholesky = expert->Cholesky();
  batch->old_log_density = expert->LogDensity(batch->contexts, batch->theta);
}

ExpertUpdater::ExpertUpdater(ExpertUpdateOptions options) : options_(std::move(options)) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument("ExpertUpdateOptions: " + why);
}

KlProjectionOptions ExpertUpdater::ProjectionOptions() const {
  KlProjectionOptions o;
  o.epsilon_mean = options_.epsilon_mean;
  o.epsilon_cov = options_.epsilon_cov;
  o.solver = options_.solver;
  return o;
}

Eigen::VectorXd ExpertUpdater::Standardise(const Eigen::VectorXd& a) {
  MOEPS_REQUIRE(a.size() >= 2, "advantages.size()", a.size(), "must be >= 2 to standardise");
  const double mean = a.mean();
  const double sd = std::sqrt((a.array() - mean).square().sum() / static_cast<double>(a.size() - 1));
  return ((a.array() - mean) / (sd + 1e-8)).matrix();
}

double ExpertUpdater::Loss(DeepExpert* expert, const ExpertBatch& b, const Eigen::VectorXd& adv,
                           Eigen::VectorXd* mean_gradient, Eigen::VectorXd* cholesky_gradient, KlProjection* projection,
                           double* surrogate) const {
  MOEPS_REQUIRE(expert && projection, "ExpertUpdater::Loss", "null", "needs an expert and a projection");
  const Eigen::Index n = b.contexts.rows();
  const int d = expert->parameter_dim();
  RequireRows("advantages", adv, n, 1);
  const bool diagonal = expert->covariance() == ExpertCovariance::kDiagonal;
  // 1. The network's Gaussian and its projections.
  const Eigen::MatrixXd mu = expert->Means(b.contexts);  // keeps the activations for Backward below
  const Eigen::MatrixXd l = expert->Cholesky();
  const Eigen::MatrixXd sigma = l * l.transpose();
  const Eigen::MatrixXd old_sigma = b.old_cholesky * b.old_cholesky.transpose();
  const MeanProjection mp = projection->ProjectMeans(mu, b.old_means, b.old_cholesky);
  const CovarianceProjection cp = diagonal ? projection->ProjectVariances(sigma.diagonal(), old_sigma.diagonal())
                                           : projection->ProjectCovariance(sigma, old_sigma);
  const auto lt = cp.cholesky.triangularView<Eigen::Lower>();
  // 2. The loss.
  const Eigen::MatrixXd delta = (b.theta - mp.means).transpose();  // d x n
  const Eigen::MatrixXd w = lt.solve(delta);                       // L~^-1 delta
  const double log_det_half = cp.cholesky.diagonal().array().log().sum();
  const Eigen::ArrayXd log_n = -0.5 * w.colwise().squaredNorm().transpose().array() - log_det_half - 0.5 * d * kLog2Pi;
  const Eigen::ArrayXd r = (log_n - b.old_log_density.array()).exp();
  const double dn = static_cast<double>(n);
  const double sur = -(r * adv.array()).sum() / dn;
  const double entropy = 0.5 * d * (1.0 + kLog2Pi) + log_det_half;
  const Eigen::MatrixXd diff = (mu - mp.means).transpose();  // d x n, zero on rows inside the bound
  const Eigen::MatrixXd wd = lt.solve(diff);
  const double kappa = options_.trust_region_coefficient;
  const double tr = kappa * 0.5 * wd.colwise().squaredNorm().sum() / dn;
  const double loss = sur - options_.entropy_coefficient * entropy + tr;
  if (surrogate) *surrogate = sur;
  if (!mean_gradient && !cholesky_gradient) return loss;
  if (!std::isfinite(loss)) {  // no gradient of a non-finite loss: NaN, for the caller to refuse
    const double nan = std::numeric_limits<double>::quiet_NaN();
    if (mean_gradient) mean_gradient->setConstant(expert->mean_network().num_parameters(), nan);
    if (cholesky_gradient) cholesky_gradient->setConstant(expert->cholesky_parameters().size(), nan);
    return loss;
  }
  // 3. Gradients. a_i = d loss / d log N_i; d log N_i / d mu~_i = P delta_i, d log N_i / d Sigma~ =
  // 1/2 (P delta_i delta_i^T P - P) with P = Sigma~^-1; d H / d Sigma~ = P / 2.
  const Eigen::ArrayXd a = -r * adv.array() / dn;
  const Eigen::MatrixXd v = lt.transpose().solve(w);  // P delta, d x n
  const Eigen::MatrixXd p = lt.transpose().solve(lt.solve(Eigen::MatrixXd::Identity(d, d)));
  const Eigen::MatrixXd g_mean_proj = (v * a.matrix().asDiagonal()).transpose();  // n x d
  const Eigen::MatrixXd g_sigma_proj =
      0.5 * (v * a.matrix().asDiagonal() * v.transpose()) - 0.5 * (a.sum() + options_.entropy_coefficient) * p;
  if (mean_gradient) {
    Eigen::MatrixXd g_mu = projection->MeanBackward(mp, b.old_cholesky, g_mean_proj);
    g_mu += (kappa / dn) * lt.transpose().solve(wd).transpose();  // kappa / n * P (mu_i - mu~_i)
    expert->mean_network().Backward(g_mu, mean_gradient);
  }
  if (cholesky_gradient) {
    const Eigen::MatrixXd g_sigma = projection->CovarianceBackward(cp, g_sigma_proj);
    *cholesky_gradient = expert->CholeskyParameterGradient(CovarianceToCholeskyGradient(l, g_sigma));
  }
  return loss;
}

ExpertUpdateSummary ExpertUpdater::Update(DeepExpert* expert, Adam* mean_adam, Adam* cholesky_adam,
                                          const ExpertBatch& b) const {
  const auto t0 = std::chrono::steady_clock::now();
  MOEPS_REQUIRE(expert && mean_adam && cholesky_adam, "ExpertUpdater::Update", "null",
                "needs an expert and its two optimisers");
  const int m = expert->context_dim(), d = expert->parameter_dim();
  const Eigen::Index n = b.contexts.rows();
  MOEPS_REQUIRE(n >= 2, "batch.contexts.rows()", n, "must be >= 2");
  RequireRows("batch.contexts", b.contexts, n, m);
  RequireRows("batch.theta", b.theta, n, d);
  RequireRows("batch.advantages", b.advantages, n, 1);
  RequireRows("batch.old_log_density", b.old_log_density, n, 1);
  RequireRows("batch.old_means", b.old_means, n, d);
  RequireRows("batch.old_cholesky", b.old_cholesky, d, d);
  for (const auto* f : {&b.contexts, &b.theta, &b.old_means, &b.old_cholesky}) RequireFinite("batch", *f);
  RequireFinite("batch.advantages", b.advantages);
  RequireFinite("batch.old_log_density", b.old_log_density);
  MOEPS_REQUIRE(mean_adam->size() == expert->mean_network().num_parameters(), "mean_adam.size()", mean_adam->size(),
                "must equal the mean network's parameters, " + std::to_string(expert->mean_network().num_parameters()));
  MOEPS_REQUIRE(cholesky_adam->size() == expert->cholesky_parameters().size(), "cholesky_adam.size()",
                cholesky_adam->size(),
                "must equal the Cholesky parameters, " + std::to_string(expert->cholesky_parameters().size()));
  const Eigen::VectorXd adv = options_.normalise_advantages ? Standardise(b.advantages) : b.advantages;
  KlProjection projection(ProjectionOptions());
  ExpertUpdateSummary s;
  s.entropy_before = expert->Entropy();
  Eigen::VectorXd gm, gz;
  for (int epoch = 0; epoch < options_.epochs; ++epoch) {
    double sur = 0.0;
    const double loss = Loss(expert, b, adv, &gm, &gz, &projection, &sur);
    if (!std::isfinite(loss) || !gm.allFinite() || !gz.allFinite()) {
      s.rejected_step = true;
      s.message = "epoch " + std::to_string(epoch) + ": non-finite loss or gradient (loss " + FormatDouble(loss) +
                  "); stopped with the parameters of the last good epoch";
      break;
    }
    if (epoch == 0) s.loss_first = loss;
    s.loss_last = loss;
    s.surrogate_last = sur;
    mean_adam->Step(expert->mean_network().mutable_parameters(), gm);
    Eigen::VectorXd z = expert->cholesky_parameters();
    cholesky_adam->Step(z, gz);
    expert->SetCholeskyParameters(z);
    ++s.epochs;
  }
  // The final network's projection; its covariance becomes the expert's.
  const Eigen::MatrixXd mu = expert->Means(b.contexts);
  const Eigen::MatrixXd l = expert->Cholesky();
  const Eigen::MatrixXd sigma = l * l.transpose(), old_sigma = b.old_cholesky * b.old_cholesky.transpose();
  const MeanProjection mp = projection.ProjectMeans(mu, b.old_means, b.old_cholesky);
  const bool diagonal = expert->covariance() == ExpertCovariance::kDiagonal;
  const CovarianceProjection cp = diagonal ? projection.ProjectVariances(sigma.diagonal(), old_sigma.diagonal())
                                           : projection.ProjectCovariance(sigma, old_sigma);
  s.mean_kl_max = mp.kl.maxCoeff();
  s.mean_rows_projected = mp.active;
  s.cov_kl = cp.kl_before;
  expert->SetCholesky(cp.cholesky);
  const Eigen::MatrixXd written = expert->Cholesky();
  s.cov_kl_written = KlCovariance(written * written.transpose(), old_sigma);
  s.entropy_after = expert->Entropy();
  s.projection = projection.stats();
  if (s.message.empty())
    s.message = std::to_string(s.epochs) + " epochs, loss " + FormatDouble(s.loss_first) + " -> " +
                FormatDouble(s.loss_last) + ", " + std::to_string(s.projection.fallbacks) + " projection fallbacks";
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return s;
}

}  // namespace moeps
