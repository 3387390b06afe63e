// PD tracking with gravity compensation and torque limits (docs/formulas.md Sec. 8), independent of the
// simulator: per joint j,
//
//   tau_j = clip( Kp_j (q_des_j - q_j) + Kd_j (qd_des_j - qd_j) + b_j,  tau_lower_j, tau_upper_j ),
//
// with b the simulator's bias forces at the current state (MuJoCo: qfrc_bias = gravity + Coriolis/centrifugal,
// at the joint's dof), so that a zero tracking error holds the arm against gravity. MuJoCo's side (reading q,
// qd, b and mapping tau to actuator controls ctrl = tau / gear) is MujocoEnv::StepPd (rollouts/mujoco_env.h).
#pragma once

#include <string>

#include <Eigen/Core>

namespace moeps {

struct PdOptions {
  Eigen::VectorXd kp;         // position gains, >= 0, one per joint
  Eigen::VectorXd kd;         // velocity gains, >= 0, same size
  Eigen::VectorXd tau_lower;  // torque limits, tau_lower <= tau_upper (may be -inf / +inf), same size
  Eigen::VectorXd tau_upper;
  bool gravity_compensation = true;  // add the bias forces b

  // True if the sizes agree and the entries follow the rules above; else *why names the field.
  bool IsValid(std::string* why) const;
};

class PdController {
 public:
  // Throws std::invalid_argument ("field = value: rule") for invalid options.
  explicit PdController(PdOptions options);

  int num_joints() const { return static_cast<int>(options_.kp.size()); }
  const PdOptions& options() const { return options_; }

  // tau (resized to num_joints()) from the desired and the current positions/velocities and the bias forces.
  // Sizes are not checked here (the hot path); CheckSizes() does it once per episode.
  template <typename A, typename B, typename C, typename D, typename E>
  void Torque(const A& q_des, const B& qd_des, const C& q, const D& qd, const E& bias, Eigen::VectorXd* tau) const {
    const Eigen::Index n = options_.kp.size();
    tau->resize(n);
    for (Eigen::Index j = 0; j < n; ++j) {
      double t = options_.kp[j] * (q_des[j] - q[j]) + options_.kd[j] * (qd_des[j] - qd[j]);
      if (options_.gravity_compensation) t += bias[j];
      (*tau)[j] =
          t < options_.tau_lower[j] ? options_.tau_lower[j] : (t > options_.tau_upper[j] ? options_.tau_upper[j] : t);
    }
  }
  // Eigen::VectorXd convenience overload.
  void Torque(const Eigen::VectorXd& q_des, const Eigen::VectorXd& qd_des, const Eigen::VectorXd& q,
              const Eigen::VectorXd& qd, const Eigen::VectorXd& bias, Eigen::VectorXd* tau) const {
    Torque<Eigen::VectorXd, Eigen::VectorXd, Eigen::VectorXd, Eigen::VectorXd, Eigen::VectorXd>(q_des, qd_des, q, qd,
                                                                                                bias, tau);
  }

  // std::invalid_argument naming `field` unless size == num_joints().
  void CheckSize(Eigen::Index size, const std::string& field) const;

 private:
  PdOptions options_;
};

}  // namespace moeps
