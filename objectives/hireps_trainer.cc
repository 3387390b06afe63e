// HiREPS runs: config, iteration, checkpoint (hireps_trainer.h).
#include "moeps/objectives/hireps_trainer.h"

#include <chrono>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "moeps/common/check.h"
#include "moeps/common/checksum.h"
#include "moeps/common/config_text.h"
#include "moeps/common/files.h"
#include "moeps/common/numbers.h"
#include "moeps/models/linalg.h"

namespace moeps {

namespace {

constexpr const char* kMagic = "moeps-hireps-checkpoint 1";
// Stream purposes (the fourth input of StreamSeed).
constexpr std::uint64_t kStreamInit = 1, kStreamCentres = 2, kStreamSamples = 3;

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

std::string Num(double v) {
  std::string s;
  AppendDouble17(s, v);
  return s;
}

using Key = ConfigKey<HirepsConfig>;

const std::vector<Key>& Keys() {
  static const std::vector<Key> keys = {
      Key{"task", [](const HirepsConfig& c) { return c.task; },
          [](HirepsConfig& c, const std::string& v) { c.task = v; }},
      MOEPS_CONFIG_INT(HirepsConfig, seed, std::uint64_t),
      MOEPS_CONFIG_INT(HirepsConfig, options, int),
      MOEPS_CONFIG_INT(HirepsConfig, iterations, long),
      MOEPS_CONFIG_INT(HirepsConfig, samples, int),
      MOEPS_CONFIG_DOUBLE(HirepsConfig, epsilon),
      MOEPS_CONFIG_DOUBLE(HirepsConfig, kappa),
      MOEPS_CONFIG_INT(HirepsConfig, features, int),
      MOEPS_CONFIG_DOUBLE(HirepsConfig, feature_bandwidth),
      MOEPS_CONFIG_DOUBLE(HirepsConfig, delete_threshold),
      MOEPS_CONFIG_DOUBLE(HirepsConfig, min_effective_samples),
      MOEPS_CONFIG_DOUBLE(HirepsConfig, expert_variance_floor),
      MOEPS_CONFIG_DOUBLE(HirepsConfig, context_variance_floor),
      MOEPS_CONFIG_DOUBLE(HirepsConfig, prior_samples),
      Key{"solver", [](const HirepsConfig& c) { return ToString(c.solver); },
          [](HirepsConfig& c, const std::string& v) { c.solver = ParseSolverBackend(v, "solver"); }},
      MOEPS_CONFIG_DOUBLE(HirepsConfig, init_context_std),
      MOEPS_CONFIG_DOUBLE(HirepsConfig, init_expert_mean_std),
      MOEPS_CONFIG_DOUBLE(HirepsConfig, init_expert_std),
      MOEPS_CONFIG_NUMBERS(HirepsConfig, init_expert_variances),
      MOEPS_CONFIG_INT(HirepsConfig, eval_every, int),
  };
  return keys;
}

}  // namespace

// ------------------------------------------------------------------------------------------------ config
HirepsConfig HirepsConfig::Preset(const std::string& task) {
  HirepsConfig c;
  c.task = task;
  // The environment-sample budgets are SVSL's on the same task with its preset (planar reacher 2,883,180
  // samples; beer pong ~3.0 M; 4-D table tennis ~8.3 M), in iterations of 1,000 rollouts.
  if (task == "beerpong" || task == "beerpong-corrected") {
    c.options = 70;
    c.epsilon = 0.3;
    c.kappa = 0.9;
    c.iterations = 3000;
    // SVSL's beer-pong start: expert mean 0, variances 0.25 / 5 alternating over the joints of each basis row,
    // 0.25 for the duration.
    c.init_expert_mean_std = 0;
    c.init_expert_variances.clear();
    for (int row = 0; row < 2; ++row)
      for (int j = 0; j < 7; ++j) c.init_expert_variances.push_back(j % 2 == 0 ? 0.25 : 5.0);
    c.init_expert_variances.push_back(0.25);
    // Not a paper setting, ours: an option has about 1,000 / 70 = 14 effective samples per iteration for a 15 x 15
    // covariance, and plain weighted ML collapses it (one seed: success 0.367 by the evaluation protocol without,
    // 0.78-0.84 with n0 = 30; bench/RESULTS.md). The planar reacher's search found no gain, so it stays at 0 there.
    c.prior_samples = 30;
  } else if (task == "table-tennis-4d") {
    c.options = 50;
    c.epsilon = 0.3;
    c.kappa = 0.9;
    c.iterations = 8300;
    c.init_context_std = 0.5;
    c.init_expert_mean_std = 0;
    c.init_expert_std = 1;
    // Ours, as for beer pong: 22 x 22 covariances from ~20 effective samples per option collapse without
    // shrinkage. The same 60-iteration check (seed 0): evaluated mean reward 0.39 without, 1.40 with n0 = 30
    // (hit rates 0.21 / 0.78; bench/RESULTS.md).
    c.prior_samples = 30;
  } else if (task.rfind("reacher5-", 0) == 0) {
    c.init_expert_mean_std = 1;
    c.init_expert_std = 1;
  }
  return c;
}

void HirepsConfig::Set(const std::string& key, const std::string& value) {
  SetConfigKey(Keys(), "HiREPS", key, value, this);
}

void HirepsConfig::ApplyText(const std::string& text, const std::string& source) {
  ApplyConfigText(text, source, [this](const std::string& key, const std::string& value) { Set(key, value); });
}

std::string HirepsConfig::ConfigText() const { return ConfigKeysText(Keys(), kHeader, *this); }

bool HirepsConfig::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (options < 1 || options > 100000) return fail(FieldMessage("options", options, "must be in [1, 100000]"));
  if (iterations < 1 || iterations > 1000000000L)
    return fail(FieldMessage("iterations", iterations, "must be in [1, 1e9]"));
  if (samples < 2 || samples > 10000000) return fail(FieldMessage("samples", samples, "must be in [2, 1e7]"));
  if (features < 1 || features > 10000) return fail(FieldMessage("features", features, "must be in [1, 10000]"));
  if (!(feature_bandwidth > 0) || !std::isfinite(feature_bandwidth))
    return fail(FieldMessage("feature_bandwidth", feature_bandwidth, "must be positive and finite"));
  if (!ValidOptionsStart(init_context_std, init_expert_mean_std, init_expert_std, init_expert_variances, why))
    return false;
  if (eval_every < 0) return fail(FieldMessage("eval_every", eval_every, "must be >= 0"));
  if (task.empty()) return fail(FieldMessage("task", "''", "must name a task"));
  std::string step_why;
  if (!StepOptions().IsValid(&step_why)) return fail(WithoutFieldPrefix(step_why, "hireps."));
  return true;
}

