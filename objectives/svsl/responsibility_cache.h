// The responsibilities pi(o|c,theta) and the gating pi(o|c) of a fixed set of samples (the rows of a replay
// buffer) under a mixture that changes a little between calls, recomputed only where something changed.
//
// SVSL's steps need, for every row n and the component o being updated, log pi(o|c_n,theta_n) =
// A(n,o) + log pi(o) - LSE_k [A(n,k) + log pi(k)] with A(n,k) = log pi(theta_n|c_n,k) + log pi(c_n|k), and
// log pi(o|c_n) = C(n,o) + log pi(o) - LSE_k [C(n,k) + log pi(k)] with C(n,k) = log pi(c_n|k) (docs/formulas.md
// Sec. 1, "Responsibilities, computed"). Between two steps of one component, most rows are the same samples and most components
// are unchanged; a cache keeps A and C, and the exponentials of both, and recomputes only the rows whose sample
// changed (ReplayBuffer::stamps) and the columns whose expert or context changed (Mixture::expert_revision /
// context_revision).
//
// The log-sum-exps never need an exp per entry and call: row n keeps E(n,k) = exp(A(n,k) - s_n) with the
// shift s_n = 64 * ceil(max_k A(n,k) / 64), so LSE = s_n + log sum_k E(n,k) pi(k) costs K multiplies. s_n is
// a function of the row's current values only (not of the history of calls), and every stored value is
// computed by the per-element kernels of Mixture::LogExpertDensity / LogContextDensity, so a cache that has
// seen any sequence of changes gives the same doubles as a new one: results do not depend on what was cached
// (a resumed run equals an uninterrupted one). A row whose weighted sum would lose precision (below 1e-290,
// e.g. every component with a large A(n,k) has pi(k) = 0) or whose maximum is not finite is computed directly.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "moeps/models/mixture.h"

namespace moeps {

// Row-wise LSE_k [x(n,k) + log w_k] of an N x K matrix x for many weight vectors w (see above).
class ShiftedExpRows {
 public:
  // x, then Refresh() with the rows and columns that changed since the last Refresh (all after a resize).
  Eigen::MatrixXd x;
  // dirty_rows / dirty_cols: 1 where the row (column) of x changed; empty = all.
  void Refresh(const std::vector<char>& dirty_rows, const std::vector<char>& dirty_cols);
  // LSE_k [x(n,k) + log_w(k)] for every row; w = exp(log_w) (w may hold zeros, log_w -inf).
  Eigen::VectorXd LogSumExp(const Eigen::VectorXd& log_w, const Eigen::VectorXd& w) const;
  long exps() const { return exps_; }  // exps computed so far

 private:
  Eigen::VectorXd shift_;
  Eigen::MatrixXd e_;
  long exps_ = 0;
};

class ResponsibilityCache {
 public:
  // Brings the cache up to date with `model` and the N rows (contexts N x m, theta N x d); stamps[n] (size >= N)
  // identifies row n's sample: a row whose stamp equals the last call's holds the same sample (0: unknown,
  // always recomputed).
  // gating = false: the caller will not ask for LogGating (the component step); its exps are then deferred to
  // the next Update that wants it.
  void Update(const Mixture& model, const Eigen::Ref<const Eigen::MatrixXd>& contexts,
              const Eigen::Ref<const Eigen::MatrixXd>& theta, const std::vector<std::uint64_t>& stamps,
              bool gating = true);
  // After Update, for the rows and the model's prior of that call: log pi(o|c_n,theta_n) and log pi(o|c_n)
  // (the latter only if that Update had gating = true).
  Eigen::VectorXd LogResponsibility(int o) const;
  Eigen::VectorXd LogGating(int o) const;
  int rows() const { return n_; }
  // Work done so far: (row, component) expert densities computed, and the number a cache-less computation
  // would have computed (for the time breakdown and the benches).
  long densities_computed() const { return densities_computed_; }
  long densities_requested() const { return densities_requested_; }
  long exps() const { return joint_.exps() + context_.exps(); }

 private:
  void RequireUpdated(int o) const;
  int n_ = 0, k_ = 0;
  std::vector<std::uint64_t> row_stamp_, expert_revision_, context_revision_;
  Eigen::MatrixXd log_expert_, log_context_;  // N x K
  ShiftedExpRows joint_, context_;            // x = log_expert + log_context, x = log_context
  Eigen::VectorXd log_prior_, lse_joint_, lse_context_;
  bool gating_ = false;                            // lse_context_ belongs to the last Update
  std::vector<char> pending_rows_, pending_cols_;  // context_ changes not yet refreshed
  long densities_computed_ = 0, densities_requested_ = 0;
};

}  // namespace moeps
