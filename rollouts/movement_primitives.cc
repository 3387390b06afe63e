#include "moeps/rollouts/movement_primitives.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "moeps/common/check.h"
#include "moeps/models/linalg.h"

namespace moeps {

namespace {

constexpr double kPi = 3.141592653589793238462643383279;

// Records the first failed rule in *why and returns false (for the IsValid / ParametersValid pattern).
template <typename T>
bool Fail(std::string* why, const std::string& field, const T& value, const std::string& rule) {
  if (why) *why = FieldMessage(field, value, rule);
  return false;
}

// n evenly spaced centres on [0, 1] (one centre: 0.5) and their spacing (1 for a single centre).
void EvenCentres(int n, Eigen::VectorXd* centres, double* spacing) {
  centres->resize(n);
  if (n == 1) {
    (*centres)(0) = 0.5;
    *spacing = 1.0;
    return;
  }
  for (int i = 0; i < n; ++i) (*centres)(i) = static_cast<double>(i) / (n - 1);
  *spacing = 1.0 / (n - 1);
}

// Normalised Gaussians phi_i(s) = b_i / sum_j b_j, b_i = exp(-(s - c_i)^2 / (2 sigma^2)), and dphi_i/ds =
// phi_i (a_i - sum_j phi_j a_j) with a_i = -(s - c_i) / sigma^2. The exponents are shifted by their maximum so that
// any phase (also far outside [0, 1]) is finite.
void NormalisedGaussians(double s, const Eigen::VectorXd& c, double sigma, double* phi, double* dphi) {
  const int n = static_cast<int>(c.size());
  const double inv_var = 1.0 / (sigma * sigma);
  double emax = -std::numeric_limits<double>::infinity();
  for (int i = 0; i < n; ++i) {
    const double d = s - c(i);
    const double e = -0.5 * d * d * inv_var;
    phi[i] = e;
    if (e > emax) emax = e;
  }
  double sum = 0.0;
  for (int i = 0; i < n; ++i) {
    phi[i] = std::exp(phi[i] - emax);
    sum += phi[i];
  }
  const double inv_sum = 1.0 / sum;
  double mean_a = 0.0;
  for (int i = 0; i < n; ++i) {
    phi[i] *= inv_sum;
    mean_a += phi[i] * (-(s - c(i)) * inv_var);
  }
  if (dphi)
    for (int i = 0; i < n; ++i) dphi[i] = phi[i] * (-(s - c(i)) * inv_var - mean_a);
}

// Gauss-Legendre nodes and weights mapped to [0, 1] (Newton on P_n from the Chebyshev guesses).
void GaussLegendre01(int n, Eigen::VectorXd* nodes, Eigen::VectorXd* weights) {
  nodes->resize(n);
  weights->resize(n);
  for (int i = 0; i < n; ++i) {
    double x = std::cos(kPi * (i + 0.75) / (n + 0.5));
    double dp = 1.0;
    for (int it = 0; it < 100; ++it) {
      double p0 = 1.0, p1 = x;
      for (int k = 2; k <= n; ++k) {
        const double p2 = ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      dp = n * (x * p1 - p0) / (x * x - 1.0);
      const double dx = p1 / dp;
      x -= dx;
      if (std::fabs(dx) < 1e-16) break;
    }
    // Recompute the derivative at the converged node.
    double p0 = 1.0, p1 = x;
    for (int k = 2; k <= n; ++k) {
      const double p2 = ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k;
      p0 = p1;
      p1 = p2;
    }
    dp = n * (x * p1 - p0) / (x * x - 1.0);
    (*nodes)(i) = 0.5 * (1.0 - x);                    // ascending on [0, 1]
    (*weights)(i) = 1.0 / ((1.0 - x * x) * dp * dp);  // 2 / ((1 - x^2) P'^2), halved for [0, 1]
  }
}

// The common input rules of Trajectory().
void RequireTrajectoryInput(const MovementPrimitive& mp, const Eigen::Ref<const Eigen::VectorXd>& params,
                            const Eigen::VectorXd& q0, const Eigen::VectorXd& qd0, double dt, int steps,
                            const Eigen::MatrixXd* q, const Eigen::MatrixXd* qd) {
  MOEPS_REQUIRE(params.size() == mp.num_parameters(), "params.size()", params.size(),
                "must equal num_parameters() = " + std::to_string(mp.num_parameters()));
  MOEPS_REQUIRE(q0.size() == mp.num_joints(), "q0.size()", q0.size(),
                "must equal num_joints() = " + std::to_string(mp.num_joints()));
  MOEPS_REQUIRE(qd0.size() == mp.num_joints(), "qd0.size()", qd0.size(),
                "must equal num_joints() = " + std::to_string(mp.num_joints()));
  MOEPS_REQUIRE(std::isfinite(dt) && dt > 0.0, "dt", dt, "must be finite and > 0");
  MOEPS_REQUIRE(steps >= 0, "steps", steps, "must be >= 0");
  MOEPS_REQUIRE(q != nullptr && qd != nullptr, "q, qd", "null", "outputs must not be null");
  for (Eigen::Index i = 0; i < params.size(); ++i)
    MOEPS_REQUIRE(std::isfinite(params(i)), "params(" + std::to_string(i) + ")", params(i), "must be finite");
  MOEPS_REQUIRE(q0.allFinite(), "q0", "non-finite", "must be finite");
  MOEPS_REQUIRE(qd0.allFinite(), "qd0", "non-finite", "must be finite");
  const double T = mp.Duration(params), delay = mp.Delay(params);
  MOEPS_REQUIRE(T > 0.0, "duration", T, "must be > 0");
  MOEPS_REQUIRE(delay >= 0.0, "delay", delay, "must be >= 0");
}

// The shared timing rules of both option structs.
template <typename O>
bool TimingValid(const O& o, std::string* why) {
  if (!(std::isfinite(o.duration) && o.duration > 0.0)) return Fail(why, "duration", o.duration, "must be > 0");
  if (!(std::isfinite(o.delay) && o.delay >= 0.0)) return Fail(why, "delay", o.delay, "must be >= 0");
  if (o.learn_duration) {
    if (!(std::isfinite(o.min_duration) && o.min_duration > 0.0))
      return Fail(why, "min_duration", o.min_duration, "must be > 0");
    if (!(std::isfinite(o.max_duration) && o.max_duration >= o.min_duration))
      return Fail(why, "max_duration", o.max_duration, "must be finite and >= min_duration");
  }
  if (o.learn_delay) {
    if (!(std::isfinite(o.min_delay) && o.min_delay >= 0.0)) return Fail(why, "min_delay", o.min_delay, "must be >= 0");
    if (!(std::isfinite(o.max_delay) && o.max_delay >= o.min_delay))
      return Fail(why, "max_delay", o.max_delay, "must be finite and >= min_delay");
  }
  return true;
}

template <typename O>
bool BasisOptionsValid(const O& o, std::string* why) {
  if (o.num_joints < 1) return Fail(why, "num_joints", o.num_joints, "must be >= 1");
  if (o.basis_per_joint < 1) return Fail(why, "basis_per_joint", o.basis_per_joint, "must be >= 1");
  if (!(std::isfinite(o.width) && o.width > 0.0)) return Fail(why, "width", o.width, "must be finite and > 0");
  if (!(std::isfinite(o.weight_scale) && o.weight_scale > 0.0))
    return Fail(why, "weight_scale", o.weight_scale, "must be finite and > 0");
  return true;
}

// Shared ParametersValid for both primitives.
template <typename O>
bool ParamsValid(const MovementPrimitive& mp, const O& o, int duration_index, int delay_index,
                 const Eigen::Ref<const Eigen::VectorXd>& params, std::string* why) {
  if (params.size() != mp.num_parameters())
    return Fail(why, "params.size()", params.size(),
                "must equal num_parameters() = " + std::to_string(mp.num_parameters()));
  for (Eigen::Index i = 0; i < params.size(); ++i)
    if (!std::isfinite(params(i))) return Fail(why, "params(" + std::to_string(i) + ")", params(i), "must be finite");
  if (duration_index >= 0 && !DurationValid(params(duration_index), o.min_duration, o.max_duration)) {
    std::ostringstream rule;
    rule.precision(17);
    rule << "outside [" << o.min_duration << ", " << o.max_duration << "]";
    return Fail(why, "duration", params(duration_index), rule.str());
  }
  if (delay_index >= 0 && !(params(delay_index) >= o.min_delay && params(delay_index) <= o.max_delay)) {
    std::ostringstream rule;
    rule.precision(17);
    rule << "outside [" << o.min_delay << ", " << o.max_delay << "]";
    return Fail(why, "delay", params(delay_index), rule.str());
  }
  if (why) why->clear();
  return true;
}

}  // namespace

MovementPrimitive::~MovementPrimitive() = default;

double MovementPrimitive::DurationViolation(double duration, double lo, double hi) {
  if (std::isnan(duration)) return std::numeric_limits<double>::infinity();
  return std::max(lo - duration, 0.0) + std::max(duration - hi, 0.0);
}

bool DurationValid(double duration, double lo, double hi) {
  return std::isfinite(duration) && duration >= lo && duration <= hi;
}

bool TrajectoryWithinLimits(const Eigen::Ref<const Eigen::MatrixXd>& q, const Eigen::VectorXd& lower,
                            const Eigen::VectorXd& upper, std::string* why) {
  MOEPS_REQUIRE(lower.size() == q.cols(), "lower.size()", lower.size(),
                "must equal the trajectory's joints " + std::to_string(q.cols()));
  MOEPS_REQUIRE(upper.size() == q.cols(), "upper.size()", upper.size(),
                "must equal the trajectory's joints " + std::to_string(q.cols()));
  for (Eigen::Index j = 0; j < q.cols(); ++j)
    for (Eigen::Index k = 0; k < q.rows(); ++k) {
      const double v = q(k, j);
      if (!(v >= lower(j) && v <= upper(j))) {
        std::ostringstream rule;
        rule.precision(17);
        rule << "outside the joint limits [" << lower(j) << ", " << upper(j) << "]";
        return Fail(why, "q(" + std::to_string(k) + ", " + std::to_string(j) + ")", v, rule.str());
      }
    }
  if (why) why->clear();
  return true;
}

// ---------------------------------------------------------------------------------------------------- ProMP

bool ProMPOptions::IsValid(std::string* why) const {
  if (why) why->clear();
  return BasisOptionsValid(*this, why) && TimingValid(*this, why);
}

ProMP::ProMP(ProMPOptions options) : options_(options) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument("ProMPOptions: " + why);
  const int K = options_.basis_per_joint;
  double spacing = 1.0;
  if (options_.zero_start) {
    EvenCentres(K + 1, &centres_, &spacing);  // K >= 1, so K + 1 >= 2 centres with phi_0 at phase 0
  } else {
    EvenCentres(K, &centres_, &spacing);
  }
  sigma_ = options_.width * spacing;
  int n = options_.num_joints * K;
  if (options_.learn_duration) duration_index_ = n++;
  if (options_.learn_delay) delay_index_ = n++;
  num_parameters_ = n;
  if (options_.zero_start) {
    Eigen::VectorXd phi0(K + 1);
    NormalisedGaussians(0.0, centres_, sigma_, phi0.data(), nullptr);
    psi_start_ratio_ = phi0.tail(K) / phi0(0);
  }
}

void ProMP::NormalisedBasis(double phase, Eigen::VectorXd* phi, Eigen::VectorXd* dphi) const {
  phi->resize(centres_.size());
  if (dphi) dphi->resize(centres_.size());
  NormalisedGaussians(phase, centres_, sigma_, phi->data(), dphi ? dphi->data() : nullptr);
}

void ProMP::WeightBasis(double phase, Eigen::VectorXd* psi, Eigen::VectorXd* dpsi) const {
  const int K = options_.basis_per_joint;
  Eigen::VectorXd phi, dphi;
  NormalisedBasis(phase, &phi, &dphi);
  if (!options_.zero_start) {
    *psi = phi;
    if (dpsi) *dpsi = dphi;
    return;
  }
  *psi = phi.tail(K) - psi_start_ratio_ * phi(0);
  if (dpsi) *dpsi = dphi.tail(K) - psi_start_ratio_ * dphi(0);
}

double ProMP::Duration(const Eigen::Ref<const Eigen::VectorXd>& params) const {
  return duration_index_ >= 0 ? params(duration_index_) : options_.duration;
}

double ProMP::Delay(const Eigen::Ref<const Eigen::VectorXd>& params) const {
  return delay_index_ >= 0 ? params(delay_index_) : options_.delay;
}

bool ProMP::ParametersValid(const Eigen::Ref<const Eigen::VectorXd>& params, std::string* why) const {
  return ParamsValid(*this, options_, duration_index_, delay_index_, params, why);
}

void ProMP::Trajectory(const Eigen::Ref<const Eigen::VectorXd>& params, const Eigen::VectorXd& q0,
                       const Eigen::VectorXd& qd0, double dt, int steps, Eigen::MatrixXd* q,
                       Eigen::MatrixXd* qd) const {
  RequireTrajectoryInput(*this, params, q0, qd0, dt, steps, q, qd);
  Eigen::MatrixXd psi, dpsi;
  TimeBasis(Duration(params), Delay(params), dt, steps, &psi, &dpsi);
  TrajectoryFromBasis(params, psi, dpsi, q0, q, qd);
}

void ProMP::TimeBasis(double duration, double delay, double dt, int steps, Eigen::MatrixXd* psi,
                      Eigen::MatrixXd* dpsi) const {
  MOEPS_REQUIRE(std::isfinite(duration) && duration > 0.0, "duration", duration, "must be finite and > 0");
  MOEPS_REQUIRE(std::isfinite(delay) && delay >= 0.0, "delay", delay, "must be finite and >= 0");
  MOEPS_REQUIRE(std::isfinite(dt) && dt > 0.0, "dt", dt, "must be finite and > 0");
  MOEPS_REQUIRE(steps >= 0, "steps", steps, "must be >= 0");
  MOEPS_REQUIRE(psi != nullptr && dpsi != nullptr, "psi, dpsi", "null", "outputs must not be null");
  const int K = options_.basis_per_joint, G = num_gaussians();
  const double T = duration;
  psi->resize(steps, K);
  dpsi->resize(steps, K);
  double phi[64], dphi[64];
  std::vector<double> phi_heap, dphi_heap;
  double* p = phi;
  double* dp = dphi;
  if (G > 64) {
    phi_heap.resize(G);
    dphi_heap.resize(G);
    p = phi_heap.data();
    dp = dphi_heap.data();
  }
  const double inv_T = 1.0 / T;
  for (int k = 0; k < steps; ++k) {
    const double u = k * dt - delay;
    double s = u * inv_T;
    const bool inside = u >= 0.0 && u <= T;
    s = std::min(std::max(s, 0.0), 1.0);
    NormalisedGaussians(s, centres_, sigma_, p, dp);
    const double vscale = inside ? inv_T : 0.0;
    if (options_.zero_start) {
      for (int i = 0; i < K; ++i) {
        (*psi)(k, i) = p[i + 1] - psi_start_ratio_(i) * p[0];
        (*dpsi)(k, i) = vscale * (dp[i + 1] - psi_start_ratio_(i) * dp[0]);
      }
    } else {
      for (int i = 0; i < K; ++i) {
        (*psi)(k, i) = p[i];
        (*dpsi)(k, i) = vscale * dp[i];
      }
    }
  }
}

void ProMP::TrajectoryFromBasis(const Eigen::Ref<const Eigen::VectorXd>& params, const Eigen::MatrixXd& psi,
                                const Eigen::MatrixXd& dpsi, const Eigen::VectorXd& q0, Eigen::MatrixXd* q,
                                Eigen::MatrixXd* qd) const {
  const int J = options_.num_joints, K = options_.basis_per_joint;
  MOEPS_REQUIRE(params.size() == num_parameters_, "params.size()", params.size(),
                "must equal num_parameters() = " + std::to_string(num_parameters_));
  MOEPS_REQUIRE(psi.cols() == K && dpsi.cols() == K && dpsi.rows() == psi.rows(), "psi",
                ShapeString(psi.rows(), psi.cols()),
                "psi and dpsi must both be steps x basis_per_joint (" + std::to_string(K) + "), as TimeBasis writes");
  MOEPS_REQUIRE(q0.size() == J, "q0.size()", q0.size(), "must equal num_joints() = " + std::to_string(J));
  MOEPS_REQUIRE(q != nullptr && qd != nullptr, "q, qd", "null", "outputs must not be null");
  // W (K x J): column j holds joint j's weights, scaled.
  const Eigen::Map<const Eigen::MatrixXd, 0, Eigen::OuterStride<>> Wmap(params.data(), K, J, Eigen::OuterStride<>(K));
  const Eigen::MatrixXd W = options_.weight_scale * Wmap;
  q->noalias() = psi * W;
  qd->noalias() = dpsi * W;
  if (options_.zero_start) q->rowwise() += q0.transpose();
}

// --------------------------------------------------------------------------------------------------- ProDMP

bool ProDMPOptions::IsValid(std::string* why) const {
  if (why) why->clear();
  if (!BasisOptionsValid(*this, why) || !TimingValid(*this, why)) return false;
  if (!(std::isfinite(alpha) && alpha > 0.0)) return Fail(why, "alpha", alpha, "must be finite and > 0");
  if (!(std::isfinite(alpha_phase) && alpha_phase >= 0.0))
    return Fail(why, "alpha_phase", alpha_phase, "must be finite and >= 0");
  if (quadrature_points < 1 || quadrature_points > 16)
    return Fail(why, "quadrature_points", quadrature_points, "must be in 1..16");
  if (relative_goal && !learn_goal) return Fail(why, "relative_goal", "true", "needs learn_goal");
  if (!(std::isfinite(goal_scale) && goal_scale > 0.0))
    return Fail(why, "goal_scale", goal_scale, "must be finite and > 0");
  if (canonical_phase_basis && !(alpha_phase > 0.0))
    return Fail(why, "alpha_phase", alpha_phase, "must be > 0 with canonical_phase_basis");
  return true;
}

ProDMP::ProDMP(ProDMPOptions options) : options_(options) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument("ProDMPOptions: " + why);
  const int K = options_.basis_per_joint;
  double spacing = 1.0;
  EvenCentres(K, &centres_, &spacing);
  sigma_ = options_.width * spacing;
  if (options_.canonical_phase_basis) {
    const Eigen::VectorXd s_centres = centres_;
    for (int i = 0; i < K; ++i) centres_(i) = std::exp(-options_.alpha_phase * s_centres(i));
    sigmas_.resize(K);
    if (K == 1) {
      sigmas_(0) = options_.width;
    } else {
      for (int i = 0; i + 1 < K; ++i) sigmas_(i) = options_.width * std::abs(centres_(i + 1) - centres_(i));
      sigmas_(K - 1) = sigmas_(K - 2);
    }
  }
  int n = options_.num_joints * K;
  if (options_.learn_goal) {
    goal_index_ = n;
    n += options_.num_joints;
  }
  if (options_.learn_duration) duration_index_ = n++;
  if (options_.learn_delay) delay_index_ = n++;
  num_parameters_ = n;
  GaussLegendre01(options_.quadrature_points, &gl_nodes_, &gl_weights_);

