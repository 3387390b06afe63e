// Di-SkilL's per-expert context-distribution update and its critic (docs/formulas.md Sec. 11), in the reference
// implementation's form.
//
// Context distribution pi(c | o) = softmax over a batch of phi_o(c) (models/deep_mixture.h). Per expert, for
// `epochs` full-batch Adam steps with gradient-norm clipping, on the expert's n buffer contexts c_i (with the
// log-softmax of the pre-update energies over those n contexts, old_i, and context advantages A_i, not
// standardised) and the iteration's large batch B of environment contexts (with log pi~(o | c_j), the gating
// of the model before this expert's update with every energy normalised over B, held fixed):
//   l_i = phi(c_i) - LSE_k phi(c_k),  r_i = exp(l_i - old_i),
//   S = mean_i min(r_i A_i, clip(r_i, 1 - clip, 1 + clip) A_i)          (PPO's clipped ratio)
//   p_j = softmax_j phi(c_j) over B,  H_B = - sum_j p_j log p_j,  G = sum_j p_j log pi~(o | c_j)
//   loss = - S - beta H_B - (beta - alpha - alpha_tilde) G.
// Gradients with respect to the energies: d(-S)/dphi_k = -(1/n) (g_k - q_k sum_i g_i) with q the buffer softmax
// and g_i = r_i A_i where the unclipped term is the one taken (or r_i lies inside the clip range), else 0;
// dH_B/dphi_j = -p_j (log p_j + H_B); dG/dphi_j = p_j (log pi~_j - G); then the energy network's backward pass
// on each batch.
//
// Critic V_o(c): an Mlp c -> 1 fitted to the task returns R_i of the expert's samples by `epochs` full-batch Adam
// steps on mean (R - V(c))^2 (no clipping).
//
// Nothing non-finite reaches a network: a step whose loss or gradient is not finite is not applied and the
// update stops, saying so.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "moeps/common/thread_pool.h"
#include "moeps/models/mlp.h"

namespace moeps {

struct ContextUpdateOptions {
  double alpha = 1e-3;       // the experts' entropy coefficient
  double beta = 0.5;         // the context entropy coefficient
  double alpha_tilde = 0.0;  // the reference's extra gating weight (0 in its settings)
  double clip = 0.2;         // PPO ratio clip
  double max_gradient_norm = 0.5;
  int epochs = 100;
  // The environment batch B goes through the network in chunks of chunk_rows rows (its terms dominate the
  // update's cost); the chunks' weight gradients are added in chunk order, so the result is the same with or
  // without a thread pool and for any number of threads.
  int chunk_rows = 1024;
  bool IsValid(std::string* why) const;
};

struct ContextBatch {
  Eigen::MatrixXd contexts;         // n x m, the expert's buffer contexts
  Eigen::VectorXd old_log_softmax;  // n, log-softmax of the pre-update energies over these n contexts
  Eigen::VectorXd advantages;       // n, A_c (not standardised)
  Eigen::MatrixXd big_contexts;     // N_B x m, the iteration's environment contexts
  Eigen::VectorXd big_log_gating;   // N_B, log pi~(o | c_j) (held fixed)
};

struct ContextUpdateSummary {
  int epochs = 0;
  bool rejected_step = false;
  std::string message;
  double loss_first = 0.0, loss_last = 0.0;
  double entropy_before = 0.0, entropy_after = 0.0;  // H_B of the energies before and after
  double clipped_fraction_last = 0.0;  // share of buffer rows whose ratio was outside the clip range (last epoch)
  double gradient_norm_last = 0.0;     // before clipping
  double seconds = 0.0;
};

class ContextUpdater {
 public:
  explicit ContextUpdater(ContextUpdateOptions options);  // std::invalid_argument naming the field
  const ContextUpdateOptions& options() const { return options_; }
  // pool (may be null): B's chunks run on its threads.
  ContextUpdateSummary Update(Mlp* energy, Adam* adam, const ContextBatch& batch, ThreadPool* pool = nullptr) const;
  // The loss at the network's parameters and its gradient (if not null). Exposed for the gradient checks.
  double Loss(Mlp* energy, const ContextBatch& batch, Eigen::VectorXd* gradient, double* clipped_fraction = nullptr,
              double* entropy = nullptr) const;

 private:
  // Per chunk of B a copy of the network (its own activations) and its gradient.
  struct Scratch {
    std::vector<Mlp> nets;
    std::vector<Eigen::VectorXd> grads;
  };
  double Loss(Mlp* energy, const ContextBatch& batch, Eigen::VectorXd* gradient, double* clipped_fraction,
              double* entropy, Scratch* scratch, ThreadPool* pool) const;
  ContextUpdateOptions options_;
};

struct CriticUpdateSummary {
  int epochs = 0;
  bool rejected_step = false;
  double loss_first = 0.0, loss_last = 0.0;  // mean squared error at the first and last epoch applied
  double seconds = 0.0;
};

// Fits critic (contexts -> 1) to returns by `epochs` full-batch Adam steps on the mean squared error.
CriticUpdateSummary UpdateCritic(Mlp* critic, Adam* adam, const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                                 const Eigen::Ref<const Eigen::VectorXd>& returns, int epochs);

}  // namespace moeps
