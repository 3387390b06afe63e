// Di-SkilL's mixture of deep experts (docs/formulas.md Sec. 9): K experts with neural means and K energy-based
// context distributions under a uniform prior,
//
//   pi(theta | c) = sum_o pi(o | c) pi(theta | c, o),   pi(o | c) = pi(c | o) pi(o) / sum_o' pi(c | o') pi(o'),
//   pi(theta | c, o) = N(mu_o(c), L_o L_o^T)   (mu_o an Mlp c -> theta, L_o free and the same for every c),
//   pi(c | o) = exp(phi_o(c)) / Z_o             (phi_o an Mlp c -> 1: an energy model),  pi(o) = 1 / K.
//
// Normalisers. Z_o is never available in closed form. The reference implementation normalises every pi(c | o)
// over whatever batch of contexts it is evaluated on, log pi(c_j | o) = phi_o(c_j) - LSE_k phi_o(c_k), so the
// gating of a context depends on the batch it comes with (with a batch of one context it is exactly uniform).
// ContextNormaliser::kBatch does exactly that (the default, faithful to the published results);
// ContextNormaliser::kGiven uses log Z_o supplied by the caller, typically LogNormalisers() of one large batch
// per iteration (Z_o = sum over the batch of exp phi_o: a constant factor common to all o cancels in the
// gating), which makes pi(o | c) a function of c alone. The two agree when the batch is the whole support.
//
// Cholesky parameters (per expert, a vector z): full covariances hold d (d + 1) / 2 entries, the lower
// triangle column by column; diagonal ones d entries. Off-diagonal entries are L's entries; a diagonal entry is
// L_ii = softplus(z_i + s0) + min_std with s0 = softplus^-1(init_std - min_std), so z = 0 gives L = init_std I.
//
// Evaluation passes work on batches (one context or sample per row). The networks keep work buffers, so a
// DeepMixture is not shared between threads while it computes (copy it per thread). Numbers are float64; a
// row's expert mean is the same double alone or in any batch (models/mlp.h), the batch-normalised context
// densities are not (they depend on the batch by definition).
//
// File format (text, versioned; numbers round-trip bit for bit):
//   moeps-deep-mixture 1
//   context_dim <m>   parameter_dim <d>   components <K>   covariance full|diagonal   min_std <x>   init_std <x>
//   expert <o>        an Mlp block (models/mlp.h, SerializeMlp) for mu_o, then  cholesky_parameters <z...>
//   context <o>       an Mlp block for phi_o
//   ...               (experts and contexts alternate for o = 0 .. K-1)
//   end
// Every malformed field is std::invalid_argument naming the source, the line and the field (an error inside a
// network block names the block and its line too).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "moeps/models/mlp.h"
#include "moeps/models/random.h"

namespace moeps {

enum class ExpertCovariance { kFull, kDiagonal };
std::string ToString(ExpertCovariance c);
// "full" or "diagonal" (std::invalid_argument naming `field` otherwise).
ExpertCovariance ParseExpertCovariance(const std::string& field, const std::string& value);

enum class ContextNormaliser { kBatch, kGiven };

struct DeepMixtureOptions {
  int components = 10;
  int context_dim = 1;
  int parameter_dim = 1;
  std::vector<int> expert_hidden = {128};      // hidden widths of each mean network
  std::vector<int> context_hidden = {16, 16};  // hidden widths of each energy network
  ExpertCovariance covariance = ExpertCovariance::kFull;
  double init_std = 1.0;  // the standard deviation of z = 0
  double min_std = 1e-5;  // added to every softplus diagonal
  // Initialisation (Initialize): orthogonal weights with these gains, zero biases, z ~ N(0, cholesky_noise^2).
  double hidden_gain = 1.4142135623730951;  // sqrt(2)
  double expert_output_gain = 0.01;
  double context_output_gain = 0.01;
  double cholesky_noise = 0.01;
  // True if valid; otherwise false with "field = value: rule" in *why.
  bool IsValid(std::string* why) const;
};

// softplus(x) = log(1 + e^x) without overflow, and its inverse for y > 0.
double Softplus(double x);
double InverseSoftplus(double y);

class DeepExpert {
 public:
  DeepExpert() = default;
  DeepExpert(int context_dim, int parameter_dim, const std::vector<int>& hidden, ExpertCovariance covariance,
             double init_std, double min_std);

  int context_dim() const { return mean_.input_dim(); }
  int parameter_dim() const { return mean_.output_dim(); }
  ExpertCovariance covariance() const { return covariance_; }
  double init_std() const { return init_std_; }
  double min_std() const { return min_std_; }

  Mlp& mean_network() { return mean_; }
  const Mlp& mean_network() const { return mean_; }
  const Eigen::VectorXd& cholesky_parameters() const { return z_; }
  // Size d (d + 1) / 2 (full) or d (diagonal), finite (std::invalid_argument otherwise).
  void SetCholeskyParameters(const Eigen::Ref<const Eigen::VectorXd>& z);
  static Eigen::Index NumCholeskyParameters(int d, ExpertCovariance c);

