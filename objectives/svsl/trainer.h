// SVSL training (paper Algorithm 1; docs/formulas.md): start with one component, add one every K iterations
// and train only the newest, fine-tune all every H-th iteration, optionally delete a newly trained component
// stuck in a local optimum; after the last addition refill the context buffers, learn pi(o) (Eq. 14) and
// prune. Each component keeps FIFO replay buffers of its last (c, theta, R) samples and draws fresh samples
// every iteration.
//
// The trainer knows distributions and samples, not tasks: it gets the context box and a SampleEvaluator.
//
// Determinism: every random draw comes from a stream derived from (seed, iteration, component, purpose), so
// the result does not depend on the thread count, and a run resumed from a checkpoint continues bit-identically
// (the checkpoint stores every number with 17 significant digits). In a fine-tuning iteration all components
// step against the model as it was at the start of the iteration (then all context distributions against the
// updated experts), which is what makes the steps independent and parallel.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "moeps/common/thread_pool.h"
#include "moeps/models/mixture.h"
#include "moeps/objectives/step.h"
#include "moeps/objectives/surrogate.h"
#include "moeps/objectives/svsl/svsl.h"
#include "moeps/objectives/svsl/config.h"
#include "moeps/objectives/svsl/replay_buffer.h"
#include "moeps/objectives/svsl/responsibility_cache.h"
#include "moeps/objectives/svsl/streams.h"

namespace moeps {

// What a task says about a batch: reward per row, and 1 where the sample counts as a success.
struct SampleEvaluation {
  Eigen::VectorXd reward;
  Eigen::VectorXi success;
  // 1 if the row counts as an environment sample (a simulated task that rejects a trajectory before simulating
  // it sets 0; the row still gets its punished reward). Empty = every row counts.
  Eigen::VectorXi simulated;
  // 1 if the row's context lies in the task's valid context region, else 0 (a task whose region is not its
  // bounding box, e.g. a disk, says so here). Empty = the trainer tests the context box. It decides which rows
  // the component fits may drop (component_fit_in_box) and which samples the prior phase's value baseline is
  // regressed on.
  Eigen::VectorXi in_region;
};
// contexts N x m, theta N x d. Must be thread-safe (called concurrently for different components).
using SampleEvaluator =
    std::function<void(const Eigen::MatrixXd& contexts, const Eigen::MatrixXd& theta, SampleEvaluation* out)>;

struct ComponentState {
  ReplayBuffer component_buffer, context_buffer;
  // The responsibilities of the two buffers' rows, kept between steps (created on first use, never checkpointed:
  // a new cache gives the same values).
  std::shared_ptr<ResponsibilityCache> component_cache, context_cache;
  Multipliers warm_component, warm_context;
  long updates = 0;        // component + context steps attempted
  long rejected = 0;       // steps whose result was not kept (reason in the step log)
  double last_reward = 0;  // mean task reward of its last fresh component samples
};

// One row of metrics.csv.
struct IterationMetrics {
  long iteration = 0;  // 1-based
  std::string phase;   // "add", "finetune", "prior"
  int components = 0;
  int trained = -1;         // component trained (-1 = all / prior)
  double mean_reward = 0;   // mean task reward of this iteration's fresh component samples
  double success_rate = 0;  // their success fraction
  double mean_kl = 0;       // mean achieved KL of this iteration's component steps
  double mean_eta = 0;
  double expert_entropy = 0;  // mean entropy of the trained experts
  double context_entropy = 0;
  long rejected_total = 0;
  long env_samples = 0;  // cumulative
  double seconds = 0;    // cumulative wall time of training (excludes checkpoint writing)
};

// Cumulative wall time per part.
struct TrainerTimings {
  double sampling = 0, evaluation = 0, responsibilities = 0, fit = 0, dual = 0, update = 0, prior = 0;
  // The responsibility caches' work (this session): (sample, component) expert densities computed, and how
  // many a computation without the caches would have computed.
  long densities_computed = 0, densities_requested = 0;
};

class SvslTrainer {
 public:
  // box_lo/box_hi: the task's valid context box; parameter_dim: d. run: seed, threads, checkpoint spacing
  // and the task's name (config.h: SvslRunSettings), validated.
  SvslTrainer(SvslConfig config, Eigen::VectorXd box_lo, Eigen::VectorXd box_hi, int parameter_dim,
              SampleEvaluator evaluator, SvslRunSettings run = {});

