// Movement primitives (docs/formulas.md Sec. 8; SVSL App. C.4, Di-SkilL App. B/C): a parameter vector theta becomes a
// desired joint trajectory (positions and velocities) that a controller tracks in simulation.
//
// Two primitives share one interface:
//   ProMP  (Paraschos et al. 2013)  q(t) = [q0 +] Phi(s)^T w, normalised Gaussian radial basis functions over the
//          phase s = (t - delay) / T in [0, 1] (they sum to one at every phase);
//   ProDMP (Li et al. 2023)         the DMP's linear second-order ODE solved in closed form,
//          q(t) = c1 y1(t) + c2 y2(t) + g + Phi(t)^T w, with y1, y2 the homogeneous solutions and c1, c2 fixed by
//          the initial position and velocity (q(0) = q0 and qd(0) = qd0 hold exactly).
//
// Parameter layout (both primitives; index helpers below):
//   [ weights (joint-major: joint j's basis_per_joint weights are contiguous, j = 0..num_joints-1),
//     goal (ProDMP with learn_goal only; one per joint),
//     duration T (learn_duration only),
//     start delay (learn_delay only) ]
//
// Validity before simulation (both papers): a learned duration outside [min_duration, max_duration] or a delay
// outside [min_delay, max_delay] is invalid. Tasks call ParametersValid() first and punish without simulating;
// Trajectory() itself only requires T > 0 and delay >= 0 (finite), so a caller may still look at the curve.
//
// Time: sample k is at t = k * dt, k = 0..steps-1. Before the delay the desired state is the start state; see
// each class for what happens after t = delay + T.
//
// All methods are const and thread-safe; no state is kept between calls.
#pragma once

#include <string>

#include <Eigen/Core>

namespace moeps {

class MovementPrimitive {
 public:
  virtual ~MovementPrimitive();
  virtual int num_parameters() const = 0;
  virtual int num_joints() const = 0;

  // Desired positions and velocities (steps x joints each) at times k*dt, k = 0..steps-1, for the episode
  // starting at joint positions q0 and velocities qd0 (num_joints each). params has num_parameters() finite
  // entries, dt > 0, steps >= 0; the learned duration must be > 0 and the learned delay >= 0 (otherwise
  // std::invalid_argument naming the field). q and qd are resized.
  virtual void Trajectory(const Eigen::Ref<const Eigen::VectorXd>& params, const Eigen::VectorXd& q0,
                          const Eigen::VectorXd& qd0, double dt, int steps, Eigen::MatrixXd* q,
                          Eigen::MatrixXd* qd) const = 0;

  // True if params may be simulated: the right size, finite, duration and delay (if learned) inside their
  // ranges. On false, *why (if given) says which rule failed ("duration = 3: outside [0.45, 1.7]").
  virtual bool ParametersValid(const Eigen::Ref<const Eigen::VectorXd>& params, std::string* why = nullptr) const = 0;

  // The duration T and the start delay these params select (the fixed option values when not learned).
  virtual double Duration(const Eigen::Ref<const Eigen::VectorXd>& params) const = 0;
  virtual double Delay(const Eigen::Ref<const Eigen::VectorXd>& params) const = 0;

  // How far a learned duration lies outside [lo, hi] (0 inside; Di-SkilL App. C's r_dur uses this).
  static double DurationViolation(double duration, double lo, double hi);
};

// True if lo <= duration <= hi and duration is finite (the duration-validity rule of both papers).
bool DurationValid(double duration, double lo, double hi);

// True if every entry of q (steps x joints) lies in [lower_j, upper_j] of its column (joint limits).
// On false, *why (if given) names the first violating step and joint.
bool TrajectoryWithinLimits(const Eigen::Ref<const Eigen::MatrixXd>& q, const Eigen::VectorXd& lower,
                            const Eigen::VectorXd& upper, std::string* why = nullptr);

// ---------------------------------------------------------------------------------------------------- ProMP
struct ProMPOptions {
  int num_joints = 1;
  int basis_per_joint = 5;  // learned weights per joint (>= 1)
  // zero_start: q(t) = q0 + weight_scale * sum_i w_i psi_i(s) with psi_i(0) = 0 exactly, so the trajectory starts
  // at q0. Construction: basis_per_joint + 1 normalised Gaussians phi_0..phi_K (centres evenly on [0, 1], phi_0 at
  // phase 0); the weight of phi_0 is not learned but set so that the curve starts at 0:
  //   psi_i(s) = phi_i(s) - phi_i(0) / phi_0(0) * phi_0(s),   i = 1..K.
  // The psi_i are linearly independent (no parameter direction without effect), constant offsets are not
  // representable (they are fixed by q0). The start velocity is in general not 0.
  // !zero_start: q(t) = weight_scale * sum_i w_i phi_i(s) (absolute; q0 and qd0 are ignored), K Gaussians with
  // centres evenly on [0, 1] (one basis: centre 0.5, a constant trajectory).
  bool zero_start = true;
  // Gaussian standard deviation in units of the centre spacing (1/sqrt(3): fancy_gym's bandwidth factor 3).
  double width = 0.5773502691896258;
  double weight_scale = 1.0;  // multiplies the weights (positive)