HirepsOptions HirepsConfig::StepOptions() const {
  HirepsOptions o;
  o.epsilon = epsilon;
  o.kappa = kappa;
  o.delete_threshold = delete_threshold;
  o.min_effective_samples = min_effective_samples;
  o.expert_variance_floor = expert_variance_floor;
  o.context_variance_floor = context_variance_floor;
  o.prior_samples = prior_samples;
  o.solver.backend = solver;
  // The dual's feature gradient is resolved to 1e-8 (the weights' feature match); NLopt's value-based line
  // search stops near there and the Hessian polish finishes.
  o.solver.gradient_tolerance = 1e-8;
  o.solver.acceptable_gradient_tolerance = 1e-5;
  o.solver.max_iterations = 2000;
  return o;
}

bool ValidOptionsStart(double context_std, double expert_mean_std, double expert_std,
                       const std::vector<double>& expert_variances, std::string* why) {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  for (const auto& [name, v] : std::vector<std::pair<const char*, double>>{{"init_context_std", context_std},
                                                                           {"init_expert_mean_std", expert_mean_std},
                                                                           {"init_expert_std", expert_std}})
    if (!(v >= 0 && v <= 1e6)) return fail(FieldMessage(name, v, "must be in [0, 1e6]"));
  if (!(context_std > 0)) return fail(FieldMessage("init_context_std", context_std, "must be positive"));
  if (!(expert_std > 0) && expert_variances.empty())
    return fail(FieldMessage("init_expert_std", expert_std, "must be positive"));
  for (double v : expert_variances)
    if (!(v > 0 && v <= 1e12))
      return fail(FieldMessage("init_expert_variances", v, "every entry must be in (0, 1e12] (a variance)"));
  return true;
}

// ------------------------------------------------------------------------------------------------ trainer
Mixture InitialOptionsMixture(std::uint64_t seed, int options, const Eigen::VectorXd& lo, const Eigen::VectorXd& hi,
                              int parameter_dim, double context_std, double expert_mean_std, double expert_std,
                              const std::vector<double>& expert_variances) {
  const int m = static_cast<int>(lo.size()), d = parameter_dim;
  const Eigen::VectorXd range = hi - lo;
  Mixture model(m, d);
  for (int o = 0; o < options; ++o) {
    Rng rng(StreamSeed(seed, 0, static_cast<std::uint64_t>(o), kStreamInit));
    Eigen::VectorXd mu(m);
    for (int i = 0; i < m; ++i) mu(i) = lo(i) + range(i) * rng.Uniform();
    Eigen::VectorXd k(d);
    for (int i = 0; i < d; ++i) k(i) = expert_mean_std * rng.Normal();
    Eigen::MatrixXd sigma_chol = Eigen::MatrixXd::Identity(d, d) * expert_std;
    if (!expert_variances.empty())
      for (int i = 0; i < d; ++i) sigma_chol(i, i) = std::sqrt(expert_variances[static_cast<std::size_t>(i)]);
    model.Add(LinearGaussian::FromCholesky(Eigen::MatrixXd::Zero(d, m), k, sigma_chol),
              Gaussian::FromCholesky(mu, (context_std * range).asDiagonal()));
  }
  return model;
}

