#include "moeps/models/deep_mixture.h"

#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "moeps/common/check.h"
#include "moeps/common/numbers.h"
#include "moeps/common/files.h"
#include "moeps/models/linalg.h"
#include "moeps/models/text_io.h"

namespace moeps {

namespace {

constexpr const char* kMagic = "moeps-deep-mixture";
constexpr int kVersion = 1;

double Sigmoid(double x) {
  if (x >= 0) return 1.0 / (1.0 + std::exp(-x));
  const double e = std::exp(x);
  return e / (1.0 + e);
}

void RequireWidths(const std::string& field, const std::vector<int>& widths, std::string* why, bool* ok) {
  for (std::size_t i = 0; i < widths.size() && *ok; ++i)
    if (widths[i] < 1 || widths[i] > 100000) {
      *why = FieldMessage(field + "[" + std::to_string(i) + "]", widths[i], "must be in [1, 100000]");
      *ok = false;
    }
}

std::vector<int> Sizes(int in, const std::vector<int>& hidden, int out) {
  std::vector<int> s{in};
  s.insert(s.end(), hidden.begin(), hidden.end());
  s.push_back(out);
  return s;
}

std::vector<int> Hidden(const std::vector<int>& sizes) { return {sizes.begin() + 1, sizes.end() - 1}; }

}  // namespace

std::string ToString(ExpertCovariance c) { return c == ExpertCovariance::kFull ? "full" : "diagonal"; }

ExpertCovariance ParseExpertCovariance(const std::string& field, const std::string& value) {
  if (value == "full") return ExpertCovariance::kFull;
  if (value == "diagonal") return ExpertCovariance::kDiagonal;
  ThrowInvalid(field, "'" + value + "'", "must be 'full' or 'diagonal'");
}

bool DeepMixtureOptions::IsValid(std::string* why) const {
  std::string local;
  std::string& w = why ? *why : local;
  auto fail = [&](const std::string& field, double v, const std::string& rule) {
    w = FieldMessage(field, v, rule);
    return false;
  };
  if (components < 1 || components > 100000) return fail("components", components, "must be in [1, 100000]");
  if (context_dim < 1 || context_dim > 10000) return fail("context_dim", context_dim, "must be in [1, 10000]");
  if (parameter_dim < 1 || parameter_dim > 10000) return fail("parameter_dim", parameter_dim, "must be in [1, 10000]");
  bool ok = true;
  RequireWidths("expert_hidden", expert_hidden, &w, &ok);
  RequireWidths("context_hidden", context_hidden, &w, &ok);
  if (!ok) return false;
  if (!(std::isfinite(min_std) && min_std >= 0.0)) return fail("min_std", min_std, "must be finite and >= 0");
  if (!(std::isfinite(init_std) && init_std > min_std))
    return fail("init_std", init_std, "must be finite and > min_std (" + FormatDouble(min_std) + ")");
  for (const auto& [name, v] : {std::pair<const char*, double>{"hidden_gain", hidden_gain},
                                {"expert_output_gain", expert_output_gain},
                                {"context_output_gain", context_output_gain},
                                {"cholesky_noise", cholesky_noise}})
    if (!(std::isfinite(v) && v >= 0.0)) return fail(name, v, "must be finite and >= 0");
  return true;
}

double Softplus(double x) { return x > 0 ? x + std::log1p(std::exp(-x)) : std::log1p(std::exp(x)); }

double InverseSoftplus(double y) {
  MOEPS_REQUIRE(y > 0.0 && std::isfinite(y), "softplus value", y, "must be finite and > 0");
  return y + std::log(-std::expm1(-y));
}

// ---------------------------------------------------------------- DeepExpert

DeepExpert::DeepExpert(int context_dim, int parameter_dim, const std::vector<int>& hidden, ExpertCovariance covariance,
                       double init_std, double min_std)
    : mean_(Sizes(context_dim, hidden, parameter_dim)),
      z_(Eigen::VectorXd::Zero(NumCholeskyParameters(parameter_dim, covariance))),
      covariance_(covariance),
      init_std_(init_std),
      min_std_(min_std),
      s0_(InverseSoftplus(init_std - min_std)) {}

Eigen::Index DeepExpert::NumCholeskyParameters(int d, ExpertCovariance c) {
  return c == ExpertCovariance::kFull ? static_cast<Eigen::Index>(d) * (d + 1) / 2 : d;
}

void DeepExpert::SetCholeskyParameters(const Eigen::Ref<const Eigen::VectorXd>& z) {
  MOEPS_REQUIRE(z.size() == z_.size(), "cholesky_parameters.size()", z.size(),
                "must be " + std::to_string(z_.size()) + " (" + ToString(covariance_) +
                    ", d = " + std::to_string(parameter_dim()) + ")");
  RequireFinite("cholesky_parameters", z);
  z_ = z;
}

Eigen::MatrixXd DeepExpert::Cholesky() const {
  const int d = parameter_dim();
  Eigen::MatrixXd l = Eigen::MatrixXd::Zero(d, d);
  if (covariance_ == ExpertCovariance::kDiagonal) {
    for (int i = 0; i < d; ++i) l(i, i) = Softplus(z_(i) + s0_) + min_std_;
    return l;
  }
  Eigen::Index k = 0;
  for (int j = 0; j < d; ++j)
    for (int i = j; i < d; ++i, ++k) l(i, j) = i == j ? Softplus(z_(k) + s0_) + min_std_ : z_(k);
  return l;
}

Eigen::VectorXd DeepExpert::CholeskyParameterGradient(const Eigen::Ref<const Eigen::MatrixXd>& dl_dl) const {
  const int d = parameter_dim();
  RequireRows("dl_dL", dl_dl, d, d);
  Eigen::VectorXd g(z_.size());
  if (covariance_ == ExpertCovariance::kDiagonal) {
    for (int i = 0; i < d; ++i) g(i) = dl_dl(i, i) * Sigmoid(z_(i) + s0_);
    return g;
  }
  Eigen::Index k = 0;
  for (int j = 0; j < d; ++j)
    for (int i = j; i < d; ++i, ++k) g(k) = i == j ? dl_dl(i, i) * Sigmoid(z_(k) + s0_) : dl_dl(i, j);
  return g;
}

void DeepExpert::SetCholesky(const Eigen::Ref<const Eigen::MatrixXd>& l) {
  const int d = parameter_dim();
  RequireRows("cholesky", l, d, d);
  RequireFinite("cholesky", l);
  for (int j = 0; j < d; ++j)
    for (int i = 0; i < d; ++i) {
      const std::string at = "cholesky(" + std::to_string(i) + "," + std::to_string(j) + ")";
      if (i == j) MOEPS_REQUIRE(l(i, i) > 0.0, at, l(i, i), "must be > 0");
      if (i < j) MOEPS_REQUIRE(l(i, j) == 0.0, at, l(i, j), "must be 0 (lower triangular)");
      if (i > j && covariance_ == ExpertCovariance::kDiagonal)
        MOEPS_REQUIRE(l(i, j) == 0.0, at, l(i, j), "must be 0 (diagonal covariance)");
    }
  const double eps = std::numeric_limits<double>::epsilon();
  auto diag = [&](int i) { return InverseSoftplus(std::max(l(i, i) - min_std_, eps)) - s0_; };
  if (covariance_ == ExpertCovariance::kDiagonal) {
    for (int i = 0; i < d; ++i) z_(i) = diag(i);
    return;
  }
  Eigen::Index k = 0;
  for (int j = 0; j < d; ++j)
    for (int i = j; i < d; ++i, ++k) z_(k) = i == j ? diag(i) : l(i, j);
}

Eigen::MatrixXd DeepExpert::Means(const Eigen::Ref<const Eigen::MatrixXd>& contexts) {
  RequireRows("contexts", contexts, -1, context_dim());
  MOEPS_REQUIRE(contexts.rows() >= 1, "contexts.rows()", contexts.rows(), "must be >= 1");
  return mean_.Forward(contexts);
}

Eigen::VectorXd DeepExpert::LogDensity(const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                                       const Eigen::Ref<const Eigen::MatrixXd>& theta) {
  RequireRows("theta", theta, contexts.rows(), parameter_dim());
  const Eigen::MatrixXd diff = (theta - Means(contexts)).transpose();  // d x N
  const Eigen::MatrixXd l = Cholesky();
  const Eigen::MatrixXd w = l.triangularView<Eigen::Lower>().solve(diff);
  const double norm = -0.5 * parameter_dim() * kLog2Pi - l.diagonal().array().log().sum();
  return (norm - 0.5 * w.colwise().squaredNorm().array()).matrix().transpose();
}

Eigen::MatrixXd DeepExpert::Sample(const Eigen::Ref<const Eigen::MatrixXd>& contexts, Rng& rng) {
  Eigen::MatrixXd theta = Means(contexts);
  const Eigen::MatrixXd l = Cholesky();
  Eigen::VectorXd z(parameter_dim());
  for (Eigen::Index n = 0; n < theta.rows(); ++n) {
    for (int i = 0; i < parameter_dim(); ++i) z(i) = rng.Normal();
    theta.row(n) += (l.triangularView<Eigen::Lower>() * z).transpose();
  }
  return theta;
}

double DeepExpert::Entropy() const {
  return 0.5 * parameter_dim() * (1.0 + kLog2Pi) + Cholesky().diagonal().array().log().sum();
}

// ---------------------------------------------------------------- DeepMixture

DeepMixture::DeepMixture(const DeepMixtureOptions& options) : options_(options) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument("DeepMixtureOptions: " + why);
  for (int o = 0; o < options_.components; ++o) {
    experts_.emplace_back(options_.context_dim, options_.parameter_dim, options_.expert_hidden, options_.covariance,
                          options_.init_std, options_.min_std);
    energies_.emplace_back(Sizes(options_.context_dim, options_.context_hidden, 1));
  }
}