  double duration = 1.0;  // T when not learned (> 0)
  bool learn_duration = false;
  double min_duration = 0.1, max_duration = 10.0;  // valid range of a learned T (0 < min <= max)
  bool learn_delay = false;
  double delay = 0.0;                       // start delay when not learned (>= 0)
  double min_delay = 0.0, max_delay = 1.0;  // valid range of a learned delay (0 <= min <= max)

  bool IsValid(std::string* why) const;
};

// q(t) for phase s = (t - delay)/T clamped to [0, 1]: before the delay q is the start value, after delay + T the
// final value; qd = dq/dt by the analytic derivative of the basis (1/T * dq/ds inside, 0 outside).
class ProMP : public MovementPrimitive {
 public:
  // Throws std::invalid_argument for invalid options.
  explicit ProMP(ProMPOptions options);

  int num_parameters() const override { return num_parameters_; }
  int num_joints() const override { return options_.num_joints; }
  void Trajectory(const Eigen::Ref<const Eigen::VectorXd>& params, const Eigen::VectorXd& q0,
                  const Eigen::VectorXd& qd0, double dt, int steps, Eigen::MatrixXd* q,
                  Eigen::MatrixXd* qd) const override;
  bool ParametersValid(const Eigen::Ref<const Eigen::VectorXd>& params, std::string* why = nullptr) const override;
  double Duration(const Eigen::Ref<const Eigen::VectorXd>& params) const override;
  double Delay(const Eigen::Ref<const Eigen::VectorXd>& params) const override;
  const ProMPOptions& options() const { return options_; }

  // Parameter indices (-1 when not learned).
  int weight_index(int joint, int basis) const { return joint * options_.basis_per_joint + basis; }
  int duration_index() const { return duration_index_; }
  int delay_index() const { return delay_index_; }

  // Trajectory in two halves. TimeBasis: the weight basis on the time grid t_k = k dt (k < steps) for one duration
  // and delay, psi (steps x basis_per_joint) and its time derivative dpsi (zero before the delay and after the
  // end). TrajectoryFromBasis: q = psi W (+ q0 for zero_start), qd = dpsi W. Trajectory(params, ...) equals
  // TrajectoryFromBasis(params, TimeBasis(Duration(params), Delay(params), ...)) bit for bit; a caller whose duration
  // and delay are not learned computes the basis once and saves its exps on every episode. Bad arguments throw
  // std::invalid_argument naming the argument.
  void TimeBasis(double duration, double delay, double dt, int steps, Eigen::MatrixXd* psi,
                 Eigen::MatrixXd* dpsi) const;
  void TrajectoryFromBasis(const Eigen::Ref<const Eigen::VectorXd>& params, const Eigen::MatrixXd& psi,
                           const Eigen::MatrixXd& dpsi, const Eigen::VectorXd& q0, Eigen::MatrixXd* q,
                           Eigen::MatrixXd* qd) const;

  // The normalised Gaussians at phase s (any real s): phi (sum one) and dphi/ds, num_gaussians() each.
  void NormalisedBasis(double phase, Eigen::VectorXd* phi, Eigen::VectorXd* dphi) const;
  // The basis_per_joint functions multiplying the weights (psi for zero_start, else phi) and d/ds.
  void WeightBasis(double phase, Eigen::VectorXd* psi, Eigen::VectorXd* dpsi) const;
  int num_gaussians() const { return static_cast<int>(centres_.size()); }
  const Eigen::VectorXd& centres() const { return centres_; }
  double sigma() const { return sigma_; }

 private:
  ProMPOptions options_;
  int num_parameters_ = 0;
  int duration_index_ = -1, delay_index_ = -1;
  Eigen::VectorXd centres_;
  double sigma_ = 0.0;
  Eigen::VectorXd psi_start_ratio_;  // zero_start: phi_i(0) / phi_0(0), i = 1..K
};

// --------------------------------------------------------------------------------------------------- ProDMP
struct ProDMPOptions {
  int num_joints = 1;
  int basis_per_joint = 5;            // forcing-term weights per joint (>= 1)
  double width = 0.5773502691896258;  // Gaussian sd in units of the centre spacing (as ProMP)
  double weight_scale = 1.0;          // multiplies the weights (positive)
  double alpha = 25.0;                // DMP stiffness alpha (> 0); beta = alpha / 4 (critical damping)
  double alpha_phase = 3.0;           // canonical system x(s) = exp(-alpha_phase * s) (>= 0)
  // learn_goal: one goal per joint follows the weights (absolute, or q0 + parameter when relative_goal);
  // !learn_goal: the goal is q0 (the DMP returns to its start once the forcing has decayed).
  bool learn_goal = true;
  bool relative_goal = false;
  double goal_scale = 1.0;    // multiplies the learned goal parameters (positive)
  int quadrature_points = 8;  // Gauss-Legendre points per step of the basis integrals (1..16)
  // canonical_phase_basis: the Gaussians live on the canonical phase x = exp(-alpha_phase s) instead of s (the
  // ProDMP of Li et al. 2023 as fancy_gym / Di-SkilL run it): centres evenly in time on [delay, delay + T], i.e.
  // at x_i = exp(-alpha_phase i / (K - 1)), each with its own standard deviation width * |x_{i+1} - x_i| (the last
  // one the previous gap; one basis: centre s = 0.5, sd = width). Needs alpha_phase > 0.
  bool canonical_phase_basis = false;
  // auto_scale_basis: every weight's basis is divided by its largest value over s in [0, 5] (the forced response
  // from rest to a unit weight), and the goal's by the largest value of its response 1 - (1 + alpha s / 2)
  // exp(-alpha s / 2) there, so that every parameter moves the trajectory by about its own size; weight_scale and
  // goal_scale multiply on top (Di-SkilL's auto_scale_basis). The factors do not depend on T.
  bool auto_scale_basis = false;

