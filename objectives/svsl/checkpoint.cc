// Writing and reading the SVSL trainer's checkpoints (format: checkpoint.h).
#include "moeps/objectives/svsl/checkpoint.h"

#include <cstdint>
#include <cstdio>
#include <sstream>
#include <stdexcept>
#include <string>

#include "moeps/common/numbers.h"
#include "moeps/models/text_io.h"
#include "moeps/objectives/svsl/trainer.h"

namespace moeps {

namespace {

void AppendBuffer(std::ostringstream& os, const char* name, const ReplayBuffer& b) {
  os << name << ' ' << b.capacity() << ' ' << b.count << ' ' << b.head << '\n';
  AppendNumbers(os, "contexts", b.contexts);
  AppendNumbers(os, "theta", b.theta);
  AppendNumbers(os, "rewards", b.rewards.transpose());
  AppendNumbers(os, "in_region", b.in_region.cast<double>().transpose());
}

void ReadBuffer(TextReader& r, const char* name, int m, int d, ReplayBuffer* b) {
  const std::vector<std::string> t = r.Expect(name, 3);
  const long cap = r.Integer(name, t[0]), count = r.Integer(name, t[1]), head = r.Integer(name, t[2]);
  if (cap < 1 || cap > 10000000 || count < 0 || count > cap || head < 0 || head >= cap)
    r.Fail(std::string(name) + ": capacity/count/head out of range");
  b->Reset(static_cast<int>(cap), m, d);
  b->count = static_cast<int>(count);
  b->head = static_cast<int>(head);
  b->contexts = r.ExpectMatrix("contexts", static_cast<int>(cap), m);
  b->theta = r.ExpectMatrix("theta", static_cast<int>(cap), d);
  b->rewards = r.ExpectMatrix("rewards", 1, static_cast<int>(cap)).transpose();
  const Eigen::VectorXd region = r.ExpectMatrix("in_region", 1, static_cast<int>(cap)).transpose();
  for (Eigen::Index i = 0; i < region.size(); ++i)
    if (region(i) != 0.0 && region(i) != 1.0)
      r.Fail(std::string(name) + ": in_region(" + std::to_string(i) + ") = " + FormatDouble(region(i)) +
             ": must be 0 or 1");
  b->in_region = region.cast<int>();
  b->Restamp();
}
}  // namespace

std::string SvslTrainer::SerializeCheckpoint() const {
  if (failed_)
    throw std::logic_error("SvslTrainer::SerializeCheckpoint(): an earlier Step() failed part-way through iteration " +
                           std::to_string(iteration_ + 1) + ", its state is no checkpoint; load the last checkpoint");
  std::ostringstream os;
  os << kSvslCheckpointMagic << ' ' << kSvslCheckpointVersion << '\n';
  os << "# integrity: the last line is 'checksum fnv1a64 <16 hex digits>', the 64-bit FNV-1a hash of every byte "
        "before it\n";
  os << "task " << run_.task << '\n';
  os << "seed " << run_.seed << '\n';
  os << "threads " << run_.threads << '\n';
  os << "checkpoint_every " << run_.checkpoint_every << '\n';
  const std::string cfg = config_.Serialize();
  int cfg_lines = 0;
  for (char ch : cfg) cfg_lines += ch == '\n';
  os << "config " << cfg_lines << '\n' << cfg;
  os << "iteration " << iteration_ << '\n';
  os << "env_samples " << env_samples_ << '\n';
  os << "removed_rejected " << removed_rejected_ << '\n';
  os << "components_created " << components_created_ << '\n';
  os << "prior_started " << (prior_started_ ? 1 : 0) << '\n';
  os << "finished " << (finished_ ? 1 : 0) << '\n';
  AppendNumbers(os, "warm_prior", Eigen::RowVector2d(warm_prior_.eta, warm_prior_.omega));
  AppendNumbers(
      os, "frozen_prior",
      prior_started_ ? Eigen::MatrixXd(frozen_prior_.log_probabilities().transpose()) : Eigen::MatrixXd(1, 0));
  os << "deleted " << deleted_.size() << '\n';
  for (const std::string& d : deleted_) os << "# " << d << '\n';
  const std::string model = model_.Serialize();
  int model_lines = 0;
  for (char ch : model) model_lines += ch == '\n';
  os << "model " << model_lines << '\n' << model;
  for (std::size_t o = 0; o < state_.size(); ++o) {
    const ComponentState& s = state_[o];
    os << "state " << o << ' ' << s.updates << ' ' << s.rejected << '\n';
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.17g", s.last_reward);
    os << "last_reward " << buf << '\n';
    AppendNumbers(
        os, "warm",
        Eigen::RowVector4d(s.warm_component.eta, s.warm_component.omega, s.warm_context.eta, s.warm_context.omega));
    AppendBuffer(os, "component_buffer", s.component_buffer);
    AppendBuffer(os, "context_buffer", s.context_buffer);
  }
  os << "end\n";
  std::string text = os.str();
  text += CheckpointChecksumLine(text);
  return text;
}

void SvslTrainer::SaveCheckpoint(const std::string& path) const { WriteTextAtomically(path, SerializeCheckpoint()); }

namespace {

// The checkpoint's text without its checksum line, after the integrity check (checkpoint.h).
std::string VerifiedCheckpointBody(const std::string& path, const std::string& text) {
  return VerifiedChecksummedBody(path, text,
                                 std::string(kSvslCheckpointMagic) + " " + std::to_string(kSvslCheckpointVersion),
                                 "moeps SVSL checkpoint of version " + std::to_string(kSvslCheckpointVersion));
}

}  // namespace

std::string SvslTrainer::CheckpointTask(const std::string& path) {
  const std::string body = VerifiedCheckpointBody(path, ReadTextFile(path));
  TextReader r(body.substr(body.find('\n') + 1), path);
  const std::vector<std::string> t = r.Expect("task", -1);
  return t.empty() ? std::string() : t[0];
}

SvslTrainer SvslTrainer::LoadCheckpoint(const std::string& path, const std::string& task, Eigen::VectorXd box_lo,
                                        Eigen::VectorXd box_hi, int parameter_dim, SampleEvaluator evaluator) {
  const std::string text = VerifiedCheckpointBody(path, ReadTextFile(path));
  std::istringstream in(text);
  std::string line;
  std::getline(in, line);  // the magic line, checked
  long line_no = 1;
  // The header: the integrity comment, then task, seed, threads, checkpoint_every (one value each).
  auto header = [&](const std::string& key) {
    do {
      if (!std::getline(in, line))
        throw std::invalid_argument(path + ": line " + std::to_string(line_no + 1) + ": truncated: expected '" + key +
                                    "'");
      ++line_no;
    } while (!line.empty() && line[0] == '#');
    const std::string where = path + ": line " + std::to_string(line_no) + ": ";
    if (line.compare(0, key.size() + 1, key + " ") != 0 && line != key)
      throw std::invalid_argument(where + "expected '" + key + " <value>', found '" + line.substr(0, 60) + "'");
    return line.size() > key.size() ? line.substr(key.size() + 1) : std::string();
  };
  SvslRunSettings run;
  run.task = header("task");
  if (!task.empty() && run.task != task)
    throw std::invalid_argument(path + ": checkpoint was written for task " +
                                (run.task.empty() ? std::string("(none)") : run.task) + ", not " + task);
  for (const std::string& key : SvslRunSettings::Keys()) {
    const std::string value = header(key);
    try {
      run.Set(key, value);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(path + ": line " + std::to_string(line_no) + ": " + e.what());
    }
  }
  // The embedded config and model are read by their own parsers; everything else by a TextReader.
  auto take_block = [&](const std::string& key) {
    std::getline(in, line);
    std::istringstream ls(line);
    std::string k;
    long n = -1;
    ls >> k >> n;
    if (k != key || n < 0) throw std::invalid_argument(path + ": expected '" + key + " <lines>', found '" + line + "'");
    std::string block;
    for (long i = 0; i < n; ++i) {
      if (!std::getline(in, line)) throw std::invalid_argument(path + ": truncated inside the " + key + " block");
      block += line + '\n';
    }
    return block;
  };
  SvslConfig config;
  const std::string config_text = take_block("config");
  config.ApplyText(config_text, path + " (config)");
  SvslTrainer t(config, std::move(box_lo), std::move(box_hi), parameter_dim, std::move(evaluator), run);
  std::string rest;
  {
    std::ostringstream ss;
    ss << in.rdbuf();
    rest = ss.str();
  }
  // Everything up to "model" is small; parse it, then the model block, then the states.
  TextReader r(rest, path);
  t.iteration_ = r.ExpectInteger("iteration", 0, 1L << 40);
  t.env_samples_ = r.ExpectInteger("env_samples", 0, 1L << 60);
  t.removed_rejected_ = r.ExpectInteger("removed_rejected", 0, 1L << 60);
  t.components_created_ = static_cast<std::uint64_t>(r.ExpectInteger("components_created", 0, 1L << 40));
  t.prior_started_ = r.ExpectInteger("prior_started", 0, 1) == 1;
  // prior_entropy_gamma came with the 0.99 default after checkpoints existed: one written without the key ran
  // its prior steps (if any) unbounded, so a resume inside that phase continues it so; before it, the default.
  if (t.prior_started_ && config_text.find("\nprior_entropy_gamma =") == std::string::npos &&
      config_text.rfind("prior_entropy_gamma =", 0) != 0)
    t.config_.prior_entropy_gamma = 0;
  t.finished_ = r.ExpectInteger("finished", 0, 1) == 1;
  const Eigen::MatrixXd wp = r.ExpectMatrix("warm_prior", 1, 2);
  t.warm_prior_ = {wp(0, 0), wp(0, 1)};
  const std::vector<std::string> fp = r.Expect("frozen_prior", -1);
  Eigen::VectorXd frozen(fp.size());
  for (std::size_t i = 0; i < fp.size(); ++i) frozen(i) = r.Number("frozen_prior", fp[i]);
  const long ndel = r.ExpectInteger("deleted", 0, 1L << 30);
  (void)ndel;  // the messages are comments (skipped by the reader); the count is informative only
  const long model_lines = r.ExpectInteger("model", 0, 1L << 40);
  // Hand the next model_lines lines to the mixture parser: rebuild them from `rest`.
  {
    std::istringstream rs(rest);
    std::string l;
    int skip = r.line();
    for (int i = 0; i < skip; ++i) std::getline(rs, l);
    std::string model_text;
    for (long i = 0; i < model_lines; ++i) {
      if (!std::getline(rs, l)) throw std::invalid_argument(path + ": truncated inside the model block");
      model_text += l + '\n';
    }
    t.model_ = Mixture::Parse(model_text, path + " (model)");
    std::ostringstream tail;
    tail << rs.rdbuf();
    TextReader r2(tail.str(), path + " (component states)");
    const int m = t.model_.context_dim(), d = t.model_.parameter_dim();
    if (m != t.box_lo_.size() || d != parameter_dim)
      throw std::invalid_argument(path + ": the model's dimensions (" + std::to_string(m) + ", " + std::to_string(d) +
                                  ") do not match the task's (" + std::to_string(t.box_lo_.size()) + ", " +
                                  std::to_string(parameter_dim) + ")");
    for (int o = 0; o < t.model_.size(); ++o) {
      const std::vector<std::string> st = r2.Expect("state", 3);
      if (r2.Integer("state", st[0]) != o) r2.Fail("expected 'state " + std::to_string(o) + "'");
      ComponentState s;
      s.updates = r2.Integer("state", st[1]);
      s.rejected = r2.Integer("state", st[2]);
      s.last_reward = r2.Number("last_reward", r2.Expect("last_reward", 1)[0]);
      const Eigen::MatrixXd w = r2.ExpectMatrix("warm", 1, 4);
      s.warm_component = {w(0, 0), w(0, 1)};
      s.warm_context = {w(0, 2), w(0, 3)};
      ReadBuffer(r2, "component_buffer", m, d, &s.component_buffer);
      ReadBuffer(r2, "context_buffer", m, d, &s.context_buffer);
      t.state_.push_back(std::move(s));
    }
    r2.Expect("end", 0);
  }
  if (t.prior_started_) {
    if (frozen.size() != t.model_.size()) throw std::invalid_argument(path + ": frozen_prior has the wrong size");
    t.frozen_prior_ = Categorical::FromLogProbabilities(frozen);
  }
  if (t.iteration_ > t.total_iterations())
    throw std::invalid_argument(path + ": iteration " + std::to_string(t.iteration_) + " is beyond the run's " +
                                std::to_string(t.total_iterations()));
  return t;
}

}  // namespace moeps
