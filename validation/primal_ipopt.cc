// The primal MORE / contextual-MORE solves of primal.h with Ipopt.
//
// Variables (column-major K, then k, then the lower triangle of L column by column, its diagonal entries as
// l_i = log L_ii). With the context moments cbar = E[c], S = E[c c^T] and m(c) = K c + k:
//   E[r]  = -1/2 tr(A L L^T) - 1/2 E[m^T A m] + E[m^T (B c + a)] + E[f(c)]
//   H     = 1/2 d log(2 pi e) + sum_i l_i
//   E KL  = 1/2 [tr(Lambda_old L L^T) + E[dm^T Lambda_old dm] - d + log|Sigma_old| - 2 sum_i l_i],  dm = m - m_old
// with E[m^T X m] = tr(K^T X K S) + 2 k^T X K cbar + k^T X k. Ipopt minimises -(E[r] + tau H) subject to
// g_0 = E KL <= epsilon and (optionally) g_1 = H >= H_min.
#include "IpSolveStatistics.hpp"
#include "IpTNLP.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "moeps/objectives/more_step.h"
#include "moeps/common/check.h"
#include "moeps/solvers/ipopt_util.h"
#include "moeps/validation/primal.h"

namespace moeps::validation {
namespace {

using internal::IpoptStatusName;
using Ipopt::Index;
using Ipopt::Number;

// Ipopt's default nlp_lower_bound_inf / nlp_upper_bound_inf are -/+1e19: anything beyond is "no bound".
constexpr double kNoBound = 2e19;
const double kLog2PiE = std::log(2.0 * std::acos(-1.0)) + 1.0;

// The step's data, in the caller's coordinates (no whitening: the primal is meant to be independent).
struct PrimalData {
  int d = 0, m = 0;
  Eigen::MatrixXd A, B;  // A symmetrised
  Eigen::VectorXd a;
  double mean_f = 0.0;   // E_c[f(c)]
  Eigen::VectorXd cbar;  // E[c]
  Eigen::MatrixXd S;     // E[c c^T]
  Eigen::MatrixXd K0, L0, Lambda0;
  Eigen::VectorXd k0;
  double logdet0 = 0.0;
  double epsilon = 0.0, tau = 0.0;
  bool with_entropy = false;
  double entropy_min = -std::numeric_limits<double>::infinity();