  double duration = 1.0;  // T when not learned (> 0)
  bool learn_duration = false;
  double min_duration = 0.1, max_duration = 10.0;
  bool learn_delay = false;
  double delay = 0.0;
  double min_delay = 0.0, max_delay = 1.0;

  bool IsValid(std::string* why) const;
};

// The DMP  T^2 q'' = alpha (beta (g - q) - T q') + alpha beta x(s) sum_i phi_i(s) w_i  with u = t - delay,
// s = u / T, phi the normalised Gaussians over s (centres evenly on [0, 1]) and x(s) = exp(-alpha_phase s) the
// canonical phase that makes the forcing decay. (The forcing is scaled by alpha beta so that weights have position
// units.) With r = -alpha / (2T) (double root) the homogeneous solutions are y1 = e^{ru}, y2 = u e^{ru}, and
//   q(u) = c1 y1(u) + c2 y2(u) + g + sum_i w_i Phi_i(u),  Phi_i(u) = int_0^u (u - v) e^{r(u - v)} h_i(v) dv,
// h_i = alpha beta / T^2 x phi_i, so Phi_i(0) = Phi_i'(0) = 0 and c1 = q0 - g, c2 = qd0 - r c1 exactly. The
// integrals are evaluated on the requested time grid by an exact exponential recursion between samples and
// Gauss-Legendre quadrature inside each step (relative accuracy ~1e-12 for dt <= T/20). The ODE runs on past
// u = T (the forcing keeps decaying, q -> g). Before the delay the desired state is (q0, qd0).
class ProDMP : public MovementPrimitive {
 public:
  explicit ProDMP(ProDMPOptions options);

  int num_parameters() const override { return num_parameters_; }
  int num_joints() const override { return options_.num_joints; }
  void Trajectory(const Eigen::Ref<const Eigen::VectorXd>& params, const Eigen::VectorXd& q0,
                  const Eigen::VectorXd& qd0, double dt, int steps, Eigen::MatrixXd* q,
                  Eigen::MatrixXd* qd) const override;
  bool ParametersValid(const Eigen::Ref<const Eigen::VectorXd>& params, std::string* why = nullptr) const override;
  double Duration(const Eigen::Ref<const Eigen::VectorXd>& params) const override;
  double Delay(const Eigen::Ref<const Eigen::VectorXd>& params) const override;
  const ProDMPOptions& options() const { return options_; }

  int weight_index(int joint, int basis) const { return joint * options_.basis_per_joint + basis; }
  int goal_index(int joint) const { return goal_index_ < 0 ? -1 : goal_index_ + joint; }
  int duration_index() const { return duration_index_; }
  int delay_index() const { return delay_index_; }

  // The goal g of joint j for these params and start q0.
  double Goal(const Eigen::Ref<const Eigen::VectorXd>& params, const Eigen::VectorXd& q0, int joint) const;
  // The factors multiplying weight i of every joint (weight_scale, times the auto-scale factor) and every goal.
  const Eigen::VectorXd& weight_factors() const { return weight_factors_; }
  double goal_factor() const { return goal_factor_; }

 private:
  // The normalised Gaussians at linear phase s (phi, basis_per_joint entries), on s or on exp(-alpha_phase s).
  void Basis(double s, double* phi) const;
  // Phi (steps x K) and dPhi/du on the grid u_k = k dt - delay (rows with u_k < 0 are left zero).
  void ForcedBasis(double T, double delay, double dt, int steps, Eigen::MatrixXd* Phi, Eigen::MatrixXd* dPhi) const;

  ProDMPOptions options_;
  int num_parameters_ = 0;
  int goal_index_ = -1, duration_index_ = -1, delay_index_ = -1;
  Eigen::VectorXd centres_, sigmas_;  // on s (one sigma) or on the canonical phase (one per centre)
  double sigma_ = 0.0;                // the Gaussian width in s (linear) or width x the centre spacing in s
  Eigen::VectorXd weight_factors_;
  double goal_factor_ = 1.0;
  Eigen::VectorXd gl_nodes_, gl_weights_;  // on [0, 1]
};

}  // namespace moeps
