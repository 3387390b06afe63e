#include "moeps/objectives/diskill/trainer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <string>
#include <type_traits>
#include <utility>

#include "moeps/common/check.h"
#include "moeps/common/checksum.h"
#include "moeps/common/config_text.h"
#include "moeps/common/files.h"
#include "moeps/common/numbers.h"
#include "moeps/models/linalg.h"
#include "moeps/models/text_io.h"

namespace moeps {

namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// What a stream is drawn for (StreamSeed's fourth input).
enum DiskillStream : std::uint64_t { kInitStream = 1, kEnvBatch = 2, kExpertSamples = 3, kTest = 4 };

std::vector<int> Sizes(int in, const std::vector<int>& hidden, int out) {
  std::vector<int> s{in};
  s.insert(s.end(), hidden.begin(), hidden.end());
  s.push_back(out);
  return s;
}

Eigen::MatrixXd Rows(const Eigen::MatrixXd& m, int first, int count) { return m.middleRows(first, count); }

constexpr const char* kCheckpointMagic = "moeps-diskill-checkpoint";
constexpr int kCheckpointVersion = 1;

std::string Widths(const std::vector<int>& w) {
  std::string s;
  for (std::size_t i = 0; i < w.size(); ++i) s += (i ? "," : "") + std::to_string(w[i]);
  return s.empty() ? "none" : s;
}

// The config's lines as key -> value.
std::map<std::string, std::string> ConfigMap(const std::string& text) {
  std::map<std::string, std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    const auto eq = line.find(" = ");
    if (eq != std::string::npos) out[line.substr(0, eq)] = line.substr(eq + 3);
  }
  return out;
}

Eigen::VectorXd Row(const Eigen::MatrixXd& m) { return m.row(0).transpose(); }

}  // namespace

bool DiskillConfig::IsValid(std::string* why) const {
  std::string local;
  std::string& w = why ? *why : local;
  auto fail = [&](const std::string& field, double v, const std::string& rule) {
    w = FieldMessage(field, v, rule);
    return false;
  };
  if (components < 1 || components > 10000) return fail("components", components, "must be in [1, 10000]");
  if (!curriculum && components != 1)
    return fail("components", components, "must be 1 without a curriculum (curriculum = false is BBRL)");
  if (samples_per_expert < 2 || samples_per_expert > 1000000)
    return fail("samples_per_expert", samples_per_expert, "must be in [2, 1000000]");
  if (env_contexts < 1 || env_contexts > 10000000) return fail("env_contexts", env_contexts, "must be in [1, 1e7]");
  if (iterations < 0) return fail("iterations", static_cast<double>(iterations), "must be >= 0");
  for (const auto& [name, v] :
       {std::pair<const char*, double>{"alpha", alpha}, {"beta", beta}, {"alpha_tilde", alpha_tilde}})
    if (!std::isfinite(v)) return fail(name, v, "must be finite");
  for (const auto& [name, v] : {std::pair<const char*, double>{"epsilon_mean", epsilon_mean},
                                {"epsilon_cov", epsilon_cov},
                                {"expert_learning_rate", expert_learning_rate},
                                {"critic_learning_rate", critic_learning_rate},
                                {"context_learning_rate", context_learning_rate},
                                {"adam_eps", adam_eps},
                                {"context_max_gradient_norm", context_max_gradient_norm}})
    if (!(std::isfinite(v) && v > 0)) return fail(name, v, "must be finite and > 0");
  if (!(std::isfinite(trust_region_coefficient) && trust_region_coefficient >= 0))
    return fail("trust_region_coefficient", trust_region_coefficient, "must be finite and >= 0");
  for (const auto& [name, v] : {std::pair<const char*, int>{"expert_epochs", expert_epochs},
                                {"critic_epochs", critic_epochs},
                                {"context_epochs", context_epochs}})
    if (v < 0 || v > 1000000) return fail(name, v, "must be in [0, 1000000]");
  for (const auto& [name, widths] : {std::pair<const char*, const std::vector<int>*>{"expert_hidden", &expert_hidden},
                                     {"critic_hidden", &critic_hidden},
                                     {"context_hidden", &context_hidden}})
    for (std::size_t i = 0; i < widths->size(); ++i)
      if ((*widths)[i] < 1 || (*widths)[i] > 100000)
        return fail(std::string(name) + "[" + std::to_string(i) + "]", (*widths)[i], "must be in [1, 100000]");
  if (!(std::isfinite(context_clip) && context_clip > 0 && context_clip < 1))
    return fail("context_clip", context_clip, "must be in (0, 1)");
  if (norm_buffer_iterations < 1 || norm_buffer_iterations > 1000000)
    return fail("norm_buffer_iterations", norm_buffer_iterations, "must be in [1, 1000000]");
  if (test_contexts < 1 || test_contexts > 10000000) return fail("test_contexts", test_contexts, "must be in [1, 1e7]");
  if (eval_every < 0) return fail("eval_every", eval_every, "must be >= 0");
  std::string inner;
  if (!solver.IsValid(&inner)) {
    w = "solver: " + inner;
    return false;
  }
  return true;
}

