// Di-SkilL's training iteration (docs/formulas.md Sec. 11) in the reference implementation's order:
//
//   1. a fresh batch B of env_contexts contexts from the task's sampler p(c), the same for every expert;
//   2. per expert o: n = samples_per_expert indices drawn with replacement from softmax_j phi_o(c_j) over B, and
//      theta ~ pi(theta | c, o) from the network (not projected);
//   3. all K n episodes through the evaluator (one batched call);
//   4. per expert, the old policy of its samples (means, factor, log densities), the log-softmax of its
//      energies over its n contexts, the critic's values, A = R - V(c) and A_mean = R - mean of the expert's last
//      norm_buffer_iterations x n task returns (the new ones included);
//   5. the expert advantages A + alpha log pi~(o | c, theta), with every energy normalised over the expert's own
//      n contexts (the reference's choice; ContextNormaliser::kGiven normalises over B instead);
//   6. every expert's update (objectives/diskill/expert_update.h), then every critic's;
//   7. the context advantages A_mean + alpha log pi~(o | c, theta) + alpha H[pi(theta | c, o)] with the updated
//      experts;
//   8. the context updates in index order (objectives/diskill/context_update.h), each with the gating over B of
//      the model as it is at the start of that expert's update;
//   9. every eval_every iterations, the evaluation protocol (Evaluate).
//
// Determinism: every draw comes from a stream derived from (seed, iteration, expert, purpose) (StreamSeed), so a
// seed fixes the run. The learning runs on set_threads() threads (the experts' and the critics' updates side by
// side, the context updates' environment batch in fixed chunks); the result does not depend on their number.
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "moeps/common/thread_pool.h"
#include "moeps/models/deep_mixture.h"
#include "moeps/models/mlp.h"
#include "moeps/models/random.h"
#include "moeps/objectives/diskill/context_update.h"
#include "moeps/objectives/diskill/expert_update.h"

namespace moeps {

struct DiskillConfig {
  // The task's name, recorded so that a checkpoint refuses a resume on another task (by this key); the trainer
  // does not read it otherwise.
  std::string task;
  // false: BBRL (one expert, no curriculum): every sample's context comes straight from the task's sampler, B is
  // not drawn, there is no context distribution to update and no responsibility term (needs components = 1).
  bool curriculum = true;
  int components = 10;
  int samples_per_expert = 50;  // n: buffer = batch, fully on-policy
  int env_contexts = 5000;      // |B|
  long iterations = 4500;
  double alpha = 1e-4;  // expert entropy / responsibility coefficient
  double beta = 16.0;   // context entropy coefficient
  double alpha_tilde = 0.0;
  double epsilon_mean = 0.05;
  double epsilon_cov = 0.001;
  double trust_region_coefficient = 100.0;
  int expert_epochs = 100, critic_epochs = 100, context_epochs = 100;
  double expert_learning_rate = 3e-4, critic_learning_rate = 3e-4, context_learning_rate = 1e-4;
  double adam_eps = 1e-8;
  std::vector<int> expert_hidden = {32, 32};
  std::vector<int> critic_hidden = {32, 32};
  std::vector<int> context_hidden = {16, 16};
  ExpertCovariance covariance = ExpertCovariance::kFull;
  double context_clip = 0.2;
  double context_max_gradient_norm = 0.5;
  // The mean-baseline advantage A_mean uses the expert's last norm_buffer_iterations x n returns. The
  // reference's value was not recovered; 1 = this iteration's returns.
  int norm_buffer_iterations = 1;
  ContextNormaliser normaliser = ContextNormaliser::kBatch;
  int test_contexts = 75;
  int eval_every = 5;  // 0 = never
  std::uint64_t seed = 0;
  SolverOptions solver;  // the covariance projection's dual solver (its backend is part of Serialize())
  bool IsValid(std::string* why) const;
  // "key = value" lines, one per field above (numbers with 17 significant digits, widths as "32,32"), in the
  // order of the fields; a checkpoint stores them and a resume with a different config is refused by key.
  std::string Serialize() const;
  // The first line of a config file Serialize() writes through ConfigText(); ApplyText skips it as a comment.
  static constexpr const char* kHeader = "# moeps Di-SkilL config (every key; apply with --config FILE)";
  std::string ConfigText() const { return std::string(kHeader) + "\n" + Serialize(); }
  // One key (the names Serialize() writes; widths as "32,32" or "none"; covariance full|diagonal; normaliser
  // batch|given; curriculum true|false; solver exact|nlopt|ipopt). std::invalid_argument "key = 'value': rule"
  // for a malformed value or an unknown key (listing the known ones). Validity across keys is IsValid's.
  void Set(const std::string& key, const std::string& value);
  // "key = value" lines, '#' comments, blank lines; a key set twice is an error naming both lines, as is
  // "preset" after another key. source names the text in messages ("FILE: line N: ...").
  void ApplyText(const std::string& text, const std::string& source);
  // The presets: "diskill" and "bbrl" (the defaults of the paper's tables), and per task "<task>" for Di-SkilL
  // and "<task>-bbrl" for the baseline where the papers give settings (reacher5-diskill, reacher5-sparse).
  // Throws std::invalid_argument naming an unknown preset and listing the known ones.
  static DiskillConfig Preset(const std::string& name);
  static std::vector<std::string> PresetNames();
  // The preset a `moeps train --method diskill|bbrl --task T` starts from: T's own if it has one, else the
  // method's default.
  static std::string PresetFor(const std::string& task, bool bbrl);
};

struct EpisodeResults {
  Eigen::VectorXd reward;
  Eigen::VectorXi success;    // empty = no success measure
  Eigen::VectorXi simulated;  // 1 if the row counts as an environment sample; empty = every row
};
// contexts N x m, theta N x d.
using EpisodeEvaluator =
    std::function<void(const Eigen::MatrixXd& contexts, const Eigen::MatrixXd& theta, EpisodeResults* out)>;
// n contexts from the task's context distribution (n x m), drawn from rng.
using ContextSampler = std::function<Eigen::MatrixXd(int n, Rng& rng)>;

struct DiskillIterationSummary {
  long iteration = 0;                       // completed iterations after this one
  long env_samples = 0;                     // this iteration's counted episodes
  double mean_reward = 0.0, success = 0.0;  // over this iteration's K n episodes
  std::vector<ExpertUpdateSummary> experts;
  std::vector<CriticUpdateSummary> critics;
  std::vector<ContextUpdateSummary> contexts;
  long projection_fallbacks = 0, rejected_steps = 0;
  double test_reward = std::numeric_limits<double>::quiet_NaN();  // the evaluation, when it ran
  double test_success = std::numeric_limits<double>::quiet_NaN();
  double seconds_sampling = 0.0, seconds_episodes = 0.0, seconds_experts = 0.0, seconds_critics = 0.0,
         seconds_contexts = 0.0, seconds_evaluation = 0.0;
};

class DiskillTrainer {
 public:
  // std::invalid_argument naming the field for an invalid config or dimensions.
  DiskillTrainer(DiskillConfig config, int context_dim, int parameter_dim, ContextSampler sampler,
                 EpisodeEvaluator evaluator);
  const DiskillConfig& config() const { return config_; }
  // The test-set evaluation's period from now on (`--eval-every` on a resume; 0: off; std::invalid_argument if
  // negative). Kept in the config and so in the next checkpoint; the training does not depend on it (the
  // evaluation draws from its own stream).
  void set_eval_every(int every);
  const DeepMixture& model() const { return model_; }
  long iteration() const { return iteration_; }
  long env_samples() const { return env_samples_; }
  bool Done() const { return iteration_ >= config_.iterations; }
  // Threads of the learning steps, in [1, ThreadPool::kMaxThreads] (std::invalid_argument otherwise); 1 = none
  // started. Not part of the config: results do not depend on it.
  void set_threads(int threads);
  int threads() const { return pool_ ? pool_->threads() : 1; }