  int NumK() const { return d * m; }
  int NumL() const { return d * (d + 1) / 2; }
  int NumVariables() const { return NumK() + d + NumL(); }
};

// Values of everything at one point, with the gradients of E[r] + tau H and of E KL.
struct PrimalValues {
  double expected_reward = 0, entropy = 0, kl = 0;
  Eigen::VectorXd objective_gradient, kl_gradient;  // d(E[r] + tau H)/dx, d(E KL)/dx
};

void Unpack(const PrimalData& p, const double* x, Eigen::MatrixXd* K, Eigen::VectorXd* k, Eigen::MatrixXd* L) {
  *K = Eigen::Map<const Eigen::MatrixXd>(x, p.d, p.m);
  *k = Eigen::Map<const Eigen::VectorXd>(x + p.NumK(), p.d);
  L->setZero(p.d, p.d);
  int idx = p.NumK() + p.d;
  for (int j = 0; j < p.d; ++j)
    for (int i = j; i < p.d; ++i) (*L)(i, j) = i == j ? std::exp(x[idx++]) : x[idx++];
}

void Pack(const PrimalData& p, const Eigen::MatrixXd& K, const Eigen::VectorXd& k, const Eigen::MatrixXd& L,
          double* x) {
  Eigen::Map<Eigen::MatrixXd>(x, p.d, p.m) = K;
  Eigen::Map<Eigen::VectorXd>(x + p.NumK(), p.d) = k;
  int idx = p.NumK() + p.d;
  for (int j = 0; j < p.d; ++j)
    for (int i = j; i < p.d; ++i) x[idx++] = i == j ? std::log(L(i, j)) : L(i, j);
}

// Writes d/dK, d/dk, d/dL (lower triangle; the diagonal by the chain rule for l_i = log L_ii, plus diag_extra
// for the terms that are linear in l_i) into the variable layout.
void PackGradient(const PrimalData& p, const Eigen::MatrixXd& gK, const Eigen::VectorXd& gk, const Eigen::MatrixXd& gL,
                  const Eigen::MatrixXd& L, double diag_extra, Eigen::VectorXd* g) {
  g->resize(p.NumVariables());
  Eigen::Map<Eigen::MatrixXd>(g->data(), p.d, p.m) = gK;
  g->segment(p.NumK(), p.d) = gk;
  int idx = p.NumK() + p.d;
  for (int j = 0; j < p.d; ++j)
    for (int i = j; i < p.d; ++i) (*g)(idx++) = i == j ? gL(i, i) * L(i, i) + diag_extra : gL(i, j);
}

PrimalValues Compute(const PrimalData& p, const double* x) {
  Eigen::MatrixXd K, L;
  Eigen::VectorXd k;
  Unpack(p, x, &K, &k, &L);
  PrimalValues v;
  const double sum_log_diag = L.diagonal().array().log().sum();

  // Expected reward and its gradient.
  const Eigen::MatrixXd AL = p.A * L;
  const Eigen::MatrixXd AK = p.A * K;
  const Eigen::VectorXd Ak = p.A * k;
  double mAm = k.dot(Ak), mr = k.dot(p.a);
  if (p.m > 0) {
    mAm += (K.transpose() * AK * p.S).trace() + 2.0 * k.dot(AK * p.cbar);
    mr += (K.transpose() * p.B * p.S).trace() + k.dot(p.B * p.cbar) + p.a.dot(K * p.cbar);
  }
  v.expected_reward = -0.5 * AL.cwiseProduct(L).sum() - 0.5 * mAm + mr + p.mean_f;
  v.entropy = 0.5 * p.d * kLog2PiE + sum_log_diag;
  Eigen::MatrixXd gK = Eigen::MatrixXd::Zero(p.d, p.m);
  Eigen::VectorXd gk = -Ak + p.a;
  if (p.m > 0) {
    gK = -AK * p.S - Ak * p.cbar.transpose() + p.B * p.S + p.a * p.cbar.transpose();
    gk += -AK * p.cbar + p.B * p.cbar;
  }
  PackGradient(p, gK, gk, -AL, L, p.tau, &v.objective_gradient);

  // Expected KL and its gradient.
  const Eigen::MatrixXd dK = K - p.K0;
  const Eigen::VectorXd dk = k - p.k0;
  const Eigen::MatrixXd LamL = p.Lambda0 * L;
  const Eigen::MatrixXd LamdK = p.Lambda0 * dK;
  const Eigen::VectorXd Lamdk = p.Lambda0 * dk;
  double quad = dk.dot(Lamdk);
  Eigen::MatrixXd kK = Eigen::MatrixXd::Zero(p.d, p.m);
  Eigen::VectorXd kk = Lamdk;
  if (p.m > 0) {
    quad += (dK.transpose() * LamdK * p.S).trace() + 2.0 * dk.dot(LamdK * p.cbar);
    kK = LamdK * p.S + Lamdk * p.cbar.transpose();
    kk += LamdK * p.cbar;
  }
  v.kl = 0.5 * (LamL.cwiseProduct(L).sum() + quad - p.d + p.logdet0 - 2.0 * sum_log_diag);
  PackGradient(p, kK, kk, LamL, L, -1.0, &v.kl_gradient);
  return v;
}

class PrimalTnlp final : public Ipopt::TNLP {
 public:
  explicit PrimalTnlp(const PrimalData& p) : p_(p), n_(p.NumVariables()), start_(n_) {
    Pack(p_, p_.K0, p_.k0, p_.L0, start_.data());
  }

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag, IndexStyleEnum& index_style) override {
    n = n_;
    m = p_.with_entropy ? 2 : 1;
    nnz_jac_g = n_ + (p_.with_entropy ? p_.d : 0);  // KL: dense; H: the log-diagonal entries only
    nnz_h_lag = 0;                                  // limited-memory Hessian
    index_style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Index n, Number* x_l, Number* x_u, Index m, Number* g_l, Number* g_u) override {
    for (Index i = 0; i < n; ++i) {
      x_l[i] = -kNoBound;
      x_u[i] = kNoBound;
    }
    g_l[0] = -kNoBound;
    g_u[0] = p_.epsilon;
    if (p_.with_entropy) {
      g_l[1] = p_.entropy_min;
      g_u[1] = kNoBound;
    }
    return true;
  }