std::string DiskillConfig::Serialize() const {
  std::ostringstream os;
  auto line = [&](const char* key, const std::string& value) { os << key << " = " << value << '\n'; };
  auto num = [&](const char* key, double v) { line(key, FormatDouble(v)); };
  line("task", task.empty() ? "none" : task);
  line("curriculum", curriculum ? "true" : "false");
  line("components", std::to_string(components));
  line("samples_per_expert", std::to_string(samples_per_expert));
  line("env_contexts", std::to_string(env_contexts));
  line("iterations", std::to_string(iterations));
  num("alpha", alpha);
  num("beta", beta);
  num("alpha_tilde", alpha_tilde);
  num("epsilon_mean", epsilon_mean);
  num("epsilon_cov", epsilon_cov);
  num("trust_region_coefficient", trust_region_coefficient);
  line("expert_epochs", std::to_string(expert_epochs));
  line("critic_epochs", std::to_string(critic_epochs));
  line("context_epochs", std::to_string(context_epochs));
  num("expert_learning_rate", expert_learning_rate);
  num("critic_learning_rate", critic_learning_rate);
  num("context_learning_rate", context_learning_rate);
  num("adam_eps", adam_eps);
  line("expert_hidden", Widths(expert_hidden));
  line("critic_hidden", Widths(critic_hidden));
  line("context_hidden", Widths(context_hidden));
  line("covariance", ToString(covariance));
  num("context_clip", context_clip);
  num("context_max_gradient_norm", context_max_gradient_norm);
  line("norm_buffer_iterations", std::to_string(norm_buffer_iterations));
  line("normaliser", normaliser == ContextNormaliser::kBatch ? "batch" : "given");
  line("test_contexts", std::to_string(test_contexts));
  line("eval_every", std::to_string(eval_every));
  line("seed", std::to_string(seed));
  line("solver", ToString(solver.backend));
  return os.str();
}

namespace {

std::vector<int> ParseWidths(const std::string& key, const std::string& value) {
  std::vector<int> out;
  if (value == "none") return out;
  std::istringstream in(value);
  for (std::string cell; std::getline(in, cell, ',');)
    out.push_back(ParseInteger<int>(key, TrimConfigSpace(cell), 1, 100000));
  if (out.empty() || value.back() == ',')
    ThrowInvalid(key, QuoteValue(value), "must be comma-separated widths in [1, 100000] such as 32,32, or none");
  return out;
}

bool ParseBool(const std::string& key, const std::string& value) {
  if (value == "true") return true;
  if (value == "false") return false;
  ThrowInvalid(key, QuoteValue(value), "must be true or false");
}

const std::vector<std::string>& DiskillKeys() {
  static const std::vector<std::string> keys = [] {
    std::vector<std::string> k;
    std::istringstream in(DiskillConfig().Serialize());
    for (std::string line; std::getline(in, line);) k.push_back(line.substr(0, line.find(" = ")));
    return k;
  }();
  return keys;
}

}  // namespace

