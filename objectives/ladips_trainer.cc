// LaDiPS runs (reconstruction): config, iteration, checkpoint (ladips_trainer.h).
#include "moeps/objectives/ladips_trainer.h"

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
#include "moeps/models/text_io.h"

namespace moeps {

namespace {

constexpr const char* kMagic = "moeps-ladips-checkpoint 1";
using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

std::string Num(double v) {
  std::string s;
  AppendDouble17(s, v);
  return s;
}

using Key = ConfigKey<LadipsConfig>;

const std::vector<Key>& Keys() {
  static const std::vector<Key> keys = {
      Key{"task", [](const LadipsConfig& c) { return c.task; },
          [](LadipsConfig& c, const std::string& v) { c.task = v; }},
      MOEPS_CONFIG_INT(LadipsConfig, seed, std::uint64_t),
      MOEPS_CONFIG_INT(LadipsConfig, options, int),
      MOEPS_CONFIG_INT(LadipsConfig, iterations, long),
      MOEPS_CONFIG_INT(LadipsConfig, samples, int),
      MOEPS_CONFIG_INT(LadipsConfig, reuse, int),
      MOEPS_CONFIG_DOUBLE(LadipsConfig, epsilon),
      MOEPS_CONFIG_DOUBLE(LadipsConfig, epsilon_gating),
      MOEPS_CONFIG_DOUBLE(LadipsConfig, gating_entropy_min),
      MOEPS_CONFIG_DOUBLE(LadipsConfig, min_effective_samples),
      MOEPS_CONFIG_DOUBLE(LadipsConfig, ridge),
      Key{"solver", [](const LadipsConfig& c) { return ToString(c.solver); },
          [](LadipsConfig& c, const std::string& v) { c.solver = ParseSolverBackend(v, "solver"); }},
      MOEPS_CONFIG_DOUBLE(LadipsConfig, init_context_std),
      MOEPS_CONFIG_DOUBLE(LadipsConfig, init_expert_mean_std),
      MOEPS_CONFIG_DOUBLE(LadipsConfig, init_expert_std),
      MOEPS_CONFIG_NUMBERS(LadipsConfig, init_expert_variances),
      MOEPS_CONFIG_INT(LadipsConfig, eval_every, int),
  };
  return keys;
}

}  // namespace

// ------------------------------------------------------------------------------------------------ config
LadipsConfig LadipsConfig::Preset(const std::string& task) {
  LadipsConfig c;
  c.task = task;
  // The starts and budgets are HiREPS's on the same task (hireps_trainer.cc), so that the baselines start and
  // spend alike.
  const HirepsConfig h = HirepsConfig::Preset(task);
  c.iterations = h.iterations;
  c.samples = h.samples;
  c.options = h.options;
  c.init_context_std = h.init_context_std;
  c.init_expert_mean_std = h.init_expert_mean_std;
  c.init_expert_std = h.init_expert_std;
  c.init_expert_variances = h.init_expert_variances;
  if (task == "table-tennis-4d") {
    c.epsilon = 0.01;
    c.epsilon_gating = 0.02;
  }
  return c;
}

void LadipsConfig::Set(const std::string& key, const std::string& value) {
  SetConfigKey(Keys(), "LaDiPS", key, value, this);
}

void LadipsConfig::ApplyText(const std::string& text, const std::string& source) {
  ApplyConfigText(text, source, [this](const std::string& key, const std::string& value) { Set(key, value); });
}

std::string LadipsConfig::ConfigText() const { return ConfigKeysText(Keys(), kHeader, *this); }

bool LadipsConfig::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (options < 1 || options > 100000) return fail(FieldMessage("options", options, "must be in [1, 100000]"));
  if (iterations < 1 || iterations > 1000000000L)
    return fail(FieldMessage("iterations", iterations, "must be in [1, 1e9]"));
  if (samples < 2 || samples > 10000000) return fail(FieldMessage("samples", samples, "must be in [2, 1e7]"));
  if (reuse < 1 || reuse > 1000) return fail(FieldMessage("reuse", reuse, "must be in [1, 1000]"));
  if (options > 1 && !(gating_entropy_min < std::log(static_cast<double>(options))))
    return fail(FieldMessage("gating_entropy_min", gating_entropy_min,
                             "must be below log(options) = " + FormatDouble(std::log(static_cast<double>(options)))));
  if (!ValidOptionsStart(init_context_std, init_expert_mean_std, init_expert_std, init_expert_variances, why))
    return false;
  if (eval_every < 0) return fail(FieldMessage("eval_every", eval_every, "must be >= 0"));
  if (task.empty()) return fail(FieldMessage("task", "''", "must name a task"));
  std::string step_why;
  if (!StepOptions().IsValid(&step_why)) return fail(WithoutFieldPrefix(step_why, "ladips."));
  return true;
}