  DiskillIterationSummary Step();

  // Checkpoints: everything a run needs to continue bit-identically (iteration, counters, every network's
  // parameters and Adam state, the Cholesky parameters and their Adam state, the return histories; numbers in
  // 17 significant digits), the config's lines and the dimensions, ending in a checksum line
  // (common/checksum.h). Layout:
  //   moeps-diskill-checkpoint 1
  //   config <key> <value>        (one per DiskillConfig::Serialize() line)
  //   context_dim, parameter_dim, iteration, env_samples
  //   per expert o: expert o + an mlp block (mean network, its Adam), cholesky_parameters,
  //     cholesky_adam_step / _first_moment / _second_moment, context o + an mlp block (energy network, its Adam),
  //     critic o + an mlp block (critic, its Adam), returns <values>
  //   end
  //   checksum fnv1a64 <16 hex digits>
  std::string SerializeCheckpoint() const;
  void SaveCheckpoint(const std::string& path) const;  // atomic (write, then rename)
  // A trainer continuing from the checkpoint at path. config, the dimensions, sampler and evaluator must be the
  // run's: a config whose lines differ from the checkpoint's is refused naming the first differing key, as are
  // other dimensions; a damaged file is refused before anything is parsed (std::invalid_argument).
  // The config a checkpoint was written with (its 'config' lines, after the checksum is verified):
  // std::invalid_argument naming the file for a damaged file or a malformed line.
  static DiskillConfig CheckpointConfig(const std::string& path);
  // True if the file at path starts with this checkpoint's magic line (cheap; nothing is verified).
  static bool IsCheckpointFile(const std::string& path);
  static DiskillTrainer LoadCheckpoint(const std::string& path, DiskillConfig config, int context_dim,
                                       int parameter_dim, ContextSampler sampler, EpisodeEvaluator evaluator);
  // The evaluation protocol: `contexts` test contexts from the sampler (a stream of (seed, iteration)), the
  // gating normalised over them (or the given normaliser of a fresh B), o ~ pi(o | c), theta = mu_o(c).
  void Evaluate(int contexts, double* reward, double* success);

 private:
  struct ExpertState {
    Adam mean_adam, cholesky_adam, context_adam, critic_adam;
    Mlp critic;
    std::deque<double> returns;  // the last norm_buffer_iterations x n task returns
  };
  // The end of Step(): the counter and the periodic evaluation.
  DiskillIterationSummary Finish(DiskillIterationSummary sum);
  std::shared_ptr<ThreadPool> pool_;  // null: one thread
  DiskillConfig config_;
  ContextSampler sampler_;
  EpisodeEvaluator evaluator_;
  DeepMixture model_;
  std::vector<ExpertState> state_;
  long iteration_ = 0, env_samples_ = 0;
};

}  // namespace moeps
