// Every hyperparameter of an SVSL training run (paper Algorithm 1, Table 1; docs/formulas.md), as one flat
// set of dotted keys. A config is built from a preset, then a file ("key = value" lines, '#' comments), then
// command-line overrides (--set key=value), in that order. Unknown keys and bad values are errors naming the
// key and the value (std::invalid_argument). Serialize() writes every key, so a run's config file reproduces it.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "moeps/solvers/solver.h"

namespace moeps {

struct SvslRunSettings;

// The options that name a choice, parsed once from their text (config files, --set); a value outside the list
// is an error naming the key and the value. Get() / Serialize() write the names given here.
enum class SurrogateFitterKind { kRidge, kCeres };  // fitter: "ridge" | "ceres"
enum class ContextStepSamples { kShared, kOwn };    // context_step_samples: "shared" | "own"
enum class KlContexts { kBuffer, kFresh };          // component_kl_contexts: "buffer" | "fresh"

struct SvslConfig {
  // Schedule (Algorithm 1).
  int components = 60;                 // N: components added in total
  int iterations_per_component = 350;  // K: iterations each new component is trained
  int finetune_every = 50;             // H: every H-th iteration all components are updated
  int prior_iterations = 450;          // prior steps (Eq. 14) after the last addition
  double prune_threshold = 1e-5;       // components with pi(o) below this are removed at the end
  // Objective (Eq. 3).
  double alpha = 1e-4;
  double beta = 1.0;
  double beta_w = 1.0;
  bool use_responsibilities = true;  // false: the paper's ablation (log pi~ terms set to zero)
  // Steps.
  double epsilon_component = 0.01;
  double epsilon_context = 0.001;
  double epsilon_prior = 0.01;
  bool component_entropy_bound = true;  // H(q) >= gamma (H_old - h0) + h0 on the component step
  double entropy_bound_gamma = 0.99;
  double entropy_bound_h0 = -75.0;
  SolverBackend solver = SolverBackend::kExactNewton;  // "exact" | "nlopt" | "ipopt"
  SurrogateFitterKind fitter = SurrogateFitterKind::kRidge;
  // Samples.
  int buffer_component = 136;  // FIFO replay buffer per component (0 = 1.5 x features)
  int buffer_context = 9;
  int samples_component = 81;  // fresh samples per component update
  int samples_context = 5;
  double value_bandwidth = 0.5;  // V(c) kernel exp(-|dc|^2 / bandwidth)
  // Prior phase (Eq. 14): fresh samples per component drawn into the component buffer when the phase starts;
  // they join the (refilled) context buffer's in the averages r_o (V(c) is regressed on the context buffers).
  // 0 = the context buffers alone.
  int prior_component_samples = 40;
  // Entropy bound of each pi(o) step: H(pi_new(o)) >= prior_entropy_gamma * H(pi_old(o)) (multiplier omega of
  // the categorical dual). 0.99 is the public reference code's bound for every task (the paper does not state
  // one); 0 = no bound. It limits how fast pi(o) concentrates, so it matters where a step may move far (table
  // tennis: KL 0.5 per step); where pi(o)'s target is near uniform it changes little (planar reacher, seed 0: it
  // binds on 1 of 450 steps and the final pi(o) moves by < 2e-10; bench/RESULTS.md).
  double prior_entropy_gamma = 0.99;
  // Which samples the context step (Eq. 6) fits its surrogate on: "shared" = the context buffer together with
  // the component buffer (the public reference code keeps one buffer per component for both steps, so its
  // context surrogate sees ~buffer_component samples); "own" = the context buffer alone.
  ContextStepSamples context_step_samples = ContextStepSamples::kShared;
  // Component step (Eq. 5), implementation details; the measurements behind each default are in
  // bench/RESULTS.md ("SVSL layer: design measurements moved out of the headers").
  // component_fit_in_box: fit the surrogate without the buffer rows whose context lies outside the task's box
  // (they carry the task's out-of-box punishment, a step in c the quadratic cannot represent and that distorts
  // the theta terms; the context step still sees them). Falls back to all rows when fewer than 3/4 (or fewer
  // than the quadratic's terms) are inside. Measured better than without, and than dropping them always.
  bool component_fit_in_box = true;
  // component_stale_weight: regression weight of buffer rows drawn in earlier updates (older versions of the
  // expert and of pi(c|o)); this update's fresh rows weigh 1 (1 = unweighted). 0.5 measured best of 0.1-0.7.
  double component_stale_weight = 0.5;
  // component_kl_contexts: the contexts on which the expected KL (and entropy) bound is evaluated: "buffer" =
  // the surrogate's buffer contexts; "fresh" = only this update's fresh contexts from the current pi(c|o)
  // (measured no gain).
  KlContexts component_kl_contexts = KlContexts::kBuffer;
  // Context step (Eq. 6): replace each sample's task reward R(c, theta) by R - q(c, theta) + E_theta q(c, theta),
  // q the component step's surrogate of this iteration (a control variate for the theta noise; needs the
  // component step first). Raises the context fit's R2 but measured worse, so off.
  bool context_control_variate = false;
  // Warm-start the dual solvers from the previous step's multipliers (only changes the solver's path: the steps
  // reach the same bound either way; off measured within seed noise).
  bool warm_start = true;
  // Order within an iteration: false = component step, then context step (Algorithm 1); true = the reverse
  // (the reference code's order; no measurable difference, but slower: no reuse of the expert densities).
  bool context_step_first = false;
  // The first context_warmup iterations of a new component update only its expert (fine-tuning iterations
  // update both): keeps a random new expert's context distribution from chasing its tip out of the box. With
  // the narrower initialisation below it made no difference beyond seed noise, so off by default (the prior
  // phase's value baseline already takes an escaped component's weight away; bench/RESULTS.md).
  int context_warmup = 0;
  // Initialisation of a new component (context box centre and range from the task). Not fixed by the paper
  // ("randomly add a component") nor by the preset. The expert's spread decides how much of a component's K
  // iterations goes into shrinking its search distribution, since each step may move it by KL = epsilon only;
  // the narrower start below raised the mean eval reward on both planar rewards (bench/RESULTS.md). The
  // reacher5 presets keep std 1 / 1, where the narrower start measured worse at the largest budget run.
  double init_context_mean_spread = 0.1;  // mean ~ centre + spread * range * N(0, 1) per axis
  double init_context_std = 0.25;         // Gamma = diag((std * range)^2)
  double init_expert_mean_std = 0.3;      // k ~ N(0, std^2 I), K = 0
  double init_expert_std = 0.5;           // Sigma = std^2 I
  double init_expert_std_first = 0.0;     // std of the first parameter (0 = init_expert_std)
  // Optional per-parameter initial variances, Sigma = diag(init_expert_variances) (one entry per parameter,
  // each > 0), replacing init_expert_std and init_expert_std_first; empty: not used. Written and read as a
  // comma-separated list ("0.25, 5, 0.25"). The beer-pong preset sets the reference's start.
  std::vector<double> init_expert_variances;
  // Optional deletion of a newly trained component stuck in a local optimum (Algorithm 1, line 13): delete it
  // if its mean task reward over its buffer is below the median of the other components' by more than margin.
  bool delete_stuck = false;
  double delete_margin = 5.0;
  std::string preset = "planar-reacher";