void DiskillConfig::Set(const std::string& key, const std::string& value) {
  auto integer = [&](auto* field, long long lo, long long hi) {
    using T = std::remove_reference_t<decltype(*field)>;
    *field = ParseInteger<T>(key, value, static_cast<T>(lo), static_cast<T>(hi));
  };
  auto number = [&](double* field) { *field = ParseDouble(key, value); };
  if (key == "preset") {
    *this = Preset(value);
  } else if (key == "task") {
    task = value == "none" ? "" : value;
  } else if (key == "curriculum") {
    curriculum = ParseBool(key, value);
  } else if (key == "components") {
    integer(&components, 1, 10000);
  } else if (key == "samples_per_expert") {
    integer(&samples_per_expert, 2, 1000000);
  } else if (key == "env_contexts") {
    integer(&env_contexts, 1, 10000000);
  } else if (key == "iterations") {
    integer(&iterations, 0, 1000000000000LL);
  } else if (key == "alpha") {
    number(&alpha);
  } else if (key == "beta") {
    number(&beta);
  } else if (key == "alpha_tilde") {
    number(&alpha_tilde);
  } else if (key == "epsilon_mean") {
    number(&epsilon_mean);
  } else if (key == "epsilon_cov") {
    number(&epsilon_cov);
  } else if (key == "trust_region_coefficient") {
    number(&trust_region_coefficient);
  } else if (key == "expert_epochs") {
    integer(&expert_epochs, 0, 1000000);
  } else if (key == "critic_epochs") {
    integer(&critic_epochs, 0, 1000000);
  } else if (key == "context_epochs") {
    integer(&context_epochs, 0, 1000000);
  } else if (key == "expert_learning_rate") {
    number(&expert_learning_rate);
  } else if (key == "critic_learning_rate") {
    number(&critic_learning_rate);
  } else if (key == "context_learning_rate") {
    number(&context_learning_rate);
  } else if (key == "adam_eps") {
    number(&adam_eps);
  } else if (key == "expert_hidden") {
    expert_hidden = ParseWidths(key, value);
  } else if (key == "critic_hidden") {
    critic_hidden = ParseWidths(key, value);
  } else if (key == "context_hidden") {
    context_hidden = ParseWidths(key, value);
  } else if (key == "covariance") {
    covariance = ParseExpertCovariance(key, value);
  } else if (key == "context_clip") {
    number(&context_clip);
  } else if (key == "context_max_gradient_norm") {
    number(&context_max_gradient_norm);
  } else if (key == "norm_buffer_iterations") {
    integer(&norm_buffer_iterations, 1, 1000000);
  } else if (key == "normaliser") {
    if (value == "batch") normaliser = ContextNormaliser::kBatch;
    else if (value == "given") normaliser = ContextNormaliser::kGiven;
    else ThrowInvalid(key, QuoteValue(value), "must be batch or given");
  } else if (key == "test_contexts") {
    integer(&test_contexts, 1, 10000000);
  } else if (key == "eval_every") {
    integer(&eval_every, 0, 1000000000);
  } else if (key == "seed") {
    std::uint64_t s = 0;
    integer(&s, 0, std::numeric_limits<long long>::max());
    seed = s;
  } else if (key == "solver") {
    solver.backend = ParseSolverBackend(value, key);
  } else {
    std::vector<std::string> known{"preset"};
    known.insert(known.end(), DiskillKeys().begin(), DiskillKeys().end());
    ThrowUnknownConfigKey("Di-SkilL/BBRL", key, known);
  }
}

void DiskillConfig::ApplyText(const std::string& text, const std::string& source) {
  ApplyConfigText(text, source, [this](const std::string& key, const std::string& value) { Set(key, value); });
}

DiskillConfig DiskillConfig::Preset(const std::string& name) {
  DiskillConfig c;  // Di-SkilL's common settings (Adam 3e-4 / 1e-4, 100 epochs, eps_mu 0.05, n 50, |B| 5000)
  if (name == "diskill") return c;
  const bool reacher = name == "reacher5-diskill" || name == "reacher5-sparse";
  if (reacher) {
    // Di-SkilL Table 5 (5-link reacher): K 10, alpha 1e-4, beta 16, experts and critics [32, 32], full
    // covariances, eps_Sigma 0.001, trust-region coefficient 100; 4500 iterations.
    c.task = name;
    return c;
  }
  if (name == "table-tennis-4d-fg" || name == "table-tennis-5d") {
    // Di-SkilL Table 3 (5-D: 10 experts, expert [128]) and Table 2 (the 4-D ablation: 5 experts, [64]); both
    // alpha 1e-3, beta 0.5, critic [8, 8], full covariances, eps_Sigma 0.005, coefficient 100.
    c.task = name;
    c.components = name == "table-tennis-5d" ? 10 : 5;
    c.expert_hidden = {name == "table-tennis-5d" ? 128 : 64};
    c.critic_hidden = {8, 8};
    c.alpha = 1e-3;
    c.beta = 0.5;
    c.epsilon_cov = 0.005;
    return c;
  }
  if (name == "bbrl" || name == "reacher5-diskill-bbrl" || name == "reacher5-sparse-bbrl" ||
      name == "table-tennis-4d-fg-bbrl" || name == "table-tennis-5d-bbrl") {
    // BBRL: one expert without curriculum, no entropy or responsibility term, trust-region coefficient 25.
    c.curriculum = false;
    c.components = 1;
    c.alpha = 0.0;
    c.beta = 0.0;
    c.context_epochs = 0;
    c.trust_region_coefficient = 25.0;
    c.critic_hidden = {32, 32};
    if (name != "bbrl") c.task = name.substr(0, name.size() - 5);
    if (name.rfind("reacher5-", 0) == 0) {
      // Di-SkilL's BBRL column for the 5-link reacher: 240 samples per iteration, policy [64, 64], full
      // covariance, eps_Sigma 0.005.
      c.samples_per_expert = 240;
      c.expert_hidden = {64, 64};
      c.epsilon_cov = 0.005;
    } else if (name != "bbrl") {
      // Table tennis: 209 samples per iteration; 4-D policy [32], eps_Sigma 0.001; 5-D [32, 32], 0.0005.
      const bool five = name == "table-tennis-5d-bbrl";
      c.samples_per_expert = 209;
      c.expert_hidden = five ? std::vector<int>{32, 32} : std::vector<int>{32};
      c.epsilon_cov = five ? 0.0005 : 0.001;
    }
    return c;
  }
  throw std::invalid_argument("preset = '" + name + "': unknown (known Di-SkilL presets: " + JoinNames(PresetNames()) +
                              ")");
}