void DeepMixture::Initialize(Rng& rng) {
  for (int o = 0; o < size(); ++o) {
    DeepExpert& e = experts_[o];
    e.mean_network().InitOrthogonal(rng, options_.hidden_gain, options_.expert_output_gain);
    Eigen::VectorXd z(e.cholesky_parameters().size());
    for (Eigen::Index i = 0; i < z.size(); ++i) z(i) = options_.cholesky_noise * rng.Normal();
    e.SetCholeskyParameters(z);
    energies_[o].InitOrthogonal(rng, options_.hidden_gain, options_.context_output_gain);
  }
}

void DeepMixture::RequireComponent(int o) const {
  MOEPS_REQUIRE(o >= 0 && o < size(), "component", o, "must be in [0, " + std::to_string(size()) + ")");
}

DeepExpert& DeepMixture::expert(int o) {
  RequireComponent(o);
  return experts_[o];
}
const DeepExpert& DeepMixture::expert(int o) const {
  RequireComponent(o);
  return experts_[o];
}
Mlp& DeepMixture::energy_network(int o) {
  RequireComponent(o);
  return energies_[o];
}
const Mlp& DeepMixture::energy_network(int o) const {
  RequireComponent(o);
  return energies_[o];
}

Eigen::MatrixXd DeepMixture::Energies(const Eigen::Ref<const Eigen::MatrixXd>& contexts) {
  RequireRows("contexts", contexts, -1, context_dim());
  MOEPS_REQUIRE(contexts.rows() >= 1, "contexts.rows()", contexts.rows(), "must be >= 1");
  Eigen::MatrixXd e(contexts.rows(), size());
  for (int o = 0; o < size(); ++o) e.col(o) = energies_[o].Forward(contexts).col(0);
  return e;
}