  const SvslConfig& config() const { return config_; }
  const SvslRunSettings& run_settings() const { return run_; }
  // The settings a resumed run may change (results do not depend on them); std::invalid_argument if invalid.
  void set_threads(int threads);
  void set_checkpoint_every(int iterations);
  // The settings only the prior phase reads (PriorPhaseKeys(): prior_iterations, prune_threshold, beta_w,
  // epsilon_prior, value_bandwidth, prior_component_samples, prior_entropy_gamma). A resumed run may change them
  // until that phase draws its first sample: the iterations before it never read them, so the run is the one a
  // fresh start with the changed config gives. std::invalid_argument names the key and the value for another
  // key, a value the config refuses, or a prior phase that has started.
  static const std::vector<std::string>& PriorPhaseKeys();
  void SetPriorPhaseKey(const std::string& key, const std::string& value);
  const Mixture& model() const { return model_; }
  long iteration() const { return iteration_; }  // completed iterations
  long total_iterations() const { return config_.total_iterations(); }
  bool done() const { return iteration_ >= total_iterations(); }

  // Runs one iteration of the schedule (the final pruning happens after the last one). Returns its metrics.
  // An exception from the evaluator (or std::invalid_argument for a reward that is not finite or beyond +-1e150,
  // or a wrong batch size) propagates, also from parallel fine-tuning. The trainer may then be partway through
  // the iteration (buffers, counters, step log), so it stops: model() stays readable (and finite), failed() is
  // true, and Step() and SerializeCheckpoint() / SaveCheckpoint() throw std::logic_error. Continue from the last
  // checkpoint (LoadCheckpoint), which gives the uninterrupted run's result.
  IterationMetrics Step();
  bool failed() const { return failed_; }

  // Every step's StepSummary as a line ("iteration component kind accepted ... message"), flushed by the caller.
  void set_step_log(std::function<void(const std::string&)> log) { step_log_ = std::move(log); }

  long env_samples() const { return env_samples_; }
  long rejected_total() const;
  const TrainerTimings& timings() const { return timings_; }
  std::vector<std::string> deleted_log() const { return deleted_; }

  // Checkpoint (format and integrity check: checkpoint.h): the task's name, the run settings, the config, the
  // counters, the model, every buffer and warm start, and a checksum. Resume (Load) continues bit-identically.
  std::string SerializeCheckpoint() const;
  void SaveCheckpoint(const std::string& path) const;
  // Refuses (std::invalid_argument naming the file) a checksum mismatch, a truncated file (naming the line), a
  // checkpoint written for another task than `task` (empty: any task) and malformed content (naming the line).
  static SvslTrainer LoadCheckpoint(const std::string& path, const std::string& task, Eigen::VectorXd box_lo,
                                    Eigen::VectorXd box_hi, int parameter_dim, SampleEvaluator evaluator);
  // The task a checkpoint was written for (after the integrity check), e.g. for a resume without --task.
  static std::string CheckpointTask(const std::string& path);

 private:
  struct Work;  // the result of one step, computed (possibly in parallel), then settled in component order
  bool Settle(const char* kind, int o, const Work& w, ComponentState* s, Multipliers* warm);
  void AddComponent();
  void UpdateComponents(const std::vector<int>& which, IterationMetrics* m);
  void UpdateContexts(const std::vector<int>& which);
  void StartPriorPhase();
  void PriorStep(IterationMetrics* m);
  void Finish();
  void MaybeDeleteNewest();
  // Fresh samples of component o from its stream (seed, iteration, o, purpose), evaluated by the task.
  void Sample(int o, int n, std::uint64_t purpose, Eigen::MatrixXd* c, Eigen::MatrixXd* th, SampleEvaluation* ev,
              double* seconds_sampling = nullptr, double* seconds_evaluation = nullptr) const;
  void Log(const std::string& kind, int o, const StepSummary& s);
  template <typename F>
  void ForEach(const std::vector<int>& which, F&& f);

  SvslConfig config_;
  SvslRunSettings run_;
  Eigen::VectorXd box_lo_, box_hi_;
  int parameter_dim_;
  SampleEvaluator evaluator_;
  Mixture model_;
  std::vector<ComponentState> state_;
  long iteration_ = 0;
  long env_samples_ = 0;
  long removed_rejected_ = 0;  // rejected steps of deleted components
  std::uint64_t components_created_ = 0;
  // Prior phase.
  bool prior_started_ = false;
  Categorical frozen_prior_;
  Multipliers warm_prior_;
  std::unique_ptr<PriorObjective> prior_objective_;
  bool finished_ = false;
  bool failed_ = false;  // a Step() threw part-way (see Step())
  std::vector<std::string> deleted_;
  TrainerTimings timings_;
  std::function<void(const std::string&)> step_log_;
  std::unique_ptr<ThreadPool> pool_;  // started on the first parallel iteration (config threads > 1)
  // This iteration's component surrogates (component, model) for the context step's control variate (config
  // context_control_variate); within one Step() only.
  std::vector<std::pair<int, ContextualQuadraticModel>> component_surrogates_;
};

}  // namespace moeps
