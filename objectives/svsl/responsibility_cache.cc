#include "moeps/objectives/svsl/responsibility_cache.h"

#include <cmath>
#include <limits>
#include <string>

#include "moeps/common/check.h"
#include "moeps/models/kernels.h"
#include "moeps/models/linalg.h"

namespace moeps {

namespace {

// The row shift: a multiple of 64 at or above the row's maximum, so exp(x - shift) lies in (e^-64, 1] for the
// largest entry (no overflow, no loss of precision) and stays valid while the maximum moves within its band.
double RowShift(double max) { return std::isfinite(max) ? 64.0 * std::ceil(max / 64.0) : max; }

// Below this a weighted sum of shifted exponentials may have lost digits to underflow: compute the row directly.
constexpr double kSmallestSum = 1e-290;

}  // namespace

void ShiftedExpRows::Refresh(const std::vector<char>& dirty_rows, const std::vector<char>& dirty_cols) {
  const Eigen::Index n = x.rows(), k = x.cols();
  MOEPS_REQUIRE(static_cast<Eigen::Index>(dirty_rows.size()) == n, "dirty_rows.size()", dirty_rows.size(),
                "must equal the rows of x, " + std::to_string(n));
  MOEPS_REQUIRE(static_cast<Eigen::Index>(dirty_cols.size()) == k, "dirty_cols.size()", dirty_cols.size(),
                "must equal the columns of x, " + std::to_string(k));
  std::vector<char> cols = dirty_cols;
  bool all_rows = false;
  if (e_.rows() != n || e_.cols() > k) {
    e_.resize(n, k);
    shift_.resize(n);
    all_rows = true;
  } else if (e_.cols() < k) {
    const Eigen::Index old = e_.cols();
    e_.conservativeResize(n, k);
    for (Eigen::Index j = old; j < k; ++j) cols[j] = 1;
  }
  Eigen::VectorXd s(n);
  // The row maxima in column sweeps (x is column-major; a strided row walk per row cost more than the sweep).
  const Eigen::VectorXd row_max = k > 0 ? Eigen::VectorXd(x.rowwise().maxCoeff()) : Eigen::VectorXd::Zero(n);
  for (Eigen::Index i = 0; i < n; ++i) s(i) = RowShift(row_max(i));
  // Rows recomputed whole: changed samples and changed shifts; the other rows only in the changed columns.
  std::vector<Eigen::Index> full;
  for (Eigen::Index i = 0; i < n; ++i)
    if (all_rows || dirty_rows[i] || !(s(i) == shift_(i))) full.push_back(i);
  Eigen::VectorXd t(n);
  for (Eigen::Index j = 0; j < k; ++j) {
    if (all_rows || cols[j]) {
      t = x.col(j) - s;
      kernels::Exp(n, t.data(), e_.col(j).data());
      exps_ += n;
    } else if (!full.empty()) {
      const Eigen::Index nf = static_cast<Eigen::Index>(full.size());
      for (Eigen::Index r = 0; r < nf; ++r) t(r) = x(full[r], j) - s(full[r]);
      kernels::Exp(nf, t.data(), t.data());
      for (Eigen::Index r = 0; r < nf; ++r) e_(full[r], j) = t(r);
      exps_ += nf;
    }
  }
  shift_ = s;
}

Eigen::VectorXd ShiftedExpRows::LogSumExp(const Eigen::VectorXd& log_w, const Eigen::VectorXd& w) const {
  const Eigen::Index n = x.rows(), k = x.cols();
  MOEPS_REQUIRE(e_.rows() == n && e_.cols() == k, "ShiftedExpRows", ShapeString(e_.rows(), e_.cols()),
                "Refresh() after setting x (" + ShapeString(n, k) + ")");
  MOEPS_REQUIRE(log_w.size() == k && w.size() == k, "weights.size()", log_w.size(),
                "must equal the columns of x, " + std::to_string(k));
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(n);
  for (Eigen::Index j = 0; j < k; ++j)
    if (w(j) != 0.0) sum += e_.col(j) * w(j);  // e <= 1, so a zero weight adds exactly 0
  Eigen::VectorXd out = shift_.array() + sum.array().log();
  for (Eigen::Index i = 0; i < n; ++i) {
    if (std::isfinite(shift_(i)) && sum(i) >= kSmallestSum && std::isfinite(sum(i))) continue;
    double mx = -std::numeric_limits<double>::infinity();
    for (Eigen::Index j = 0; j < k; ++j) mx = std::max(mx, x(i, j) + log_w(j));
    if (!std::isfinite(mx)) {
      out(i) = mx;
      continue;
    }
    double acc = 0.0;
    for (Eigen::Index j = 0; j < k; ++j) acc += kernels::Exp(x(i, j) + log_w(j) - mx);
    out(i) = mx + std::log(acc);
  }
  return out;
}

void ResponsibilityCache::Update(const Mixture& model, const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                                 const Eigen::Ref<const Eigen::MatrixXd>& theta,
                                 const std::vector<std::uint64_t>& stamps, bool gating) {
  RequireRows("contexts", contexts, -1, model.context_dim());
  RequireRows("theta", theta, contexts.rows(), model.parameter_dim());
  const int n = static_cast<int>(contexts.rows()), k = model.size();
  MOEPS_REQUIRE(static_cast<int>(stamps.size()) >= n, "stamps.size()", stamps.size(),
                "must be at least the number of rows, " + std::to_string(n));
  // Which stored columns still hold the model's components: a revision identifies one expert (context).
  auto find = [](const std::vector<std::uint64_t>& revs, int hint, std::uint64_t rev) {
    if (hint < static_cast<int>(revs.size()) && revs[hint] == rev) return hint;
    for (int j = 0; j < static_cast<int>(revs.size()); ++j)
      if (revs[j] == rev) return j;
    return -1;
  };
  std::vector<int> old_e(k), old_c(k);
  bool prefix = n == n_ && k >= k_;  // every kept column at its old index: storage can be extended in place
  for (int j = 0; j < k; ++j) {
    old_e[j] = find(expert_revision_, j, model.expert_revision(j));
    old_c[j] = find(context_revision_, j, model.context_revision(j));
    if ((old_e[j] >= 0 && old_e[j] != j) || (old_c[j] >= 0 && old_c[j] != j)) prefix = false;
  }
  if (prefix) {
    log_expert_.conservativeResize(n, k);
    context_.x.conservativeResize(n, k);
  } else {
    // Rows or columns moved (a component removed, the buffer resized): keep what can be kept, recompute the
    // rest; the shifted exponentials are rebuilt whole.
    Eigen::MatrixXd le(n, k), lc(n, k);
    const int keep = std::min(n, n_);
    for (int j = 0; j < k; ++j) {
      if (old_e[j] >= 0 && keep > 0) le.col(j).head(keep) = log_expert_.col(old_e[j]).head(keep);
      if (old_c[j] >= 0 && keep > 0) lc.col(j).head(keep) = context_.x.col(old_c[j]).head(keep);
    }
    log_expert_ = std::move(le);
    joint_ = ShiftedExpRows();
    context_ = ShiftedExpRows();
    context_.x = std::move(lc);
    pending_rows_.clear();
    pending_cols_.clear();
  }
  std::vector<char> dirty_rows(n), dirty_e(k), dirty_c(k), dirty_joint(k);
  std::vector<int> rows;  // the changed rows
  for (int i = 0; i < n; ++i) {
    dirty_rows[i] = i >= n_ || i >= static_cast<int>(row_stamp_.size()) || stamps[i] == 0 || row_stamp_[i] != stamps[i];
    if (dirty_rows[i]) rows.push_back(i);
  }
  for (int j = 0; j < k; ++j) {
    dirty_e[j] = old_e[j] < 0;
    dirty_c[j] = old_c[j] < 0;
    dirty_joint[j] = dirty_e[j] || dirty_c[j];
  }
  // Densities: changed columns for every row, the other columns for the changed rows only (gathered).
  const int nr = static_cast<int>(rows.size());
  Eigen::MatrixXd rc(nr, model.context_dim()), rt(nr, model.parameter_dim());
  for (int r = 0; r < nr; ++r) {
    rc.row(r) = contexts.row(rows[r]);
    rt.row(r) = theta.row(rows[r]);
  }
  Eigen::VectorXd t(nr);
  for (int j = 0; j < k; ++j) {
    if (dirty_e[j]) {
      model.LogExpertDensity(j, contexts, theta, log_expert_.col(j));
      densities_computed_ += n;
    } else if (nr > 0) {
      model.LogExpertDensity(j, rc, rt, t);
      for (int r = 0; r < nr; ++r) log_expert_(rows[r], j) = t(r);
      densities_computed_ += nr;
    }
    if (dirty_c[j]) {
      model.LogContextDensity(j, contexts, context_.x.col(j));
    } else if (nr > 0) {
      model.LogContextDensity(j, rc, t);
      for (int r = 0; r < nr; ++r) context_.x(rows[r], j) = t(r);
    }
  }
  densities_requested_ += static_cast<long>(n) * k;
  joint_.x = log_expert_ + context_.x;
  joint_.Refresh(dirty_rows, dirty_joint);
  // The context exponentials: the changes since their last refresh (rows and columns only accumulate while
  // the storage keeps its shape; a reshaped context_ was reset above and is rebuilt whole).
  pending_rows_.resize(n, 0);
  pending_cols_.resize(k, 0);
  for (int i = 0; i < n; ++i) pending_rows_[i] |= dirty_rows[i];
  for (int j = 0; j < k; ++j) pending_cols_[j] |= dirty_c[j];
  log_prior_ = k > 0 ? model.prior().log_probabilities() : Eigen::VectorXd();
  const Eigen::VectorXd w = k > 0 ? model.prior().probabilities() : Eigen::VectorXd();
  lse_joint_ = joint_.LogSumExp(log_prior_, w);
  gating_ = gating;
  if (gating) {
    context_.Refresh(pending_rows_, pending_cols_);
    pending_rows_.assign(n, 0);
    pending_cols_.assign(k, 0);
    lse_context_ = context_.LogSumExp(log_prior_, w);
  }
  n_ = n;
  k_ = k;
  row_stamp_.assign(stamps.begin(), stamps.begin() + n);
  expert_revision_.resize(k);
  context_revision_.resize(k);
  for (int j = 0; j < k; ++j) {
    expert_revision_[j] = model.expert_revision(j);
    context_revision_[j] = model.context_revision(j);
  }
}

void ResponsibilityCache::RequireUpdated(int o) const {
  MOEPS_REQUIRE(o >= 0 && o < k_, "component", o, "must be in [0, " + std::to_string(k_) + ") (Update() first)");
}

Eigen::VectorXd ResponsibilityCache::LogResponsibility(int o) const {
  RequireUpdated(o);
  return (joint_.x.col(o).array() + log_prior_(o) - lse_joint_.array()).matrix();
}

Eigen::VectorXd ResponsibilityCache::LogGating(int o) const {
  RequireUpdated(o);
  MOEPS_REQUIRE(gating_, "ResponsibilityCache::LogGating", o, "the last Update() had gating = false");
  return (context_.x.col(o).array() + log_prior_(o) - lse_context_.array()).matrix();
}

}  // namespace moeps