  weight_factors_ = Eigen::VectorXd::Constant(K, options_.weight_scale);
  goal_factor_ = options_.goal_scale;
  if (options_.auto_scale_basis) {
    // The forced responses on s in [0, 5] (T = 1, 1000 samples per unit of s), each peak refined by the parabola
    // through the largest sample and its neighbours (the grid alone would be ~1e-6 low), and the goal response's
    // maximum, which is at s = 5 (it rises monotonically).
    constexpr int kPerUnit = 1000, kUnits = 5;
    Eigen::MatrixXd Phi, dPhi;
    ForcedBasis(1.0, 0.0, 1.0 / kPerUnit, kUnits * kPerUnit + 1, &Phi, &dPhi);
    for (int i = 0; i < K; ++i) {
      Eigen::Index at = 0;
      double peak = Phi.col(i).maxCoeff(&at);
      if (at > 0 && at + 1 < Phi.rows()) {
        const double a = Phi(at - 1, i), b = peak, c = Phi(at + 1, i);
        const double curvature = a - 2.0 * b + c;
        if (curvature < 0.0) peak = b - 0.125 * (c - a) * (c - a) / curvature;
      }
      if (!(peak > 0.0))
        throw std::invalid_argument("ProDMPOptions: auto_scale_basis: basis " + std::to_string(i) +
                                    " has no positive response");
      weight_factors_(i) /= peak;
    }
    const double a = 0.5 * options_.alpha * kUnits;
    goal_factor_ /= 1.0 - (1.0 + a) * std::exp(-a);
  }
}

