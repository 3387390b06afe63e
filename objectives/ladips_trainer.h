// LaDiPS training runs, RECONSTRUCTED (`moeps train --method ladips`; ladips_step.h says what the reconstruction
// is and is not): the config, the iteration and the checkpoint.
//
// One iteration: `samples` contexts from the task's p(c), o ~ pi(o | c), theta ~ pi(theta | c, o) from the
// current mixture (all options from the start, none added or deleted); the rollouts; one LadipsUpdate on the
// samples of the last `reuse` iterations (each with the log density of the mixture that drew it), its gating
// step on this iteration's contexts. Every draw comes from a stream seeded by (seed, iteration, purpose), so a run
// is a function of its seed and a resumed run continues bit-identically; the thread count only changes how the
// rollouts are spread.
//
// The checkpoint is a checksummed text file (common/checksum.h):
//   moeps-ladips-checkpoint 1
//   # integrity: ...
//   task <name>
//   config <n>       then the config's n "key = value" lines
//   iteration, env_samples, rejected   <value>   (one line each)
//   warm <k> <k numbers>   the last step's multipliers (the next step's warm starts)
//   buffer <b>       then per kept batch: "batch <rows>", contexts, theta, rewards, log_behaviour lines
//   model            then the mixture's own text format (models/mixture.h)
//   checksum fnv1a64 <hash>
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "moeps/common/thread_pool.h"
#include "moeps/models/mixture.h"
#include "moeps/models/random.h"
#include "moeps/objectives/hireps_trainer.h"
#include "moeps/objectives/ladips_step.h"

namespace moeps {

// Every setting of a LaDiPS run, as "key = value" lines (a config file, --set). Unknown keys and bad values are
// std::invalid_argument naming the key and the value.
struct LadipsConfig {
  static constexpr const char* kHeader = "# moeps LaDiPS (reconstruction) config";
  std::string task = "planar-reacher";
  std::uint64_t seed = 0;
  int options = 60;        // all options exist from the start
  long iterations = 2883;  // x samples = the environment-sample budget
  int samples = 1000;      // rollouts per iteration
  int reuse = 1;           // iterations whose samples each step uses (1: this iteration's only)
  double epsilon = 0.1;    // the options' KL bound
  double epsilon_gating = 0.05;
  double gating_entropy_min = 3.4011973816621555;  // alpha = log 30
  double min_effective_samples = 10;
  double ridge = 1e-6;
  SolverBackend solver = SolverBackend::kExactNewton;
  // The options' start, as HiREPS's (hireps_trainer.h): gating mean uniform in the context box, gating
  // covariance diag((std x range)^2); K = 0, k ~ N(0, mean_std^2 I), Sigma = std^2 I or diag(init_expert_variances).
  double init_context_std = 0.25;
  double init_expert_mean_std = 0.3;
  double init_expert_std = 0.5;
  std::vector<double> init_expert_variances;
  int eval_every = 50;  // test-set evaluation every N iterations (metrics.csv test_reward, test_success; 0: off)

  // SVSL Table 3's settings for LaDiPS (beer pong 0.1 / 0.05 / log 30 / 70 options; table tennis 0.01 / 0.02 /
  // log 30 / 50) and SVSL's environment-sample budget on the task. The paper did not run LaDiPS on the planar
  // reacher: there the beer-pong bounds are used with HiREPS's 60 options.
  static LadipsConfig Preset(const std::string& task);
  void Set(const std::string& key, const std::string& value);
  void ApplyText(const std::string& text, const std::string& source);
  std::string ConfigText() const;  // kHeader, then every key
  bool IsValid(std::string* why) const;
  LadipsOptions StepOptions() const;
  bool operator==(const LadipsConfig& o) const { return ConfigText() == o.ConfigText(); }
};

using LadipsSamples = HirepsSamples;  // the same per-rollout record

struct LadipsIterationSummary {
  long iteration = 0;  // after the step (1-based)
  double mean_reward = 0, success = 0;
  long simulated = 0;
  LadipsStepSummary step;
  double seconds_sampling = 0, seconds_rollouts = 0, seconds_step = 0;
};

class LadipsTrainer {
 public:
  using ContextSampler = std::function<Eigen::MatrixXd(int n, Rng& rng)>;
  using Evaluator = std::function<void(const Eigen::MatrixXd& contexts, const Eigen::MatrixXd& theta, LadipsSamples*)>;

  LadipsTrainer(LadipsConfig config, Eigen::VectorXd box_lo, Eigen::VectorXd box_hi, int parameter_dim,
                ContextSampler sampler, Evaluator evaluator);

  LadipsIterationSummary Step();
  // Threads of the step's per-option updates (1: serial). A run setting, not part of the config or the
  // checkpoint: the result is the same doubles for every count.
  void SetThreads(int threads);
  bool Done() const { return iteration_ >= config_.iterations; }
  long iteration() const { return iteration_; }
  long env_samples() const { return env_samples_; }
  long rejected() const { return rejected_; }  // gating steps rejected
  long deleted() const { return 0; }           // LaDiPS deletes no option
  const Mixture& model() const { return model_; }
  const LadipsConfig& config() const { return config_; }
  // The test-set evaluation's period from now on (`--eval-every` on a resume; 0: off; std::invalid_argument if
  // negative). Kept in the config and so in the next checkpoint; the training does not depend on it.
  void SetEvalEvery(int every);

  std::string SerializeCheckpoint() const;
  void SaveCheckpoint(const std::string& path) const;  // atomic
  static bool IsCheckpointFile(const std::string& path);
  static LadipsConfig CheckpointConfig(const std::string& path);
  static LadipsTrainer LoadCheckpoint(const std::string& path, Eigen::VectorXd box_lo, Eigen::VectorXd box_hi,
                                      int parameter_dim, ContextSampler sampler, Evaluator evaluator);

 private:
  struct Batch {
    Eigen::MatrixXd contexts, theta;
    Eigen::VectorXd rewards, log_behaviour;
  };
  LadipsConfig config_;
  Eigen::VectorXd lo_, hi_;
  int parameter_dim_;
  ContextSampler sampler_;
  Evaluator evaluator_;
  Mixture model_;
  long iteration_ = 0, env_samples_ = 0, rejected_ = 0;
  std::vector<double> warm_;
  std::deque<Batch> buffer_;
  std::shared_ptr<ThreadPool> pool_;  // null: serial
};

}  // namespace moeps