  bool get_starting_point(Index n, bool init_x, Number* x, bool init_z, Number* z_L, Number* z_U, Index m,
                          bool init_lambda, Number* lambda) override {
    if (init_z || init_lambda) return false;
    if (init_x) std::copy(start_.begin(), start_.end(), x);
    return true;
  }

  bool eval_f(Index n, const Number* x, bool new_x, Number& obj_value) override {
    if (!At(x)) return false;
    obj_value = -(values_.expected_reward + p_.tau * values_.entropy);
    return std::isfinite(obj_value);
  }

  bool eval_grad_f(Index n, const Number* x, bool new_x, Number* grad_f) override {
    if (!At(x)) return false;
    for (Index i = 0; i < n; ++i) grad_f[i] = -values_.objective_gradient(i);
    return true;
  }

  bool eval_g(Index n, const Number* x, bool new_x, Index m, Number* g) override {
    if (!At(x)) return false;
    g[0] = values_.kl;
    if (p_.with_entropy) g[1] = values_.entropy;
    return std::isfinite(values_.kl);
  }

  bool eval_jac_g(Index n, const Number* x, bool new_x, Index m, Index nele_jac, Index* iRow, Index* jCol,
                  Number* values) override {
    if (values == nullptr) {  // the structure
      Index e = 0;
      for (Index i = 0; i < n_; ++i, ++e) {
        iRow[e] = 0;
        jCol[e] = i;
      }
      if (p_.with_entropy)
        for (int i : LogDiagonalIndices()) {
          iRow[e] = 1;
          jCol[e] = i;
          ++e;
        }
      return true;
    }
    if (!At(x)) return false;
    Index e = 0;
    for (Index i = 0; i < n_; ++i) values[e++] = values_.kl_gradient(i);
    if (p_.with_entropy)
      for (size_t i = 0; i < LogDiagonalIndices().size(); ++i) values[e++] = 1.0;  // dH/dl_i
    return true;
  }

  void finalize_solution(Ipopt::SolverReturn status, Index n, const Number* x, const Number* z_L, const Number* z_U,
                         Index m, const Number* g, const Number* lambda, Number obj_value,
                         const Ipopt::IpoptData* ip_data, Ipopt::IpoptCalculatedQuantities* ip_cq) override {
    if (x) solution_.assign(x, x + n);
    // Ipopt's Lagrangian is f + lambda^T g with f = -(E r + tau H): an active upper bound (KL <= eps) has
    // lambda >= 0 = eta, an active lower bound (H >= H_min) lambda <= 0 = -omega.
    if (lambda) {
      kl_multiplier_ = lambda[0];
      entropy_multiplier_ = p_.with_entropy ? -lambda[1] : 0.0;
    }
  }

  const std::vector<double>& solution() const { return solution_; }
  double kl_multiplier() const { return kl_multiplier_; }
  double entropy_multiplier() const { return entropy_multiplier_; }
  const std::exception_ptr& error() const { return error_; }

 private:
  std::vector<int> LogDiagonalIndices() const {
    std::vector<int> out;
    int idx = p_.NumK() + p_.d;
    for (int j = 0; j < p_.d; ++j) {
      out.push_back(idx);
      idx += p_.d - j;
    }
    return out;
  }

  // Evaluates at x unless x is the cached point. Nothing thrown may cross Ipopt: it is stored and the
  // evaluation fails (rethrown after the solve).
  bool At(const Number* x) {
    if (error_) return false;
    if (have_ && std::equal(x, x + n_, x_.begin())) return ok_;
    x_.assign(x, x + n_);
    have_ = true;
    ok_ = false;
    try {
      values_ = Compute(p_, x);
      ok_ = std::isfinite(values_.expected_reward) && std::isfinite(values_.kl) && std::isfinite(values_.entropy) &&
            values_.objective_gradient.allFinite() && values_.kl_gradient.allFinite();
    } catch (...) {
      error_ = std::current_exception();
    }
    return ok_;
  }

