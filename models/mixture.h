// The SVSL skill library (docs/formulas.md Sec. 1; paper Sec. 3): a mixture of K experts
//   pi(theta | c) = sum_o pi(o | c) pi(theta | c, o),   pi(theta | c, o) = N(K_o c + k_o, Sigma_o)
// with a Gaussian context distribution pi(c | o) = N(mu_o, Gamma_o) per component and a categorical prior pi(o).
// Gating and responsibilities follow from Bayes' rule and are computed in log space with a per-row
// log-sum-exp:
//   log pi(o|c)       = log pi(c|o) + log pi(o) - LSE_o' [log pi(c|o') + log pi(o')]
//   log pi(o|c,theta) = log pi(theta|c,o) + log pi(o|c) - LSE_o' [log pi(theta|c,o') + log pi(o'|c)].
// Batches are row-major in the sample index: contexts N x m, theta N x d; per-component results N x K.
//
// Save/Load: a versioned, human-readable text format (see mixture.cc) that round-trips exactly (17
// significant digits; Cholesky factors are stored, not covariances). A malformed or truncated file is
// rejected with std::invalid_argument naming the line and what was expected.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "moeps/models/categorical.h"
#include "moeps/models/gaussian.h"
#include "moeps/models/linear_gaussian.h"
#include "moeps/models/random.h"
#include "moeps/models/text_io.h"

namespace moeps {

class Mixture {
 public:
  Mixture() = default;
  Mixture(int context_dim, int parameter_dim);

  int size() const { return static_cast<int>(experts_.size()); }
  int context_dim() const { return context_dim_; }
  int parameter_dim() const { return parameter_dim_; }

  const LinearGaussian& expert(int o) const;
  const Gaussian& context(int o) const;
  const Categorical& prior() const { return prior_; }
  // Numbers that change whenever component o's expert (context distribution) is set or added, unique across
  // every mixture of the process: equal numbers mean the same parameters (a copy of a mixture keeps them). They
  // let caches of per-component values (objectives/svsl/responsibility_cache.h) see what changed.
  std::uint64_t expert_revision(int o) const;
  std::uint64_t context_revision(int o) const;

  // Adds a component; the prior becomes uniform over all components (training holds it uniform).
  void Add(const LinearGaussian& expert, const Gaussian& context);
  // Removes component o; the prior is renormalised over the rest (uniform stays uniform).
  void Remove(int o);
  void SetExpert(int o, const LinearGaussian& expert);
  void SetContext(int o, const Gaussian& context);
  void SetPrior(const Categorical& prior);  // size must equal size()
  void SetUniformPrior();

  // N x K matrices.
  Eigen::MatrixXd LogContextDensities(const Eigen::Ref<const Eigen::MatrixXd>& contexts) const;  // log pi(c|o)
  Eigen::MatrixXd LogGating(const Eigen::Ref<const Eigen::MatrixXd>& contexts) const;            // log pi(o|c)
  // The same with another prior (e.g. the frozen gating pi_hat of the prior phase).
  Eigen::MatrixXd LogGating(const Eigen::Ref<const Eigen::MatrixXd>& contexts, const Categorical& prior) const;
  Eigen::MatrixXd LogExpertDensities(const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                                     const Eigen::Ref<const Eigen::MatrixXd>& theta) const;  // log pi(theta|c,o)
  // One column of the two matrices above, written into `out` (size N): the value for a sample is the same
  // double whichever other samples or components are computed with it (models/kernels.h), so callers may cache
  // columns and rows.
  void LogExpertDensity(int o, const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                        const Eigen::Ref<const Eigen::MatrixXd>& theta, Eigen::Ref<Eigen::VectorXd> out) const;
  void LogContextDensity(int o, const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                         Eigen::Ref<Eigen::VectorXd> out) const;
  Eigen::MatrixXd LogResponsibilities(const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                                      const Eigen::Ref<const Eigen::MatrixXd>& theta) const;  // log pi(o|c,theta)
  // log pi(theta | c) of the whole mixture (N).
  Eigen::VectorXd LogDensity(const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                             const Eigen::Ref<const Eigen::MatrixXd>& theta) const;
  // log pi(c) = LSE_o [log pi(c|o) + log pi(o)] (N).
  Eigen::VectorXd LogContextMarginal(const Eigen::Ref<const Eigen::MatrixXd>& contexts) const;

  // Inference sampling (the library in use): for each context row draw o ~ pi(o|c), then theta ~ pi(theta|c,o)
  // or, with use_mean, theta = K_o c + k_o. components receives the drawn o per row.
  Eigen::MatrixXd Act(const Eigen::Ref<const Eigen::MatrixXd>& contexts, Rng& rng, bool use_mean,
                      std::vector<int>* components = nullptr) const;
  // Training sampling of one component: c ~ pi(c|o), theta ~ pi(theta|c,o).
  void SampleComponent(int o, int n, Rng& rng, Eigen::MatrixXd* contexts, Eigen::MatrixXd* theta) const;
  // Joint sampling o ~ pi(o), c ~ pi(c|o), theta ~ pi(theta|c,o).
  void SampleJoint(int n, Rng& rng, std::vector<int>* components, Eigen::MatrixXd* contexts,
                   Eigen::MatrixXd* theta) const;

  // Monte-Carlo estimate of the expected mixture entropy E_c H[pi(theta|c)] over the given contexts:
  // `draws` samples theta ~ pi(theta|c) per context, averaging -log pi(theta|c).
  double ExpectedMixtureEntropy(const Eigen::Ref<const Eigen::MatrixXd>& contexts, int draws, Rng& rng) const;

  std::string Serialize() const;
  static Mixture Parse(const std::string& text, const std::string& source = "model");
  void Save(const std::string& path) const;  // atomic: writes path.tmp then renames
  static Mixture Load(const std::string& path);

  bool operator==(const Mixture& other) const;  // exact equality of every number

 private:
  void RequireComponent(int o) const;
  void RefreshCache(int o);  // whitened form of component o
  void RebuildCache();
  int context_dim_ = 0;
  int parameter_dim_ = 0;
  std::vector<LinearGaussian> experts_;
  std::vector<Gaussian> contexts_;
  std::vector<std::uint64_t> expert_revision_, context_revision_;
  Categorical prior_;
  // Whitened components stacked for one matrix product over all of them (rows [o d, (o+1) d) belong to o):
  // z = L^-1 theta - L^-1 K c - L^-1 k; log density = lognorm - |z|^2 / 2. Derived data, kept in sync by
  // every mutator.
  Eigen::MatrixXd e_inv_l_, e_gain_, c_inv_l_;
  Eigen::VectorXd e_offset_, e_lognorm_, c_offset_, c_lognorm_;
};

}  // namespace moeps