void ProDMP::Basis(double s, double* phi) const {
  if (!options_.canonical_phase_basis) {
    NormalisedGaussians(s, centres_, sigma_, phi, nullptr);
    return;
  }
  const double x = std::exp(-options_.alpha_phase * s);
  const int K = static_cast<int>(centres_.size());
  double emax = -std::numeric_limits<double>::infinity();
  for (int i = 0; i < K; ++i) {
    const double d = (x - centres_(i)) / sigmas_(i);
    phi[i] = -0.5 * d * d;
    emax = std::max(emax, phi[i]);
  }
  double sum = 0.0;
  for (int i = 0; i < K; ++i) {
    phi[i] = std::exp(phi[i] - emax);
    sum += phi[i];
  }
  for (int i = 0; i < K; ++i) phi[i] /= sum;
}

void ProDMP::ForcedBasis(double T, double delay, double dt, int steps, Eigen::MatrixXd* Phi_out,
                         Eigen::MatrixXd* dPhi_out) const {
  const int K = options_.basis_per_joint, Q = options_.quadrature_points;
  const double alpha = options_.alpha, beta = 0.25 * alpha;
  const double r = -alpha / (2.0 * T);
  const double h_scale = alpha * beta / (T * T);
  const double inv_T = 1.0 / T;
  // By the exact exponential recursion between grid points and Gauss-Legendre quadrature of the local
  // integrals. A step longer than a quarter Gaussian width (in time) is subdivided.
  Eigen::MatrixXd& Phi = *Phi_out;
  Eigen::MatrixXd& dPhi = *dPhi_out;
  Phi.setZero(steps, K);
  dPhi.setZero(steps, K);
  Eigen::VectorXd I1 = Eigen::VectorXd::Zero(K), I2 = Eigen::VectorXd::Zero(K);
  Eigen::VectorXd phi(K), l1(K), l2(K);
  const double max_sub = 0.25 * sigma_ * T;
  double u_prev = 0.0;
  for (int k = 0; k < steps; ++k) {
    const double u = k * dt - delay;
    if (u < 0.0) continue;  // hold: filled in by the caller
    const double span = u - u_prev;
    const int subs = span > max_sub ? static_cast<int>(std::ceil(span / max_sub)) : 1;
    const double h = span / subs;
    for (int m = 0; m < subs && h > 0.0; ++m) {
      const double a = u_prev + m * h;  // sub-interval [a, a + h]
      l1.setZero();
      l2.setZero();
      for (int n = 0; n < Q; ++n) {
        const double tau = h * gl_nodes_(n);  // v = a + tau
        const double v = a + tau;
        const double s = v * inv_T;
        Basis(s, phi.data());
        const double f = h_scale * std::exp(-options_.alpha_phase * s);
        const double e = std::exp(r * (h - tau));
        const double wq = h * gl_weights_(n) * f * e;
        l1 += wq * phi;
        l2 += (wq * (h - tau)) * phi;
      }
      const double eh = std::exp(r * h);
      I2 = eh * (I2 + h * I1) + l2;
      I1 = eh * I1 + l1;
    }
    u_prev = u;
    Phi.row(k) = I2.transpose();
    dPhi.row(k) = (I1 + r * I2).transpose();
  }
}