void CheckOptionsProblem(const Eigen::VectorXd& lo, const Eigen::VectorXd& hi, int parameter_dim,
                         const std::vector<double>& expert_variances) {
  MOEPS_REQUIRE(lo.size() >= 1 && lo.size() == hi.size() && (hi.array() > lo.array()).all(), "context box",
                std::to_string(lo.size()) + " / " + std::to_string(hi.size()) + " entries",
                "needs lower < upper on every axis");
  MOEPS_REQUIRE(parameter_dim >= 1, "parameter_dim", parameter_dim, "must be >= 1");
  MOEPS_REQUIRE(expert_variances.empty() || static_cast<int>(expert_variances.size()) == parameter_dim,
                "init_expert_variances", std::to_string(expert_variances.size()) + " entries",
                "needs one per parameter (" + std::to_string(parameter_dim) + ")");
}

OptionsRollouts DrawOptionsRollouts(
    const Mixture& model, std::uint64_t seed, long iteration, int samples,
    const std::function<Eigen::MatrixXd(int n, Rng& rng)>& sampler,
    const std::function<void(const Eigen::MatrixXd& contexts, const Eigen::MatrixXd& theta, HirepsSamples*)>&
        evaluator) {
  OptionsRollouts r;
  const auto t0 = Clock::now();
  Rng rng(StreamSeed(seed, static_cast<std::uint64_t>(iteration), 0, kStreamSamples));
  r.contexts = sampler(samples, rng);
  r.theta = model.Act(r.contexts, rng, /*use_mean=*/false);
  r.seconds_sampling = Since(t0);
  const auto t1 = Clock::now();
  evaluator(r.contexts, r.theta, &r.out);
  MOEPS_REQUIRE(r.out.reward.size() == r.contexts.rows(), "evaluator reward.size()", r.out.reward.size(),
                "must equal the number of samples");
  RequireFinite("rewards", r.out.reward);
  r.seconds_rollouts = Since(t1);
  const Eigen::Index n = r.out.reward.size();
  r.mean_reward = r.out.reward.mean();
  r.success = r.out.success.size() == n ? r.out.success.cast<double>().mean() : 0.0;
  r.simulated = r.out.simulated.size() == n ? r.out.simulated.cast<long>().sum() : static_cast<long>(n);
  return r;
}

HirepsTrainer::HirepsTrainer(HirepsConfig config, Eigen::VectorXd box_lo, Eigen::VectorXd box_hi, int parameter_dim,
                             ContextSampler sampler, Evaluator evaluator)
    : config_(std::move(config)),
      lo_(std::move(box_lo)),
      hi_(std::move(box_hi)),
      parameter_dim_(parameter_dim),
      sampler_(std::move(sampler)),
      evaluator_(std::move(evaluator)) {
  std::string why;
  if (!config_.IsValid(&why)) throw std::invalid_argument("config: " + why);
  CheckOptionsProblem(lo_, hi_, parameter_dim_, config_.init_expert_variances);
  const Eigen::VectorXd range = hi_ - lo_;
  // Feature centres from p(c), drawn once; widths a fraction of the box's range.
  Rng crng(StreamSeed(config_.seed, 0, 0, kStreamCentres));
  centres_ = sampler_(config_.features, crng);
  bandwidths_ = config_.feature_bandwidth * range;
  model_ = InitialOptionsMixture(config_.seed, config_.options, lo_, hi_, parameter_dim_, config_.init_context_std,
                                 config_.init_expert_mean_std, config_.init_expert_std, config_.init_expert_variances);
}

void HirepsTrainer::SetEvalEvery(int every) {
  MOEPS_REQUIRE(every >= 0, "eval_every", every, "must be >= 0");
  config_.eval_every = every;
}