std::vector<std::string> DiskillConfig::PresetNames() {
  return {"diskill",
          "bbrl",
          "reacher5-diskill",
          "reacher5-diskill-bbrl",
          "reacher5-sparse",
          "reacher5-sparse-bbrl",
          "table-tennis-4d-fg",
          "table-tennis-4d-fg-bbrl",
          "table-tennis-5d",
          "table-tennis-5d-bbrl"};
}

std::string DiskillConfig::PresetFor(const std::string& task, bool bbrl) {
  const std::string own = bbrl ? task + "-bbrl" : task;
  for (const std::string& n : PresetNames())
    if (n == own) return own;
  return bbrl ? "bbrl" : "diskill";
}

DiskillTrainer::DiskillTrainer(DiskillConfig config, int context_dim, int parameter_dim, ContextSampler sampler,
                               EpisodeEvaluator evaluator)
    : config_(std::move(config)), sampler_(std::move(sampler)), evaluator_(std::move(evaluator)) {
  std::string why;
  if (!config_.IsValid(&why)) throw std::invalid_argument("DiskillConfig: " + why);
  MOEPS_REQUIRE(sampler_ != nullptr, "sampler", "null", "a context sampler is needed");
  MOEPS_REQUIRE(evaluator_ != nullptr, "evaluator", "null", "an episode evaluator is needed");
  DeepMixtureOptions mo;
  mo.components = config_.components;
  mo.context_dim = context_dim;
  mo.parameter_dim = parameter_dim;
  mo.expert_hidden = config_.expert_hidden;
  mo.context_hidden = config_.context_hidden;
  mo.covariance = config_.covariance;
  model_ = DeepMixture(mo);
  Rng rng(StreamSeed(config_.seed, 0, 0, kInitStream));
  model_.Initialize(rng);
  auto adam = [&](Eigen::Index n, double lr) {
    AdamOptions o;
    o.learning_rate = lr;
    o.eps = config_.adam_eps;
    return Adam(n, o);
  };
  for (int o = 0; o < config_.components; ++o) {
    ExpertState s;
    s.critic = Mlp(Sizes(context_dim, config_.critic_hidden, 1));
    s.critic.InitOrthogonal(rng, std::sqrt(2.0), 1.0);
    s.mean_adam = adam(model_.expert(o).mean_network().num_parameters(), config_.expert_learning_rate);
    s.cholesky_adam = adam(model_.expert(o).cholesky_parameters().size(), config_.expert_learning_rate);
    s.context_adam = adam(model_.energy_network(o).num_parameters(), config_.context_learning_rate);
    s.critic_adam = adam(s.critic.num_parameters(), config_.critic_learning_rate);
    state_.push_back(std::move(s));
  }
}