double ProDMP::Duration(const Eigen::Ref<const Eigen::VectorXd>& params) const {
  return duration_index_ >= 0 ? params(duration_index_) : options_.duration;
}

double ProDMP::Delay(const Eigen::Ref<const Eigen::VectorXd>& params) const {
  return delay_index_ >= 0 ? params(delay_index_) : options_.delay;
}

bool ProDMP::ParametersValid(const Eigen::Ref<const Eigen::VectorXd>& params, std::string* why) const {
  return ParamsValid(*this, options_, duration_index_, delay_index_, params, why);
}

double ProDMP::Goal(const Eigen::Ref<const Eigen::VectorXd>& params, const Eigen::VectorXd& q0, int joint) const {
  if (!options_.learn_goal) return q0(joint);
  const double g = goal_factor_ * params(goal_index_ + joint);
  return options_.relative_goal ? q0(joint) + g : g;
}

void ProDMP::Trajectory(const Eigen::Ref<const Eigen::VectorXd>& params, const Eigen::VectorXd& q0,
                        const Eigen::VectorXd& qd0, double dt, int steps, Eigen::MatrixXd* q,
                        Eigen::MatrixXd* qd) const {
  RequireTrajectoryInput(*this, params, q0, qd0, dt, steps, q, qd);
  const int J = options_.num_joints, K = options_.basis_per_joint;
  const double T = Duration(params), delay = Delay(params);
  const double r = -options_.alpha / (2.0 * T);

  const Eigen::Map<const Eigen::MatrixXd, 0, Eigen::OuterStride<>> Wmap(params.data(), K, J, Eigen::OuterStride<>(K));
  const Eigen::MatrixXd W = weight_factors_.asDiagonal() * Wmap;
  Eigen::VectorXd g(J), c1(J), c2(J);
  for (int j = 0; j < J; ++j) {
    g(j) = Goal(params, q0, j);
    c1(j) = q0(j) - g(j);
    c2(j) = qd0(j) - r * c1(j);
  }
  Eigen::MatrixXd Phi, dPhi;
  ForcedBasis(T, delay, dt, steps, &Phi, &dPhi);
  q->noalias() = Phi * W;
  qd->noalias() = dPhi * W;
  for (int k = 0; k < steps; ++k) {
    const double u = k * dt - delay;
    if (u < 0.0) {
      q->row(k) = q0.transpose();
      qd->row(k) = qd0.transpose();
      continue;
    }
    const double e = std::exp(r * u);
    for (int j = 0; j < J; ++j) {
      (*q)(k, j) += c1(j) * e + c2(j) * u * e + g(j);
      (*qd)(k, j) += c1(j) * r * e + c2(j) * (1.0 + r * u) * e;
    }
  }
}

}  // namespace moeps