HirepsIterationSummary HirepsTrainer::Step() {
  HirepsIterationSummary s;
  const OptionsRollouts r =
      DrawOptionsRollouts(model_, config_.seed, iteration_, config_.samples, sampler_, evaluator_);
  const Eigen::MatrixXd& contexts = r.contexts;
  const Eigen::MatrixXd& theta = r.theta;
  s.seconds_sampling = r.seconds_sampling;
  s.seconds_rollouts = r.seconds_rollouts;
  s.mean_reward = r.mean_reward;
  s.success = r.success;
  s.simulated = r.simulated;
  env_samples_ += s.simulated;
  const auto t2 = Clock::now();
  const Eigen::MatrixXd phi = SquaredExponentialFeatures(contexts, centres_, bandwidths_);
  HirepsOptions options = config_.StepOptions();
  // The gating floor is relative to the box (contexts of different tasks differ in scale by orders).
  options.context_variance_floor =
      config_.context_variance_floor * (hi_ - lo_).squaredNorm() / static_cast<double>(lo_.size());
  Mixture next;
  s.step = HirepsUpdate(model_, contexts, theta, r.out.reward, phi, options, &warm_, &next);
  s.seconds_step = Since(t2);
  if (s.step.accepted) {
    model_ = std::move(next);
    warm_ = s.step.x;
    deleted_ += s.step.deleted;
  } else {
    ++rejected_;
  }
  ++iteration_;
  s.iteration = iteration_;
  return s;
}

// ------------------------------------------------------------------------------------------------ checkpoint
std::string HirepsTrainer::SerializeCheckpoint() const {
  std::ostringstream os;
  os << kMagic << "\n# integrity: the last line is the FNV-1a 64-bit hash of every byte before it\n";
  os << "task " << config_.task << "\n";
  const std::string ct = config_.ConfigText();
  int lines = 0;
  for (char ch : ct) lines += ch == '\n';
  os << "config " << lines << "\n" << ct;
  os << "iteration " << iteration_ << "\nenv_samples " << env_samples_ << "\nrejected " << rejected_ << "\ndeleted "
     << deleted_ << "\nwarm " << warm_.size();
  for (double v : warm_) os << ' ' << Num(v);
  os << "\nmodel\n" << model_.Serialize();
  const std::string body = os.str();
  return body + CheckpointChecksumLine(body);
}

void HirepsTrainer::SaveCheckpoint(const std::string& path) const { WriteTextAtomically(path, SerializeCheckpoint()); }

bool HirepsTrainer::IsCheckpointFile(const std::string& path) {
  std::ifstream in(path);
  std::string first;
  return in && std::getline(in, first) && first == kMagic;
}

namespace {

struct ParsedCheckpoint {
  HirepsConfig config;
  long iteration = 0, env_samples = 0, rejected = 0, deleted = 0;
  std::vector<double> warm;
  std::string model;
};

ParsedCheckpoint ParseCheckpoint(const std::string& path) {
  const std::string body = VerifiedChecksummedBody(path, ReadTextFile(path), kMagic, "HiREPS checkpoint");
  CheckpointLines in(body, path);
  ParsedCheckpoint p;
  std::string task;
  p.config.ApplyText(in.ConfigBlock(&task), path + " (config)");
  if (p.config.task != task)
    throw std::invalid_argument(path + ": the config's task '" + p.config.task + "' differs from '" + task + "'");
  p.iteration = ParseInteger<long>("iteration", in.Value("iteration"), 0);
  p.env_samples = ParseInteger<long>("env_samples", in.Value("env_samples"), 0);
  p.rejected = ParseInteger<long>("rejected", in.Value("rejected"), 0);
  p.deleted = ParseInteger<long>("deleted", in.Value("deleted"), 0);
  p.warm = in.Numbers("warm");
  in.Expect("model");
  p.model = in.Rest();
  return p;
}

}  // namespace

HirepsConfig HirepsTrainer::CheckpointConfig(const std::string& path) { return ParseCheckpoint(path).config; }

HirepsTrainer HirepsTrainer::LoadCheckpoint(const std::string& path, Eigen::VectorXd box_lo, Eigen::VectorXd box_hi,
                                            int parameter_dim, ContextSampler sampler, Evaluator evaluator) {
  ParsedCheckpoint p = ParseCheckpoint(path);
  HirepsTrainer t(p.config, std::move(box_lo), std::move(box_hi), parameter_dim, std::move(sampler),
                  std::move(evaluator));
  Mixture model = Mixture::Parse(p.model, path + " (model)");
  if (model.context_dim() != t.model_.context_dim() || model.parameter_dim() != t.model_.parameter_dim())
    throw std::invalid_argument(path + ": the model's dimensions do not fit the task");
  t.model_ = std::move(model);
  t.iteration_ = p.iteration;
  t.env_samples_ = p.env_samples;
  t.rejected_ = p.rejected;
  t.deleted_ = p.deleted;
  t.warm_ = std::move(p.warm);
  return t;
}

}  // namespace moeps