  // The paper's settings for a task (the planar reacher, Table 1; the MuJoCo reacher, App. C.4.1 Table 4).
  static SvslConfig Preset(const std::string& name);
  static std::vector<std::string> PresetNames();
  // Sets one key from text; throws std::invalid_argument naming the key and value.
  void Set(const std::string& key, const std::string& value);
  // Applies "key = value" lines (comments with '#'); errors name the source and the line. The keys of the run
  // settings (seed, threads, checkpoint_every) go to *run; without run they are an error naming the key.
  void ApplyText(const std::string& text, const std::string& source, SvslRunSettings* run = nullptr);
  std::string Serialize() const;
  static std::vector<std::string> Keys();
  std::string Get(const std::string& key) const;

  bool IsValid(std::string* why) const;
  void Validate() const;  // throws std::invalid_argument with IsValid's message

  int total_iterations() const { return components * iterations_per_component + prior_iterations; }
  // The keys whose values differ from other's, in Keys() order.
  std::vector<std::string> DifferingKeys(const SvslConfig& other) const;
};

// The settings of one training run that are not hyperparameters of the method. What a resumed run does with
// each (SvslTrainer::LoadCheckpoint restores all of them from the checkpoint):
//   seed              every random stream is derived from it (streams.h), so the checkpoint stores it and a
//                     resume that asks for another seed is refused naming the key;
//   threads           results do not depend on it (the trainer's and the rollout engine's thread pools hand
//                     out independent work only); a resume may change it (SvslTrainer::set_threads);
//   checkpoint_every  only decides when checkpoints are written; a resume may change it;
//   task              the task the run trains on (its name); the checkpoint stores it, a resume for another
//                     task is refused. Not a config key (the command line's --task).
struct SvslRunSettings {
  std::uint64_t seed = 0;
  int threads = 1;
  int checkpoint_every = 2000;  // iterations; 0 = only at exit
  std::string task;

  // seed, threads, checkpoint_every: the keys a config file or --set may carry for the run.
  static std::vector<std::string> Keys();
  static bool IsKey(const std::string& key);
  void Set(const std::string& key, const std::string& value);  // std::invalid_argument naming key and value
  std::string Get(const std::string& key) const;
  std::string Serialize() const;  // "key = value" lines of Keys()
  bool IsValid(std::string* why) const;
  void Validate() const;
};

}  // namespace moeps