Eigen::VectorXd DeepMixture::LogNormalisers(const Eigen::Ref<const Eigen::MatrixXd>& contexts) {
  const Eigen::MatrixXd e = Energies(contexts);
  Eigen::VectorXd z(size());
  for (int o = 0; o < size(); ++o) z(o) = LogSumExp(e.col(o));
  return z;
}

Eigen::MatrixXd DeepMixture::LogContextDensities(const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                                                 ContextNormaliser normaliser, const Eigen::VectorXd& log_normalisers) {
  Eigen::MatrixXd e = Energies(contexts);
  if (normaliser == ContextNormaliser::kBatch) {
    for (int o = 0; o < size(); ++o) e.col(o).array() -= LogSumExp(e.col(o));
    return e;
  }
  MOEPS_REQUIRE(log_normalisers.size() == size(), "log_normalisers.size()", log_normalisers.size(),
                "must equal the number of components, " + std::to_string(size()));
  RequireFinite("log_normalisers", log_normalisers);
  for (int o = 0; o < size(); ++o) e.col(o).array() -= log_normalisers(o);
  return e;
}

Eigen::MatrixXd DeepMixture::LogGatingFrom(const Eigen::Ref<const Eigen::MatrixXd>& log_context_densities) const {
  RequireRows("log_context_densities", log_context_densities, -1, size());
  Eigen::MatrixXd g = log_context_densities.array() - std::log(static_cast<double>(size()));
  g.colwise() -= LogSumExpRows(g);
  return g;
}

Eigen::MatrixXd DeepMixture::LogGating(const Eigen::Ref<const Eigen::MatrixXd>& contexts, ContextNormaliser normaliser,
                                       const Eigen::VectorXd& log_normalisers) {
  return LogGatingFrom(LogContextDensities(contexts, normaliser, log_normalisers));
}