  const PrimalData& p_;
  const int n_;
  std::vector<double> start_;
  bool have_ = false, ok_ = false;
  std::vector<double> x_;
  PrimalValues values_;
  std::exception_ptr error_;
  std::vector<double> solution_;
  double kl_multiplier_ = 0.0, entropy_multiplier_ = 0.0;
};

void RequireValid(const StepOptions& o, const PrimalOptions& primal) {
  std::string why;
  if (!o.IsValid(&why)) throw std::invalid_argument(why);
  MOEPS_REQUIRE(primal.tolerance > 0 && std::isfinite(primal.tolerance), "primal.tolerance", primal.tolerance,
                "must be positive and finite");
  MOEPS_REQUIRE(primal.max_iterations >= 1, "primal.max_iterations", primal.max_iterations, "must be >= 1");
  MOEPS_REQUIRE(primal.lbfgs_memory >= 1, "primal.lbfgs_memory", primal.lbfgs_memory, "must be >= 1");
}

template <typename Matrix>
void RequireSize(const std::string& field, const Matrix& x, Eigen::Index rows, Eigen::Index cols) {
  if (x.rows() != rows || x.cols() != cols)
    ThrowInvalid(field + " size", std::to_string(x.rows()) + "x" + std::to_string(x.cols()),
                 "must be " + std::to_string(rows) + "x" + std::to_string(cols));
  if (!x.allFinite()) ThrowInvalid(field, "(matrix)", "must be finite");
}

PrimalData MakeData(const LinearGaussian& old, const ContextualQuadraticModel& s,
                    const Eigen::Ref<const Eigen::MatrixXd>& contexts, const StepOptions& o) {
  PrimalData p;
  p.d = old.dim();
  p.m = old.context_dim();
  RequireSize("surrogate.A", s.A, p.d, p.d);
  RequireSize("surrogate.B", s.B, p.d, p.m);
  RequireSize("surrogate.a", s.a, p.d, 1);
  RequireSize("surrogate.F", s.F, p.m, p.m);
  RequireSize("surrogate.f", s.f, p.m, 1);
  MOEPS_REQUIRE(std::isfinite(s.f0), "surrogate.f0", s.f0, "must be finite");
  MOEPS_REQUIRE(contexts.rows() >= 1, "contexts.rows()", contexts.rows(), "must be >= 1");
  RequireSize("contexts", contexts, contexts.rows(), p.m);
  const double n = static_cast<double>(contexts.rows());
  p.A = 0.5 * (s.A + s.A.transpose());
  p.B = s.B;
  p.a = s.a;
  p.cbar = contexts.colwise().sum().transpose() / n;
  p.S = contexts.transpose() * contexts / n;
  p.mean_f = s.f0;
  if (p.m > 0) p.mean_f += -0.5 * (0.5 * (s.F + s.F.transpose())).cwiseProduct(p.S).sum() + s.f.dot(p.cbar);
  p.K0 = old.gain();
  p.k0 = old.offset();
  p.L0 = old.cholesky();
  p.Lambda0 = old.precision();
  p.Lambda0 = 0.5 * (p.Lambda0 + p.Lambda0.transpose());
  p.logdet0 = old.log_det_covariance();
  p.epsilon = o.epsilon;
  p.tau = o.entropy_bonus;
  p.with_entropy = o.entropy_bound.enabled;
  p.entropy_min = EntropyMinimum(o.entropy_bound, old.Entropy());
  return p;
}

PrimalResult<LinearGaussian> Solve(const PrimalData& p, const PrimalOptions& po) {
  const auto t0 = std::chrono::steady_clock::now();
  // Quiet, limited-memory, and no bound relaxation: Ipopt relaxes every bound by 1e-8 relative by default,
  // so the KL bound would be met only to 1e-8, which moves the optimal value by ~ eta * 1e-8; the comparison
  // needs the exact constraint.
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = internal::MakeQuietIpoptApplication(po.lbfgs_memory);
  Ipopt::OptionsList& o = *app->Options();
  bool ok = true;
  ok &= o.SetNumericValue("tol", po.tolerance);
  ok &= o.SetNumericValue("dual_inf_tol", po.tolerance);
  ok &= o.SetNumericValue("constr_viol_tol", po.tolerance);
  ok &= o.SetNumericValue("compl_inf_tol", po.tolerance);
  // No early "acceptable" stop: with the quasi-Newton Hessian the last digits come slowly, and the checks
  // want them (acceptable_iter = 0 switches that heuristic off).
  ok &= o.SetIntegerValue("acceptable_iter", 0);
  // The low-rank quasi-Newton term in one extended augmented system, factorised once per iteration, instead
  // of Sherman-Morrison with 2 x memory back-solves: ~5x faster here with MUMPS.
  ok &= o.SetStringValue("limited_memory_aug_solver", "extended");
  ok &= o.SetIntegerValue("max_iter", po.max_iterations);
  MOEPS_CHECK(ok, "Ipopt refused a built-in option of the primal solve");
  const Ipopt::ApplicationReturnStatus init = app->Initialize("");  // never read a stray ipopt.opt
  MOEPS_CHECK(init == Ipopt::Solve_Succeeded, "Ipopt failed to initialise: " + IpoptStatusName(init));

  Ipopt::SmartPtr<PrimalTnlp> tnlp = new PrimalTnlp(p);
  const Ipopt::ApplicationReturnStatus status = app->OptimizeTNLP(GetRawPtr(tnlp));
  if (tnlp->error()) std::rethrow_exception(tnlp->error());

  PrimalResult<LinearGaussian> r;
  r.status = static_cast<int>(status);
  r.status_name = IpoptStatusName(status);
  r.succeeded = status == Ipopt::Solve_Succeeded || status == Ipopt::Solved_To_Acceptable_Level;
  Ipopt::SmartPtr<Ipopt::SolveStatistics> stats = app->Statistics();
  r.iterations = Ipopt::IsValid(stats) ? stats->IterationCount() : 0;
  r.entropy_min = p.entropy_min;
  r.kl_multiplier = tnlp->kl_multiplier();
  r.entropy_multiplier = tnlp->entropy_multiplier();
  std::vector<double> x = tnlp->solution();
  if (static_cast<int>(x.size()) != p.NumVariables()) {  // no point came back: report the start
    x.resize(p.NumVariables());
    Pack(p, p.K0, p.k0, p.L0, x.data());
    r.succeeded = false;
  }
  const PrimalValues v = Compute(p, x.data());
  r.expected_reward = v.expected_reward;
  r.entropy = v.entropy;
  r.kl = v.kl;
  r.objective = v.expected_reward + p.tau * v.entropy;
  Eigen::MatrixXd K, L;
  Eigen::VectorXd k;
  Unpack(p, x.data(), &K, &k, &L);
  r.distribution = LinearGaussian::FromCholesky(K, k, L);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace

bool PrimalAvailable() { return true; }

MorePrimalResult SolveMorePrimal(const Gaussian& old, const QuadraticModel& surrogate, const StepOptions& options,
                                 const PrimalOptions& primal) {
  RequireValid(options, primal);
  MOEPS_REQUIRE(old.dim() >= 1, "old.dim()", old.dim(), "must be >= 1");
  ContextualQuadraticModel s;
  s.A = surrogate.A;
  s.B = Eigen::MatrixXd(surrogate.A.rows(), 0);
  s.a = surrogate.a;
  s.F = Eigen::MatrixXd(0, 0);
  s.f = Eigen::VectorXd(0);
  s.f0 = surrogate.a0;
  const LinearGaussian lg = LinearGaussian::FromCholesky(Eigen::MatrixXd(old.dim(), 0), old.mean(), old.cholesky());
  const PrimalResult<LinearGaussian> c = Solve(MakeData(lg, s, Eigen::MatrixXd(1, 0), options), primal);
  MorePrimalResult r;
  r.distribution = Gaussian::FromCholesky(c.distribution.offset(), c.distribution.cholesky());
  r.objective = c.objective;
  r.expected_reward = c.expected_reward;
  r.entropy = c.entropy;
  r.kl = c.kl;
  r.entropy_min = c.entropy_min;
  r.kl_multiplier = c.kl_multiplier;
  r.entropy_multiplier = c.entropy_multiplier;
  r.status = c.status;
  r.status_name = c.status_name;
  r.succeeded = c.succeeded;
  r.iterations = c.iterations;
  r.seconds = c.seconds;
  return r;
}

ContextualMorePrimalResult SolveContextualMorePrimal(const LinearGaussian& old,
                                                     const ContextualQuadraticModel& surrogate,
                                                     const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                                                     const StepOptions& options, const PrimalOptions& primal) {
  RequireValid(options, primal);
  MOEPS_REQUIRE(old.dim() >= 1, "old.dim()", old.dim(), "must be >= 1");
  return Solve(MakeData(old, surrogate, contexts, options), primal);
}

}  // namespace moeps::validation