LadipsOptions LadipsConfig::StepOptions() const {
  LadipsOptions o;
  o.epsilon = epsilon;
  o.epsilon_gating = epsilon_gating;
  o.gating_entropy_min = gating_entropy_min;
  o.min_effective_samples = min_effective_samples;
  o.ridge = ridge;
  o.solver.backend = solver;
  return o;
}

// ------------------------------------------------------------------------------------------------ trainer
LadipsTrainer::LadipsTrainer(LadipsConfig config, Eigen::VectorXd box_lo, Eigen::VectorXd box_hi, int parameter_dim,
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
  model_ = InitialOptionsMixture(config_.seed, config_.options, lo_, hi_, parameter_dim_, config_.init_context_std,
                                 config_.init_expert_mean_std, config_.init_expert_std, config_.init_expert_variances);
}

void LadipsTrainer::SetEvalEvery(int every) {
  MOEPS_REQUIRE(every >= 0, "eval_every", every, "must be >= 0");
  config_.eval_every = every;
}

void LadipsTrainer::SetThreads(int threads) {
  MOEPS_REQUIRE(threads >= 1 && threads <= ThreadPool::kMaxThreads, "threads", threads,
                "must be in [1, " + std::to_string(ThreadPool::kMaxThreads) + "]");
  if (threads == 1) pool_.reset();
  else if (!pool_ || pool_->threads() != threads) pool_ = std::make_shared<ThreadPool>(threads);
}

LadipsIterationSummary LadipsTrainer::Step() {
  LadipsIterationSummary s;
  OptionsRollouts fresh = DrawOptionsRollouts(model_, config_.seed, iteration_, config_.samples, sampler_, evaluator_);
  const auto t0 = Clock::now();
  Batch b;
  b.log_behaviour = model_.LogDensity(fresh.contexts, fresh.theta);
  b.contexts = std::move(fresh.contexts);
  b.theta = std::move(fresh.theta);
  b.rewards = std::move(fresh.out.reward);
  s.seconds_sampling = fresh.seconds_sampling + Since(t0);
  s.seconds_rollouts = fresh.seconds_rollouts;
  s.mean_reward = fresh.mean_reward;
  s.success = fresh.success;
  s.simulated = fresh.simulated;
  env_samples_ += s.simulated;
  const auto t2 = Clock::now();
  buffer_.push_back(std::move(b));
  while (static_cast<int>(buffer_.size()) > config_.reuse) buffer_.pop_front();
  Eigen::Index rows = 0;
  for (const Batch& x : buffer_) rows += x.contexts.rows();
  const int m = static_cast<int>(lo_.size());
  Eigen::MatrixXd c(rows, m), th(rows, parameter_dim_);
  Eigen::VectorXd r(rows), lq(rows);
  Eigen::Index at = 0;
  for (const Batch& x : buffer_) {
    const Eigen::Index k = x.contexts.rows();
    c.middleRows(at, k) = x.contexts;
    th.middleRows(at, k) = x.theta;
    r.segment(at, k) = x.rewards;
    lq.segment(at, k) = x.log_behaviour;
    at += k;
  }
  Mixture next;
  s.step =
      LadipsUpdate(model_, c, th, r, lq, buffer_.back().contexts, config_.StepOptions(), &warm_, &next, pool_.get());
  s.seconds_step = Since(t2);
  model_ = std::move(next);  // the updated options, and the gating if its step was accepted
  warm_ = s.step.warm;
  if (!s.step.accepted) ++rejected_;
  ++iteration_;
  s.iteration = iteration_;
  return s;
}

// ------------------------------------------------------------------------------------------------ checkpoint
std::string LadipsTrainer::SerializeCheckpoint() const {
  std::ostringstream os;
  os << kMagic << "\n# integrity: the last line is the FNV-1a 64-bit hash of every byte before it\n";
  os << "task " << config_.task << "\n";
  const std::string ct = config_.ConfigText();
  int lines = 0;
  for (char ch : ct) lines += ch == '\n';
  os << "config " << lines << "\n" << ct;
  os << "iteration " << iteration_ << "\nenv_samples " << env_samples_ << "\nrejected " << rejected_ << "\nwarm "
     << warm_.size();
  for (double v : warm_) os << ' ' << Num(v);
  os << "\nbuffer " << buffer_.size() << "\n";
  for (const Batch& b : buffer_) {
    os << "batch " << b.contexts.rows() << "\n";
    AppendNumbers(os, "contexts", b.contexts);
    AppendNumbers(os, "theta", b.theta);
    AppendNumbers(os, "rewards", b.rewards);
    AppendNumbers(os, "log_behaviour", b.log_behaviour);
  }
  os << "model\n" << model_.Serialize();
  const std::string body = os.str();
  return body + CheckpointChecksumLine(body);
}