Eigen::MatrixXd DeepMixture::LogExpertDensities(const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                                                const Eigen::Ref<const Eigen::MatrixXd>& theta) {
  RequireRows("contexts", contexts, -1, context_dim());
  Eigen::MatrixXd out(contexts.rows(), size());
  for (int o = 0; o < size(); ++o) out.col(o) = experts_[o].LogDensity(contexts, theta);
  return out;
}

Eigen::MatrixXd DeepMixture::LogResponsibilities(const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                                                 const Eigen::Ref<const Eigen::MatrixXd>& theta,
                                                 ContextNormaliser normaliser, const Eigen::VectorXd& log_normalisers) {
  Eigen::MatrixXd joint = LogExpertDensities(contexts, theta) + LogGating(contexts, normaliser, log_normalisers);
  joint.colwise() -= LogSumExpRows(joint);
  return joint;
}

Eigen::MatrixXd DeepMixture::Act(const Eigen::Ref<const Eigen::MatrixXd>& contexts, Rng& rng, bool use_mean,
                                 std::vector<int>* components, ContextNormaliser normaliser,
                                 const Eigen::VectorXd& log_normalisers) {
  RequireFinite("contexts", contexts);
  const Eigen::MatrixXd gating = LogGating(contexts, normaliser, log_normalisers);
  const Eigen::Index n = contexts.rows();
  const int d = parameter_dim();
  // Per row: the component (inverse CDF of the gating), then d normals unless use_mean.
  std::vector<int> pick(n);
  Eigen::MatrixXd noise = Eigen::MatrixXd::Zero(n, d);
  for (Eigen::Index r = 0; r < n; ++r) {
    const double u = rng.Uniform();
    double acc = 0.0;
    int o = size() - 1;
    for (int k = 0; k < size(); ++k) {
      acc += std::exp(gating(r, k));
      if (u < acc) {
        o = k;
        break;
      }
    }
    pick[r] = o;
    if (!use_mean)
      for (int i = 0; i < d; ++i) noise(r, i) = rng.Normal();
  }
  Eigen::MatrixXd theta(n, d);
  for (int o = 0; o < size(); ++o) {
    std::vector<Eigen::Index> rows;
    for (Eigen::Index r = 0; r < n; ++r)
      if (pick[r] == o) rows.push_back(r);
    if (rows.empty()) continue;
    Eigen::MatrixXd c(static_cast<Eigen::Index>(rows.size()), context_dim());
    for (std::size_t j = 0; j < rows.size(); ++j) c.row(static_cast<Eigen::Index>(j)) = contexts.row(rows[j]);
    const Eigen::MatrixXd mu = experts_[o].Means(c);
    const Eigen::MatrixXd l = experts_[o].Cholesky();
    for (std::size_t j = 0; j < rows.size(); ++j) {
      theta.row(rows[j]) = mu.row(static_cast<Eigen::Index>(j));
      if (!use_mean)
        theta.row(rows[j]) += (l.triangularView<Eigen::Lower>() * noise.row(rows[j]).transpose()).transpose();
    }
  }
  if (components) components->assign(pick.begin(), pick.end());
  return theta;
}

// ---------------------------------------------------------------- files

std::string DeepMixture::Serialize() const {
  std::ostringstream os;
  os << kMagic << ' ' << kVersion << '\n';
  os << "context_dim " << context_dim() << '\n';
  os << "parameter_dim " << parameter_dim() << '\n';
  os << "components " << size() << '\n';
  os << "covariance " << ToString(options_.covariance) << '\n';
  AppendNumbers(os, "min_std", Eigen::MatrixXd::Constant(1, 1, options_.min_std));
  AppendNumbers(os, "init_std", Eigen::MatrixXd::Constant(1, 1, options_.init_std));
  for (int o = 0; o < size(); ++o) {
    const Mlp& mean = experts_[o].mean_network();
    os << "expert " << o << '\n' << SerializeMlp(mean, Adam(mean.num_parameters(), AdamOptions()));
    AppendNumbers(os, "cholesky_parameters", experts_[o].cholesky_parameters().transpose());
    os << "context " << o << '\n' << SerializeMlp(energies_[o], Adam(energies_[o].num_parameters(), AdamOptions()));
  }
  os << "end\n";
  return os.str();
}