DiskillIterationSummary DiskillTrainer::Step() {
  const int k = config_.components, n = config_.samples_per_expert, m = model_.context_dim(),
            d = model_.parameter_dim();
  DiskillIterationSummary sum;
  auto t0 = Clock::now();
  // 1. The iteration's environment contexts.
  // Without a curriculum (BBRL) there is no B: the expert's contexts come from the sampler itself.
  const bool curriculum = config_.curriculum;
  Eigen::MatrixXd big, energies;
  if (curriculum) {
    Rng rb(StreamSeed(config_.seed, static_cast<std::uint64_t>(iteration_), 0, kEnvBatch));
    big = sampler_(config_.env_contexts, rb);
    RequireRows("sampled contexts", big, config_.env_contexts, m);
    RequireFinite("sampled contexts", big);
    // phi_o over B for every o: unchanged until the context updates of step 8, which refresh their own column.
    energies = model_.Energies(big);
  }
  // 2. Per expert: contexts from its softmax over B (with replacement), parameters from the network.
  Eigen::MatrixXd c(static_cast<Eigen::Index>(k) * n, m), th(static_cast<Eigen::Index>(k) * n, d);
  for (int o = 0; o < k; ++o) {
    Rng rs(StreamSeed(config_.seed, static_cast<std::uint64_t>(iteration_), static_cast<std::uint64_t>(o),
                      kExpertSamples));
    if (!curriculum) {
      const Eigen::MatrixXd co = sampler_(n, rs);
      RequireRows("sampled contexts", co, n, m);
      RequireFinite("sampled contexts", co);
      c.middleRows(static_cast<Eigen::Index>(o) * n, n) = co;
      th.middleRows(static_cast<Eigen::Index>(o) * n, n) = model_.expert(o).Sample(co, rs);
      continue;
    }
    const Eigen::VectorXd phi = energies.col(o);
    const Eigen::ArrayXd p = (phi.array() - LogSumExp(phi)).exp();
    std::vector<double> cdf(p.size());
    double acc = 0.0;
    for (Eigen::Index j = 0; j < p.size(); ++j) cdf[j] = (acc += p(j));
    Eigen::MatrixXd co(n, m);
    for (int i = 0; i < n; ++i) {
      const double u = rs.Uniform() * acc;
      const auto it = std::upper_bound(cdf.begin(), cdf.end(), u);
      const Eigen::Index j = std::min<Eigen::Index>(it - cdf.begin(), p.size() - 1);
      co.row(i) = big.row(j);
    }
    c.middleRows(static_cast<Eigen::Index>(o) * n, n) = co;
    th.middleRows(static_cast<Eigen::Index>(o) * n, n) = model_.expert(o).Sample(co, rs);
  }
  sum.seconds_sampling = Since(t0);
  // 3. The episodes.
  t0 = Clock::now();
  EpisodeResults res;
  evaluator_(c, th, &res);
  RequireRows("evaluator reward", res.reward, c.rows(), 1);
  RequireFinite("evaluator reward", res.reward);
  if (res.success.size() > 0) RequireRows("evaluator success", res.success.cast<double>(), c.rows(), 1);
  if (res.simulated.size() > 0) RequireRows("evaluator simulated", res.simulated.cast<double>(), c.rows(), 1);
  sum.env_samples = res.simulated.size() > 0 ? static_cast<long>(res.simulated.sum()) : static_cast<long>(c.rows());
  env_samples_ += sum.env_samples;
  sum.mean_reward = res.reward.mean();
  sum.success = res.success.size() > 0 ? res.success.cast<double>().mean() : 0.0;
  sum.seconds_episodes = Since(t0);
  // 4.-5. Buffers and expert advantages, with the model as it is now.
  t0 = Clock::now();
  const Eigen::VectorXd z =
      curriculum && config_.normaliser == ContextNormaliser::kGiven ? model_.LogNormalisers(big) : Eigen::VectorXd();
  std::vector<ExpertBatch> eb(k);
  std::vector<Eigen::VectorXd> old_ctx(k), a_mean(k);
  for (int o = 0; o < k; ++o) {
    ExpertBatch& b = eb[o];
    b.contexts = Rows(c, o * n, n);
    b.theta = Rows(th, o * n, n);
    FillOldPolicy(&model_.expert(o), &b);
    if (curriculum) {
      const Eigen::VectorXd phi = model_.energy_network(o).Forward(b.contexts).col(0);
      old_ctx[o] = phi.array() - LogSumExp(phi);
    }
    const Eigen::VectorXd r = res.reward.segment(static_cast<Eigen::Index>(o) * n, n);
    const Eigen::VectorXd v = state_[o].critic.Forward(b.contexts).col(0);
    std::deque<double>& hist = state_[o].returns;
    for (Eigen::Index i = 0; i < r.size(); ++i) hist.push_back(r(i));
    while (hist.size() > static_cast<std::size_t>(config_.norm_buffer_iterations) * n) hist.pop_front();
    double mean = 0.0;
    for (double x : hist) mean += x;
    mean /= static_cast<double>(hist.size());
    a_mean[o] = r.array() - mean;
    b.advantages = r - v;
    if (curriculum)
      b.advantages += config_.alpha * model_.LogResponsibilities(b.contexts, b.theta, config_.normaliser, z).col(o);
  }
  // 6. Experts, then critics.
  ExpertUpdateOptions eo;
  eo.epsilon_mean = config_.epsilon_mean;
  eo.epsilon_cov = config_.epsilon_cov;
  eo.entropy_coefficient = config_.alpha;
  eo.trust_region_coefficient = config_.trust_region_coefficient;
  eo.epochs = config_.expert_epochs;
  eo.solver = config_.solver;
  const ExpertUpdater updater(eo);
  // Every expert (and then every critic) alone with its own batch, networks and optimisers: side by side.
  auto each = [&](const std::function<void(int)>& f) {
    if (pool_ && k > 1) pool_->ParallelFor(k, [&](std::int64_t o, int) { f(static_cast<int>(o)); });
    else
      for (int o = 0; o < k; ++o) f(o);
  };
  sum.experts.resize(static_cast<std::size_t>(k));
  each([&](int o) {
    sum.experts[static_cast<std::size_t>(o)] =
        updater.Update(&model_.expert(o), &state_[o].mean_adam, &state_[o].cholesky_adam, eb[o]);
  });
  for (const ExpertUpdateSummary& e : sum.experts) {
    sum.projection_fallbacks += e.projection.fallbacks;
    sum.rejected_steps += e.rejected_step ? 1 : 0;
  }
  sum.seconds_experts = Since(t0);
  t0 = Clock::now();
  sum.critics.resize(static_cast<std::size_t>(k));
  each([&](int o) {
    const Eigen::VectorXd r = res.reward.segment(static_cast<Eigen::Index>(o) * n, n);
    sum.critics[static_cast<std::size_t>(o)] =
        UpdateCritic(&state_[o].critic, &state_[o].critic_adam, eb[o].contexts, r, config_.critic_epochs);
  });
  for (const CriticUpdateSummary& c : sum.critics) sum.rejected_steps += c.rejected_step ? 1 : 0;
  sum.seconds_critics = Since(t0);
  // 7.-8. Context advantages with the updated experts; the context updates in index order.
  t0 = Clock::now();
  if (!curriculum) return Finish(std::move(sum));
  const Eigen::VectorXd z2 =
      config_.normaliser == ContextNormaliser::kGiven ? model_.LogNormalisers(big) : Eigen::VectorXd();
  std::vector<Eigen::VectorXd> a_ctx(k);
  for (int o = 0; o < k; ++o) {
    const Eigen::VectorXd log_resp =
        model_.LogResponsibilities(eb[o].contexts, eb[o].theta, config_.normaliser, z2).col(o);
    a_ctx[o] =
        a_mean[o] + config_.alpha * log_resp + Eigen::VectorXd::Constant(n, config_.alpha * model_.expert(o).Entropy());
  }
  ContextUpdateOptions co;
  co.alpha = config_.alpha;
  co.beta = config_.beta;
  co.alpha_tilde = config_.alpha_tilde;
  co.clip = config_.context_clip;
  co.max_gradient_norm = config_.context_max_gradient_norm;
  co.epochs = config_.context_epochs;
  const ContextUpdater cu(co);
  for (int o = 0; o < k; ++o) {
    ContextBatch cb;
    cb.contexts = eb[o].contexts;
    cb.old_log_softmax = old_ctx[o];
    cb.advantages = a_ctx[o];
    cb.big_contexts = big;
    // Every energy normalised over B, as it is now (the lower-index ones already updated).
    Eigen::MatrixXd log_context = energies;
    for (int j = 0; j < k; ++j) log_context.col(j).array() -= LogSumExp(log_context.col(j));
    cb.big_log_gating = model_.LogGatingFrom(log_context).col(o);
    sum.contexts.push_back(cu.Update(&model_.energy_network(o), &state_[o].context_adam, cb, pool_.get()));
    energies.col(o) = model_.energy_network(o).Forward(big).col(0);
    sum.rejected_steps += sum.contexts.back().rejected_step ? 1 : 0;
  }
  sum.seconds_contexts = Since(t0);
  return Finish(std::move(sum));
}