void LadipsTrainer::SaveCheckpoint(const std::string& path) const { WriteTextAtomically(path, SerializeCheckpoint()); }

bool LadipsTrainer::IsCheckpointFile(const std::string& path) {
  std::ifstream in(path);
  std::string first;
  return in && std::getline(in, first) && first == kMagic;
}

namespace {

struct ParsedCheckpoint {
  LadipsConfig config;
  long iteration = 0, env_samples = 0, rejected = 0;
  std::vector<double> warm;
  std::string buffer;  // the batches' lines, for a TextReader once the dimensions are known
  int batches = 0;
  int buffer_line = 0;
  std::string model;
};

ParsedCheckpoint ParseCheckpoint(const std::string& path) {
  const std::string body = VerifiedChecksummedBody(path, ReadTextFile(path), kMagic, "LaDiPS checkpoint");
  CheckpointLines in(body, path);
  ParsedCheckpoint p;
  std::string task;
  p.config.ApplyText(in.ConfigBlock(&task), path + " (config)");
  if (p.config.task != task)
    throw std::invalid_argument(path + ": the config's task '" + p.config.task + "' differs from '" + task + "'");
  p.iteration = ParseInteger<long>("iteration", in.Value("iteration"), 0);
  p.env_samples = ParseInteger<long>("env_samples", in.Value("env_samples"), 0);
  p.rejected = ParseInteger<long>("rejected", in.Value("rejected"), 0);
  p.warm = in.Numbers("warm");
  p.batches = ParseInteger<int>("buffer", in.Value("buffer"), 0, 1000);
  p.buffer_line = in.line();
  for (int i = 0; i < 5 * p.batches; ++i) p.buffer += in.Next("a buffer line") + "\n";
  in.Expect("model");
  p.model = in.Rest();
  return p;
}

}  // namespace

LadipsConfig LadipsTrainer::CheckpointConfig(const std::string& path) { return ParseCheckpoint(path).config; }

LadipsTrainer LadipsTrainer::LoadCheckpoint(const std::string& path, Eigen::VectorXd box_lo, Eigen::VectorXd box_hi,
                                            int parameter_dim, ContextSampler sampler, Evaluator evaluator) {
  ParsedCheckpoint p = ParseCheckpoint(path);
  LadipsTrainer t(p.config, std::move(box_lo), std::move(box_hi), parameter_dim, std::move(sampler),
                  std::move(evaluator));
  Mixture model = Mixture::Parse(p.model, path + " (model)");
  if (model.context_dim() != t.model_.context_dim() || model.parameter_dim() != t.model_.parameter_dim() ||
      model.size() != t.model_.size())
    throw std::invalid_argument(path + ": the model's dimensions do not fit the task and config");
  if (p.batches > t.config_.reuse)
    throw std::invalid_argument(path + ": " + std::to_string(p.batches) +
                                " kept batches, more than reuse = " + std::to_string(t.config_.reuse));
  TextReader reader(p.buffer, path + " (buffer, after line " + std::to_string(p.buffer_line) + ")");
  const int m = model.context_dim(), d = model.parameter_dim();
  for (int i = 0; i < p.batches; ++i) {
    reader.set_context("batch " + std::to_string(i) + ": ");
    const long rows = reader.ExpectInteger("batch", 1, 10000000);
    Batch b;
    b.contexts = reader.ExpectMatrix("contexts", rows, m);
    b.theta = reader.ExpectMatrix("theta", rows, d);
    b.rewards = reader.ExpectMatrix("rewards", rows, 1);
    b.log_behaviour = reader.ExpectMatrix("log_behaviour", rows, 1);
    t.buffer_.push_back(std::move(b));
  }
  t.model_ = std::move(model);
  t.iteration_ = p.iteration;
  t.env_samples_ = p.env_samples;
  t.rejected_ = p.rejected;
  t.warm_ = std::move(p.warm);
  return t;
}

}  // namespace moeps