DeepMixture DeepMixture::Parse(const std::string& text, const std::string& source) {
  TextReader r(text, source);
  {
    const std::vector<std::string> head = r.Next("'" + std::string(kMagic) + " " + std::to_string(kVersion) + "'");
    if (head.size() != 2 || head[0] != kMagic)
      r.Fail("not a moeps deep-mixture file (first line must be '" + std::string(kMagic) + " <version>')");
    const long version = r.Integer("version", head[1], 0, 1000000);
    if (version != kVersion)
      r.Fail("format version " + std::to_string(version) + " is not supported (this build reads version " +
             std::to_string(kVersion) + ")");
  }
  DeepMixtureOptions o;
  o.context_dim = static_cast<int>(r.ExpectInteger("context_dim", 1, 10000));
  o.parameter_dim = static_cast<int>(r.ExpectInteger("parameter_dim", 1, 10000));
  o.components = static_cast<int>(r.ExpectInteger("components", 1, 100000));
  {
    const std::vector<std::string> c = r.Expect("covariance", 1);
    o.covariance = r.Checked("covariance", [&] { return ParseExpertCovariance("covariance", c[0]); });
  }
  o.min_std = r.Number("min_std", r.Expect("min_std", 1)[0], NonFinite::kReject);
  o.init_std = r.Number("init_std", r.Expect("init_std", 1)[0], NonFinite::kReject);
  std::string why;
  if (!o.IsValid(&why)) r.Fail(why);
  // The networks' hidden widths come from the blocks: the first expert's and the first context's, which every
  // other must repeat.
  std::vector<Mlp> means, energies;
  std::vector<Eigen::VectorXd> zs;
  auto block = [&](const std::string& what, int in, int out) {
    int first = 0;
    const std::string b = r.ReadBlock(what + " (an mlp block)", &first);
    const std::string where = source + ": line " + std::to_string(first) + " (" + what + ")";
    Mlp net = ParseMlp(b, where).net;
    if (net.input_dim() != in || net.output_dim() != out)
      r.Fail(what + ": sizes " + std::to_string(net.input_dim()) + " -> " + std::to_string(net.output_dim()) +
             ", expected " + std::to_string(in) + " -> " + std::to_string(out));
    return net;
  };
  for (int k = 0; k < o.components; ++k) {
    const long ei = r.ExpectInteger("expert", 0, o.components - 1);
    if (ei != k) r.Fail("expected 'expert " + std::to_string(k) + "', found expert " + std::to_string(ei));
    means.push_back(block("expert " + std::to_string(k) + " mean network", o.context_dim, o.parameter_dim));
    r.set_context("expert " + std::to_string(k) + ": ");
    zs.push_back(
        r.ExpectMatrix("cholesky_parameters", 1, DeepExpert::NumCholeskyParameters(o.parameter_dim, o.covariance))
            .transpose());
    r.set_context("");
    const long ci = r.ExpectInteger("context", 0, o.components - 1);
    if (ci != k) r.Fail("expected 'context " + std::to_string(k) + "', found context " + std::to_string(ci));
    energies.push_back(block("context " + std::to_string(k) + " energy network", o.context_dim, 1));
    if (k > 0 && means.back().sizes() != means.front().sizes())
      r.Fail("expert " + std::to_string(k) + " mean network: hidden widths differ from expert 0's");
    if (k > 0 && energies.back().sizes() != energies.front().sizes())
      r.Fail("context " + std::to_string(k) + " energy network: hidden widths differ from context 0's");
  }
  if (r.Expect("end", 0).size() != 0) r.Fail("expected 'end'");
  o.expert_hidden = Hidden(means.front().sizes());
  o.context_hidden = Hidden(energies.front().sizes());
  DeepMixture mix(o);
  for (int k = 0; k < o.components; ++k) {
    mix.experts_[k].mean_network().SetParameters(means[k].parameters());
    mix.experts_[k].SetCholeskyParameters(zs[k]);
    mix.energies_[k].SetParameters(energies[k].parameters());
  }
  return mix;
}

void DeepMixture::Save(const std::string& path) const { WriteTextAtomically(path, Serialize()); }

DeepMixture DeepMixture::Load(const std::string& path) { return Parse(ReadTextFile(path), path); }

bool DeepMixture::operator==(const DeepMixture& other) const {
  const DeepMixtureOptions &a = options_, &b = other.options_;
  if (a.components != b.components || a.context_dim != b.context_dim || a.parameter_dim != b.parameter_dim ||
      a.covariance != b.covariance || a.expert_hidden != b.expert_hidden || a.context_hidden != b.context_hidden ||
      !(a.min_std == b.min_std) || !(a.init_std == b.init_std))
    return false;
  for (int o = 0; o < size(); ++o) {
    if (experts_[o].mean_network().parameters() != other.experts_[o].mean_network().parameters()) return false;
    if (experts_[o].cholesky_parameters() != other.experts_[o].cholesky_parameters()) return false;
    if (energies_[o].parameters() != other.energies_[o].parameters()) return false;
  }
  return true;
}

}  // namespace moeps