void DiskillTrainer::set_eval_every(int every) {
  MOEPS_REQUIRE(every >= 0, "eval_every", every, "must be >= 0");
  config_.eval_every = every;
}

void DiskillTrainer::set_threads(int threads) {
  MOEPS_REQUIRE(threads >= 1 && threads <= ThreadPool::kMaxThreads, "threads", threads,
                "must be in [1, " + std::to_string(ThreadPool::kMaxThreads) + "]");
  if (threads == this->threads()) return;
  pool_ = threads == 1 ? nullptr : std::make_shared<ThreadPool>(threads);
}

DiskillIterationSummary DiskillTrainer::Finish(DiskillIterationSummary sum) {
  ++iteration_;
  sum.iteration = iteration_;
  if (config_.eval_every > 0 && iteration_ % config_.eval_every == 0) {
    const auto t0 = Clock::now();
    Evaluate(config_.test_contexts, &sum.test_reward, &sum.test_success);
    sum.seconds_evaluation = Since(t0);
  }
  return sum;
}

std::string DiskillTrainer::SerializeCheckpoint() const {
  std::ostringstream os;
  os << kCheckpointMagic << ' ' << kCheckpointVersion << '\n';
  std::istringstream cfg(config_.Serialize());
  for (std::string line; std::getline(cfg, line);) {
    const auto eq = line.find(" = ");
    os << "config " << line.substr(0, eq) << ' ' << line.substr(eq + 3) << '\n';
  }
  os << "context_dim " << model_.context_dim() << '\n'
     << "parameter_dim " << model_.parameter_dim() << '\n'
     << "iteration " << iteration_ << '\n'
     << "env_samples " << env_samples_ << '\n';
  for (int o = 0; o < config_.components; ++o) {
    const DeepExpert& e = model_.expert(o);
    const ExpertState& s = state_[o];
    os << "expert " << o << '\n' << SerializeMlp(e.mean_network(), s.mean_adam);
    AppendNumbers(os, "cholesky_parameters", e.cholesky_parameters().transpose());
    os << "cholesky_adam_step " << s.cholesky_adam.step() << '\n';
    AppendNumbers(os, "cholesky_adam_first_moment", s.cholesky_adam.first_moment().transpose());
    AppendNumbers(os, "cholesky_adam_second_moment", s.cholesky_adam.second_moment().transpose());
    os << "context " << o << '\n' << SerializeMlp(model_.energy_network(o), s.context_adam);
    os << "critic " << o << '\n' << SerializeMlp(s.critic, s.critic_adam);
    Eigen::MatrixXd ret(1, static_cast<Eigen::Index>(s.returns.size()));
    for (std::size_t i = 0; i < s.returns.size(); ++i) ret(0, static_cast<Eigen::Index>(i)) = s.returns[i];
    AppendNumbers(os, "returns", ret);
  }
  os << "end\n";
  std::string text = os.str();
  text += CheckpointChecksumLine(text);
  return text;
}