  // L from the parameters (lower triangular, positive diagonal).
  Eigen::MatrixXd Cholesky() const;
  // dl/dz from dl/dL (d x d; its upper part is ignored; for diagonal covariances only the diagonal counts).
  Eigen::VectorXd CholeskyParameterGradient(const Eigen::Ref<const Eigen::MatrixXd>& dl_dl) const;
  // Writes a factor back into the parameters (the projected covariance after an update): off-diagonals as
  // they are (zero for diagonal covariances: std::invalid_argument if not), diagonals through the inverse
  // softplus with L_ii - min_std clamped below at the machine epsilon. L must be lower triangular, finite,
  // with a positive diagonal.
  void SetCholesky(const Eigen::Ref<const Eigen::MatrixXd>& l);

  // mu(c) for every row (N x d).
  Eigen::MatrixXd Means(const Eigen::Ref<const Eigen::MatrixXd>& contexts);
  // log N(theta_n | mu(c_n), L L^T) (N).
  Eigen::VectorXd LogDensity(const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                             const Eigen::Ref<const Eigen::MatrixXd>& theta);
  // theta_n = mu(c_n) + L z_n, z_n ~ N(0, I) drawn row by row (N x d).
  Eigen::MatrixXd Sample(const Eigen::Ref<const Eigen::MatrixXd>& contexts, Rng& rng);
  // H[N(., L L^T)] (the same for every context).
  double Entropy() const;

 private:
  Mlp mean_;
  Eigen::VectorXd z_;
  ExpertCovariance covariance_ = ExpertCovariance::kFull;
  double init_std_ = 1.0, min_std_ = 1e-5, s0_ = 0.0;
};

class DeepMixture {
 public:
  DeepMixture() = default;
  // Every network's parameters zero (Initialize draws them); std::invalid_argument if the options are invalid.
  explicit DeepMixture(const DeepMixtureOptions& options);
  // The reference's initialisation (see DeepMixtureOptions) from rng, for o = 0 .. K-1 in turn: expert o's mean
  // network, its Cholesky parameters, then context o's energy network.
  void Initialize(Rng& rng);

  int size() const { return static_cast<int>(experts_.size()); }
  int context_dim() const { return options_.context_dim; }
  int parameter_dim() const { return options_.parameter_dim; }
  const DeepMixtureOptions& options() const { return options_; }
  DeepExpert& expert(int o);
  const DeepExpert& expert(int o) const;
  Mlp& energy_network(int o);
  const Mlp& energy_network(int o) const;

  // phi_o(c_j) for every row and component (N x K).
  Eigen::MatrixXd Energies(const Eigen::Ref<const Eigen::MatrixXd>& contexts);
  // log Z_o = LSE_j phi_o(c_j) over this batch (K): the kGiven normaliser of one large batch.
  Eigen::VectorXd LogNormalisers(const Eigen::Ref<const Eigen::MatrixXd>& contexts);
  // log pi(c_j | o) (N x K): normalised over this batch (kBatch; N >= 1), or phi_o(c_j) - log_normalisers(o)
  // (kGiven; log_normalisers of size K, finite).
  Eigen::MatrixXd LogContextDensities(const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                                      ContextNormaliser normaliser = ContextNormaliser::kBatch,
                                      const Eigen::VectorXd& log_normalisers = Eigen::VectorXd());
  // log pi(o | c_j) (N x K) from log context densities: + log pi(o), minus the row's log-sum-exp.
  Eigen::MatrixXd LogGatingFrom(const Eigen::Ref<const Eigen::MatrixXd>& log_context_densities) const;
  Eigen::MatrixXd LogGating(const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                            ContextNormaliser normaliser = ContextNormaliser::kBatch,
                            const Eigen::VectorXd& log_normalisers = Eigen::VectorXd());
  // log pi(theta_n | c_n, o) (N x K).
  Eigen::MatrixXd LogExpertDensities(const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                                     const Eigen::Ref<const Eigen::MatrixXd>& theta);
  // log pi(o | c_n, theta_n) = log pi(theta_n | c_n, o) + log pi(o | c_n) - LSE_o' [...] (N x K).
  Eigen::MatrixXd LogResponsibilities(const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                                      const Eigen::Ref<const Eigen::MatrixXd>& theta,
                                      ContextNormaliser normaliser = ContextNormaliser::kBatch,
                                      const Eigen::VectorXd& log_normalisers = Eigen::VectorXd());
  // Inference: per row o ~ pi(o | c) (gating normalised as given, over the whole batch for kBatch), then
  // theta ~ pi(theta | c, o), or theta = mu_o(c) with use_mean. components receives o per row.
  Eigen::MatrixXd Act(const Eigen::Ref<const Eigen::MatrixXd>& contexts, Rng& rng, bool use_mean,
                      std::vector<int>* components = nullptr, ContextNormaliser normaliser = ContextNormaliser::kBatch,
                      const Eigen::VectorXd& log_normalisers = Eigen::VectorXd());

  std::string Serialize() const;
  static DeepMixture Parse(const std::string& text, const std::string& source = "model");
  void Save(const std::string& path) const;  // atomic
  static DeepMixture Load(const std::string& path);
  bool operator==(const DeepMixture& other) const;  // same options and every parameter bit for bit

 private:
  void RequireComponent(int o) const;
  DeepMixtureOptions options_;
  std::vector<DeepExpert> experts_;
  std::vector<Mlp> energies_;
};

}  // namespace moeps
