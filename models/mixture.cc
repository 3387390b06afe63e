#include "moeps/models/mixture.h"

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "moeps/models/kernels.h"
#include "moeps/models/linalg.h"
#include "moeps/models/text_io.h"
#include "moeps/common/check.h"

namespace moeps {

namespace {
constexpr const char* kMagic = "moeps-mixture";
constexpr int kVersion = 1;

std::uint64_t NextRevision() {
  static std::atomic<std::uint64_t> next{1};
  return next.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

Mixture::Mixture(int context_dim, int parameter_dim) : context_dim_(context_dim), parameter_dim_(parameter_dim) {
  MOEPS_REQUIRE(context_dim >= 1, "mixture.context_dim", context_dim, "must be >= 1");
  MOEPS_REQUIRE(parameter_dim >= 1, "mixture.parameter_dim", parameter_dim, "must be >= 1");
  RebuildCache();
}

void Mixture::RequireComponent(int o) const {
  MOEPS_REQUIRE(o >= 0 && o < size(), "component", o, "must be in [0, " + std::to_string(size()) + ")");
}

const LinearGaussian& Mixture::expert(int o) const {
  RequireComponent(o);
  return experts_[o];
}

const Gaussian& Mixture::context(int o) const {
  RequireComponent(o);
  return contexts_[o];
}

std::uint64_t Mixture::expert_revision(int o) const {
  RequireComponent(o);
  return expert_revision_[o];
}

std::uint64_t Mixture::context_revision(int o) const {
  RequireComponent(o);
  return context_revision_[o];
}

void Mixture::RefreshCache(int o) {
  const int d = parameter_dim_, m = context_dim_;
  const LinearGaussian& e = experts_[o];
  const auto le = e.cholesky().triangularView<Eigen::Lower>();
  e_inv_l_.middleRows(o * d, d) = le.solve(Eigen::MatrixXd::Identity(d, d));
  e_gain_.middleRows(o * d, d) = le.solve(e.gain());
  e_offset_.segment(o * d, d) = le.solve(e.offset());
  e_lognorm_(o) = -0.5 * (d * kLog2Pi + e.log_det_covariance());
  const Gaussian& g = contexts_[o];
  const auto lc = g.cholesky().triangularView<Eigen::Lower>();
  c_inv_l_.middleRows(o * m, m) = lc.solve(Eigen::MatrixXd::Identity(m, m));
  c_offset_.segment(o * m, m) = lc.solve(g.mean());
  c_lognorm_(o) = -0.5 * (m * kLog2Pi + g.log_det_covariance());
}

void Mixture::RebuildCache() {
  const int k = size(), d = parameter_dim_, m = context_dim_;
  e_inv_l_.resize(k * d, d);
  e_gain_.resize(k * d, m);
  e_offset_.resize(k * d);
  e_lognorm_.resize(k);
  c_inv_l_.resize(k * m, m);
  c_offset_.resize(k * m);
  c_lognorm_.resize(k);
  for (int o = 0; o < k; ++o) RefreshCache(o);
}

void Mixture::SetExpert(int o, const LinearGaussian& expert) {
  RequireComponent(o);
  MOEPS_REQUIRE(expert.dim() == parameter_dim_ && expert.context_dim() == context_dim_, "expert.dim()", expert.dim(),
                "expert must be " + std::to_string(parameter_dim_) + " x " + std::to_string(context_dim_));
  experts_[o] = expert;
  expert_revision_[o] = NextRevision();
  RefreshCache(o);
}

void Mixture::SetContext(int o, const Gaussian& context) {
  RequireComponent(o);
  MOEPS_REQUIRE(context.dim() == context_dim_, "context.dim()", context.dim(),
                "must equal context_dim = " + std::to_string(context_dim_));
  contexts_[o] = context;
  context_revision_[o] = NextRevision();
  RefreshCache(o);
}

void Mixture::Add(const LinearGaussian& expert, const Gaussian& context) {
  MOEPS_REQUIRE(context_dim_ >= 1, "mixture.context_dim", context_dim_, "construct the mixture with its dimensions");
  MOEPS_REQUIRE(expert.dim() == parameter_dim_ && expert.context_dim() == context_dim_, "expert.dim()", expert.dim(),
                "expert must be " + std::to_string(parameter_dim_) + " x " + std::to_string(context_dim_));
  MOEPS_REQUIRE(context.dim() == context_dim_, "context.dim()", context.dim(),
                "must equal context_dim = " + std::to_string(context_dim_));
  experts_.push_back(expert);
  contexts_.push_back(context);
  expert_revision_.push_back(NextRevision());
  context_revision_.push_back(NextRevision());
  RebuildCache();
  SetUniformPrior();
}

void Mixture::Remove(int o) {
  RequireComponent(o);
  experts_.erase(experts_.begin() + o);
  contexts_.erase(contexts_.begin() + o);
  expert_revision_.erase(expert_revision_.begin() + o);
  context_revision_.erase(context_revision_.begin() + o);
  RebuildCache();
  if (experts_.empty()) {
    prior_ = Categorical();
    return;
  }
  Eigen::VectorXd lp(size());
  for (int i = 0, j = 0; i < prior_.size(); ++i)
    if (i != o) lp(j++) = prior_.log_probabilities()(i);
  if (!std::isfinite(LogSumExp(lp))) lp.setZero();
  prior_ = Categorical::FromLogits(lp);
}

void Mixture::SetPrior(const Categorical& prior) {
  MOEPS_REQUIRE(prior.size() == size(), "prior.size()", prior.size(),
                "must equal the number of components " + std::to_string(size()));
  prior_ = prior;
}

void Mixture::SetUniformPrior() { prior_ = Categorical::Uniform(size()); }

Eigen::MatrixXd Mixture::LogContextDensities(const Eigen::Ref<const Eigen::MatrixXd>& contexts) const {
  RequireRows("contexts", contexts, -1, context_dim_);
  Eigen::MatrixXd out(contexts.rows(), size());
  for (int o = 0; o < size(); ++o) LogContextDensity(o, contexts, out.col(o));
  return out;
}

Eigen::MatrixXd Mixture::LogGating(const Eigen::Ref<const Eigen::MatrixXd>& contexts) const {
  return LogGating(contexts, prior_);
}

Eigen::MatrixXd Mixture::LogGating(const Eigen::Ref<const Eigen::MatrixXd>& contexts, const Categorical& prior) const {
  MOEPS_REQUIRE(prior.size() == size(), "prior.size()", prior.size(),
                "must equal the number of components " + std::to_string(size()));
  Eigen::MatrixXd joint = LogContextDensities(contexts);
  joint.rowwise() += prior.log_probabilities().transpose();
  const Eigen::VectorXd lse = LogSumExpRows(joint);
  joint.colwise() -= lse;
  return joint;
}

Eigen::MatrixXd Mixture::LogExpertDensities(const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                                            const Eigen::Ref<const Eigen::MatrixXd>& theta) const {
  RequireRows("contexts", contexts, -1, context_dim_);
  RequireRows("theta", theta, contexts.rows(), parameter_dim_);
  Eigen::MatrixXd out(contexts.rows(), size());
  for (int o = 0; o < size(); ++o) LogExpertDensity(o, contexts, theta, out.col(o));
  return out;
}

void Mixture::LogExpertDensity(int o, const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                               const Eigen::Ref<const Eigen::MatrixXd>& theta, Eigen::Ref<Eigen::VectorXd> out) const {
  RequireComponent(o);
  RequireRows("contexts", contexts, -1, context_dim_);
  RequireRows("theta", theta, contexts.rows(), parameter_dim_);
  RequireRows("out", out, contexts.rows(), 1);
  const int d = parameter_dim_, m = context_dim_;
  const long kd = static_cast<long>(size()) * d;
  kernels::LogGaussianDensities(contexts.rows(), d, m, theta.data(), theta.outerStride(), contexts.data(),
                                contexts.outerStride(), e_inv_l_.data() + o * d, kd, e_gain_.data() + o * d, kd,
                                e_offset_.data() + o * d, e_lognorm_(o), out.data());
}

void Mixture::LogContextDensity(int o, const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                                Eigen::Ref<Eigen::VectorXd> out) const {
  RequireComponent(o);
  RequireRows("contexts", contexts, -1, context_dim_);
  RequireRows("out", out, contexts.rows(), 1);
  const int m = context_dim_;
  kernels::LogGaussianDensities(contexts.rows(), m, 0, contexts.data(), contexts.outerStride(), nullptr, 0,
                                c_inv_l_.data() + o * m, static_cast<long>(size()) * m, nullptr, 0,
                                c_offset_.data() + o * m, c_lognorm_(o), out.data());
}

Eigen::MatrixXd Mixture::LogResponsibilities(const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                                             const Eigen::Ref<const Eigen::MatrixXd>& theta) const {
  Eigen::MatrixXd joint = LogExpertDensities(contexts, theta) + LogGating(contexts);
  const Eigen::VectorXd lse = LogSumExpRows(joint);
  joint.colwise() -= lse;
  return joint;
}

Eigen::VectorXd Mixture::LogDensity(const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                                    const Eigen::Ref<const Eigen::MatrixXd>& theta) const {
  return LogSumExpRows(LogExpertDensities(contexts, theta) + LogGating(contexts));
}

Eigen::VectorXd Mixture::LogContextMarginal(const Eigen::Ref<const Eigen::MatrixXd>& contexts) const {
  Eigen::MatrixXd joint = LogContextDensities(contexts);
  joint.rowwise() += prior_.log_probabilities().transpose();
  return LogSumExpRows(joint);
}

namespace {
constexpr Eigen::Index kBlockRows = 2048;

int DrawFromLogRow(const Eigen::Ref<const Eigen::RowVectorXd>& log_p, Rng& rng) {
  const double u = rng.Uniform();
  double acc = 0;
  int last = -1;
  for (Eigen::Index o = 0; o < log_p.size(); ++o) {
    if (!(log_p(o) > -std::numeric_limits<double>::infinity())) continue;
    acc += std::exp(log_p(o));
    last = static_cast<int>(o);
    if (u < acc) return last;
  }
  return last;  // roundoff: acc slightly below 1
}
}  // namespace

Eigen::MatrixXd Mixture::Act(const Eigen::Ref<const Eigen::MatrixXd>& contexts, Rng& rng, bool use_mean,
                             std::vector<int>* components) const {
  MOEPS_REQUIRE(size() >= 1, "mixture.size()", size(), "must be >= 1 to act");
  RequireFinite("contexts", contexts);
  Eigen::MatrixXd theta(contexts.rows(), parameter_dim_);
  if (components) components->assign(contexts.rows(), 0);
  Eigen::MatrixXd gating;
  for (Eigen::Index n = 0; n < contexts.rows(); ++n) {
    // The gating in blocks of kBlockRows rows: memory O(block x K), not O(N x K), for large batches.
    if (n % kBlockRows == 0) gating = LogGating(contexts.middleRows(n, std::min(kBlockRows, contexts.rows() - n)));
    const int o = DrawFromLogRow(gating.row(n % kBlockRows), rng);
    MOEPS_CHECK(o >= 0, "gating row without a finite entry");
    if (components) (*components)[n] = o;
    const LinearGaussian& e = experts_[o];
    Eigen::VectorXd mean = e.gain() * contexts.row(n).transpose() + e.offset();
    if (!use_mean) {
      Eigen::VectorXd z(parameter_dim_);
      for (int i = 0; i < parameter_dim_; ++i) z(i) = rng.Normal();
      mean += e.cholesky().triangularView<Eigen::Lower>() * z;
    }
    theta.row(n) = mean.transpose();
  }
  return theta;
}

void Mixture::SampleComponent(int o, int n, Rng& rng, Eigen::MatrixXd* contexts, Eigen::MatrixXd* theta) const {
  RequireComponent(o);
  *contexts = contexts_[o].Sample(n, rng);
  *theta = experts_[o].Sample(*contexts, rng);
}

void Mixture::SampleJoint(int n, Rng& rng, std::vector<int>* components, Eigen::MatrixXd* contexts,
                          Eigen::MatrixXd* theta) const {
  MOEPS_REQUIRE(size() >= 1, "mixture.size()", size(), "must be >= 1 to sample");
  *components = prior_.Sample(n, rng);
  contexts->resize(n, context_dim_);
  theta->resize(n, parameter_dim_);
  for (int i = 0; i < n; ++i) {
    const int o = (*components)[i];
    contexts->row(i) = contexts_[o].Sample(1, rng);
    theta->row(i) = experts_[o].Sample(contexts->row(i), rng);
  }
}

double Mixture::ExpectedMixtureEntropy(const Eigen::Ref<const Eigen::MatrixXd>& contexts, int draws, Rng& rng) const {
  MOEPS_REQUIRE(draws >= 1, "draws", draws, "must be >= 1");
  MOEPS_REQUIRE(contexts.rows() >= 1, "contexts.rows()", contexts.rows(), "must be >= 1");
  Eigen::MatrixXd rep(contexts.rows() * draws, context_dim_);
  for (int k = 0; k < draws; ++k) rep.middleRows(k * contexts.rows(), contexts.rows()) = contexts;
  const Eigen::MatrixXd theta = Act(rep, rng, /*use_mean=*/false);
  double sum = 0;
  for (Eigen::Index n = 0; n < rep.rows(); n += kBlockRows) {
    const Eigen::Index b = std::min(kBlockRows, rep.rows() - n);
    sum += LogDensity(rep.middleRows(n, b), theta.middleRows(n, b)).sum();
  }
  return -sum / static_cast<double>(rep.rows());
}

// ---- text format ----------------------------------------------------------------------------------------
// moeps-mixture 1
// context_dim <m>
// parameter_dim <d>
// components <K>
// log_prior <K numbers>
// then per component o = 0..K-1:
//   component <o>
//   context_mean <m>          context_cholesky <m*m, row-major, lower triangle with zeros>
//   expert_gain <d*m, row-major>   expert_offset <d>   expert_cholesky <d*d, row-major>
// end

std::string Mixture::Serialize() const {
  std::ostringstream os;
  os << kMagic << ' ' << kVersion << '\n';
  os << "context_dim " << context_dim_ << '\n';
  os << "parameter_dim " << parameter_dim_ << '\n';
  os << "components " << size() << '\n';
  AppendNumbers(os, "log_prior",
                size() ? Eigen::MatrixXd(prior_.log_probabilities().transpose()) : Eigen::MatrixXd(1, 0));
  for (int o = 0; o < size(); ++o) {
    os << "component " << o << '\n';
    AppendNumbers(os, "context_mean", contexts_[o].mean().transpose());
    AppendNumbers(os, "context_cholesky", contexts_[o].cholesky());
    AppendNumbers(os, "expert_gain", experts_[o].gain());
    AppendNumbers(os, "expert_offset", experts_[o].offset().transpose());
    AppendNumbers(os, "expert_cholesky", experts_[o].cholesky());
  }
  os << "end\n";
  return os.str();
}

Mixture Mixture::Parse(const std::string& text, const std::string& source) {
  TextReader r(text, source);
  {
    const std::vector<std::string> head = r.Next("'" + std::string(kMagic) + " " + std::to_string(kVersion) + "'");
    if (head.size() != 2 || head[0] != kMagic)
      r.Fail("not a moeps mixture file (first line must be '" + std::string(kMagic) + " <version>')");
    const long version = r.Integer("version", head[1], 0, 1000000);
    if (version != kVersion)
      r.Fail("format version " + std::to_string(version) + " is not supported (this build reads version " +
             std::to_string(kVersion) + ")");
  }
  const int m = static_cast<int>(r.ExpectInteger("context_dim", 1, 10000));
  const int d = static_cast<int>(r.ExpectInteger("parameter_dim", 1, 10000));
  const int k = static_cast<int>(r.ExpectInteger("components", 0, 1000000));
  Mixture mix(m, d);
  const Eigen::VectorXd log_prior = r.ExpectMatrix("log_prior", 1, k, /*finite=*/false).transpose();
  Categorical prior;
  if (k > 0) prior = r.Checked("log_prior", [&] { return Categorical::FromLogProbabilities(log_prior); });
  for (int o = 0; o < k; ++o) {
    const long idx = r.ExpectInteger("component", 0, k - 1);
    if (idx != o) r.Fail("expected 'component " + std::to_string(o) + "', found component " + std::to_string(idx));
    r.set_context("component " + std::to_string(o) + ": ");
    const Eigen::VectorXd mu = r.ExpectMatrix("context_mean", 1, m).transpose();
    const Eigen::MatrixXd lc = r.ExpectCholesky("context_cholesky", m);
    Gaussian ctx = r.Checked("context", [&] { return Gaussian::FromCholesky(mu, lc); });
    const Eigen::MatrixXd gain = r.ExpectMatrix("expert_gain", d, m);
    const Eigen::VectorXd off = r.ExpectMatrix("expert_offset", 1, d).transpose();
    const Eigen::MatrixXd le = r.ExpectCholesky("expert_cholesky", d);
    LinearGaussian ex = r.Checked("expert", [&] { return LinearGaussian::FromCholesky(gain, off, le); });
    mix.experts_.push_back(ex);
    mix.contexts_.push_back(ctx);
    mix.expert_revision_.push_back(NextRevision());
    mix.context_revision_.push_back(NextRevision());
  }
  r.set_context("");
  if (r.Expect("end", 0).size() != 0) r.Fail("expected 'end'");
  mix.RebuildCache();
  mix.prior_ = prior;
  return mix;
}

void Mixture::Save(const std::string& path) const { WriteTextAtomically(path, Serialize()); }

Mixture Mixture::Load(const std::string& path) { return Parse(ReadTextFile(path), path); }

bool Mixture::operator==(const Mixture& o) const {
  if (context_dim_ != o.context_dim_ || parameter_dim_ != o.parameter_dim_ || size() != o.size()) return false;
  if (size() && prior_.log_probabilities() != o.prior_.log_probabilities()) return false;
  for (int i = 0; i < size(); ++i) {
    if (contexts_[i].mean() != o.contexts_[i].mean() || contexts_[i].cholesky() != o.contexts_[i].cholesky())
      return false;
    if (experts_[i].gain() != o.experts_[i].gain() || experts_[i].offset() != o.experts_[i].offset() ||
        experts_[i].cholesky() != o.experts_[i].cholesky())
      return false;
  }
  return true;
}

}  // namespace moeps