void DiskillTrainer::SaveCheckpoint(const std::string& path) const { WriteTextAtomically(path, SerializeCheckpoint()); }

DiskillConfig DiskillTrainer::CheckpointConfig(const std::string& path) {
  const std::string body = VerifiedChecksummedBody(
      path, ReadTextFile(path), std::string(kCheckpointMagic) + " " + std::to_string(kCheckpointVersion),
      "moeps Di-SkilL checkpoint of version " + std::to_string(kCheckpointVersion));
  DiskillConfig c;
  std::istringstream in(body);
  std::string line;
  std::getline(in, line);  // the magic line
  int no = 1;
  while (std::getline(in, line)) {
    ++no;
    if (line.rfind("config ", 0) != 0) break;
    const std::string rest = line.substr(7);
    const auto sp = rest.find(' ');
    try {
      if (sp == std::string::npos) throw std::invalid_argument("expected 'config <key> <value>'");
      c.Set(rest.substr(0, sp), rest.substr(sp + 1));
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(path + ": line " + std::to_string(no) + ": " + e.what());
    }
  }
  std::string why;
  if (!c.IsValid(&why)) throw std::invalid_argument(path + ": its config: " + why);
  return c;
}

bool DiskillTrainer::IsCheckpointFile(const std::string& path) {
  std::ifstream in(path);
  std::string first;
  if (!in || !std::getline(in, first)) return false;
  return first.rfind(std::string(kCheckpointMagic) + " ", 0) == 0;
}

DiskillTrainer DiskillTrainer::LoadCheckpoint(const std::string& path, DiskillConfig config, int context_dim,
                                              int parameter_dim, ContextSampler sampler, EpisodeEvaluator evaluator) {
  const std::string body = VerifiedChecksummedBody(
      path, ReadTextFile(path), std::string(kCheckpointMagic) + " " + std::to_string(kCheckpointVersion),
      "moeps Di-SkilL checkpoint of version " + std::to_string(kCheckpointVersion));
  DiskillTrainer t(config, context_dim, parameter_dim, std::move(sampler), std::move(evaluator));
  TextReader r(body, path);
  r.Next("the magic line");  // checked above
  const std::map<std::string, std::string> want = ConfigMap(t.config_.Serialize());
  for (std::size_t i = 0; i < want.size(); ++i) {
    std::vector<std::string> tok = r.Next("'config <key> <value>'");
    if (tok.size() < 2 || tok[0] != "config")
      r.Fail("expected 'config <key> <value>' (" + std::to_string(want.size()) + " of them)");
    std::string value;
    for (std::size_t j = 2; j < tok.size(); ++j) value += (j > 2 ? " " : "") + tok[j];
    const auto it = want.find(tok[1]);
    if (it == want.end()) r.Fail("config key '" + tok[1] + "' is not a Di-SkilL config key");
    if (it->second != value)
      r.Fail("config " + tok[1] + " = " + value + " in the checkpoint, but the run's config has " + it->second +
             " (resume with the checkpoint's config)");
  }
  const long m = r.ExpectInteger("context_dim", 1, 10000), d = r.ExpectInteger("parameter_dim", 1, 10000);
  if (m != context_dim || d != parameter_dim)
    r.Fail("dimensions " + std::to_string(m) + " x " + std::to_string(d) + " in the checkpoint, the task has " +
           std::to_string(context_dim) + " x " + std::to_string(parameter_dim));
  t.iteration_ = r.ExpectInteger("iteration", 0, std::numeric_limits<long>::max());
  t.env_samples_ = r.ExpectInteger("env_samples", 0, std::numeric_limits<long>::max());
  auto block = [&](const std::string& key, int o, const std::string& what, const Mlp& like, Mlp* net, Adam* adam) {
    const long idx = r.ExpectInteger(key, 0, t.config_.components - 1);
    if (idx != o) r.Fail("expected '" + key + " " + std::to_string(o) + "', found " + key + " " + std::to_string(idx));
    int first = 0;
    const std::string b = r.ReadBlock(what + " (an mlp block)", &first);
    MlpState st = ParseMlp(b, path + ": line " + std::to_string(first) + " (" + what + ")");
    if (st.net.sizes() != like.sizes()) r.Fail(what + ": its layer sizes differ from the config's");
    *net = std::move(st.net);
    *adam = std::move(st.adam);
  };
  for (int o = 0; o < t.config_.components; ++o) {
    DeepExpert& e = t.model_.expert(o);
    ExpertState& s = t.state_[o];
    const std::string os = std::to_string(o);
    Mlp mean = e.mean_network();
    block("expert", o, "expert " + os + " mean network", e.mean_network(), &mean, &s.mean_adam);
    e.mean_network().SetParameters(mean.parameters());
    r.set_context("expert " + os + ": ");
    const Eigen::Index nz = e.cholesky_parameters().size();
    e.SetCholeskyParameters(Row(r.ExpectMatrix("cholesky_parameters", 1, nz)));
    const long step = r.ExpectInteger("cholesky_adam_step", 0, std::numeric_limits<long>::max());
    const Eigen::VectorXd m1 = Row(r.ExpectMatrix("cholesky_adam_first_moment", 1, nz));
    const Eigen::VectorXd m2 = Row(r.ExpectMatrix("cholesky_adam_second_moment", 1, nz));
    r.Checked("cholesky_adam", [&] {
      s.cholesky_adam.SetState(m1, m2, step);
      return 0;
    });
    r.set_context("");
    Mlp energy = t.model_.energy_network(o);
    block("context", o, "context " + os + " energy network", t.model_.energy_network(o), &energy, &s.context_adam);
    t.model_.energy_network(o).SetParameters(energy.parameters());
    Mlp critic = s.critic;
    block("critic", o, "critic " + os, s.critic, &critic, &s.critic_adam);
    s.critic = std::move(critic);
    r.set_context("expert " + os + ": ");
    const std::vector<std::string> ret = r.Expect("returns", -1);
    if (ret.size() > static_cast<std::size_t>(t.config_.norm_buffer_iterations) * t.config_.samples_per_expert)
      r.Fail("'returns' holds " + std::to_string(ret.size()) +
             " values, more than norm_buffer_iterations x samples_per_expert");
    s.returns.clear();
    for (const std::string& v : ret) s.returns.push_back(r.Number("returns", v, NonFinite::kReject));
    r.set_context("");
  }
  if (r.Expect("end", 0).size() != 0) r.Fail("expected 'end'");
  // The Adam options come from the config (the blocks hold the same values; a checkpoint of this config).
  return t;
}

void DiskillTrainer::Evaluate(int contexts, double* reward, double* success) {
  MOEPS_REQUIRE(contexts >= 1, "contexts", contexts, "must be >= 1");
  Rng rt(StreamSeed(config_.seed, static_cast<std::uint64_t>(iteration_), 0, kTest));
  const Eigen::MatrixXd ct = sampler_(contexts, rt);
  RequireRows("sampled contexts", ct, contexts, model_.context_dim());
  Eigen::VectorXd z;
  if (config_.normaliser == ContextNormaliser::kGiven) z = model_.LogNormalisers(sampler_(config_.env_contexts, rt));
  const Eigen::MatrixXd theta = model_.Act(ct, rt, /*use_mean=*/true, nullptr, config_.normaliser, z);
  EpisodeResults res;
  evaluator_(ct, theta, &res);
  RequireRows("evaluator reward", res.reward, ct.rows(), 1);
  if (reward) *reward = res.reward.mean();
  if (success) *success = res.success.size() > 0 ? res.success.cast<double>().mean() : 0.0;
}

}  // namespace moeps
